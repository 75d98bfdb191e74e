//! Geometry (paper section 4): orientation kernels, the incremental convex hull, one exact mesh
//! checker, and the point and mesh formats as strings. Knows nothing about particles, scenes or
//! the simulation.
//!
//! The API is what this module re-exports; its files are private. Build a hull with a kernel,
//! check any mesh with [`validate`]:
//!
//! ```
//! use chalk::geom::{Exact, convex_hull, validate};
//! use chalk::Vec3;
//! let cube: Vec<Vec3> = (0..8).map(|i: u32| Vec3::new(f64::from(i & 1), f64::from(i >> 1 & 1), f64::from(i >> 2 & 1))).collect();
//! let hull = convex_hull::<Exact>(&cube).unwrap();
//! assert_eq!(hull.faces.len(), 12);
//! assert!(validate(&cube, &hull.faces).is_empty());
//! ```

mod fixed;
mod format;
mod hull;
mod predicates;
mod validate;

pub use fixed::MAX_SPAN_BITS;
pub use format::{FormatError, Mesh, ObjVertices, PointParser, parse_mesh, parse_points, write_obj};
pub use hull::{
    DEBUG_CHECK_MAX_POINTS, DIAMETER_SAFETY, Hull, HullError, HullOptions, MAX_COORD, MAX_POINTS, MIN_COORD, PREFILTER_MARGIN,
    PREFILTER_MIN_POINTS, Repair, Repairs, SLIVER_MIN_SINE, check_input, convex_hull, convex_hull_with,
};
pub use predicates::{Exact, FILTER, Float, Kernel, Orientation, Plane, collinear, orient3d_float};
pub use validate::{BRUTE_FORCE_PAIRS, INNER_BALL_ERR, INNER_BALL_SHRINK, Violation, validate, validate_mesh};
