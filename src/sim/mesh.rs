//! The worn stick's mesh (`[output.mesh]`): the convex hull of the particles' world positions.

use crate::geom::{Exact, Float, Kernel};
use crate::geom::{Hull, HullError, convex_hull};
use crate::model::MeshKernel;
use crate::num::vec::Vec3;

/// The worn stick's mesh: the convex hull of the particles' current world positions, with the
/// scene's kernel.
#[derive(Debug, Clone)]
pub struct StickMesh {
    /// Particle world positions, m, in particle order.
    pub points: Vec<Vec3>,
    /// The hull over them.
    pub hull: Hull,
    /// Kernel name.
    pub kernel: &'static str,
}

/// `[output.mesh]` the convex hull of a stick's world positions with the scene's kernel.
pub(super) fn stick_mesh(points: Vec<Vec3>, kernel: MeshKernel) -> Result<StickMesh, HullError> {
    let (hull, kernel) = match kernel {
        MeshKernel::Exact => (convex_hull::<Exact>(&points)?, Exact::NAME),
        MeshKernel::Float => (convex_hull::<Float>(&points)?, Float::NAME),
    };
    Ok(StickMesh { points, hull, kernel })
}
