// chalk view ([view.page]): draws the data chalk put in #chalk-data on canvases, with an
// orthographic camera of its own. Plain script, no library, nothing fetched.
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('chalk-data').textContent);
  const RF = 19; // [view.data] floats per record: step, centre 3, normal 3, friction 3, applied 3, hand 3, contacts, crossing, corrections
  const COLORS = { // [view.states]
    plain: '#c9cfc6', receded: '#5fb8a8', touching: '#f0a030', pushed: '#4f7df5', broken: '#2fcf5f',
    penetrating: '#ef4040', worn: '#59605b', cut: '#c46a9a',
    normal: '#5ad0f0', friction: '#f08a3a', applied: '#d070f0', hand: '#ffe14d', path: '#8c9690', other: '#d070f0', mark: '#f5f5ee', board: '#263a2d'
  };
  const STATE_NAMES = [['touching', 'touching the board'], ['pushed', 'pushed out (a penetration that did not break)'], ['broken', 'broken bond (recedes next step)'],
    ['penetrating', 'through the board, not pushed out'], ['receded', 'receded at least once'], ['plain', 'other particles'],
    ['cut', 'cut off the stick: the piece is left where it broke']];

  function f32(b64) {
    const bin = atob(b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return new Float32Array(bytes.buffer);
  }
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const mul = (a, k) => [a[0] * k, a[1] * k, a[2] * k];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const len = (a) => Math.sqrt(dot(a, a));
  const unit = (a) => { const l = len(a); return l > 0 ? mul(a, 1 / l) : [0, 0, 0]; };
  const finite3 = (a) => Number.isFinite(a[0]) && Number.isFinite(a[1]) && Number.isFinite(a[2]);

  // ---- the data ----
  const scene = data.scene;
  let offsets = null, active = null;
  if (scene) {
    offsets = f32(scene.offsets);
    active = new Uint8Array(scene.particles);
    for (let i = 0; i < scene.particles; i++) active[i] = scene.active.charCodeAt(i) === 49 ? 1 : 0;
  }
  const traces = data.traces.map(function (t) {
    const table = f32(t.table);
    const byFrame = new Map(); // frame index -> events (frame = record index + 1; the initial state is frame 0)
    for (const e of t.events) byFrame.set(e.i + 1, e);
    const frames = t.records;
    const col = (f, k) => table[f * RF + k];
    let maxF = 1e-12;
    for (let f = 0; f < frames; f++) {
      for (const k of [4, 7, 10]) {
        const m = len([col(f, k), col(f, k + 1), col(f, k + 2)]);
        if (Number.isFinite(m) && m > maxF) maxF = m;
      }
    }
    return { meta: t, table, byFrame, frames, col, maxForce: maxF, cache: null };
  });
  const first = Math.min(...traces.map((t) => t.meta.initial_step));
  const last = Math.max(...traces.map((t) => t.meta.initial_step + t.frames - 1));

  // The state of a trace at frame f: recessions so far, marks so far, the sets of the step.
  function stateAt(tr, f) {
    let c = tr.cache;
    if (!c || c.f > f) {
      // cutAt[i]: the frame in which particle i was cut off the stick, -1 while it is not ([fracture.pieces.shown])
      c = { f: -1, recede: new Uint16Array(scene ? scene.particles : 0), cutAt: new Int32Array(scene ? scene.particles : 0).fill(-1), marks: [], touch: [] };
    }
    for (let g = c.f + 1; g <= f; g++) {
      const e = tr.byFrame.get(g);
      if (!e) continue;
      if (e.r) for (const id of e.r) c.recede[id]++;
      if (e.m) for (let k = 0; k + 2 < e.m.length; k += 3) c.marks.push([e.m[k], e.m[k + 1], e.m[k + 2]]);
      if (e.t) c.touch = e.t;
      if (e.x) for (const id of e.x) c.cutAt[id] = g;
    }
    c.f = f;
    tr.cache = c;
    const e = tr.byFrame.get(f) || {};
    return { recede: c.recede, cutAt: c.cutAt, marks: c.marks, touch: c.touch, broken: e.b || [], pen: e.p || [], receded: e.r || [], cut: e.x || [] };
  }

  function frameOf(tr, step) {
    return Math.max(0, Math.min(tr.frames - 1, step - tr.meta.initial_step));
  }

  // ---- the camera ----
  const boardN = scene ? scene.board_normal : [0, 0, 1];
  const boardU = scene ? scene.board_u : [1, 0, 0];
  const boardV = scene ? scene.board_v : [0, 1, 0];
  const view = { az: -60, el: 55, scale: 1, pan: [0, 0], target: [0, 0, 0] };
  function basis() {
    const a = view.az * Math.PI / 180, e = view.el * Math.PI / 180;
    const eye = add(add(mul(boardU, Math.cos(e) * Math.cos(a)), mul(boardV, Math.cos(e) * Math.sin(a))), mul(boardN, Math.sin(e)));
    const fwd = mul(eye, -1);
    let right = unit(cross(fwd, boardV));
    if (len(right) === 0) right = boardU;
    const up = cross(right, fwd);
    return { fwd, right, up };
  }
  // what the view frames at reset: the stick at the start (with the scene), else the centre's
  // path and the marks of the whole run
  function points0() {
    const pts = [];
    if (scene) {
      const c = [traces[0].col(0, 1), traces[0].col(0, 2), traces[0].col(0, 3)];
      const n = scene.particles, stride = Math.max(1, Math.floor(n / 2000));
      for (let i = 0; i < n; i += stride) pts.push(add(c, [offsets[3 * i], offsets[3 * i + 1], offsets[3 * i + 2]]));
      return pts.filter(finite3);
    }
    for (const tr of traces) {
      for (let f = 0; f < tr.frames; f += Math.max(1, Math.floor(tr.frames / 200))) pts.push([tr.col(f, 1), tr.col(f, 2), tr.col(f, 3)]);
      pts.push([tr.col(tr.frames - 1, 1), tr.col(tr.frames - 1, 2), tr.col(tr.frames - 1, 3)]);
      for (const e of tr.meta.events) if (e.m) for (let k = 0; k + 2 < e.m.length; k += 3 * Math.max(1, Math.floor(e.m.length / 30))) pts.push([e.m[k], e.m[k + 1], e.m[k + 2]]);
    }
    return pts.filter(finite3);
  }
  function resetView() {
    view.az = -60; view.el = 55; view.pan = [0, 0];
    const pts = points0();
    const b = basis();
    let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity], mid = [0, 0, 0];
    for (const p of pts) {
      const x = dot(p, b.right), y = dot(p, b.up);
      lo = [Math.min(lo[0], x), Math.min(lo[1], y)]; hi = [Math.max(hi[0], x), Math.max(hi[1], y)];
      mid = add(mid, p);
    }
    if (!pts.length) { lo = [-0.05, -0.05]; hi = [0.05, 0.05]; } else mid = mul(mid, 1 / pts.length);
    const cx = (lo[0] + hi[0]) / 2, cy = (lo[1] + hi[1]) / 2;
    view.target = add(add(mul(b.right, cx - dot(mid, b.right)), mul(b.up, cy - dot(mid, b.up))), mid);
    view.span = Math.max(hi[0] - lo[0], hi[1] - lo[1], 1e-6) * (scene ? 1.8 : 1.15);
    view.scale = 1;
  }
  // the camera's target at a step: with "follow", it moves with the reference trace's centre
  function targetAt(step) {
    const tr = traces[0], f = frameOf(tr, step);
    const d = sub([tr.col(f, 1), tr.col(f, 2), tr.col(f, 3)], [tr.col(0, 1), tr.col(0, 2), tr.col(0, 3)]);
    return show.follow && finite3(d) ? add(view.target, d) : view.target;
  }

  // ---- the page ----
  const slider = document.getElementById('slider');
  const stepText = document.getElementById('stepText');
  slider.min = String(first); slider.max = String(last);
  const panelsEl = document.getElementById('panels');
  const panels = traces.map(function (tr, k) {
    const div = document.createElement('div');
    div.className = 'panel';
    const h = document.createElement('h2');
    h.textContent = (traces.length > 1 ? (k === 0 ? 'reference: ' : 'other: ') : '') + tr.meta.name + ' (' + tr.meta.reading + ' reading)';
    const canvas = document.createElement('canvas');
    const hud = document.createElement('div');
    hud.className = 'hud mono';
    div.append(h, canvas, hud);
    panelsEl.append(div);
    return { tr, div, canvas, hud, ctx: canvas.getContext('2d') };
  });
  const notes = document.getElementById('notes');
  for (const n of data.notes) {
    const p = document.createElement('p');
    p.className = 'warn';
    p.textContent = n;
    notes.append(p);
  }
  const gen = document.createElement('p');
  gen.textContent = data.generator + (scene ? '; scene ' + scene.hash.slice(0, 12) + ', ' + scene.particles + ' particles, ' + scene.reading + ' reading' : '');
  notes.append(gen);
  const legend = document.getElementById('legend');
  const items = (scene ? STATE_NAMES : []).concat([['normal', 'normal force'], ['friction', 'friction'], ['applied', 'applied force'], ['hand', "hand's target"], ['mark', 'marks']]);
  for (const [key, name] of items) {
    const s = document.createElement('span');
    s.innerHTML = '<span class="sw"></span>';
    s.firstChild.style.background = COLORS[key];
    s.append(name);
    legend.append(s);
  }

  const div = data.divergence;
  const jump = document.getElementById('jump');
  const marker = document.getElementById('marker');
  if (div) {
    jump.hidden = false;
    jump.textContent = 'first divergence: step ' + div.step;
    jump.title = div.what;
    marker.hidden = false;
    marker.style.left = (last > first ? (100 * (div.step - first) / (last - first)) : 0) + '%';
    marker.title = 'first divergence, step ' + div.step + ': ' + div.what;
    jump.addEventListener('click', () => setStep(div.step));
  }

  const show = { particles: true, marks: true, forces: true, path: true, follow: !!scene };
  for (const k of Object.keys(show)) {
    const el = document.getElementById('show' + k[0].toUpperCase() + k.slice(1));
    el.checked = show[k];
    el.addEventListener('change', () => { show[k] = el.checked; draw(); });
  }

  // ---- drawing ----
  function draw() {
    const step = Number(slider.value);
    document.body.dataset.step = String(step);
    stepText.textContent = 'step ' + step + ' of ' + last;
    for (const p of panels) drawPanel(p, step);
  }

  function drawPanel(p, step) {
    const { tr, canvas, ctx } = p;
    const dpr = window.devicePixelRatio || 1;
    const W = Math.max(50, Math.round(canvas.clientWidth * dpr)), H = Math.max(50, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== W || canvas.height !== H) { canvas.width = W; canvas.height = H; }
    const b = basis();
    const s = Math.min(W, H) / view.span * view.scale;
    const target = targetAt(step);
    const proj = (q) => {
      const d = sub(q, target);
      return [W / 2 + dot(d, b.right) * s + view.pan[0] * dpr, H / 2 - dot(d, b.up) * s + view.pan[1] * dpr, dot(d, b.fwd)];
    };
    ctx.fillStyle = '#161a18';
    ctx.fillRect(0, 0, W, H);
    const f = frameOf(tr, step);
    const st = stateAt(tr, f);
    const center = [tr.col(f, 1), tr.col(f, 2), tr.col(f, 3)];
    if (scene) drawBoard(ctx, proj, target);
    if (show.marks) {
      ctx.fillStyle = COLORS.mark;
      const r = Math.max(1, (scene ? scene.particle_radius_m : 0) * s);
      for (const m of st.marks) { const q = proj(m); ctx.fillRect(q[0] - r, q[1] - r, 2 * r, 2 * r); }
    }
    if (show.path) {
      for (const other of traces) {
        if (other !== tr && traces.length > 1) drawPath(ctx, proj, other, frameOf(other, step), COLORS.other, 0.5);
      }
      drawPath(ctx, proj, tr, f, COLORS.path, 0.9);
    }
    let tip = center;
    if (scene && show.particles) tip = drawParticles(ctx, proj, tr, f, st, center, s);
    if (show.forces) drawForces(ctx, proj, tr, f, tip);
    drawHand(ctx, proj, tr, f, tip);
    if (!finite3(center)) { ctx.fillStyle = '#f66'; ctx.font = 14 * dpr + 'px sans-serif'; ctx.fillText('non-finite centre at this step', 10, 20 * dpr); }
    hud(p, f, st);
    p.div.classList.toggle('diverged', !!div && step === div.step);
  }

  function drawBoard(ctx, proj, target) {
    const c = target, e = view.span * 3 / Math.max(view.scale, 0.05);
    const o = sub(c, mul(boardN, dot(sub(c, scene.board_point), boardN)));
    const corners = [[-1, -1], [1, -1], [1, 1], [-1, 1]].map(([a, bb]) => proj(add(o, add(mul(boardU, a * e), mul(boardV, bb * e)))));
    ctx.fillStyle = COLORS.board;
    ctx.beginPath();
    corners.forEach((q, i) => (i ? ctx.lineTo(q[0], q[1]) : ctx.moveTo(q[0], q[1])));
    ctx.closePath();
    ctx.fill();
  }

  function drawPath(ctx, proj, tr, f, color, alpha) {
    ctx.strokeStyle = color; ctx.globalAlpha = alpha; ctx.lineWidth = 1.2;
    ctx.beginPath();
    let started = false;
    const stride = Math.max(1, Math.floor(f / 4000));
    for (let g = 0; g <= f; g += stride) {
      const q = proj([tr.col(g, 1), tr.col(g, 2), tr.col(g, 3)]);
      if (!Number.isFinite(q[0]) || !Number.isFinite(q[1])) { started = false; continue; }
      if (started) ctx.lineTo(q[0], q[1]); else { ctx.moveTo(q[0], q[1]); started = true; }
    }
    const q = proj([tr.col(f, 1), tr.col(f, 2), tr.col(f, 3)]);
    if (started && Number.isFinite(q[0])) ctx.lineTo(q[0], q[1]);
    ctx.stroke();
    ctx.globalAlpha = 1;
  }

  // [view.states] each particle's state at this frame, then discs farthest first; returns the tip
  function drawParticles(ctx, proj, tr, f, st, center, s) {
    const n = scene.particles, ax = scene.axis, dz = scene.recede_m;
    const state = new Uint8Array(n); // 0 plain, 1 receded, 2 touching, 3 penetrating, 4 pushed, 5 broken, 6 cut off
    for (let i = 0; i < n; i++) if (st.recede[i] > 0) state[i] = 1;
    for (const i of st.touch) state[i] = 2;
    const pushedOut = tr.col(f, 18) > 0;
    for (const i of st.pen) state[i] = pushedOut ? 4 : 3;
    for (const i of st.broken) state[i] = 5;
    for (let i = 0; i < n; i++) if (st.cutAt[i] >= 0) state[i] = 6;
    const names = ['plain', 'receded', 'touching', 'penetrating', 'pushed', 'broken', 'cut'];
    const xs = new Float32Array(n), ys = new Float32Array(n), ds = new Float32Array(n);
    let tipSum = [0, 0, 0], tipN = 0, low = null, lowH = Infinity;
    for (let i = 0; i < n; i++) {
      const k = st.recede[i] * dz;
      // [fracture.pieces.shown] a cut-off particle stays where its piece broke off: drawn with
      // the centre of the frame it was cut in
      const g = st.cutAt[i];
      const at = g >= 0 ? [tr.col(g, 1), tr.col(g, 2), tr.col(g, 3)] : center;
      const w = [at[0] + offsets[3 * i] - ax[0] * k, at[1] + offsets[3 * i + 1] - ax[1] * k, at[2] + offsets[3 * i + 2] - ax[2] * k];
      const q = proj(w);
      xs[i] = q[0]; ys[i] = q[1]; ds[i] = q[2];
      if (state[i] === 2) { tipSum = add(tipSum, w); tipN++; }
      const h = dot(w, boardN);
      if (active[i] && g < 0 && h < lowH) { lowH = h; low = w; }
    }
    const order = Array.from({ length: n }, (_, i) => i);
    order.sort((a, b) => (ds[b] - ds[a]) || (a - b));
    const r = Math.max(1.2, scene.particle_radius_m * s);
    for (const i of order) {
      const stt = state[i];
      ctx.fillStyle = active[i] || stt ? COLORS[names[stt]] : COLORS.worn;
      if (r < 2.5) ctx.fillRect(xs[i] - r, ys[i] - r, 2 * r, 2 * r);
      else { ctx.beginPath(); ctx.arc(xs[i], ys[i], r, 0, 2 * Math.PI); ctx.fill(); }
    }
    return tipN ? mul(tipSum, 1 / tipN) : (low || center);
  }

  function arrow(ctx, proj, from, vec, color) {
    if (!finite3(vec) || len(vec) === 0) return;
    const a = proj(from), b = proj(add(from, vec));
    const dx = b[0] - a[0], dy = b[1] - a[1], l = Math.hypot(dx, dy);
    if (l < 0.5) return;
    ctx.strokeStyle = color; ctx.fillStyle = color; ctx.lineWidth = 2.5;
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
    const hl = Math.min(14, l / 2), ux = dx / l, uy = dy / l;
    ctx.beginPath(); ctx.moveTo(b[0], b[1]);
    ctx.lineTo(b[0] - ux * hl - uy * hl * 0.45, b[1] - uy * hl + ux * hl * 0.45);
    ctx.lineTo(b[0] - ux * hl + uy * hl * 0.45, b[1] - uy * hl - ux * hl * 0.45);
    ctx.closePath(); ctx.fill();
  }

  function drawForces(ctx, proj, tr, f, tip) {
    if (!finite3(tip)) return;
    const k = view.span * 0.3 / tr.maxForce; // the largest force of the run is 0.3 of the view
    const v = (c) => mul([tr.col(f, c), tr.col(f, c + 1), tr.col(f, c + 2)], k);
    arrow(ctx, proj, tip, v(10), COLORS.applied);
    arrow(ctx, proj, tip, v(4), COLORS.normal);
    arrow(ctx, proj, tip, v(7), COLORS.friction);
  }

  function drawHand(ctx, proj, tr, f, tip) {
    const h = [tr.col(f, 13), tr.col(f, 14), tr.col(f, 15)];
    if (!finite3(h)) return;
    const q = proj(h);
    ctx.strokeStyle = COLORS.hand; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(q[0], q[1], 7, 0, 2 * Math.PI); ctx.stroke();
    ctx.beginPath(); ctx.moveTo(q[0] - 11, q[1]); ctx.lineTo(q[0] + 11, q[1]); ctx.moveTo(q[0], q[1] - 11); ctx.lineTo(q[0], q[1] + 11); ctx.stroke();
    if (finite3(tip)) {
      const t = proj(tip);
      ctx.setLineDash([4, 4]); ctx.beginPath(); ctx.moveTo(t[0], t[1]); ctx.lineTo(q[0], q[1]); ctx.stroke(); ctx.setLineDash([]);
    }
  }

  function fmt(x) { return Number.isFinite(x) ? x.toPrecision(5) : String(x); }
  function hud(p, f, st) {
    const tr = p.tr, c = (k) => tr.col(f, k);
    const vec = (k) => '[' + fmt(c(k)) + ', ' + fmt(c(k + 1)) + ', ' + fmt(c(k + 2)) + ']';
    const lines = [
      (f === 0 ? 'initial state, step ' : 'step ') + c(0) + (f === tr.frames - 1 && Number(slider.value) > c(0) ? ' (the trace ends here)' : '') + '   t = ' + fmt(c(0) * tr.meta.timestep_s) + ' s',
      'centre ' + vec(1) + ' m',
      'f_normal ' + vec(4) + ' N   f_friction ' + vec(7) + ' N',
      'f_applied ' + vec(10) + ' N' + (Number.isFinite(c(13)) ? '   hand ' + vec(13) + ' m' : ''),
      'contacts ' + c(16) + '   crossing ' + c(17) + '   corrections ' + c(18) + '   broken ' + st.broken.length + '   receded ' + st.receded.length + '   marks so far ' + st.marks.length +
        (st.cutAt.some((g) => g >= 0) ? '   cut off ' + st.cutAt.filter((g) => g >= 0).length + ' particles (left where they broke)' : '')
    ];
    p.hud.textContent = lines.join('\n');
  }

  // ---- interaction ----
  let playing = null;
  const playBtn = document.getElementById('play');
  function setStep(s) {
    slider.value = String(Math.max(first, Math.min(last, Math.round(s))));
    draw();
  }
  function stop() { if (playing) { cancelAnimationFrame(playing); playing = null; playBtn.innerHTML = '&#9654;'; } }
  function play() {
    if (playing) { stop(); return; }
    if (Number(slider.value) >= last) setStep(first);
    playBtn.innerHTML = '&#10074;&#10074;';
    const tick = () => {
      const next = Number(slider.value) + Number(document.getElementById('speed').value);
      setStep(next);
      if (next >= last) { stop(); return; }
      playing = requestAnimationFrame(tick);
    };
    playing = requestAnimationFrame(tick);
  }
  playBtn.addEventListener('click', play);
  document.getElementById('back').addEventListener('click', () => { stop(); setStep(Number(slider.value) - 1); });
  document.getElementById('fwd').addEventListener('click', () => { stop(); setStep(Number(slider.value) + 1); });
  document.getElementById('reset').addEventListener('click', () => { resetView(); draw(); });
  slider.addEventListener('input', draw);
  document.addEventListener('keydown', (e) => {
    if (e.target === slider) return;
    if (e.key === 'ArrowRight') setStep(Number(slider.value) + 1);
    else if (e.key === 'ArrowLeft') setStep(Number(slider.value) - 1);
    else if (e.key === ' ') { e.preventDefault(); play(); }
  });
  for (const p of panels) {
    let drag = null;
    p.canvas.addEventListener('pointerdown', (e) => { drag = { x: e.clientX, y: e.clientY, shift: e.shiftKey }; p.canvas.setPointerCapture(e.pointerId); });
    p.canvas.addEventListener('pointermove', (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      drag.x = e.clientX; drag.y = e.clientY;
      if (drag.shift) { view.pan = [view.pan[0] + dx, view.pan[1] + dy]; } else { view.az -= dx * 0.4; view.el = Math.max(-89, Math.min(89, view.el + dy * 0.4)); }
      draw();
    });
    p.canvas.addEventListener('pointerup', () => { drag = null; });
    p.canvas.addEventListener('wheel', (e) => { e.preventDefault(); view.scale *= Math.exp(-e.deltaY * 0.0015); draw(); }, { passive: false });
  }
  window.addEventListener('resize', draw);

  // for tests and for the curious: the step, and a signature of what the canvases show
  window.chalkView = {
    ready: true,
    setStep,
    step: () => Number(slider.value),
    first, last,
    divergence: div ? div.step : null,
    signature: function () {
      let h = 0;
      for (const p of panels) {
        const img = p.ctx.getImageData(0, 0, p.canvas.width, p.canvas.height).data;
        for (let i = 0; i < img.length; i += 4 * 7) h = (h * 31 + img[i] + 3 * img[i + 1] + 7 * img[i + 2]) >>> 0;
      }
      return h;
    },
    litPixels: function (k) {
      const p = panels[k || 0];
      const img = p.ctx.getImageData(0, 0, p.canvas.width, p.canvas.height).data;
      let n = 0;
      for (let i = 0; i < img.length; i += 4) if (img[i] > 150 && img[i + 1] > 150 && img[i + 2] > 140) n++;
      return n;
    }
  };
  resetView();
  setStep(div ? div.step : first);

  // [view.selftest] with #selftest in the URL: check the page as a user would see it, and write
  // the result as JSON into the pre#selftest element (and the title), for a headless browser's DOM dump.
  function selftest() {
    const res = { first, last, divergence: div ? div.step : null, initial_step: Number(slider.value), checks: {} };
    res.checks.jumped_to_divergence = !div || res.initial_step === div.step;
    res.checks.divergence_marked = !div || (!marker.hidden && !jump.hidden && panels.some((p) => p.div.classList.contains('diverged')));
    res.checks.has_steps = last > first;
    const sig0 = window.chalkView.signature();
    const target = res.initial_step === last ? first : last;
    slider.value = String(target);
    slider.dispatchEvent(new Event('input'));
    res.moved_to = Number(document.body.dataset.step);
    res.checks.slider_changes_frame = res.moved_to === target && window.chalkView.signature() !== sig0;
    setStep(first);
    res.lit_pixels = window.chalkView.litPixels(0);
    res.checks.particles_drawn = !scene || res.lit_pixels > 50;
    if (div) { setStep(first); jump.click(); res.checks.jump_button = Number(slider.value) === div.step; }
    setStep(first);
    playBtn.click();
    setTimeout(function () {
      res.played_to = Number(slider.value);
      stop();
      res.checks.play_advances = res.played_to > first;
      res.errors = window.chalkErrors.slice();
      res.pass = res.errors.length === 0 && Object.values(res.checks).every((x) => x === true);
      const out = document.getElementById('selftest');
      out.textContent = JSON.stringify(res);
      out.hidden = false;
      document.title = 'selftest ' + (res.pass ? 'pass' : 'FAIL');
    }, 400);
  }
  if (location.hash === '#selftest') {
    try { selftest(); } catch (e) {
      const out = document.getElementById('selftest');
      out.textContent = JSON.stringify({ pass: false, errors: window.chalkErrors.concat([String(e)]) });
      out.hidden = false;
    }
  }
})();
