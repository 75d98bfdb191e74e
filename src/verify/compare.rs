//! Comparing two traces (`[compare.tolerance]`, `[compare.modes]`): the oracle's verdict on
//! another implementation's trace. Values in, a [`Comparison`] out; no I/O.
//!
//! What is compared is data: [`RECORD_FIELDS`] lists every field of a step record with its
//! [`Rule`], [`HEADER_FIELDS`] the header's plain fields, [`FLOAT_QUANTITIES`] the tolerances and
//! [`QUANTITY_CLAUSES`] the clauses charged; `tests/it/compare.rs` checks the lists against the
//! fields `StepRecord` and `Header` serialise, so a new trace field cannot go unjudged.

use std::borrow::Borrow;
use std::collections::BTreeMap;

use serde::Serialize;
use serde_json::Value;

use crate::trace::{Decoded, Header};

/// `[compare.tolerance]` a float agrees when `|a - b| <= atol + rtol * max(|a|, |b|)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerance {
    /// Absolute tolerance, in the quantity's unit.
    pub atol: f64,
    /// Relative tolerance.
    pub rtol: f64,
}

impl Tolerance {
    /// Whether `a` and `b` agree: `|a - b| <= atol + rtol * max(|a|, |b|)`. Both NaN, or equal
    /// infinities, agree; NaN against a number does not, nor does an infinity against anything
    /// but itself: their difference is infinite, which no tolerance covers (not even when
    /// `rtol * max(|a|, |b|)` is infinite too). A difference that overflows binary64 counts as
    /// infinite.
    pub fn accepts(&self, a: f64, b: f64) -> bool {
        if a == b || (a.is_nan() && b.is_nan()) {
            return true;
        }
        let difference = (a - b).abs();
        difference.is_finite() && difference <= self.atol + self.rtol * a.abs().max(b.abs())
    }
}

