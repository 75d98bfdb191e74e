//! Teacher forcing (`[compare.modes]`): each step of a scene computed from a reference trace's
//! state before it, so a difference in one step does not carry into the next.

use serde_json::Value;

use crate::model::StepRecord;
use crate::model::{Start, ValidScene};
use crate::sim::{Batch, RunError};
use crate::trace::Decoded;

/// Why a reference trace cannot teach a scene.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TeacherError {
    /// A record of the reference is malformed (1-based record number).
    #[error("record {record}: {message}")]
    Record {
        /// Record number, 1-based (the line after the header).
        record: usize,
        /// What is wrong.
        message: String,
    },
    /// The state before a step does not fit the scene.
    #[error("before step {step}: {source}")]
    Start {
        /// The step that could not start.
        step: u64,
        /// Why.
        source: RunError,
    },
    /// The state before a step is not one the scene can run from (`[scene.start]`).
    #[error("before step {step}: {message}")]
    Scene {
        /// The step that could not start.
        step: u64,
        /// Why.
        message: String,
    },
    /// The reference has more steps than the scene's run.
    #[error("step {0} is past the end of the scene's run")]
    PastEnd(u64),
}

fn record_error(record: usize, message: String) -> TeacherError {
    TeacherError::Record { record, message }
}

fn v3(r: &Value, k: &str, record: usize) -> Result<[f64; 3], TeacherError> {
    let a = r.get(k).and_then(Value::as_array).filter(|a| a.len() == 3);
    let a = a.ok_or_else(|| record_error(record, format!("{k} is not an array of 3 numbers")))?;
    let mut out = [0.0; 3];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x.as_f64().ok_or_else(|| record_error(record, format!("{k} holds a non-number")))?;
    }
    Ok(out)
}

fn ids(r: &Value, k: &str, record: usize) -> Result<Vec<u32>, TeacherError> {
    let a = r.get(k).and_then(Value::as_array).ok_or_else(|| record_error(record, format!("{k} is not an array of ids")))?;
    a.iter()
        .map(|x| x.as_u64().and_then(|i| u32::try_from(i).ok()).ok_or_else(|| record_error(record, format!("{k} holds a non-id"))))
        .collect()
}

/// `[wear.bond]` a wear-reading record's `work`: `[id, J]` pairs (absent in other readings).
fn work_of(r: &Value, record: usize) -> Result<Vec<(u32, f64)>, TeacherError> {
    let Some(list) = r.get("work") else { return Ok(Vec::new()) };
    let bad = || record_error(record, "work is not a list of [id, J] pairs".to_string());
    let list = list.as_array().ok_or_else(bad)?;
    list.iter()
        .map(|p| {
            let p = p.as_array().filter(|p| p.len() == 2).ok_or_else(bad)?;
            let id = p[0].as_u64().and_then(|i| u32::try_from(i).ok()).ok_or_else(bad)?;
            Ok((id, p[1].as_f64().ok_or_else(bad)?))
        })
        .collect()
}

/// `[compare.modes]` the state before each of `reference`'s records, as `[start]` tables of
/// one step: record k's start is the header's initial state advanced by records before k
/// (centre, velocity and contacts of record k-1, its broken ids as the flags, every recession so
/// far in order). All of them at once: a long run's starts take memory as the square of its
/// steps; [`ReferenceStarts`] gives them one at a time.
pub fn reference_starts(reference: &Decoded) -> Result<Vec<Start>, TeacherError> {
    ReferenceStarts::new(reference, false).collect()
}

/// `[compare.modes]` `[conformance.batch]` the states before each of a reference's records, one
/// at a time, as [`reference_starts`] lists them: each whole, or (`changes`) the first whole
/// and each later one as its changes since the one before (`start.receded_new`: the previous
/// record's `receded`; `start.work_new_ids` / `start.work_new_j`: the previous record's `work`
/// in id order, a value of 0 kept), so that the whole sequence takes memory and text linear in
/// the reference. [`ReferenceStarts::whole`] gives the last start's whole state (a batch's first
/// start).
#[derive(Debug)]
pub struct ReferenceStarts<'a> {
    reference: &'a Decoded,
    changes: bool,
    /// The whole state before the next record.
    st: Start,
    /// Every particle's last recorded work (zeros kept).
    work: std::collections::BTreeMap<u32, f64>,
    /// The changes the next start carries: the last record's recessions and work.
    new_receded: Vec<u32>,
    new_work: std::collections::BTreeMap<u32, f64>,
    /// The next record (0-based); past the end after an error.
    next: usize,
}

