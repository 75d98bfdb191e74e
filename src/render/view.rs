//! `[view.page]` the viewer of a trace: one self-contained HTML page (`assets/viewer/`, its
//! script and style inlined; nothing is fetched when it is opened) with a step slider and a
//! play button, the stick's particles coloured by state, the board's marks up to the step, the
//! forces as arrows and the hand's target; with two traces, both side by side and the first
//! divergence marked and jumped to.
//!
//! `[view.data]` the particles are not in a trace (`[trace.format]`): with the trace's scene,
//! the field is generated again (`[particles.*]`), placed (`[place.transform]`) and the trace's
//! recessions replayed, so the page receives the particles once (offsets from the centre at the
//! start, float32) and per step only the centre, the forces and what changed.

use serde::Serialize;
use serde_json::Value;

use crate::model::Stick;
use crate::model::ValidScene;
use crate::model::{Network, Reading, Shape, generate, inset, past_the_back, z_back};
use crate::num::vec::{Vec3, dot};
use crate::trace::{Decoded, Header, TraceError, decode};

/// The page template, its script and its style (`assets/viewer/`).
const TEMPLATE: &str = include_str!("../../assets/viewer/viewer.html");
const SCRIPT: &str = include_str!("../../assets/viewer/viewer.js");
const STYLE: &str = include_str!("../../assets/viewer/viewer.css");

/// `[view.page]` the marker that says a page was written by `chalk view` (a file holding it may
/// be replaced by another run of it, `[cli.outputs.safety]`).
pub const GENERATOR: &str = "<meta name=\"generator\" content=\"chalk view\">";

/// `[view.divergence]` where two traces first differ, as the page shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FirstDivergence {
    /// The step (0: the header or the initial state).
    pub step: u64,
    /// What differs, in words (quantity, entity, both values).
    pub what: String,
}

/// One trace to show, with the name the page gives it.
#[derive(Debug, Clone, Copy)]
pub struct Named<'a> {
    /// Shown above its panel (a file name, say).
    pub name: &'a str,
    /// The decoded trace.
    pub trace: &'a Decoded,
}

/// What the page shows.
#[derive(Debug, Clone, Copy)]
pub struct ViewInput<'a> {
    /// The trace (the reference, when there are two).
    pub reference: Named<'a>,
    /// A second trace, shown beside the first.
    pub other: Option<Named<'a>>,
    /// `[view.scene]` the scene the traces ran, for the particles and the board; without it the
    /// page draws the centre's path, the forces, the hand and the marks only, and says so.
    pub scene: Option<&'a ValidScene>,
    /// `[view.divergence]` the first divergence of `other` from `reference`.
    pub divergence: Option<&'a FirstDivergence>,
}

/// Why there is no page.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ViewError {
    /// A text is not a trace.
    #[error("{name}: {source}")]
    Trace {
        /// The trace's name.
        name: String,
        /// Why.
        source: TraceError,
    },
    /// `[view.scene]` the scene given is not the scene the trace ran.
    #[error(
        "{name}: the scene given has hash {scene}, the trace's header says {trace}: not the scene that made this trace (give the scene it ran, or none)"
    )]
    SceneMismatch {
        /// The trace's name.
        name: String,
        /// The given scene's hash.
        scene: String,
        /// The trace header's `scene_hash`.
        trace: String,
    },
    /// `[view.divergence]` two traces of different scenes.
    #[error(
        "{other}: its scene hash is {other_hash}, {reference}'s is {reference_hash}: traces of different scenes are not two runs of one scene"
    )]
    DifferentScenes {
        /// The reference trace's name.
        reference: String,
        /// Its scene hash.
        reference_hash: String,
        /// The other trace's name.
        other: String,
        /// Its scene hash.
        other_hash: String,
    },
    /// `[view.scene]` the trace's records do not fit the scene's field.
    #[error("{name}: step {step}: particle id {id} is not in the scene's field of {particles} particles")]
    BadId {
        /// The trace's name.
        name: String,
        /// The record's step.
        step: u64,
        /// The id.
        id: u64,
        /// Particles in the field.
        particles: usize,
    },
}

