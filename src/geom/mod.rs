//! Geometry: orientation kernels, the incremental convex hull of paper section 4, and one exact
//! mesh checker. Knows nothing about particles, scenes or the simulation.

pub mod fixed;
pub mod format;
pub mod hull;
pub mod predicates;
pub mod validate;
