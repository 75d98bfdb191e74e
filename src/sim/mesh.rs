//! The worn stick's mesh (`[output.mesh]`): the convex hull of the particles' world positions.

use crate::geom::hull::{Hull, HullError, convex_hull};
use crate::geom::predicates::{Exact, Float, Kernel};
use crate::model::scene::MeshKernel;
use crate::num::vec::Vec3;

use super::Simulation;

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

impl Simulation {
    /// `[output.mesh]` the convex hull of the stick as it is now.
    pub fn mesh(&self) -> Result<StickMesh, HullError> {
        let points: Vec<Vec3> = self.stick().world_positions();
        let (hull, kernel) = match self.scene().output.mesh_kernel {
            MeshKernel::Exact => (convex_hull::<Exact>(&points)?, Exact::NAME),
            MeshKernel::Float => (convex_hull::<Float>(&points)?, Float::NAME),
        };
        Ok(StickMesh { points, hull, kernel })
    }
}
