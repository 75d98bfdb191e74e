#!/usr/bin/env python3
"""chalk conformance kit runner ([conformance.kit]): runs an implementation of the chalk
model over a kit written by `chalk conformance --export DIR` and writes report.json with
the verdicts `chalk conformance` gives. Python 3.11 or later, standard library only.

    python3 DIR/run.py --impl "./my-chalk --trace" --out report [--mode step] [--batch]

The implementation is a command (split on whitespace, no shell) run with a scene file's
path as its last argument; it prints a trace (spec/trace.md) on stdout, or refuses an
invalid scene with exit status 2 and a message on stderr ([conformance.impl]).
"""

import argparse
import hashlib
import json
import math
import os
import subprocess
import sys
import tempfile
import threading
import tomllib

KIT = os.path.dirname(os.path.abspath(__file__))


class NotATrace(Exception):
    """The text is not a trace: the line and what is wrong ([trace.format])."""


class RunFailed(Exception):
    """A run of the implementation gave no trace: (status, reason)."""

    def __init__(self, status, reason):
        super().__init__(reason)
        self.status, self.reason = status, reason


# ---------------------------------------------------------------- reading traces

def _no_constant(name):
    raise ValueError(f"{name} is not JSON")


def _float(token):
    """A JSON number with a fraction or exponent, as serde_json reads it: out of range is an error."""
    x = float(token)
    if not math.isfinite(x):
        raise ValueError(f"number out of range: {token[:40]}")
    return x


def _int(token):
    """A JSON integer as serde_json reads it: an integer within u64 or i64, else a float (out of
    range an error); `-0` is the float -0.0."""
    v = int(token)
    if v == 0 and token.startswith("-"):
        return -0.0
    if -(2**63) <= v < 2**64:
        return v
    return _float(token)


def _json(text, hook=None):
    return json.loads(text, parse_constant=_no_constant, parse_int=_int, parse_float=_float, object_pairs_hook=hook)


class _Obj(dict):
    """A JSON object that remembers the keys it held more than once (the last value kept)."""
    repeated = ()


def _pairs(pairs):
    d, repeated = _Obj(), []
    for k, v in pairs:
        if k in d:
            repeated.append(k)
        d[k] = v
    d.repeated = repeated
    return d


# the header's typed fields ([trace.schema]) by object: the oracle reads the header into typed
# structs, which refuse a field given twice (and ignore a field they do not know, however often);
# a record is read as a plain JSON object, where the last of a repeated key holds, as here
HEADER_FIELDS = {"format", "version", "units", "scene_hash", "seed", "reading", "steps", "timestep_s", "mass_kg",
                 "particles", "surface_particles", "field_hash", "initial"}
UNITS_FIELDS = {"length", "time", "force", "velocity", "mass"}
INITIAL_FIELDS = {"step", "t", "center", "velocity", "contacts", "flagged", "receded", "work", "frame", "omega",
                  "tip_offset"}


def _repeated_field(v):
    """The first typed header field given twice, with its object's name, if any."""
    for obj, fields, name in [(v, HEADER_FIELDS, ""), (v.get("units"), UNITS_FIELDS, "units."),
                              (v.get("initial"), INITIAL_FIELDS, "initial.")]:
        for k in getattr(obj, "repeated", ()):
            if k in fields:
                return name + k
    return None


# the characters Rust's str::trim takes off (Unicode White_Space)
RUST_SPACE = set("\t\n\x0b\x0c\r \x85\xa0\u1680\u2028\u2029\u202f\u205f\u3000") | {chr(c) for c in range(0x2000, 0x200B)}


def _blank(line):
    return all(c in RUST_SPACE for c in line)


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _need(ok, line, what):
    if not ok:
        raise NotATrace(f"line {line}: not a trace header: {what}")


