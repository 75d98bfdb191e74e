//! The paper's model: the scene that goes in, the particles of section 2, the stick and the
//! four phases of section 3.1, the board's marks and chalk, the hand and the wear model of
//! `spec/wear.md`. Opens no files and knows nothing of the oracle (`verify`) or the studies.
//!
//! The API is what this module re-exports; its files are private. One step of the paper's
//! algorithm, phase by phase:
//!
//! ```
//! use chalk::model::{Stick, generate};
//! let scene = chalk::Scene::paper();
//! let field = generate(&scene.chalk, scene.run.reading, scene.run.seed);
//! let mut stick = Stick::new(&scene, &field);
//! let forces = stick.phase1_forces();
//! let (receded, _marks) = stick.phase2_recede();
//! let evaluation = stick.phase3_evaluate(&forces);
//! let integration = stick.phase4_integrate(&forces, &evaluation);
//! assert!(receded.is_empty() && integration.f_net.x.is_finite());
//! ```

mod board;
mod fracture;
mod hand;
mod limits;
mod particles;
mod scene;
mod stability;
mod step;
mod stick;
mod texture;
mod turn;
mod wear;

pub use board::{
    BoardFrame, COVERED_OPACITY, DEPOSIT_CELL_M, Deposits, EMPTY_RASTER_SIDE, MAX_RASTER_SIDE, MAX_STRIP_M, MIN_COVER, Mark, Marks,
    OPAQUE_THICKNESS_M, RASTER_MARGIN_PX, Raster,
};
pub use fracture::{
    CONDITION_ITERATIONS, FRACTURE_CONDITION_LIMIT, FRACTURE_RESIDUAL_LIMIT, FractureError, Loaded, Material, Neck, Network, Piece,
    STATION_DOFS, Shape, Solution, StationLoad, station_loads,
};
pub use hand::{HandInput, HandMode, HandPlan, Segment, Target};
pub use limits::{
    MAX_COORD_M, MAX_DIRECTION_COMPONENT, MAX_FORCE_N, MAX_GRAVITY_M_S2, MAX_IDS, MAX_KEYFRAME_TIME_S, MAX_KEYFRAMES, MAX_PARTICLES,
    MAX_SPEED_M_S, MAX_STEPS, MAX_STROKE_POINTS, MAX_STROKES, MIN_DIRECTION_NORM, ids_fit,
};
pub use particles::{MAX_REJECTION_TRIES, ParticleField, ParticleKind, generate, hull_surface, inset, past_the_back, z_back};
pub use scene::{
    Absent, Board, Chalk, DEFAULT_GRIP_HZ, DEFAULT_LAYER_STIFFNESS_PA_M, DEFAULT_ROUGHNESS_LENGTH_M, DEFAULT_ROUGHNESS_M,
    DEFAULT_TORSION_N_M_RAD, DEFAULT_WEAR_ENERGY_J_M3, Direction, DirectionError, FieldInfo, FloatRange, Fracture, Hand, IntRange, Kind,
    MaxAbs, MeshKernel, Motion, Output, Reading, Representation, Run, SECTIONS, Scene, SceneError, SceneErrors, Start, ValidScene, fields,
    tip_rings_upper_bound,
};
pub use stability::{
    GRIP_STABILITY_LIMIT, LITERAL_REACH_FACTOR, MAX_REACH_M, ReachError, drive_acceleration, drive_bound_n, grip_limit_s,
    grip_stability_limit, reach_m, reachable, stability_warning, start_speed, travel_limit_s,
};
pub use step::{Evaluation, Forces, Integration, StepExtra, StepRecord, applied_force};
pub use stick::{CONTACT_SLACK_PER_PARTICLE_RADIUS, PATCH_DEPTH_PER_DIAMETER, StartError, Stick, TRAIL_S, chalk_mass, texture_of};
pub use texture::{LEVEL_BRACKET, LEVEL_STEPS, TEXTURE_SEED_MIX, Texture, overlap, upper_tail};
pub use wear::{Deposit, WearModel};