/// `[view.selftest]` the element the page's self-test (`#selftest`) writes its JSON result into.
pub const SELFTEST_ELEMENT: &str = "<pre id=\"selftest\"";

/// `[view.data]` numbers per record in the page's float32 table: step, centre (3), normal,
/// friction and applied forces (3 each), the hand's target (3, NaN without a hand), contacts,
/// crossing, corrections.
pub const RECORD_FLOATS: usize = 19;

/// Rounding of a coordinate sent as decimal text (marks, the board), m: 0.1 um.
const DECIMAL_M: f64 = 1e-7;

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], chunk.get(1).copied().unwrap_or(0), chunk.get(2).copied().unwrap_or(0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(char::from(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Values as little-endian float32, base64.
fn b64_f32(values: impl Iterator<Item = f64>) -> String {
    let bytes: Vec<u8> = values.flat_map(|v| (v as f32).to_le_bytes()).collect();
    base64(&bytes)
}

fn round_m(x: f64) -> f64 {
    (x / DECIMAL_M).round() * DECIMAL_M
}

fn v3(r: &Value, key: &str) -> [f64; 3] {
    let mut out = [f64::NAN; 3];
    if let Some(a) = r.get(key).and_then(Value::as_array) {
        for (k, x) in a.iter().take(3).enumerate() {
            out[k] = x.as_f64().unwrap_or(f64::NAN);
        }
    }
    out
}

fn num(r: &Value, key: &str) -> f64 {
    r.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

fn ids(r: &Value, key: &str) -> Vec<u64> {
    r.get(key).and_then(Value::as_array).map(|a| a.iter().filter_map(Value::as_u64).collect()).unwrap_or_default()
}

/// `[view.data]` what changed in one record, sent only for records where something did.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
struct Events {
    /// Index of the record (0-based; -1 is the initial state).
    i: i64,
    /// Receded ids.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    r: Vec<u64>,
    /// Broken (flagged) ids.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    b: Vec<u64>,
    /// Marks, world points flattened.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    m: Vec<f64>,
    /// `[view.states]` the particles touching after the step, when the set changed (with a scene).
    #[serde(skip_serializing_if = "Option::is_none")]
    t: Option<Vec<u32>>,
    /// `[view.states]` the penetrations phase 3 found (with a scene), when any.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    p: Vec<u32>,
    /// `[fracture.pieces.shown]` the particles cut off the stick in this step (with the scene of
    /// a fracture run), replayed from the record's `snapped`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    x: Vec<u32>,
}

impl Events {
    fn is_empty(&self) -> bool {
        self.r.is_empty() && self.b.is_empty() && self.m.is_empty() && self.t.is_none() && self.p.is_empty() && self.x.is_empty()
    }
}

/// One trace's fields as the page receives them, before its table and events.
#[derive(Debug, Clone, Serialize)]
struct TraceMeta {
    name: String,
    reading: String,
    scene_hash: String,
    timestep_s: f64,
    initial_step: u64,
    records: usize,
}

/// `[view.scene]` the scene as the page draws it.
#[derive(Debug, Clone, Serialize)]
struct SceneData {
    hash: String,
    reading: String,
    particle_radius_m: f64,
    axis: [f64; 3],
    board_point: [f64; 3],
    board_normal: [f64; 3],
    board_u: [f64; 3],
    board_v: [f64; 3],
    particles: usize,
    /// Offsets from the centre at the start, float32 x, y, z, base64.
    offsets: String,
    /// Whether each particle takes part in contact, as `0`/`1` characters.
    active: String,
    /// The recession step along the axis, m: `2 r`.
    recede_m: f64,
}

/// The height order of a field, kept as the stick keeps it (`[contact.touching]`): active
/// particles by (height along the board's normal, id), refreshed after each recession.
struct Heights {
    height: Vec<f64>,
    body_z: Vec<f64>,
    active: Vec<bool>,
    order: Vec<u32>,
    normal: Vec3,
    axis: Vec3,
    r: f64,
    z_back: f64,
    offsets: Vec<Vec3>,
    /// `[fracture.pieces.shown]` a fracture run's network, its bonds broken as the trace records
    /// them (no solve: the trace says what broke), and which particles are cut off.
    network: Option<(Network, Vec<bool>)>,
}

impl Heights {
    fn new(scene: &ValidScene) -> Heights {
        let field = generate(&scene.chalk, scene.run.reading, scene.run.seed);
        let stick = Stick::new(scene, &field);
        let center = stick.center;
        let offsets: Vec<Vec3> = stick.world_positions().iter().map(|p| p - center).collect();
        let normal = scene.board.normal.vec3();
        let height = offsets.iter().map(|q| dot(q, &normal)).collect();
        let mut h = Heights {
            height,
            body_z: field.body.iter().map(|b| b.z).collect(),
            active: stick.active().to_vec(),
            order: Vec::new(),
            normal,
            axis: scene.chalk.axis.vec3(),
            r: scene.chalk.particle_radius_m,
            z_back: z_back(&scene.chalk, scene.run.reading),
            offsets,
            network: fracture_network(scene).map(|n| (n, vec![false; field.body.len()])),
        };
        h.sort();
        h
    }

    fn sort(&mut self) {
        let mut ids: Vec<u32> = (0..self.height.len() as u32).filter(|&i| self.active[i as usize]).collect();
        ids.sort_by(|&a, &b| self.height[a as usize].total_cmp(&self.height[b as usize]).then(a.cmp(&b)));
        self.order = ids;
    }

    /// `[step.recede]` particle `i` recedes 2r along -axis (as `Stick::recede_one` does it).
    fn recede(&mut self, i: usize) {
        self.body_z[i] -= 2.0 * self.r;
        self.offsets[i] -= self.axis * (2.0 * self.r);
        self.height[i] = dot(&self.offsets[i], &self.normal);
        if past_the_back(self.body_z[i], self.z_back) {
            self.active[i] = false;
        }
    }

    /// `[fracture.run]` `[fracture.pieces.shown]` break the bonds a record says broke and cut off
    /// what the grip no longer holds, as `Stick` does it: every particle not yet cut whose station
    /// (of its body z now) lies outside the held piece. Returns the ids cut off, ascending.
    fn snap(&mut self, bonds: &[u64]) -> Vec<u32> {
        let Some((net, cut)) = self.network.as_mut() else { return Vec::new() };
        if bonds.is_empty() {
            return Vec::new();
        }
        for &b in bonds {
            if (b as usize) < net.broken().len() {
                net.break_bond(b as usize);
            }
        }
        let held = *net.pieces().iter().find(|p| p.held).expect("the grip holds a piece");
        let shape = net.shape();
        let gone: Vec<u32> = (0..cut.len())
            .filter(|&i| !cut[i] && !(held.first_station..=held.last_station).contains(&shape.station_of(self.body_z[i])))
            .map(|i| i as u32)
            .collect();
        for &i in &gone {
            cut[i as usize] = true;
            self.active[i as usize] = false;
        }
        if !gone.is_empty() {
            self.sort();
        }
        gone
    }

    /// The `count` lowest active particles, in id order.
    fn lowest(&self, count: usize) -> Vec<u32> {
        let mut v = self.order[..count.min(self.order.len())].to_vec();
        v.sort_unstable();
        v
    }
}

/// `[fracture.run]` the network a fracture run builds when it places the stick (the wear
/// reading with `[fracture]`), as `Stick` builds it; None otherwise (or when it cannot be built:
/// such a scene does not validate).
fn fracture_network(scene: &ValidScene) -> Option<Network> {
    let f = scene.fracture.as_ref().filter(|_| scene.run.reading == Reading::Wear)?;
    let c = &scene.chalk;
    let z_tip = c.length_m / 2.0 - inset(c, Reading::Wear);
    let shape = Shape::rings(c.radius_m, c.length_m, z_tip, z_back(c, Reading::Wear), c.ring_spacing_m, c.sides, f.held_length_m);
    Network::new(shape, f.material()).ok()
}

/// The offsets the page starts from: the field placed, with the initial recessions undone.
fn scene_data(scene: &ValidScene) -> SceneData {
    let h = Heights::new(scene);
    let board = {
        let field = generate(&scene.chalk, scene.run.reading, scene.run.seed);
        *Stick::new(scene, &field).board()
    };
    let a = |x: Vec3| [x.x, x.y, x.z];
    SceneData {
        hash: scene.hash(),
        reading: scene.run.reading.as_str().to_string(),
        particle_radius_m: scene.chalk.particle_radius_m,
        axis: a(h.axis),
        board_point: a(board.origin),
        board_normal: a(h.normal),
        board_u: a(board.u),
        board_v: a(board.v),
        particles: h.offsets.len(),
        offsets: b64_f32(h.offsets.iter().flat_map(|q| [q.x, q.y, q.z])),
        active: h.active.iter().map(|&x| if x { '1' } else { '0' }).collect(),
        recede_m: 2.0 * h.r,
    }
}

/// One row of the record table.
fn row(step: f64, center: [f64; 3], r: Option<&Value>) -> [f64; RECORD_FLOATS] {
    let z = [0.0; 3];
    let (fn_, ff, fa, hand) = match r {
        Some(r) => (v3(r, "f_normal"), v3(r, "f_friction"), v3(r, "f_applied"), v3(r, "hand")),
        None => (z, z, z, [f64::NAN; 3]),
    };
    let c = |k: &str| r.map_or(0.0, |r| num(r, k));
    let mut out = [0.0; RECORD_FLOATS];
    out[0] = step;
    out[1..4].copy_from_slice(&center);
    out[4..7].copy_from_slice(&fn_);
    out[7..10].copy_from_slice(&ff);
    out[10..13].copy_from_slice(&fa);
    out[13..16].copy_from_slice(&hand);
    out[16] = c("contacts");
    out[17] = c("crossing");
    out[18] = c("corrections");
    out
}

fn check_ids(name: &str, step: u64, list: &[u64], particles: usize) -> Result<(), ViewError> {
    match list.iter().find(|&&id| id as usize >= particles) {
        Some(&id) => Err(ViewError::BadId { name: name.to_string(), step, id, particles }),
        None => Ok(()),
    }
}

/// `[view.states]` the touching and penetrating sets of a record from the height order: phase 3
/// finds the `crossing` lowest through the board (after the step's recessions), and leaves the
/// `contacts` lowest touching.
fn states(h: &mut Heights, ev: &mut Events, r: &Value, last_touch: &mut Vec<u32>) {
    for &id in &ev.r {
        h.recede(id as usize);
    }
    if !ev.r.is_empty() {
        h.sort();
    }
    let crossing = num(r, "crossing");
    if crossing.is_finite() && crossing > 0.0 {
        ev.p = h.lowest(crossing as usize);
    }
    let contacts = num(r, "contacts");
    let touch = if contacts.is_finite() { h.lowest(contacts as usize) } else { Vec::new() };
    if touch != *last_touch {
        ev.t = Some(touch.clone());
        *last_touch = touch;
    }
}

/// `[view.data]` one trace as the page receives it, gathered a record at a time ([`TraceView::record`]),
/// so a trace of any length is read in the memory of its table (19 float32 a record) and its
/// events (serialised as they come), never its records: the particles' states are replayed with
/// the scene (the one that made the trace: [`page_scene`] checks it).
pub struct TraceView {
    meta: TraceMeta,
    /// `RECORD_FLOATS` little-endian float32 per record, record 0 the initial state.
    table: Vec<u8>,
    /// The events so far, as JSON objects separated by commas.
    events: String,
    heights: Option<Heights>,
    last_touch: Vec<u32>,
    n_field: usize,
}

impl std::fmt::Debug for TraceView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TraceView").field("name", &self.meta.name).field("records", &self.meta.records).finish_non_exhaustive()
    }
}

impl TraceView {
    /// The view of the trace `name` with this header, before its records; with the scene, its
    /// particles placed and the initial recessions replayed.
    pub fn new(name: &str, header: &Header, scene: Option<&ValidScene>) -> Result<TraceView, ViewError> {
        let meta = TraceMeta {
            name: name.to_string(),
            reading: header.reading.clone(),
            scene_hash: header.scene_hash.clone(),
            timestep_s: header.timestep_s,
            initial_step: header.initial.step,
            records: 1,
        };
        let mut v = TraceView {
            meta,
            table: Vec::new(),
            events: String::new(),
            heights: scene.map(Heights::new),
            last_touch: Vec::new(),
            n_field: usize::MAX,
        };
        v.push_row(&row(header.initial.step as f64, header.initial.center, None));
        v.n_field = v.heights.as_ref().map_or(usize::MAX, |h| h.offsets.len());
        let mut initial = Events { i: -1, r: header.initial.receded.iter().map(|&x| u64::from(x)).collect(), ..Events::default() };
        if let Some(h) = v.heights.as_mut() {
            check_ids(name, header.initial.step, &initial.r, v.n_field)?;
            for &id in &initial.r {
                h.recede(id as usize);
            }
            h.sort();
            let touch = h.lowest(header.initial.contacts);
            initial.t = Some(touch.clone());
            v.last_touch = touch;
        }
        v.push_event(&initial);
        Ok(v)
    }

    fn push_row(&mut self, row: &[f64; RECORD_FLOATS]) {
        self.table.extend(row.iter().flat_map(|&x| (x as f32).to_le_bytes()));
    }

    fn push_event(&mut self, ev: &Events) {
        if ev.is_empty() {
            return;
        }
        if !self.events.is_empty() {
            self.events.push(',');
        }
        self.events += &script_safe(&serde_json::to_string(ev).expect("events serialise"));
    }

    /// The next record (in the trace's order).
    pub fn record(&mut self, r: &Value) -> Result<(), ViewError> {
        let i = self.meta.records as i64 - 1;
        self.meta.records += 1;
        let step = num(r, "step");
        self.push_row(&row(step, v3(r, "center"), Some(r)));
        let marks: Vec<f64> = r.get("marks").and_then(Value::as_array).map_or_else(Vec::new, |a| {
            a.iter()
                .flat_map(|m| {
                    m.as_array()
                        .map(|p| p.iter().take(3).map(|x| round_m(x.as_f64().unwrap_or(f64::NAN))).collect::<Vec<_>>())
                        .unwrap_or_default()
                })
                .collect()
        });
        let mut ev = Events { i, r: ids(r, "receded"), b: ids(r, "broken"), m: marks, ..Events::default() };
        if let Some(h) = self.heights.as_mut() {
            let s = step as u64;
            check_ids(&self.meta.name, s, &ev.r, self.n_field)?;
            check_ids(&self.meta.name, s, &ev.b, self.n_field)?;
            states(h, &mut ev, r, &mut self.last_touch);
            // [fracture.run] the cut comes after phase 4: the step's touching set is the one
            // before it, the next step's is without the piece
            ev.x = h.snap(&ids(r, "snapped"));
        }
        self.push_event(&ev);
        Ok(())
    }

    /// The trace's JSON for the page, in pieces (its table's base64 in pieces of
    /// [`CHUNK_BYTES`] bytes).
    fn pieces(self) -> impl Iterator<Item = String> {
        let meta = script_safe(&serde_json::to_string(&self.meta).expect("trace serialises"));
        let head = format!("{},\"table\":\"", meta.strip_suffix('}').expect("an object"));
        let table = self.table;
        let chunks =
            (0..table.len().div_ceil(CHUNK_BYTES)).map(move |k| base64(&table[k * CHUNK_BYTES..((k + 1) * CHUNK_BYTES).min(table.len())]));
        std::iter::once(head).chain(chunks).chain(std::iter::once(format!("\",\"events\":[{}]}}", self.events)))
    }
}

/// `[view.page]` raw bytes per piece of a table's base64 (a multiple of 3, so the pieces'
/// base64 join into the whole's): 48 KiB, so writing a page never holds its table twice.
pub const CHUNK_BYTES: usize = 3 << 14;

/// `[view.page]` JSON made safe inside the page's `<script>`: `<`, `>` and `&` as `\u003c`,
/// `\u003e`, `\u0026`, and U+2028 and U+2029 as `\u2028`, `\u2029`, so no string of a trace, a
/// file name or a scene can end the script, open a comment or a nested script in it
/// (`<!--<script>`, `</script>`), and the text stays the same JSON. These characters occur in
/// JSON only inside strings, where the escapes mean them.
pub fn script_safe(json: &str) -> String {
    let mut out = String::with_capacity(json.len());
    for c in json.chars() {
        match c {
            '<' => out += "\\u003c",
            '>' => out += "\\u003e",
            '&' => out += "\\u0026",
            '\u{2028}' => out += "\\u2028",
            '\u{2029}' => out += "\\u2029",
            c => out.push(c),
        }
    }
    out
}

/// `[view.scene]` check that `scene` made the trace with this header: its hash is the header's
/// `scene_hash`, or is once the header's reading is applied (a run with `--reading`).
pub fn matching_scene(scene: &ValidScene, header: &Header) -> Option<ValidScene> {
    if scene.hash() == header.scene_hash {
        return Some(scene.clone());
    }
    use crate::model::Reading;
    [Reading::Literal, Reading::Physical, Reading::Wear]
        .into_iter()
        .filter(|r| r.as_str() == header.reading)
        .map(|r| scene.with_reading(r))
        .find(|s| s.hash() == header.scene_hash)
}

/// `[view.scene]` `[view.divergence]` the scene a page of these traces (name and header) draws:
/// `scene` as the reference trace ran it (an error when it did not make that trace), after
/// checking that the other trace, if any, is of the same scene.
pub fn page_scene(
    reference: (&str, &Header),
    other: Option<(&str, &Header)>,
    scene: Option<&ValidScene>,
) -> Result<Option<ValidScene>, ViewError> {
    if let Some((name, o)) = other
        && o.scene_hash != reference.1.scene_hash
    {
        return Err(ViewError::DifferentScenes {
            reference: reference.0.to_string(),
            reference_hash: reference.1.scene_hash.clone(),
            other: name.to_string(),
            other_hash: o.scene_hash.clone(),
        });
    }
    scene
        .map(|s| {
            matching_scene(s, reference.1).ok_or_else(|| ViewError::SceneMismatch {
                name: reference.0.to_string(),
                scene: s.hash(),
                trace: reference.1.scene_hash.clone(),
            })
        })
        .transpose()
}

/// `[view.page]` the page of `traces` (the reference first, each with all its records), drawn
/// on `scene` (from [`page_scene`]), in pieces to write one after another (a long trace's page
/// is never one string): the template up to the data, the data's JSON ([`script_safe`]), the
/// rest.
pub fn page(
    scene: Option<&ValidScene>,
    traces: Vec<TraceView>,
    divergence: Option<&FirstDivergence>,
) -> impl Iterator<Item = String> + use<> {
    let mut notes = Vec::new();
    if scene.is_none() {
        notes.push("no scene: the particles and the board are not drawn (give the scene the trace ran with --scene); the centre's path, the forces, the hand's target and the marks are".to_string());
    }
    let title = traces.iter().map(|t| t.meta.name.as_str()).collect::<Vec<_>>().join(" vs ");
    let head = format!(
        "{{\"generator\":{},\"scene\":{},\"traces\":[",
        json(&format!("chalk view {}", env!("CARGO_PKG_VERSION"))),
        json(&scene.map(scene_data))
    );
    let tail = format!("],\"divergence\":{},\"notes\":{}}}", json(&divergence.cloned()), json(&notes));
    let (before, after) = TEMPLATE.split_once("{{DATA}}").expect("the template has a place for the data");
    let fill = |t: &str| {
        t.replace("{{GENERATOR}}", GENERATOR)
            .replace("{{TITLE}}", &escape(&title))
            .replace("{{STYLE}}", STYLE)
            .replace("{{SCRIPT}}", &SCRIPT.replace("</", "<\\/"))
    };
    let (before, after) = (fill(before) + &head, tail + &fill(after));
    let count = traces.len();
    let bodies = traces.into_iter().enumerate().flat_map(move |(k, t)| {
        let comma = (k > 0).then(|| ",".to_string());
        comma.into_iter().chain(t.pieces())
    });
    debug_assert!(count >= 1, "a page shows at least one trace");
    std::iter::once(before).chain(bodies).chain(std::iter::once(after))
}

/// A small part of the page's data as script-safe JSON.
fn json<T: Serialize>(v: &T) -> String {
    script_safe(&serde_json::to_string(v).expect("the page data serialises"))
}

/// `[view.page]` the page for `input`. The scene, when given, must be the reference trace's
/// (`[view.scene]`).
pub fn html(input: &ViewInput) -> Result<String, ViewError> {
    let (r, o) = (&input.reference, input.other.as_ref());
    let scene = page_scene((r.name, &r.trace.header), o.map(|o| (o.name, &o.trace.header)), input.scene)?;
    let mut traces = Vec::new();
    for t in std::iter::once(r).chain(o) {
        let mut v = TraceView::new(t.name, &t.trace.header, scene.as_ref())?;
        for rec in &t.trace.records {
            v.record(rec)?;
        }
        traces.push(v);
    }
    Ok(page(scene.as_ref(), traces, input.divergence).collect())
}

/// `[view.page]` the page from trace texts: decode them, then [`html`].
pub fn html_from_text(
    reference: (&str, &str),
    other: Option<(&str, &str)>,
    scene: Option<&ValidScene>,
    divergence: Option<&FirstDivergence>,
) -> Result<String, ViewError> {
    let dec = |(name, text): (&str, &str)| decode(text).map_err(|source| ViewError::Trace { name: name.to_string(), source });
    let a = dec(reference)?;
    let b = other.map(dec).transpose()?;
    let input = ViewInput {
        reference: Named { name: reference.0, trace: &a },
        other: other.zip(b.as_ref()).map(|((name, _), trace)| Named { name, trace }),
        scene,
        divergence,
    };
    html(&input)
}

/// Text for HTML.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[view.page]` the page's base64 is RFC 4648's (section 10's test vectors), and what
    /// `b64_f32` embeds decodes back to the float32 values (decoded here by hand).
    #[test]
    fn base64_is_rfc_4648() {
        for (plain, coded) in
            [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foob", "Zm9vYg=="), ("fooba", "Zm9vYmE="), ("foobar", "Zm9vYmFy")]
        {
            assert_eq!(base64(plain.as_bytes()), coded, "{plain:?}");
        }
        let alphabet = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let decode = |s: &str| -> Vec<u8> {
            let vals: Vec<u32> = s.bytes().filter(|&c| c != b'=').map(|c| alphabet.iter().position(|&a| a == c).unwrap() as u32).collect();
            let mut out = Vec::new();
            for q in vals.chunks(4) {
                let n = q.iter().enumerate().fold(0u32, |n, (k, v)| n | (v << (18 - 6 * k)));
                out.extend(n.to_be_bytes()[1..q.len()].iter().copied());
            }
            out
        };
        let values = [0.0, -1.5, 3.25e-3, 1e6, f64::from(f32::MAX)];
        let bytes = decode(&b64_f32(values.iter().copied()));
        let back: Vec<f32> = bytes.chunks(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        assert_eq!(back, values.iter().map(|&v| v as f32).collect::<Vec<_>>());
        // every byte value survives
        let all: Vec<u8> = (0..=255).collect();
        assert_eq!(decode(&base64(&all)), all);
    }
}
