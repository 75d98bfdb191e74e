//! Numbers with a stated evaluation order: vector arithmetic and the named seeded generator.
//! Knows nothing of the model or the geometry above it.

pub(crate) mod hash;
pub(crate) mod order;
pub mod rng;
pub mod vec;