/// The float quantities of a trace and their default tolerances (`[compare.tolerance]`).
pub const FLOAT_QUANTITIES: &[(&str, &str, Tolerance)] = &[
    ("t", "s", Tolerance { atol: 1e-12, rtol: 1e-12 }),
    ("center", "m", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("velocity", "m/s", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("f_applied", "N", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("f_gravity", "N", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("f_normal", "N", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("f_friction", "N", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("f_net", "N", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("marks", "m", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("hand", "m", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("work", "J", Tolerance { atol: 1e-15, rtol: 1e-9 }),
    ("e1", "", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("e2", "", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("axis", "", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("omega", "rad/s", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("tip_offset", "m", Tolerance { atol: 1e-12, rtol: 1e-9 }),
    ("mass_kg", "kg", Tolerance { atol: 0.0, rtol: 1e-12 }),
    ("timestep_s", "s", Tolerance { atol: 0.0, rtol: 0.0 }),
];

/// How one field of a trace is compared (`[compare.tolerance]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// The step number: records are matched by it, and a record only one trace has diverges in
    /// the quantity [`RECORDS`].
    Key,
    /// One number, within the quantity's tolerance.
    Float,
    /// Three numbers, each within the quantity's tolerance (entities `x`, `y`, `z`).
    Vector,
    /// Equal as JSON values: counts and flags.
    Exact,
    /// An id list, equal; a divergence names the first index that differs (`[trace.ids]`).
    Ids,
    /// The marks: as many as the reference's, each a vector within the tolerance of `marks`,
    /// named by its index and the id it marks (`mark 2 (id 17) y`).
    Marks,
    /// `[wear.bond]` `[id, J]` pairs: as many as the reference's, ids equal, each J within the
    /// tolerance of `work` (`work 1 (id 452)`).
    Work,
}

impl Rule {
    /// Whether the rule compares floats (so its quantity needs a tolerance).
    pub fn is_float(self) -> bool {
        matches!(self, Rule::Float | Rule::Vector | Rule::Marks | Rule::Work)
    }
}

/// `[trace.schema]` every field of a step record and how it is compared, in the order
/// [`compare`] walks them: of the divergences at one step, the first in this order is the
/// finding (`[compare.modes]`). A record field is its own quantity.
pub const RECORD_FIELDS: &[(&str, Rule)] = &[
    ("step", Rule::Key),
    ("t", Rule::Float),
    ("center", Rule::Vector),
    ("velocity", Rule::Vector),
    ("f_applied", Rule::Vector),
    ("f_gravity", Rule::Vector),
    ("f_normal", Rule::Vector),
    ("f_friction", Rule::Vector),
    ("f_net", Rule::Vector),
    ("collisions", Rule::Exact),
    ("crossing", Rule::Exact),
    ("corrections", Rule::Exact),
    ("passes", Rule::Exact),
    ("correction_bound_hit", Rule::Exact),
    ("contacts", Rule::Exact),
    ("broken", Rule::Ids),
    ("receded", Rule::Ids),
    ("marks", Rule::Marks),
    ("hand", Rule::Vector),
    ("work", Rule::Work),
    ("e1", Rule::Vector),
    ("e2", Rule::Vector),
    ("axis", Rule::Vector),
    ("omega", Rule::Vector),
    ("tip_offset", Rule::Vector),
    ("snapped", Rule::Ids),
    ("pieces", Rule::Exact),
];

/// `[compare.tolerance]` the header's plain fields (field, the quantity a divergence in it is
/// charged to, rule), in the order [`compare`] walks them. After them come [`FIELD_HASH`] (exact
/// when both traces have one, else a note), the notes of [`NOT_COMPARED`], and the initial state
/// ([`INITIAL_FIELDS`]).
pub const HEADER_FIELDS: &[(&str, &str, Rule)] = &[
    ("format", "format", Rule::Exact),
    ("version", "format", Rule::Exact),
    ("reading", "reading", Rule::Exact),
    ("steps", "steps", Rule::Exact),
    ("particles", "particles", Rule::Exact),
    ("surface_particles", "surface_particles", Rule::Exact),
    ("timestep_s", "timestep_s", Rule::Float),
    ("mass_kg", "mass_kg", Rule::Float),
];

/// `[trace.field_hash]` the header's field hash: compared exactly when both traces have one.
pub const FIELD_HASH: &str = "field_hash";

/// The header's initial state (the field holding [`INITIAL_FIELDS`]).
pub const INITIAL: &str = "initial";

/// The quantity of a record that one trace has and the other lacks.
pub const RECORDS: &str = "records";

/// The initial state's compared fields (field, quantity, rule), in the order [`compare`] walks
/// them; entities are prefixed `initial ` for vectors.
pub const INITIAL_FIELDS: &[(&str, &str, Rule)] = &[
    ("center", "center", Rule::Vector),
    ("velocity", "velocity", Rule::Vector),
    ("contacts", INITIAL, Rule::Exact),
    ("step", INITIAL, Rule::Exact),
    ("work", INITIAL, Rule::Exact),
    ("frame", INITIAL, Rule::Exact),
    ("omega", INITIAL, Rule::Exact),
    ("tip_offset", INITIAL, Rule::Exact),
];

/// Fields of the header (`initial.` for its initial state) that are deliberately not
/// divergences, and why (`[compare.tolerance]`).
pub const NOT_COMPARED: &[(&str, &str)] = &[
    ("scene_hash", "a difference is a note: another implementation need not hash scenes our way"),
    ("seed", "a difference is a note"),
    ("units", "not compared: trace version 1 fixes the units"),
    ("initial.t", "not compared: it is `step * timestep_s`, and both are compared"),
    ("initial.flagged", "not compared: the flagged ids recede in the first record, which is compared"),
    ("initial.receded", "not compared: their effect shows in the records that follow"),
];

/// `[compare.clauses]` the clauses whose rule produces each quantity: a divergence in the
/// quantity is charged to them in a conformance report.
pub const QUANTITY_CLAUSES: &[(&str, &[&str])] = &[
    (RECORDS, &["run.loop", "run.steps"]),
    ("step", &["run.loop"]),
    ("t", &["run.steps"]),
    ("center", &["step.integrate", "step.pushout"]),
    ("velocity", &["step.integrate", "step.pushout.velocity", "step.stick"]),
    ("f_applied", &["motion.applied"]),
    ("f_gravity", &["mass.chalk"]),
    ("f_normal", &["step.normal"]),
    (
        "f_friction",
        &[
            "step.perp",
            "step.rest",
            "step.friction.static",
            "step.friction.breakaway",
            "step.friction.kinetic",
            "step.share",
            "step.resist",
        ],
    ),
    ("f_net", &["step.net"]),
    ("collisions", &["step.collisions.initial", "contact.touching"]),
    ("crossing", &["contact.through"]),
    ("corrections", &["step.pushout", "step.correction.bound"]),
    ("passes", &["step.loop", "step.recount"]),
    ("correction_bound_hit", &["step.correction.bound"]),
    ("broken", &["step.bond", "step.evaluate"]),
    ("receded", &["step.recede", "step.recede.consumed", "run.end.flush"]),
    ("marks", &["board.mark"]),
    ("hand", &["hand.schedule"]),
    ("work", &["wear.bond", "wear.friction"]),
    ("e1", &["hand.turn"]),
    ("e2", &["hand.turn"]),
    ("axis", &["hand.turn"]),
    ("omega", &["hand.turn"]),
    ("tip_offset", &["wear.patch", "hand.coupling"]),
    ("snapped", &["fracture.break", "fracture.stress", "fracture.load", "fracture.run", "fracture.record"]),
    ("pieces", &["fracture.pieces", "fracture.run", "fracture.record"]),
    ("contacts", &["contact.touching", "step.recount"]),
    ("particles", &["particles.uniform", "particles.frame"]),
    ("surface_particles", &["particles.surface"]),
    (FIELD_HASH, &["particles.frame", "particles.uniform", "particles.order", "particles.inset", "rng.unit"]),
    ("mass_kg", &["mass.chalk"]),
    ("steps", &["run.steps"]),
    ("timestep_s", &["run.steps"]),
    ("reading", &["trace.format"]),
    (INITIAL, &["step.collisions.initial", "place.transform"]),
    ("format", &["trace.format"]),
];

/// The clauses charged for a divergence in `quantity`.
pub fn clauses_of(quantity: &str) -> &'static [&'static str] {
    QUANTITY_CLAUSES.iter().find(|(q, _)| *q == quantity).map_or(&[], |(_, c)| c)
}

/// Every quantity [`compare`] can name: the record's fields, the header's quantities,
/// [`FIELD_HASH`], [`INITIAL`] and [`RECORDS`]. Each needs its clauses in [`QUANTITY_CLAUSES`].
pub fn quantities() -> Vec<&'static str> {
    let mut q: Vec<&'static str> = RECORD_FIELDS.iter().map(|(f, _)| *f).collect();
    let header = HEADER_FIELDS.iter().chain(INITIAL_FIELDS).map(|(_, quantity, _)| *quantity);
    for name in header.chain([FIELD_HASH, INITIAL, RECORDS]) {
        if !q.contains(&name) {
            q.push(name);
        }
    }
    q
}

/// Why a tolerance override is refused (`[compare.tolerance]`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolicyError {
    /// A negative, NaN or infinite `atol` or `rtol`.
    #[error("tolerance for {quantity}: atol and rtol must be finite and >= 0; got {}, {}", .tolerance.atol, .tolerance.rtol)]
    Invalid {
        /// The quantity (or `all`).
        quantity: String,
        /// The refused tolerance.
        tolerance: Tolerance,
    },
    /// A name that is neither a float quantity of [`FLOAT_QUANTITIES`] nor `all`.
    #[error("no float quantity {quantity:?}; allowed: all, {}", float_quantity_names())]
    UnknownQuantity {
        /// The name given.
        quantity: String,
    },
    /// Text that is not `QUANTITY=ATOL,RTOL` with two numbers.
    #[error("--tol {text:?}: expected QUANTITY=ATOL,RTOL, e.g. center=1e-12,1e-9")]
    Syntax {
        /// The text given.
        text: String,
    },
}

fn float_quantity_names() -> String {
    FLOAT_QUANTITIES.iter().map(|q| q.0).collect::<Vec<_>>().join(", ")
}

/// Per-quantity tolerances: the defaults of [`FLOAT_QUANTITIES`], with overrides.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Policy {
    /// Quantity name to tolerance.
    pub float: BTreeMap<String, Tolerance>,
}

impl Default for Policy {
    fn default() -> Policy {
        Policy { float: FLOAT_QUANTITIES.iter().map(|(q, _, t)| (q.to_string(), *t)).collect() }
    }
}

impl Policy {
    /// Set the tolerance of one float quantity, or of all of them (`all`).
    pub fn set(&mut self, quantity: &str, tol: Tolerance) -> Result<(), PolicyError> {
        if !(tol.atol >= 0.0 && tol.rtol >= 0.0 && tol.atol.is_finite() && tol.rtol.is_finite()) {
            return Err(PolicyError::Invalid { quantity: quantity.to_string(), tolerance: tol });
        }
        if quantity == "all" {
            for t in self.float.values_mut() {
                *t = tol;
            }
            return Ok(());
        }
        let t = self.float.get_mut(quantity).ok_or_else(|| PolicyError::UnknownQuantity { quantity: quantity.to_string() })?;
        *t = tol;
        Ok(())
    }

    /// Parse `QUANTITY=ATOL,RTOL` and set it.
    pub fn set_from_str(&mut self, text: &str) -> Result<(), PolicyError> {
        let bad = || PolicyError::Syntax { text: text.to_string() };
        let (q, v) = text.split_once('=').ok_or_else(bad)?;
        let (a, r) = v.split_once(',').ok_or_else(bad)?;
        let atol: f64 = a.trim().parse().map_err(|_| bad())?;
        let rtol: f64 = r.trim().parse().map_err(|_| bad())?;
        self.set(q.trim(), Tolerance { atol, rtol })
    }

    fn tol(&self, quantity: &str) -> Tolerance {
        self.float.get(quantity).copied().unwrap_or(Tolerance { atol: 0.0, rtol: 0.0 })
    }
}

/// How the other trace was made (`[compare.modes]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// A whole run from the same scene: after the first divergence, later ones may be its echo.
    Trajectory,
    /// Teacher-forced: each of the other's records was computed from the reference's state
    /// before that step, so every step is judged on its own.
    Step,
}

/// One value that differs beyond tolerance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// Step (0: the header and initial state).
    pub step: u64,
    /// Quantity.
    pub field: String,
    /// Which part: a component (`x`), an index (`[3]`), a mark (`mark 2 (id 17) y`).
    pub entity: String,
    /// The reference's value, as text.
    pub reference: String,
    /// The other's value, as text.
    pub other: String,
    /// `|a - b|`, floats only.
    pub abs_err: Option<f64>,
    /// Units in the last place between them, floats only.
    pub ulps: Option<u64>,
    /// The tolerance applied, floats only.
    pub tolerance: Option<Tolerance>,
}

/// Error statistics of one quantity over the whole comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Values compared.
    pub compared: u64,
    /// Values beyond tolerance (or unequal, for exact quantities).
    pub diverged: u64,
    /// Largest `|a - b|` (floats).
    pub max_abs_err: f64,
    /// Largest ulps distance (floats).
    pub max_ulps: u64,
    /// Where the largest error is: `step N entity`.
    pub max_at: String,
}

/// The verdict of [`compare`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// Mode.
    pub mode: Mode,
    /// Records compared.
    pub steps_compared: u64,
    /// The first divergence (None: within tolerance everywhere).
    pub first: Option<Divergence>,
    /// Steps with at least one divergence.
    pub divergent_steps: u64,
    /// Divergences kept for the report: the first of each divergent step, at most [`KEEP`].
    pub divergences: Vec<Divergence>,
    /// Per quantity.
    pub stats: BTreeMap<String, Stats>,
    /// Things worth knowing that are not divergences (a different scene hash, say).
    pub notes: Vec<String>,
    /// The tolerances used.
    pub policy: Policy,
    /// The quantities that diverged at each of the first [`KEEP`] divergent steps (so a
    /// comparison of traces of any length holds a bounded amount).
    #[serde(skip)]
    pub at_step: BTreeMap<u64, Vec<String>>,
}

/// How many per-step divergences a [`Comparison`] keeps.
pub const KEEP: usize = 100;

impl Comparison {
    /// Whether the other trace is within tolerance.
    pub fn passed(&self) -> bool {
        self.first.is_none()
    }

    /// Quantities that diverged somewhere.
    pub fn diverged_quantities(&self) -> Vec<&str> {
        self.stats.iter().filter(|(_, s)| s.diverged > 0).map(|(q, _)| q.as_str()).collect()
    }

    /// Quantities that diverged at the first divergent step (trajectory mode charges only these).
    pub fn first_step_quantities(&self) -> Vec<String> {
        let mut q = self.first.as_ref().and_then(|f| self.at_step.get(&f.step)).cloned().unwrap_or_default();
        q.sort();
        q
    }
}

/// Units in the last place between two doubles (0 when equal; `u64::MAX` across NaN).
pub fn ulps(a: f64, b: f64) -> u64 {
    if a.is_nan() || b.is_nan() {
        return if a.is_nan() && b.is_nan() { 0 } else { u64::MAX };
    }
    let key = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 { i64::MIN - i } else { i }
    };
    key(a).abs_diff(key(b))
}

fn num(v: &Value) -> Option<f64> {
    v.as_f64()
}

fn text(v: Option<&Value>) -> String {
    match v {
        None => "(missing)".to_string(),
        Some(v) => v.to_string(),
    }
}

/// What a comparison gathers as it walks the traces, in step order: bounded whatever their
/// length (the first divergence, the count of divergent steps, the first of each of the first
/// [`KEEP`] divergent steps, per-quantity statistics).
struct Acc<'p> {
    policy: &'p Policy,
    stats: BTreeMap<String, Stats>,
    first: Option<Divergence>,
    divergent_steps: u64,
    kept: Vec<Divergence>,
    last_step: Option<u64>,
    at_step: BTreeMap<u64, Vec<String>>,
    notes: Vec<String>,
}

impl<'p> Acc<'p> {
    fn new(policy: &'p Policy) -> Acc<'p> {
        Acc {
            policy,
            stats: BTreeMap::new(),
            first: None,
            divergent_steps: 0,
            kept: Vec::new(),
            last_step: None,
            at_step: BTreeMap::new(),
            notes: Vec::new(),
        }
    }

    fn stat(&mut self, q: &str) -> &mut Stats {
        self.stats.entry(q.to_string()).or_insert(Stats { compared: 0, diverged: 0, max_abs_err: 0.0, max_ulps: 0, max_at: String::new() })
    }

    /// A divergence: the walk visits steps in increasing order, so the first of a step is the
    /// first divergence seen at it.
    fn diverge(&mut self, d: Divergence) {
        let q = d.field.clone();
        self.stat(&q).diverged += 1;
        if self.last_step != Some(d.step) {
            self.last_step = Some(d.step);
            self.divergent_steps += 1;
            if self.kept.len() < KEEP {
                self.kept.push(d.clone());
            }
        }
        if self.kept.last().is_some_and(|k| k.step == d.step) {
            let list = self.at_step.entry(d.step).or_default();
            if !list.contains(&q) {
                list.push(q);
            }
        }
        if self.first.is_none() {
            self.first = Some(d);
        }
    }

    /// A divergence with no numeric error (a count, an id, a missing or non-numeric value).
    fn diverge_values(&mut self, step: u64, q: &str, entity: String, reference: String, other: String, tolerance: Option<Tolerance>) {
        self.diverge(Divergence { step, field: q.into(), entity, reference, other, abs_err: None, ulps: None, tolerance });
    }

    fn float(&mut self, step: u64, q: &str, entity: String, a: Option<&Value>, b: Option<&Value>) {
        let tol = self.policy.tol(q);
        let (Some(x), Some(y)) = (a.and_then(num), b.and_then(num)) else {
            self.stat(q).compared += 1;
            if text(a) != text(b) {
                self.diverge_values(step, q, entity, text(a), text(b), Some(tol));
            }
            return;
        };
        let err = (x - y).abs();
        let u = ulps(x, y);
        let s = self.stat(q);
        s.compared += 1;
        if err > s.max_abs_err || (err.is_nan() && !s.max_abs_err.is_nan()) {
            s.max_abs_err = err;
            s.max_at = format!("step {step} {entity}");
        }
        s.max_ulps = s.max_ulps.max(u);
        if !tol.accepts(x, y) {
            self.diverge(Divergence {
                step,
                field: q.into(),
                entity,
                reference: format!("{x:?}"),
                other: format!("{y:?}"),
                abs_err: Some(err),
                ulps: Some(u),
                tolerance: Some(tol),
            });
        }
    }

    fn vec3(&mut self, step: u64, q: &str, prefix: &str, a: Option<&Value>, b: Option<&Value>) {
        let la = a.and_then(Value::as_array);
        let lb = b.and_then(Value::as_array);
        match (la, lb) {
            (Some(x), Some(y)) if x.len() == 3 && y.len() == 3 => {
                for (k, c) in ["x", "y", "z"].iter().enumerate() {
                    self.float(step, q, format!("{prefix}{c}"), x.get(k), y.get(k));
                }
            }
            _ => self.exact(step, q, prefix.trim_end().to_string(), a, b),
        }
    }

    fn exact(&mut self, step: u64, q: &str, entity: String, a: Option<&Value>, b: Option<&Value>) {
        self.stat(q).compared += 1;
        if a != b {
            self.diverge_values(step, q, entity, text(a), text(b), None);
        }
    }

    fn id_list(&mut self, step: u64, q: &str, a: Option<&Value>, b: Option<&Value>) {
        let (Some(x), Some(y)) = (a.and_then(Value::as_array), b.and_then(Value::as_array)) else {
            return self.exact(step, q, "list".into(), a, b);
        };
        self.stat(q).compared += 1;
        if x == y {
            return;
        }
        let k = x.iter().zip(y).position(|(p, r)| p != r).unwrap_or(x.len().min(y.len()));
        let entity =
            if x.len() != y.len() { format!("[{k}] (reference has {} ids, other {})", x.len(), y.len()) } else { format!("[{k}]") };
        self.diverge_values(step, q, entity, text(x.get(k)), text(y.get(k)), None);
    }

    /// [`Rule::Marks`]: the records' `marks`, each named by its index and the reference's
    /// receded id at that index.
    fn marks(&mut self, step: u64, q: &str, a: &Value, b: &Value) {
        let (ma, mb) = (a.get(q).and_then(Value::as_array), b.get(q).and_then(Value::as_array));
        match (ma, mb) {
            (Some(x), Some(y)) if x.len() == y.len() => {
                let ids = a.get("receded").and_then(Value::as_array);
                for (k, (p, r)) in x.iter().zip(y).enumerate() {
                    let id = ids.and_then(|l| l.get(k)).map_or_else(String::new, |v| format!(" (id {v})"));
                    self.vec3(step, q, &format!("mark {k}{id} "), Some(p), Some(r));
                }
            }
            _ => {
                let n = |m: Option<&Vec<Value>>| m.map(|l| Value::from(l.len()));
                self.exact(step, q, "count".into(), n(ma).as_ref(), n(mb).as_ref());
            }
        }
    }

    /// [`Rule::Work`]: `[id, J]` pairs, ids exact, work within the tolerance.
    fn work(&mut self, step: u64, q: &str, a: Option<&Value>, b: Option<&Value>) {
        match (work_pairs(a), work_pairs(b)) {
            (Some(x), Some(y)) if x.len() == y.len() => {
                for (k, (p, r)) in x.iter().zip(y).enumerate() {
                    let (p, r) = (p.as_array().expect("pair"), r.as_array().expect("pair"));
                    self.exact(step, q, format!("work {k} id"), p.first(), r.first());
                    self.float(step, q, format!("work {k} (id {})", text(p.first())), p.get(1), r.get(1));
                }
            }
            _ => self.exact(step, q, "pairs".into(), a, b),
        }
    }

    /// Step 0: [`HEADER_FIELDS`], the field hash, the notes and [`INITIAL_FIELDS`].
    fn header(&mut self, h: &Header, o: &Header) {
        let hv = serde_json::to_value(h).expect("header is JSON");
        let ov = serde_json::to_value(o).expect("header is JSON");
        for &(field, q, rule) in HEADER_FIELDS {
            match rule {
                Rule::Float => self.float(0, q, "value".into(), hv.get(field), ov.get(field)),
                Rule::Exact => self.exact(0, q, field.to_string(), hv.get(field), ov.get(field)),
                _ => unreachable!("header field {field}: {rule:?} is not a header rule"),
            }
        }
        if !h.field_hash.is_empty() && !o.field_hash.is_empty() {
            self.exact(0, FIELD_HASH, "value".into(), hv.get(FIELD_HASH), ov.get(FIELD_HASH));
        } else {
            self.notes.push("a trace has no field_hash: the particle fields were not compared directly".to_string());
        }
        if h.scene_hash != o.scene_hash {
            self.notes.push(format!(
                "scene hashes differ ({} vs {}): the traces may come from different scenes (or the other implementation hashes differently)",
                short(&h.scene_hash),
                short(&o.scene_hash)
            ));
        }
        if h.seed != o.seed {
            self.notes.push(format!("seeds differ: {} vs {}", h.seed, o.seed));
        }
        let (hi, oi) = (hv.get(INITIAL), ov.get(INITIAL));
        for &(field, q, rule) in INITIAL_FIELDS {
            let (a, b) = (hi.and_then(|x| x.get(field)), oi.and_then(|x| x.get(field)));
            match rule {
                Rule::Vector => self.vec3(0, q, "initial ", a, b),
                Rule::Exact => self.exact(0, q, field.to_string(), a, b),
                _ => unreachable!("initial field {field}: {rule:?} is not an initial-state rule"),
            }
        }
    }

    /// Steps 1..: each of the reference's records against the other's record of the same step
    /// ([`RECORD_FIELDS`]), a record only the reference has, and the first record only the other
    /// has; both read in step order (a merge of the two streams, each record dropped once
    /// judged). A record without an integer step (a hand-made [`Decoded`]) is passed over.
    /// Returns the records compared.
    fn records<A, B, RA, RB, E>(&mut self, reference: A, other: B) -> Result<u64, E>
    where
        A: Iterator<Item = Result<RA, E>>,
        B: Iterator<Item = Result<RB, E>>,
        RA: Borrow<Value>,
        RB: Borrow<Value>,
    {
        let (mut ra, mut rb) = (reference, other);
        let (mut a, mut b) = (next_record(&mut ra)?, next_record(&mut rb)?);
        let (mut steps_compared, mut extra_seen) = (0, false);
        loop {
            match (a.take(), b.take()) {
                (None, None) => return Ok(steps_compared),
                (Some((sa, va)), Some((sb, vb))) if sa == sb => {
                    steps_compared += 1;
                    self.record(sa, va.borrow(), vb.borrow());
                    (a, b) = (next_record(&mut ra)?, next_record(&mut rb)?);
                }
                (Some((sa, va)), other) if other.as_ref().is_none_or(|(sb, _)| sa < *sb) => {
                    self.exact(sa, RECORDS, "record".into(), Some(&Value::String(format!("step {sa}"))), None);
                    drop(va);
                    (a, b) = (next_record(&mut ra)?, other);
                }
                (mine, Some((sb, _))) => {
                    if !extra_seen {
                        extra_seen = true;
                        self.exact(sb, RECORDS, "record".into(), None, Some(&Value::String(format!("step {sb}"))));
                    }
                    (a, b) = (mine, next_record(&mut rb)?);
                }
                (Some(_), None) => unreachable!("a reference record with no other is the arm above"),
            }
        }
    }

    fn record(&mut self, step: u64, a: &Value, b: &Value) {
        for &(q, rule) in RECORD_FIELDS {
            let (x, y) = (a.get(q), b.get(q));
            match rule {
                Rule::Key => {}
                Rule::Float => self.float(step, q, "value".into(), x, y),
                Rule::Vector => self.vec3(step, q, "", x, y),
                Rule::Exact => self.exact(step, q, "value".into(), x, y),
                Rule::Ids => self.id_list(step, q, x, y),
                Rule::Marks => self.marks(step, q, a, b),
                Rule::Work => self.work(step, q, x, y),
            }
        }
    }
}

/// `[compare.modes]` compare `other` against `reference`: the header, the initial state, then
/// each record by step number. Counts, flags and ids must be equal; floats within `policy`.
pub fn compare(reference: &Decoded, other: &Decoded, policy: &Policy, mode: Mode) -> Comparison {
    let ok = |v| Ok::<&Value, core::convert::Infallible>(v);
    match compare_streams(&reference.header, &other.header, reference.records.iter().map(ok), other.records.iter().map(ok), policy, mode) {
        Ok(c) => c,
        Err(never) => match never {},
    }
}

/// `[compare.modes]` [`compare`] of two traces read as streams (`trace::read`), in the memory of
/// a record of each, whatever their length: the records of each in step order (as
/// `trace::read` gives them), the first error of either stream ending the comparison.
pub fn compare_streams<A, B, RA, RB, E>(
    reference: &Header,
    other: &Header,
    reference_records: A,
    other_records: B,
    policy: &Policy,
    mode: Mode,
) -> Result<Comparison, E>
where
    A: Iterator<Item = Result<RA, E>>,
    B: Iterator<Item = Result<RB, E>>,
    RA: Borrow<Value>,
    RB: Borrow<Value>,
{
    let mut acc = Acc::new(policy);
    acc.header(reference, other);
    let steps_compared = acc.records(reference_records, other_records)?;
    if mode == Mode::Trajectory && acc.divergent_steps > 1 {
        acc.notes.push("trajectory mode: divergences after the first may be its consequences; --mode step judges each step alone".into());
    }
    Ok(Comparison {
        mode,
        steps_compared,
        first: acc.first,
        divergent_steps: acc.divergent_steps,
        divergences: acc.kept,
        stats: acc.stats,
        notes: acc.notes,
        policy: policy.clone(),
        at_step: acc.at_step,
    })
}

/// The next record of a stream that has an integer step, with its step (records without one,
/// which only a hand-made [`Decoded`] has, are passed over).
fn next_record<R: Borrow<Value>, E>(it: &mut impl Iterator<Item = Result<R, E>>) -> Result<Option<(u64, R)>, E> {
    for r in it.by_ref() {
        let v = r?;
        if let Some(s) = v.borrow().get("step").and_then(Value::as_u64) {
            return Ok(Some((s, v)));
        }
    }
    Ok(None)
}

/// A record's `work`, when it is a list of pairs.
fn work_pairs(v: Option<&Value>) -> Option<&Vec<Value>> {
    v.and_then(Value::as_array).filter(|l| l.iter().all(|p| p.as_array().is_some_and(|p| p.len() == 2)))
}

/// The first 12 characters of a hash, for a note. A hash from another implementation is
/// untrusted text: it is cut at a character, never inside one.
fn short(hash: &str) -> &str {
    hash.char_indices().nth(12).map_or(hash, |(i, _)| &hash[..i])
}

/// A human-readable account of a comparison (what `chalk compare` prints).
pub fn render(c: &Comparison) -> String {
    let mut out = String::new();
    let mode = match c.mode {
        Mode::Trajectory => "trajectory",
        Mode::Step => "step (teacher-forced)",
    };
    out += &format!("mode: {mode}; {} records compared\n", c.steps_compared);
    for n in &c.notes {
        out += &format!("note: {n}\n");
    }
    match &c.first {
        None => out += "within tolerance\n",
        Some(d) => {
            out += &format!("first divergence: step {}, {} {}: reference {}, other {}", d.step, d.field, d.entity, d.reference, d.other);
            if let (Some(e), Some(u), Some(t)) = (d.abs_err, d.ulps, d.tolerance) {
                out += &format!(" (|diff| {e:e}, {u} ulps; allowed {:e} + {:e} * max)", t.atol, t.rtol);
            }
            out += &format!("\ndivergent steps: {}\n", c.divergent_steps);
            if c.mode == Mode::Step {
                for d in c.divergences.iter().skip(1).take(9) {
                    out += &format!("  step {}: {} {}: reference {}, other {}\n", d.step, d.field, d.entity, d.reference, d.other);
                }
            }
        }
    }
    out += "quantity              compared  diverged  max |diff|    max ulps  where\n";
    for (q, s) in &c.stats {
        let ulps = if s.max_ulps == u64::MAX { "NaN".to_string() } else { s.max_ulps.to_string() };
        out += &format!("{q:<20} {:>9} {:>9}  {:<12.3e} {:>9}  {}\n", s.compared, s.diverged, s.max_abs_err, ulps, s.max_at);
    }
    out
}
