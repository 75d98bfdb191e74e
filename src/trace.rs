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
    /// `[hand.turn]` a turning stick's orientation before the first step, `[e1, e2, axis]`
    /// (`start.e1`, `start.e2`, `start.axis`); absent when the `[start]` gives none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<[[f64; 3]; 3]>,
    /// `[hand.turn]` its angular velocity, rad/s (`start.omega_rad_s`); absent when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<[f64; 3]>,
    /// `[wear.patch]` the tip's reference offset, m (`start.tip_offset_m`); absent when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_offset: Option<[f64; 3]>,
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

/// `[trace.format]` the longest line a reader takes, bytes: a record lists the ids a step broke
/// and receded and a mark per recession (about 70 bytes an id), so 64 MiB holds a step that
/// recedes nearly a million particles, far beyond any scene of the suite (the conformance
/// scenes' longest line is under 100 kB), while a line with no end (`/dev/zero`) is refused
/// before it fills the memory. The command line stops reading a line at this length.
pub const MAX_LINE_BYTES: usize = 64 << 20;

/// What one line of a trace is, as [`LineReader::line`] reads it.
#[derive(Debug, Clone, PartialEq)]
pub enum Line {
    /// The header (the first line that is not blank or a snapshot's front matter).
    Header(Box<Header>),
    /// A step record, its step number greater than every earlier one's.
    Record(serde_json::Value),
    /// A blank line, or a line of an insta snapshot's front matter: nothing.
    Skipped,
}

/// `[trace.format]` a trace read a line at a time, in bounded memory: the header first, then
/// records whose `step` (a non-negative integer) is greater than the last record's (or the
/// header's `initial.step`). A repeated step, a step out of order and a line that is not a
/// record (not JSON, not an object, no integer `step`) are errors naming the line (1-based).
/// Blank lines are skipped; an insta snapshot (a `---` line, its front matter, a `---` line,
/// then the trace) reads as the trace it holds.
#[derive(Debug, Clone, Default)]
pub struct LineReader {
    /// Lines read so far.
    line: usize,
    /// Inside a snapshot's front matter.
    front_matter: bool,
    /// The header was read.
    header: bool,
    /// The last record's step, or the header's initial step.
    last_step: Option<u64>,
}

impl LineReader {
    /// A reader at the start of a trace.
    pub fn new() -> LineReader {
        LineReader::default()
    }

    /// The number of the line read last (1-based; 0 before the first).
    pub fn line_number(&self) -> usize {
        self.line
    }

    /// Read the next line (without its line end).
    pub fn line(&mut self, text: &str) -> Result<Line, TraceError> {
        self.line += 1;
        let at = |line: usize, message: String| TraceError::Line { line, message };
        if self.line == 1 && text == "---" {
            self.front_matter = true;
            return Ok(Line::Skipped);
        }
        if self.front_matter {
            self.front_matter = text != "---";
            return Ok(Line::Skipped);
        }
        if text.trim().is_empty() {
            return Ok(Line::Skipped);
        }
        if !self.header {
            let header: Header = serde_json::from_str(text).map_err(|e| at(self.line, format!("not a trace header: {e}")))?;
            if header.format != "chalk-trace" {
                return Err(at(self.line, format!("format is {:?}, expected \"chalk-trace\"", header.format)));
            }
            self.header = true;
            self.last_step = Some(header.initial.step);
            return Ok(Line::Header(Box::new(header)));
        }
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| at(self.line, format!("not JSON: {e}")))?;
        let step = v.get("step").and_then(serde_json::Value::as_u64);
        let step = step.ok_or_else(|| at(self.line, "not a step record: no integer \"step\"".to_string()))?;
        match self.last_step {
            Some(last) if step == last => return Err(at(self.line, format!("step {step} again: a step has one record"))),
            Some(last) if step < last => return Err(at(self.line, format!("step {step} after step {last}: records go in step order"))),
            _ => {}
        }
        self.last_step = Some(step);
        Ok(Line::Record(v))
    }
}

/// `[trace.format]` a trace's records read from its lines one at a time ([`read`]): each item a
/// record, or the error that ends the trace (a line that is not a record, a step out of order,
/// or an error of the lines themselves, which the caller gives as [`TraceError::Line`]).
#[derive(Debug)]
pub struct Records<I> {
    lines: I,
    reader: LineReader,
    done: bool,
}

impl<I: Iterator<Item = Result<String, TraceError>>> Iterator for Records<I> {
    type Item = Result<serde_json::Value, TraceError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            let text = match self.lines.next() {
                None => {
                    self.done = true;
                    return None;
                }
                Some(Err(e)) => Err(e),
                Some(Ok(t)) => self.reader.line(&t),
            };
            match text {
                Ok(Line::Record(v)) => return Some(Ok(v)),
                Ok(_) => {}
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
        }
        None
    }
}

/// `[trace.format]` start reading a trace from its lines (each without its line end; an error
/// of the source, such as a line too long or a read that failed, as a [`TraceError`]): the
/// header, and the records as an iterator, so a trace of any length is read in the memory of one
/// record. The command line reads files so; [`decode`] reads a string so.
pub fn read<I: Iterator<Item = Result<String, TraceError>>>(mut lines: I) -> Result<(Header, Records<I>), TraceError> {
    let mut reader = LineReader::new();
    for text in lines.by_ref() {
        match reader.line(&text?)? {
            Line::Header(h) => return Ok((*h, Records { lines, reader, done: false })),
            Line::Record(_) => unreachable!("the reader reads a header first"),
            Line::Skipped => {}
        }
    }
    Err(TraceError::Empty)
}

/// A text's lines as [`read`] takes them.
pub fn lines_of(text: &str) -> impl Iterator<Item = Result<String, TraceError>> + '_ {
    text.lines().map(|l| Ok(l.to_string()))
}

/// Decode a trace ([`read`] over the text's lines); the error names the line and what is wrong.
/// An insta snapshot of a trace (a file of `golden/`: a `---` header, then the trace) reads as
/// the trace it holds.
pub fn decode(text: &str) -> Result<Decoded, TraceError> {
    let (header, records) = read(lines_of(text))?;
    let records = records.collect::<Result<Vec<_>, _>>()?;
    Ok(Decoded { header, records })
}
