//! The per-step trace (`[trace.format]`, `[trace.schema]`; `spec/trace.schema.json`): a header line and one JSON object per step, encoded to
//! and decoded from strings. No wall-clock value goes in (`[trace.determinism]`).

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::model::StepRecord;

/// Trace format version, bumped on any change of meaning.
pub const TRACE_VERSION: u32 = 1;

/// Units of the trace's quantities.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Units {
    /// Length.
    pub length: String,
    /// Time.
    pub time: String,
    /// Force.
    pub force: String,
    /// Velocity.
    pub velocity: String,
    /// Mass.
    pub mass: String,
}

/// The state the run starts from (record 0; the scene's `[start]` when it has one).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Initial {
    /// Steps already taken: 0, or `start.step`.
    pub step: u64,
    /// `step * timestep_s`.
    pub t: f64,
    /// Centre, m.
    pub center: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Particles touching the board initially: the collision count of the first step.
    pub contacts: usize,
    /// Ids flagged with a broken bond, receding in the first step (`start.flagged`).
    #[serde(default)]
    pub flagged: Vec<u32>,
    /// Recessions before the first step, in order (`start.receded`).
    #[serde(default)]
    pub receded: Vec<u32>,
    /// `[wear.bond]` wear reading: `[id, J]`, the work each particle carried before the first
    /// step (`start.work_ids`, `start.work_j`); absent when there is none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub work: Vec<(u32, f64)>,
}

/// The first line of a trace.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Header {
    /// Always `"chalk-trace"`.
    pub format: String,
    /// [`TRACE_VERSION`].
    pub version: u32,
    /// Units.
    pub units: Units,
    /// SHA-256 of the canonical scene, `[trace.scene_hash]`.
    pub scene_hash: String,
    /// Generator seed.
    pub seed: u64,
    /// `literal` or `physical`.
    pub reading: String,
    /// Steps the run will take.
    pub steps: u64,
    /// Timestep, s.
    pub timestep_s: f64,
    /// The chalk's mass, kg (`[mass.chalk]`).
    pub mass_kg: f64,
    /// Number of particles.
    pub particles: usize,
    /// Number of surface particles (those that take part in contact).
    pub surface_particles: usize,
    /// `[trace.field_hash]` SHA-256 of the generated particle field.
    #[serde(default)]
    pub field_hash: String,
    /// The initial state.
    pub initial: Initial,
}

/// Encode the header as one JSON line (no newline).
pub fn encode_header(h: &Header) -> String {
    serde_json::to_string(h).expect("header serialises")
}

/// Encode one record as one JSON line (no newline). Floats are written as the shortest decimal
/// that reads back to the same binary64 (`[trace.floats]`).
pub fn encode_record(r: &StepRecord) -> String {
    serde_json::to_string(r).expect("record serialises")
}

/// SHA-256 of a trace's bytes, lowercase hex (`[trace.hash]`).
pub fn hash(text: &str) -> String {
    Sha256::digest(text.as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
}

/// `[trace.hash]` the same hash, fed line by line (for traces too long to hold in memory).
#[derive(Debug, Clone, Default)]
pub struct Hasher(Sha256);

impl Hasher {
    /// Feed bytes.
    pub fn update(&mut self, text: &str) {
        self.0.update(text.as_bytes());
    }

    /// The lowercase hex digest of everything fed.
    pub fn finish(self) -> String {
        self.0.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// A decoded trace: the header and the records as generic JSON values (so a trace from another
/// implementation with extra fields still reads).
#[derive(Debug, Clone)]
pub struct Decoded {
    /// The header.
    pub header: Header,
    /// The records, in order.
    pub records: Vec<serde_json::Value>,
}

/// Why a text is not a trace: the line (1-based, in the text) and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TraceError {
    /// No header line at all.
    #[error("empty trace: no header line")]
    Empty,
    /// A line that is not what it must be.
    #[error("line {line}: {message}")]
    Line {
        /// 1-based line number in the text.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Decode a trace; the error names the line and what is wrong. An insta snapshot of a trace
/// (a file of `golden/`: a `---` header, then the trace) reads as the trace it holds.
pub fn decode(text: &str) -> Result<Decoded, TraceError> {
    let skip =
        if text.starts_with("---\n") { text.lines().enumerate().skip(1).find(|(_, l)| *l == "---").map_or(0, |(i, _)| i + 1) } else { 0 };
    let mut lines = text.lines().enumerate().skip(skip).filter(|(_, l)| !l.trim().is_empty());
    let (_, first) = lines.next().ok_or(TraceError::Empty)?;
    let at = |line: usize, message: String| TraceError::Line { line, message };
    let header: Header = serde_json::from_str(first).map_err(|e| at(1, format!("not a trace header: {e}")))?;
    if header.format != "chalk-trace" {
        return Err(at(1, format!("format is {:?}, expected \"chalk-trace\"", header.format)));
    }
    let mut records = Vec::new();
    for (i, l) in lines {
        let v: serde_json::Value = serde_json::from_str(l).map_err(|e| at(i + 1, format!("not JSON: {e}")))?;
        records.push(v);
    }
    Ok(Decoded { header, records })
}