def _header(v, line):
    """The header with every field of [trace.schema] checked and put in its typed form."""
    _need(isinstance(v, dict), line, "not an object")
    u64 = lambda x: _is_int(x) and 0 <= x < 2**64
    vec = lambda x: isinstance(x, list) and len(x) == 3 and all(_is_num(c) for c in x)
    ids = lambda x: isinstance(x, list) and all(u64(c) and c < 2**32 for c in x)
    for k, ok in [("format", lambda x: isinstance(x, str)), ("version", lambda x: u64(x) and x < 2**32),
                  ("units", lambda x: isinstance(x, dict)), ("scene_hash", lambda x: isinstance(x, str)),
                  ("seed", u64), ("reading", lambda x: isinstance(x, str)), ("steps", u64),
                  ("timestep_s", _is_num), ("mass_kg", _is_num), ("particles", u64),
                  ("surface_particles", u64), ("initial", lambda x: isinstance(x, dict))]:
        _need(k in v and ok(v[k]), line, f"field {k} missing or of the wrong type")
    for k in ["length", "time", "force", "velocity", "mass"]:
        _need(isinstance(v["units"].get(k), str), line, f"units.{k} missing")
    _need(isinstance(v.get("field_hash", ""), str), line, "field_hash is not a string")
    ini = v["initial"]
    for k, ok in [("step", u64), ("t", _is_num), ("center", vec), ("velocity", vec), ("contacts", u64)]:
        _need(k in ini and ok(ini[k]), line, f"initial.{k} missing or of the wrong type")
    for k in ["flagged", "receded"]:
        _need(ids(ini.get(k, [])), line, f"initial.{k} is not a list of ids")
    work = ini.get("work", [])
    _need(isinstance(work, list) and all(isinstance(p, list) and len(p) == 2 and u64(p[0]) and p[0] < 2**32 and _is_num(p[1]) for p in work),
          line, "initial.work is not a list of [id, J] pairs")
    frame = ini.get("frame")
    _need(frame is None or (isinstance(frame, list) and len(frame) == 3 and all(vec(r) for r in frame)), line, "initial.frame")
    for k in ["omega", "tip_offset"]:
        _need(ini.get(k) is None or vec(ini[k]), line, f"initial.{k}")
    if v["format"] != "chalk-trace":
        raise NotATrace(f"line {line}: format is {json.dumps(v['format'])}, expected \"chalk-trace\"")
    # the typed form the oracle compares (as a Rust struct re-serialised): floats as floats,
    # absent optional fields absent
    f = lambda x: float(x)
    typed_ini = {"step": ini["step"], "t": f(ini["t"]), "center": [f(c) for c in ini["center"]],
                 "velocity": [f(c) for c in ini["velocity"]], "contacts": ini["contacts"],
                 "flagged": ini.get("flagged", []), "receded": ini.get("receded", [])}
    if work:
        typed_ini["work"] = [[p[0], f(p[1])] for p in work]
    if frame is not None:
        typed_ini["frame"] = [[f(c) for c in r] for r in frame]
    for k in ["omega", "tip_offset"]:
        if ini.get(k) is not None:
            typed_ini[k] = [f(c) for c in ini[k]]
    h = dict(v)
    h["timestep_s"], h["mass_kg"] = f(v["timestep_s"]), f(v["mass_kg"])
    h["field_hash"] = v.get("field_hash", "")
    h["initial"] = typed_ini
    return h


def read_trace(text):
    """(header, records) of a trace's text; NotATrace names the line and what is wrong."""
    header, records, last = None, [], None
    front = False
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    for n, line in enumerate(lines, start=1):
        if line.endswith("\r"):
            line = line[:-1]
        # an insta snapshot's front matter: a first line "---" up to the next "---"
        if n == 1 and line == "---":
            front = True
            continue
        if front:
            front = line != "---"
            continue
        if _blank(line):
            continue
        if header is None:
            try:
                v = _json(line, _pairs)
            except ValueError as e:
                raise NotATrace(f"line {n}: not a trace header: {e}")
            repeated = _repeated_field(v) if isinstance(v, dict) else None
            if repeated:
                raise NotATrace(f"line {n}: not a trace header: duplicate field {repeated}")
            header = _header(v, n)
            last = header["initial"]["step"]
            continue
        try:
            v = _json(line)
        except ValueError as e:
            raise NotATrace(f"line {n}: not JSON: {e}")
        step = v.get("step") if isinstance(v, dict) else None
        if not (_is_int(step) and step >= 0):
            raise NotATrace(f'line {n}: not a step record: no integer "step"')
        if step == last:
            raise NotATrace(f"line {n}: step {step} again: a step has one record")
        if step < last:
            raise NotATrace(f"line {n}: step {step} after step {last}: records go in step order")
        last = step
        records.append(v)
    if header is None:
        raise NotATrace("the trace is empty")
    return header, records


# ---------------------------------------------------------------- comparing ([compare.tolerance])

