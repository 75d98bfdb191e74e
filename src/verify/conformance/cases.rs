//! The embedded conformance scenes and golden snapshots (`[conformance.scenes]`,
//! `[conformance.golden]`): each scene's `# about:`, `# clauses:`, `# readings:` and
//! `# expect:` lines, and the golden snapshot each check is held to.

use serde::Serialize;

use crate::model::Reading;
use crate::trace;

include!(concat!(env!("OUT_DIR"), "/embedded.rs"));

/// What a scene's check expects (`# expect:`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Expect {
    /// The trace must match the golden trace.
    Trace,
    /// Invalid: must be refused.
    Reject,
    /// Valid but warned about: must run, and match its golden trace.
    Warn,
    /// The stick's hull (this crate only).
    Hull,
    /// `chalk run`'s outputs (this crate only).
    Run,
    /// A long run: trace hash and totals pinned.
    Hash,
}

impl Expect {
    fn parse(s: &str) -> Option<Expect> {
        Some(match s {
            "trace" => Expect::Trace,
            "reject" => Expect::Reject,
            "warn" => Expect::Warn,
            "hull" => Expect::Hull,
            "run" => Expect::Run,
            "hash" => Expect::Hash,
            _ => return None,
        })
    }

    /// Whether the golden snapshot is per reading.
    pub fn per_reading(self) -> bool {
        !matches!(self, Expect::Reject | Expect::Run)
    }
}

/// One conformance scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// File stem.
    pub name: String,
    /// What it is.
    pub about: String,
    /// Clause IDs it exercises.
    pub clauses: Vec<String>,
    /// Readings it runs in.
    pub readings: Vec<Reading>,
    /// What its check expects.
    pub expect: Expect,
    /// The scene file's text.
    #[serde(skip)]
    pub text: String,
}

/// What is wrong with a conformance scene's comment lines (`[conformance.scenes]`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CaseError {
    /// `# readings:` names something other than `literal`, `physical` or `wear`.
    #[error("{case}: unknown reading {reading:?}")]
    UnknownReading {
        /// The scene.
        case: String,
        /// The word given.
        reading: String,
    },
    /// `# expect:` is not one of [`Expect`]'s names.
    #[error("{case}: unknown expect {expect:?}")]
    UnknownExpect {
        /// The scene.
        case: String,
        /// The word given.
        expect: String,
    },
    /// A required comment line is missing, or (clauses, readings) empty.
    #[error("{case}: no `# {key}:` line at the top")]
    Missing {
        /// The scene.
        case: String,
        /// `about`, `clauses`, `readings` or `expect`.
        key: &'static str,
    },
}

fn parse_readings(case: &str, words: &str) -> Result<Vec<Reading>, CaseError> {
    words
        .split_whitespace()
        .map(|w| match w {
            "literal" => Ok(Reading::Literal),
            "physical" => Ok(Reading::Physical),
            "wear" => Ok(Reading::Wear),
            _ => Err(CaseError::UnknownReading { case: case.to_string(), reading: w.to_string() }),
        })
        .collect()
}

/// Parse a scene's `# about:`, `# clauses:`, `# readings:` and `# expect:` lines.
pub fn parse_case(name: &str, text: &str) -> Result<Case, CaseError> {
    let mut about = None;
    let mut clauses = None;
    let mut readings = None;
    let mut expect = None;
    for l in text.lines().take_while(|l| l.starts_with('#')) {
        let l = l.trim_start_matches('#').trim();
        if let Some(v) = l.strip_prefix("about:") {
            about = Some(v.trim().to_string());
        } else if let Some(v) = l.strip_prefix("clauses:") {
            clauses = Some(v.split_whitespace().map(str::to_string).collect::<Vec<_>>());
        } else if let Some(v) = l.strip_prefix("readings:") {
            readings = Some(parse_readings(name, v)?);
        } else if let Some(v) = l.strip_prefix("expect:") {
            let unknown = || CaseError::UnknownExpect { case: name.to_string(), expect: v.trim().to_string() };
            expect = Some(Expect::parse(v.trim()).ok_or_else(unknown)?);
        }
    }
    let missing = |key: &'static str| CaseError::Missing { case: name.to_string(), key };
    Ok(Case {
        name: name.to_string(),
        about: about.ok_or_else(|| missing("about"))?,
        clauses: clauses.filter(|c| !c.is_empty()).ok_or_else(|| missing("clauses"))?,
        readings: readings.filter(|r| !r.is_empty()).ok_or_else(|| missing("readings"))?,
        expect: expect.ok_or_else(|| missing("expect"))?,
        text: text.to_string(),
    })
}

/// Every embedded scene, in name order.
pub fn cases() -> Result<Vec<Case>, CaseError> {
    SCENES.iter().map(|(n, t)| parse_case(n, t)).collect()
}

/// The golden snapshot's name for a case in a reading.
pub fn golden_name(case: &Case, reading: Reading) -> String {
    if case.expect.per_reading() { format!("{}-{}", case.name, reading.as_str()) } else { case.name.clone() }
}

/// The body of an insta snapshot: what follows its `---` header.
pub fn snapshot_body(snap: &str) -> &str {
    let rest = snap.strip_prefix("---\n").unwrap_or(snap);
    match rest.find("\n---\n") {
        Some(i) => &rest[i + 5..],
        None => rest,
    }
}

/// The embedded golden body named `name`.
pub fn golden(name: &str) -> Option<&'static str> {
    GOLDEN.iter().find(|(n, _)| *n == name).map(|(_, t)| snapshot_body(t))
}

/// `[conformance.golden]` SHA-256 over the golden files in name order: name, NUL, bytes, NUL.
pub fn manifest_hash() -> String {
    let mut h = trace::Hasher::default();
    for (n, t) in GOLDEN {
        h.update(&format!("{n}.snap\0{t}\0"));
    }
    h.finish()
}
