//! The oracle: comparing traces, teacher forcing, the conformance harness (the embedded scenes,
//! the [`Implementation`](conformance::Implementation) it checks, in-process or not), differential
//! fuzzing with generated scenes, the hull corpus and the invariants the fuzz targets check.

pub mod compare;
pub mod conformance;
pub mod corpus;
pub mod differential;
pub mod invariants;
mod par;
pub mod random;
pub mod teacher;