def same(a, b):
    """JSON values equal as the oracle sees them: an integer is not a float."""
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if _is_num(a) and _is_num(b):
        return type(a) is type(b) and a == b
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


MISSING = object()


def text(v):
    return "(missing)" if v is MISSING else json.dumps(v, separators=(",", ":"))


def accepts(tol, a, b):
    if a == b or (math.isnan(a) and math.isnan(b)):
        return True
    d = abs(a - b)
    return math.isfinite(d) and d <= tol[0] + tol[1] * max(abs(a), abs(b))


class Compare:
    """The first divergence of a comparison, walking the traces as the oracle does."""

    def __init__(self, rules):
        self.rules, self.first, self.divergent = rules, None, set()
        self.tol = {q: (t["atol"], t["rtol"]) for q, t in rules["tolerances"].items()}

    def diverge(self, step, q, entity, ref, other):
        self.divergent.add(step)
        if self.first is None:
            self.first = {"step": step, "field": q, "entity": entity, "reference": ref, "other": other}

    def exact(self, step, q, entity, a, b):
        if (a is MISSING) != (b is MISSING) or (a is not MISSING and not same(a, b)):
            self.diverge(step, q, entity, text(a), text(b))

    def float(self, step, q, entity, a, b):
        if not (_is_num(a) and _is_num(b)):
            if text(a) != text(b):
                self.diverge(step, q, entity, text(a), text(b))
            return
        x, y = float(a), float(b)
        if not accepts(self.tol[q], x, y):
            self.diverge(step, q, entity, repr(x), repr(y))

    def vec3(self, step, q, prefix, a, b):
        if isinstance(a, list) and isinstance(b, list) and len(a) == 3 and len(b) == 3:
            for k, c in enumerate("xyz"):
                self.float(step, q, prefix + c, a[k], b[k])
        else:
            self.exact(step, q, prefix.rstrip(), a, b)

    def ids(self, step, q, a, b):
        if not (isinstance(a, list) and isinstance(b, list)):
            return self.exact(step, q, "list", a, b)
        if same(a, b):
            return
        k = next((i for i, (p, r) in enumerate(zip(a, b)) if not same(p, r)), min(len(a), len(b)))
        entity = f"[{k}] (reference has {len(a)} ids, other {len(b)})" if len(a) != len(b) else f"[{k}]"
        self.diverge(step, q, entity, text(a[k]) if k < len(a) else "(missing)", text(b[k]) if k < len(b) else "(missing)")

    def marks(self, step, q, ra, rb):
        ma, mb = ra.get(q, MISSING), rb.get(q, MISSING)
        if isinstance(ma, list) and isinstance(mb, list) and len(ma) == len(mb):
            ids = ra.get("receded")
            for k, (p, r) in enumerate(zip(ma, mb)):
                i = f" (id {text(ids[k])})" if isinstance(ids, list) and k < len(ids) else ""
                self.vec3(step, q, f"mark {k}{i} ", p, r)
        else:
            n = lambda m: len(m) if isinstance(m, list) else MISSING
            self.exact(step, q, "count", n(ma), n(mb))

    def work(self, step, q, a, b):
        pairs = lambda v: isinstance(v, list) and all(isinstance(p, list) and len(p) == 2 for p in v)
        if pairs(a) and pairs(b) and len(a) == len(b):
            for k, (p, r) in enumerate(zip(a, b)):
                self.exact(step, q, f"work {k} id", p[0], r[0])
                self.float(step, q, f"work {k} (id {text(p[0])})", p[1], r[1])
        else:
            self.exact(step, q, "pairs", a, b)

    def header(self, h, o):
        for field, q, rule in self.rules["header_fields"]:
            a, b = h.get(field, MISSING), o.get(field, MISSING)
            (self.float if rule == "Float" else self.exact)(0, q, "value" if rule == "Float" else field, a, b)
        if h["field_hash"] and o["field_hash"]:
            self.exact(0, "field_hash", "value", h["field_hash"], o["field_hash"])
        hi, oi = h["initial"], o["initial"]
        for field, q, rule in self.rules["initial_fields"]:
            a, b = hi.get(field, MISSING), oi.get(field, MISSING)
            if rule == "Vector":
                self.vec3(0, q, "initial ", a, b)
            else:
                self.exact(0, q, field, a, b)

    def record(self, step, a, b):
        for q, rule in self.rules["record_fields"]:
            x, y = a.get(q, MISSING), b.get(q, MISSING)
            if rule == "Float":
                self.float(step, q, "value", x, y)
            elif rule == "Vector":
                self.vec3(step, q, "", x, y)
            elif rule == "Exact":
                self.exact(step, q, "value", x, y)
            elif rule == "Ids":
                self.ids(step, q, x, y)
            elif rule == "Marks":
                self.marks(step, q, a, b)
            elif rule == "Work":
                self.work(step, q, x, y)

    def records(self, ra, rb):
        i = j = compared = 0
        extra_seen = False
        while i < len(ra) or j < len(rb):
            sa = ra[i]["step"] if i < len(ra) else None
            sb = rb[j]["step"] if j < len(rb) else None
            if sa is not None and sa == sb:
                compared += 1
                self.record(sa, ra[i], rb[j])
                i, j = i + 1, j + 1
            elif sa is not None and (sb is None or sa < sb):
                self.exact(sa, "records", "record", f"step {sa}", MISSING)
                i += 1
            else:
                if not extra_seen:
                    extra_seen = True
                    self.exact(sb, "records", "record", MISSING, f"step {sb}")
                j += 1
        return compared


