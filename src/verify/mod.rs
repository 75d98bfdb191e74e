//! The oracle: comparing traces, teacher forcing, the conformance harness, the hull corpus and
//! the invariants the fuzz targets check.

pub mod compare;
pub mod conformance;
pub mod corpus;
pub mod invariants;
mod par;
pub mod random;
pub mod teacher;
