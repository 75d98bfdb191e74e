//! Teacher forcing (`[compare.modes]`): each step of a scene computed from a reference trace's
//! state before it, so a difference in one step does not carry into the next.

use serde_json::Value;

use crate::model::StepRecord;
use crate::model::generate;
use crate::model::{Start, ValidScene};
use crate::sim::{RunError, Simulation};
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
/// far in order).
pub fn reference_starts(reference: &Decoded) -> Result<Vec<Start>, TeacherError> {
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
    let mut work: std::collections::BTreeMap<u32, f64> = ini.work.iter().copied().collect();
    let mut out = Vec::with_capacity(reference.records.len());
    for (i, r) in reference.records.iter().enumerate() {
        let record = i + 1;
        let step = r.get("step").and_then(Value::as_u64).ok_or_else(|| record_error(record, "no step".to_string()))?;
        if st.step.checked_add(1) != Some(step) {
            return Err(record_error(record, format!("step {step} does not follow step {}", st.step)));
        }
        st.work_ids = work.iter().filter(|(_, j)| **j != 0.0).map(|(id, _)| *id).collect();
        st.work_j = work.values().copied().filter(|j| *j != 0.0).collect();
        out.push(st.clone());
        st.step = step;
        for (id, j) in work_of(r, record)? {
            work.insert(id, j);
        }
        st.center_m = v3(r, "center", record)?;
        st.velocity_m_s = v3(r, "velocity", record)?;
        st.contacts = r.get("contacts").and_then(Value::as_u64).ok_or_else(|| record_error(record, "no contacts".to_string()))?;
        st.flagged = ids(r, "broken", record)?;
        st.receded.extend(ids(r, "receded", record)?);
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
    }
    Ok(out)
}

/// `[compare.modes]` teacher forcing: each step of `scene` computed from `reference`'s state
/// before it, so a difference in one step does not carry into the next.
pub fn teacher_forced(scene: &ValidScene, reference: &Decoded) -> Result<Vec<StepRecord>, TeacherError> {
    let field = generate(&scene.chalk, scene.run.reading, scene.run.seed);
    let mut out = Vec::new();
    for st in reference_starts(reference)? {
        // the step this state comes before (every error names it)
        let step = st.step + 1;
        let s = scene.with_start(st).map_err(|e| TeacherError::Scene { step, message: e.to_string() })?;
        let mut sim = Simulation::with_field(&s, field.clone()).map_err(|source| TeacherError::Start { step, source })?;
        // a start the scene accepts lies within the run, so its one step is always taken;
        // the arm keeps that an error value rather than a panic
        match sim.step() {
            Some(r) => out.push(r),
            None => return Err(TeacherError::PastEnd(step)),
        }
    }
    Ok(out)
}