# ---------------------------------------------------------------- running the implementation

# [conformance.impl] the most a run may print, as the oracle keeps it: 256 MiB of stdout, 1 MiB of
# stderr; a run that prints more is ended with its group and is an ERROR (a flood)
MAX_STDOUT_BYTES = 256 << 20
MAX_STDERR_BYTES = 1 << 20


def _read_capped(pipe, cap, p, kept, name):
    """Read `pipe` until its end or `cap` bytes: past them the run's group is ended."""
    buf, flooded = bytearray(), False
    while True:
        chunk = pipe.read1(1 << 16)
        if not chunk:
            break
        if len(buf) + len(chunk) > cap:
            buf += chunk[:cap - len(buf)]
            flooded = True
            _end_group(p)
            break
        buf += chunk
    kept[name] = (bytes(buf), flooded)


def run(cmd, scene_text, limit, work):
    """Run the implementation on a scene file holding `scene_text`: its stdout, or RunFailed."""
    fd, path = tempfile.mkstemp(suffix=".toml", dir=work)
    with os.fdopen(fd, "w") as f:
        f.write(scene_text)
    try:
        # in a group of its own, so that a timeout ends what it started too
        p = subprocess.Popen(cmd + [path], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             start_new_session=True)
    except OSError as e:
        os.unlink(path)
        raise RunFailed("ERROR", f"cannot start {cmd[0]!r}: {e}")
    kept = {}
    readers = [threading.Thread(target=_read_capped, args=(pipe, cap, p, kept, name), daemon=True)
               for pipe, cap, name in [(p.stdout, MAX_STDOUT_BYTES, "stdout"), (p.stderr, MAX_STDERR_BYTES, "stderr")]]
    for t in readers:
        t.start()
    try:
        p.wait(timeout=limit)
    except subprocess.TimeoutExpired:
        _end_group(p)
        p.wait()
        raise RunFailed("TIMEOUT", f"no result within {limit} s")
    finally:
        os.unlink(path)
    _end_group(p)
    for t in readers:
        # a pipe still held open by a process that left the group is not waited for
        t.join(timeout=5)
    for name, cap in [("stdout", MAX_STDOUT_BYTES), ("stderr", MAX_STDERR_BYTES)]:
        data, flooded = kept.get(name, (b"", False))
        if flooded:
            head = data[:200].decode("utf-8", "replace")
            raise RunFailed("ERROR", f"printed more than {cap} bytes on {name} (a flood; the run was ended); it began {head!r}")
    out, err = kept.get("stdout", (b"", False))[0], kept.get("stderr", (b"", False))[0]
    if p.returncode != 0:
        raise RunFailed("EXIT", (p.returncode, err.decode("utf-8", "replace")))
    return out.decode("utf-8", "replace")


def _end_group(p):
    try:
        os.killpg(p.pid, 9)
    except (ProcessLookupError, PermissionError):
        pass


def tail(s):
    return " / ".join(s.splitlines()[-3:])


def exit_text(code):
    return f"exit {code}" if code >= 0 else "killed by a signal"


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    return "[" + ", ".join(toml_value(x) for x in v) + "]"


START_KEYS = ["step", "center_m", "velocity_m_s", "contacts", "flagged", "receded", "steps", "work_ids", "work_j",
              "e1", "e2", "axis", "omega_rad_s", "tip_offset_m"]