impl<'a> ReferenceStarts<'a> {
    /// The starts of `reference`, whole or (`changes`) as changes after the first.
    pub fn new(reference: &'a Decoded, changes: bool) -> ReferenceStarts<'a> {
        let ini = &reference.header.initial;
        let mut st = Start {
            step: ini.step,
            center_m: ini.center,
            velocity_m_s: ini.velocity,
            contacts: ini.contacts as u64,
            flagged: ini.flagged.clone(),
            receded: ini.receded.clone(),
            steps: Some(1),
            work_ids: Vec::new(),
            work_j: Vec::new(),
            receded_new: None,
            work_new_ids: Vec::new(),
            work_new_j: Vec::new(),
            e1: None,
            e2: None,
            axis: None,
            omega_rad_s: None,
            tip_offset_m: None,
        };
        // [hand.turn] a turning stick's state, from the header, then each record
        if let Some([a, b, c]) = ini.frame {
            (st.e1, st.e2, st.axis) = (Some(a), Some(b), Some(c));
        }
        (st.omega_rad_s, st.tip_offset_m) = (ini.omega, ini.tip_offset);
        let work = ini.work.iter().copied().collect();
        ReferenceStarts { reference, changes, st, work, new_receded: Vec::new(), new_work: Default::default(), next: 0 }
    }

    /// The whole state of the start [`Iterator::next`] gave last (the first start's before it).
    pub fn whole(&self) -> Start {
        Start { work_ids: self.work_ids(), work_j: self.work_j(), ..self.st.clone() }
    }

    fn work_ids(&self) -> Vec<u32> {
        self.work.iter().filter(|(_, j)| **j != 0.0).map(|(id, _)| *id).collect()
    }

    fn work_j(&self) -> Vec<f64> {
        self.work.values().copied().filter(|j| *j != 0.0).collect()
    }

    /// Advance the whole state past record `i` (0-based), keeping its changes. Its step was
    /// checked to follow when its start was made ([`Iterator::next`]).
    fn advance(&mut self, i: usize) -> Result<(), TeacherError> {
        let r = &self.reference.records[i];
        let record = i + 1;
        let st = &mut self.st;
        st.step += 1;
        self.new_work.clear();
        for (id, j) in work_of(r, record)? {
            self.work.insert(id, j);
            self.new_work.insert(id, j);
        }
        st.center_m = v3(r, "center", record)?;
        st.velocity_m_s = v3(r, "velocity", record)?;
        st.contacts = r.get("contacts").and_then(Value::as_u64).ok_or_else(|| record_error(record, "no contacts".to_string()))?;
        st.flagged = ids(r, "broken", record)?;
        self.new_receded = ids(r, "receded", record)?;
        st.receded.extend_from_slice(&self.new_receded);
        let turning = |key: &str| r.get(key).map(|_| v3(r, key, record)).transpose();
        if let (Some(a), Some(b), Some(c)) = (turning("e1")?, turning("e2")?, turning("axis")?) {
            (st.e1, st.e2, st.axis) = (Some(a), Some(b), Some(c));
        }
        if let Some(w) = turning("omega")? {
            st.omega_rad_s = Some(w);
        }
        if let Some(t) = turning("tip_offset")? {
            st.tip_offset_m = Some(t);
        }
        Ok(())
    }
}

impl Iterator for ReferenceStarts<'_> {
    type Item = Result<Start, TeacherError>;

    /// The state before the next record, whole or as its changes; after an error, nothing.
    fn next(&mut self) -> Option<Result<Start, TeacherError>> {
        let i = self.next;
        if i >= self.reference.records.len() {
            return None;
        }
        if i > 0
            && let Err(e) = self.advance(i - 1)
        {
            self.next = usize::MAX;
            return Some(Err(e));
        }
        // the record's own step must follow, or it has no start
        let r = &self.reference.records[i];
        let step = r.get("step").and_then(Value::as_u64);
        if step.is_none_or(|s| self.st.step.checked_add(1) != Some(s)) {
            self.next = usize::MAX;
            return Some(Err(match step {
                None => record_error(i + 1, "no step".to_string()),
                Some(s) => record_error(i + 1, format!("step {s} does not follow step {}", self.st.step)),
            }));
        }
        self.next = i + 1;
        if !self.changes || i == 0 {
            return Some(Ok(self.whole()));
        }
        // field by field: the whole `receded` so far is not copied for a start that leaves it out
        let st = &self.st;
        Some(Ok(Start {
            step: st.step,
            center_m: st.center_m,
            velocity_m_s: st.velocity_m_s,
            contacts: st.contacts,
            flagged: st.flagged.clone(),
            receded: Vec::new(),
            steps: st.steps,
            work_ids: Vec::new(),
            work_j: Vec::new(),
            receded_new: Some(self.new_receded.clone()),
            work_new_ids: self.new_work.keys().copied().collect(),
            work_new_j: self.new_work.values().copied().collect(),
            e1: st.e1,
            e2: st.e2,
            axis: st.axis,
            omega_rad_s: st.omega_rad_s,
            tip_offset_m: st.tip_offset_m,
        }))
    }
}

/// `[compare.modes]` teacher forcing: each step of `scene` computed from `reference`'s state
/// before it, so a difference in one step does not carry into the next. The states are set up
/// as a batch's ([`Batch`]): each from the replay of the one before, so the cost is linear in
/// the reference.
pub fn teacher_forced(scene: &ValidScene, reference: &Decoded) -> Result<Vec<StepRecord>, TeacherError> {
    let mut batch = Batch::new();
    let mut out = Vec::new();
    for st in ReferenceStarts::new(reference, true) {
        let st = st?;
        // the step this state comes before (every error names it)
        let step = st.step + 1;
        let s = scene.with_batch_start(st).map_err(|e| TeacherError::Scene { step, message: e.to_string() })?;
        // [plan.records-only] a forced step keeps its record only
        let mut sim = batch.next(&s).map_err(|source| TeacherError::Start { step, source })?.records_only();
        // a start the scene accepts lies within the run, so its one step is always taken;
        // the arm keeps that an error value rather than a panic
        match sim.step() {
            Some(r) => out.push(r),
            None => return Err(TeacherError::PastEnd(step)),
        }
    }
    Ok(out)
}
