//! The model's limits: every bound a scene is checked against (`[scene.ranges]`,
//! `[scene.contradictions]`), each named once with its reason. Plain numbers: the scene uses
//! them, so they know nothing of the scene (the run-level checks that read a scene, the reach
//! guard and the timestep limit, are `super::stability`).

/// Largest number of particles a scene may ask for (memory bound: about 200 bytes a particle,
/// so 1 GB).
pub const MAX_PARTICLES: u64 = 5_000_000;
/// Largest number of steps a scene may ask for (a run of 1e8 steps of the default scene takes
/// hours; more is surely a mistake in `duration_s` or `timestep_s`).
pub const MAX_STEPS: u64 = 100_000_000;
/// Largest coordinate magnitude accepted for positions, m: keeps the contact slack
/// (`[contact.slack]`, 1e-6 r) above the rounding of a coordinate (2^-52 * 1e3 m = 2.2e-13 m
/// against a slack of 2e-10 m at the default r).
pub const MAX_COORD_M: f64 = 1.0e3;
/// Largest speed magnitude per component accepted, m/s (the same reason as [`MAX_COORD_M`]:
/// one step at 1 s must not leave the coordinate range).
pub const MAX_SPEED_M_S: f64 = 1.0e3;
/// Largest gravitational acceleration per component, m/s^2 (a hundred thousand g: stiff-case
/// studies go there, nothing physical does).
pub const MAX_GRAVITY_M_S2: f64 = 1.0e6;
/// Largest force component of an applied-force keyframe, N.
pub const MAX_FORCE_N: f64 = 1.0e9;
/// Largest keyframe time, s.
pub const MAX_KEYFRAME_TIME_S: f64 = 1.0e9;
/// Most applied-force keyframes.
pub const MAX_KEYFRAMES: usize = 100_000;
/// Most ids in a `[start]` id list (`start.flagged`, `start.receded`): twenty recessions of
/// every particle of the largest field.
pub const MAX_IDS: usize = 100_000_000;

/// `[scene.ranges]` whether a `[start]` list of `len` items (ids, or works) is within
/// [`MAX_IDS`] (inclusive).
pub fn ids_fit(len: usize) -> bool {
    len <= MAX_IDS
}
/// Most strokes a hand may draw (`[hand.strokes]`).
pub const MAX_STROKES: usize = 100_000;
/// Most stroke points in all (a page of text in a single-stroke font is a few tens of
/// thousands).
pub const MAX_STROKE_POINTS: usize = 1_000_000;
/// Largest magnitude of a direction's component (`chalk.axis`, `board.normal`) before it is
/// normalised: its squared norm stays far from overflow.
pub const MAX_DIRECTION_COMPONENT: f64 = 1.0e6;
/// Smallest norm a direction may have: below it the squared components underflow and the
/// normalised vector loses its digits.
pub const MIN_DIRECTION_NORM: f64 = 1.0e-150;