CHANGE_KEYS = ["receded_new", "work_new_ids", "work_new_j"]

# [conformance.batch] the most ids a batch file holds, each start counted as written in the
# changes form (the first of a batch is then written whole, but counted by its changes)
BATCH_IDS = 1_000_000


def replayed(batch_text):
    """Each start of a batch file of changes, with a function giving its whole state; call it
    before taking the next start."""
    receded, work = [], {}
    for st in tomllib.loads(batch_text)["start"]:
        if "receded_new" in st:
            receded.extend(st["receded_new"])
            for i, j in zip(st.get("work_new_ids", []), st.get("work_new_j", [])):
                work[i] = j
        else:
            receded = list(st.get("receded", []))
            work = dict(zip(st.get("work_ids", []), st.get("work_j", [])))

        def whole(st=st):
            w = {k: v for k, v in st.items() if k not in CHANGE_KEYS}
            w["receded"] = list(receded)
            ids = sorted(i for i, j in work.items() if j != 0.0)
            w["work_ids"], w["work_j"] = ids, [work[i] for i in ids]
            return w

        yield st, whole


def start_lines(st):
    keys = START_KEYS + CHANGE_KEYS
    keep = ("flagged", "receded", "receded_new")
    return "".join(f"{k} = {toml_value(st[k])}\n" for k in keys if k in st and (st[k] != [] or k in keep))


def start_ids(st):
    return sum(len(st.get(k, [])) for k in ["receded", "flagged", "work_ids", "receded_new", "work_new_ids"])


def whole_starts(batch_text):
    """Each start of a batch of changes ([conformance.batch]) as a scene with a whole `[start]`."""
    scene = batch_text.split("\n[[start]]\n", 1)[0]
    for _, whole in replayed(batch_text):
        yield scene + "\n[start]\n" + start_lines(whole())


def batches(batch_text):
    """The batch files `chalk conformance --batch` hands out for these starts: consecutive starts
    up to BATCH_IDS ids, each batch's first start whole; the file itself when it is one batch."""
    scene = batch_text.split("\n[[start]]\n", 1)[0]
    groups, group, ids = [], [], 0
    for st, whole in replayed(batch_text):
        n = start_ids(st)
        if group and ids + n > BATCH_IDS:
            groups.append(group)
            group, ids = [], 0
        group.append(whole() if not group and "receded_new" in st else st)
        ids += n
    if group:
        groups.append(group)
    if len(groups) <= 1:
        return [batch_text]
    return [scene + "".join("\n[[start]]\n" + start_lines(st) for st in g) for g in groups]


def forced(cmd, starts_text, limit, batch, work):
    """The teacher-forced trace: one run per start, or one for the whole batch file."""
    outs = []
    if batch:
        for text in batches(starts_text):
            n = text.count("\n[[start]]\n")
            outs.append(run(cmd, text, limit * max(n, 1), work))
    else:
        for text in whole_starts(starts_text):
            outs.append(run(cmd, text, limit, work))
    header, body = None, []
    for out in outs:
        lines = [l for l in out.split("\n") if l.strip()]
        if header is None:
            header = lines[0] if lines else ""
        body.extend(lines[1:])
    return (header or "") + "\n" + "".join(l + "\n" for l in body)


# ---------------------------------------------------------------- the rows ([conformance.report])

def judge(case, reading, reference, other, rules):
    try:
        rh, rr = read_trace(reference)
    except NotATrace as e:
        return "ERROR", f"the golden trace does not decode: {e}", None
    try:
        oh, orr = read_trace(other)
    except NotATrace as e:
        return "ERROR", f"the implementation's output is not a trace: {e}", None
    c = Compare(rules)
    c.header(rh, oh)
    n = c.records(rr, orr)
    if c.first is None:
        return "PASS", f"{n} records within tolerance", None
    d = c.first
    return "FAIL", f"step {d['step']} {d['field']} {d['entity']}: reference {d['reference']}, other {d['other']} ({len(c.divergent)} divergent steps)", d


