//! Which stages a scene needs (`[plan.stages]`): a stage runs only if a requested output or a
//! later stage needs it. `chalk run --explain` prints this plan.

use serde::Serialize;

use crate::model::{MeshKernel, Representation, Scene};

/// The stages a run can have, in the order they run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StageId {
    /// Generate the particle field (paper section 2).
    ParticlesGenerate,
    /// Select the particles that take part in contact (`[particles.surface]`).
    ParticlesSurface,
    /// The steps of section 3.1.
    Step,
    /// The contact broad phase (`[step.evaluate]`).
    StepContactBroadphase,
    /// Load, solve and break the stick's elastic network (`[fracture.run]`).
    StepFracture,
    /// Accumulate the marks on the board (`[board.mark]`).
    BoardMarks,
    /// Lay the chalk on the board and track the swept area (`[wear.deposit]`, `[board.coverage]`).
    BoardDeposits,
    /// Rasterise the board (`[board.raster]`).
    BoardRaster,
    /// The worn stick's hull (`[output.mesh]`).
    Mesh,
    /// Encode the trace (`[trace.format]`).
    TraceEncode,
}

impl StageId {
    /// The stage's stable name, as `chalk run --explain` prints it.
    pub fn as_str(self) -> &'static str {
        match self {
            StageId::ParticlesGenerate => "particles.generate",
            StageId::ParticlesSurface => "particles.surface",
            StageId::Step => "step",
            StageId::StepContactBroadphase => "step.contact.broadphase",
            StageId::StepFracture => "step.fracture",
            StageId::BoardMarks => "board.marks",
            StageId::BoardDeposits => "board.deposits",
            StageId::BoardRaster => "board.raster",
            StageId::Mesh => "mesh",
            StageId::TraceEncode => "trace.encode",
        }
    }
}

/// One stage of a run and whether it is kept.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Stage {
    /// Which stage.
    #[serde(skip)]
    pub id: StageId,
    /// Stable name (`id.as_str()`).
    pub name: &'static str,
    /// Whether it runs.
    pub kept: bool,
    /// Why it is kept or left out.
    pub why: String,
}

/// The plan of a run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Plan {
    /// Stages in the order they run.
    pub stages: Vec<Stage>,
}

impl Plan {
    /// Whether the stage is kept.
    pub fn keeps(&self, id: StageId) -> bool {
        self.stages.iter().any(|s| s.id == id && s.kept)
    }
}

/// Plan a run of `scene`.
pub fn plan(scene: &Scene) -> Plan {
    let o = &scene.output;
    let steps = scene.steps();
    let uniform_physical = scene.chalk.representation == Representation::Uniform && scene.run.reading.physical();
    let deposits = scene.lays_chalk();
    let fracture = steps > 0 && scene.fracture.is_some() && scene.run.reading == crate::model::Reading::Wear;
    let stage = |id: StageId, kept, why: &str| Stage { id, name: id.as_str(), kept, why: why.to_string() };
    let stages = vec![
        stage(StageId::ParticlesGenerate, true, "every later stage needs the particles"),
        stage(
            StageId::ParticlesSurface,
            uniform_physical,
            if uniform_physical {
                "the uniform field in the physical reading fills the volume; only surface particles take part in contact"
            } else {
                "every particle of this representation is a surface particle"
            },
        ),
        stage(
            StageId::Step,
            steps > 0,
            if steps > 0 { "the scene asks for at least one step" } else { "run.duration_s / run.timestep_s rounds to zero steps" },
        ),
        stage(
            StageId::StepContactBroadphase,
            steps > 0,
            "particles are kept sorted by height above the board; each pass tests only the prefix that can touch it, never the rest",
        ),
        stage(
            StageId::StepFracture,
            fracture,
            if fracture {
                "[fracture] in the wear reading: the stick is an elastic network, loaded by each step's contact, that snaps ([fracture.run])"
            } else {
                "no [fracture] table: the stick cannot break (a rigid body, as the paper's)"
            },
        ),
        stage(StageId::BoardMarks, true, "the trace and summary report marks"),
        stage(
            StageId::BoardDeposits,
            deposits,
            if deposits {
                "the wear reading or a hand writes: chalk laid along the slip and the swept area ([wear.deposit], [board.coverage])"
            } else {
                "the paper's readings without a hand make marks only, or output.board_png = false: no deposit map (no coverage)"
            },
        ),
        stage(
            StageId::BoardRaster,
            o.board_png,
            if o.board_png { "output.board_png = true" } else { "output.board_png = false: no image, so no raster" },
        ),
        stage(
            StageId::Mesh,
            o.mesh,
            if o.mesh {
                if o.mesh_kernel == MeshKernel::Exact {
                    "output.mesh = true: convex hull, exact kernel"
                } else {
                    "output.mesh = true: convex hull, the paper's float kernel"
                }
            } else {
                "output.mesh = false: no hull, no mesh"
            },
        ),
        stage(StageId::TraceEncode, o.trace, if o.trace { "output.trace = true" } else { "output.trace = false: records are not encoded" }),
    ];
    Plan { stages }
}