def row_of(case, reading, a, rules, work):
    cmd, kind = a.impl.split(), case["expect"]
    base = "cases/" + case["name"]
    if kind in ("hull", "run"):
        why = {"hull": "the trace carries no mesh: the hull is checked for this crate only",
               "run": "chalk run's files are checked for this crate only"}[kind]
        return "SKIP", why, None
    try:
        if kind == "reject":
            try:
                run(cmd, kit_text(f"{base}/scene.toml"), a.timeout, work)
                return "FAIL", "the implementation accepted an invalid scene (exit 0)", None
            except RunFailed as f:
                if f.status != "EXIT":
                    raise
                code, err = f.reason
                if code == 2 and err.strip():
                    return "PASS", f"refused: exit 2: {tail(err)}", None
                if code == 2:
                    return "FAIL", "exit 2 but no message on stderr: a refusal names what is wrong", None
                return "FAIL", f"{exit_text(code)}, not exit 2: a crash or another failure is not a refusal ([conformance.impl]): {tail(err)}", None
        reference = kit_text(f"{base}/{reading}.trace.jsonl")
        if a.mode == "trajectory":
            other = run(cmd, kit_text(f"{base}/{reading}.scene.toml"), a.timeout, work)
        else:
            other = forced(cmd, kit_text(f"{base}/{reading}.starts.toml"), a.timeout, a.batch, work)
    except RunFailed as f:
        if f.status == "EXIT":
            code, err = f.reason
            return "ERROR", f"{exit_text(code)}: {tail(err)}", None
        return f.status, f.reason, None
    return judge(case, reading, reference, other, rules)


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


FILES = {}


def kit_text(rel):
    """A file of the kit, read only if the manifest lists it and it has the manifest's SHA-256
    as it is read (a kit edited by hand is refused)."""
    want = FILES.get(rel)
    if want is None:
        sys.exit(f"run.py: {rel}: not in the kit's manifest")
    with open(os.path.join(KIT, rel), "rb") as f:
        data = f.read()
    got = hashlib.sha256(data).hexdigest()
    if got != want:
        sys.exit(f"run.py: {rel}: SHA-256 {got} is not the manifest's {want}: the kit was changed")
    return data.decode("utf-8")


def check_manifest(manifest):
    """Every file of the kit as the manifest says, every case name a plain file name."""
    FILES.update(manifest["files"])
    for rel in manifest["files"]:
        kit_text(rel)
    for case in manifest["cases"]:
        name = case["name"]
        if not name or "/" in name or "\\" in name or name.startswith("."):
            sys.exit(f"run.py: case name {name!r} is not a plain file name")


def main():
    p = argparse.ArgumentParser(description="Run an implementation over a chalk conformance kit.")
    p.add_argument("--impl", required=True, help="the implementation: a command, split on whitespace")
    p.add_argument("--out", required=True, help="report directory")
    p.add_argument("--mode", choices=["trajectory", "step"], default="trajectory")
    p.add_argument("--batch", action="store_true", help="the implementation reads batch files ([conformance.batch])")
    p.add_argument("--timeout", type=float, default=60.0, help="seconds for each run (a batch: for each start)")
    p.add_argument("--scene", action="append", default=[], help="only this scene (repeatable)")
    a = p.parse_args()
    if not a.impl.split():
        sys.exit("run.py: --impl is empty")
    manifest = json.loads(read(os.path.join(KIT, "manifest.json")))
    check_manifest(manifest)
    rules = json.loads(kit_text("rules.json"))
    rows = []
    with tempfile.TemporaryDirectory(prefix="chalk-kit-") as work:
        for case in manifest["cases"]:
            if a.scene and case["name"] not in a.scene:
                continue
            readings = case["readings"] if case["per_reading"] else case["readings"][:1]
            for reading in readings:
                status, reason, first = row_of(case, reading, a, rules, work)
                rows.append({"scene": case["name"], "reading": reading, "expect": case["expect"],
                             "status": status, "reason": reason, "first_divergence": first})
                print(f"{status:<8}{case['name']:<27}{reading:<9}{reason}", flush=True)
    failed = sum(r["status"] in ("FAIL", "ERROR", "TIMEOUT") for r in rows)
    passed = sum(r["status"] == "PASS" for r in rows)
    os.makedirs(a.out, exist_ok=True)
    report = {"implementation": a.impl, "runner": "kit/run.py", "spec_version": manifest["spec_version"],
              "golden_manifest_sha256": manifest["golden_manifest_sha256"], "mode": a.mode, "rows": rows}
    with open(os.path.join(a.out, "report.json"), "w", encoding="utf-8") as f:
        json.dump(report, f, indent=2)
        f.write("\n")
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
