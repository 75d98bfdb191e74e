//! The scene: what goes in (`[scene.format]`). Every key is declared once, in the tables below
//! (`section!` entries): the struct field, its default, range and unit, and from that one entry
//! the parser (with line and column errors), the range check of a scene built in code, the
//! canonical TOML (`emit`), the JSON Schema (`schema`) and `spec/scene-keys.md`.
//!
//! A [`Scene`] is plain data; a [`ValidScene`] is one that passed every check, and is the only
//! kind a simulation runs. This module parses strings; it opens no files.

mod emit;
mod fields;
pub(crate) mod parse;
mod schema;
mod toml10;

use serde::Serialize;
use sha2::{Digest, Sha256};

pub use fields::{Absent, Direction, DirectionError, FieldInfo, FloatRange, IntRange, Kind, MaxAbs, SceneError, SceneErrors};

use fields::{choice, section};

use crate::model::limits::{MAX_COORD_M, MAX_GRAVITY_M_S2, MAX_PARTICLES, MAX_SPEED_M_S, MAX_STEPS};
use crate::num::vec::{Vec3, dot, norm};

choice! {
    /// Which initial representation of paper section 2 to build (`[particles.tip-rings]`,
    /// `[particles.uniform]`).
    pub enum Representation {
        /// Paper Figure 4: a dense disc of particles at the tip plus evenly spaced rings.
        TipRings = "tip-rings",
        /// Paper Figures 2 and 3: `particles` random particles in the cylinder.
        Uniform = "uniform",
    }
}

choice! {
    /// Which reading of the paper to run (`[reading]`): see `spec/errata.md`.
    pub enum Reading {
        /// Follow the paper's words wherever they can run.
        Literal = "literal",
        /// Fix what the literal reading gets physically wrong.
        Physical = "physical",
        /// The physical reading with the wear model beside the paper (`[wear.reading]`): bonds
        /// break by frictional work, friction stays Coulomb, worn chalk is laid on the board.
        Wear = "wear",
    }
}

impl Reading {
    /// Whether this reading takes the physical reading's side of every erratum (the physical and
    /// wear readings; the wear reading differs only in `[wear.*]`).
    pub fn physical(self) -> bool {
        matches!(self, Reading::Physical | Reading::Wear)
    }
}

choice! {
    /// The orientation kernel of the worn stick's hull (`[hull.kernel]`, `[output.mesh]`).
    pub enum MeshKernel {
        /// Exact predicates.
        Exact = "exact",
        /// The paper's plain float test.
        Float = "float",
    }
}

fn dir(v: [f64; 3]) -> Direction {
    Direction::new(v).expect("a default direction is a direction")
}

/// The hash form of `output.mesh_kernel` (`[trace.scene_hash]`): `"mesh_exact": true` for the
/// exact kernel, as spec version 1 hashes it.
fn mesh_exact<S: serde::Serializer>(k: &MeshKernel, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_bool(*k == MeshKernel::Exact)
}

section! {
    /// The chalk stick.
    pub struct Chalk in "chalk" {
        /// stick radius R
        pub radius_m: f64 = default { 0.005 }, range FloatRange::open(0.0, 1.0), unit "m";
        /// stick length L
        pub length_m: f64 = default { 0.08 }, range FloatRange::open(0.0, 10.0), unit "m";
        /// density (paper section 5)
        pub density_kg_m3: f64 = default { 1425.0 }, range FloatRange::open(0.0, 1.0e6), unit "kg/m^3";
        /// particle radius r; must be less than radius_m and length_m / 2
        pub particle_radius_m: f64 = default { 0.0002 }, range FloatRange::open(0.0, 1.0), unit "m";
        /// bond force f_bond (paper section 5)
        pub bond_force_n: f64 = default { 0.15 }, range FloatRange::closed(0.0, 1.0e12), unit "N";
        /// tip-rings (paper Figure 4) or uniform (Figures 2 and 3)
        pub representation: Representation = default { Representation::TipRings }, range (), unit "";
        /// cylinder resolution: points per ring
        pub sides: u32 = default { 32 }, range IntRange::new(3, 100_000), unit "";
        /// surface resolution: grid spacing of the tip disc
        pub tip_spacing_m: f64 = default { 0.0004 }, range FloatRange::open(0.0, 1.0), unit "m";
        /// spacing of the rings along the axis; defaults to tip_spacing_m
        pub ring_spacing_m: f64 = derived { tip_spacing_m }, range FloatRange::open(0.0, 10.0), unit "m";
        /// number of particles, uniform representation only
        pub particles: u32 = default { 10_000 }, range IntRange::new(4, MAX_PARTICLES as i64), unit "";
        /// where the stick's centre starts
        pub center_m: [f64; 3] = default { [0.0, 0.0, 0.0401] }, range MaxAbs(MAX_COORD_M), unit "m";
        /// orientation d, from the held end to the writing tip; normalised
        pub axis: Direction = default { dir([0.0, 0.0, -1.0]) }, range (), unit "";
        /// initial velocity
        pub velocity_m_s: [f64; 3] = default { [0.0, 0.0, 0.0] }, range MaxAbs(MAX_SPEED_M_S), unit "m/s";
        /// specific wear energy w of the wear reading: frictional work per volume worn off ([wear.bond])
        #[serde(skip_serializing_if = "is_default_wear_energy")]
        pub wear_energy_j_m3: f64 = default { DEFAULT_WEAR_ENERGY_J_M3 }, range FloatRange::closed(MIN_WEAR_ENERGY_J_M3, 1.0e15), unit "J/m^3";
        /// the wear reading's stiffness of the chalk's worn face pressed into the board's texture ([board.contact])
        #[serde(skip_serializing_if = "is_default_layer_stiffness")]
        pub layer_stiffness_pa_m: f64 = default { DEFAULT_LAYER_STIFFNESS_PA_M }, range FloatRange::open(1.0e3, 1.0e18), unit "Pa/m";
    }
}

/// `[wear.bond]` the default specific wear energy, J/m^3: a classroom stick (9 mm by 80 mm,
/// 5.1e-6 m^3) writes about a kilometre of line at a 1 N press (a line ~3 mm wide holding ~1 um of
/// solid chalk is 3e-9 m^3 per metre, 1.7 km for the whole stick, of which about 2 cm stays in
/// the hand): w = mu_k N L / V = 0.634 * 1 N * 1000 m / 5.1e-6 m^3 = 1.2e8. It is ten times the
/// energy density of crushing chalk (compressive strength ~10 MPa): most friction work is heat.
pub const DEFAULT_WEAR_ENERGY_J_M3: f64 = 1.2e8;

/// `[wear.bond]` the least specific wear energy a scene may give, J/m^3: a joule of friction
/// wearing off a millilitre of chalk, four orders of magnitude below any chalk (the default is
/// 1.2e8). Below it the worn volume is not a measurement: at 5e-324 it overflowed to infinity and
/// at 1e-300 it read 3.2e298 m^3, both reported as a finite run.
pub const MIN_WEAR_ENERGY_J_M3: f64 = 1.0e3;

/// `[board.texture]` the default RMS height of the board's surface, m: an estimate, a painted or
/// enamelled chalkboard's roughness Ra of about a micrometre (RMS about 1.25 Ra for a Gaussian
/// surface); slate is rougher.
pub const DEFAULT_ROUGHNESS_M: f64 = 1.0e-6;

/// `[board.texture]` the default correlation length of the board's texture, m: an estimate, the
/// size of the specks a chalk line shows on a dark board (a few tenths of a millimetre).
pub const DEFAULT_ROUGHNESS_LENGTH_M: f64 = 2.0e-4;

/// `[board.contact]` the default stiffness of the chalk's worn face pressed into the texture,
/// Pa/m: an estimate, the powdery layer a stick wears to (modulus about 10 MPa) over about 0.1 mm,
/// 1e11 Pa/m, so the face reaches the board's mean height under `k s` = 100 kPa (1 N on a
/// 10 mm^2 facet).
pub const DEFAULT_LAYER_STIFFNESS_PA_M: f64 = 1.0e11;

fn is_default_roughness(v: &f64) -> bool {
    *v == DEFAULT_ROUGHNESS_M
}

fn is_default_roughness_length(v: &f64) -> bool {
    *v == DEFAULT_ROUGHNESS_LENGTH_M
}

fn is_default_layer_stiffness(v: &f64) -> bool {
    *v == DEFAULT_LAYER_STIFFNESS_PA_M
}

/// `[trace.scene_hash]` keys added after spec version 1 are hashed only when they are not at
/// their default, so every scene of version 1 keeps its hash.
fn is_false(b: &bool) -> bool {
    !*b
}

/// `[trace.scene_hash]` keys added after spec version 1 are hashed only when they are not at
/// their default, so every scene of version 1 keeps its hash.
fn is_default_wear_energy(w: &f64) -> bool {
    *w == DEFAULT_WEAR_ENERGY_J_M3
}

section! {
    /// The board plane.
    pub struct Board in "board" {
        /// a point on the board plane
        pub point_m: [f64; 3] = default { [0.0, 0.0, 0.0] }, range MaxAbs(MAX_COORD_M), unit "m";
        /// normal pointing out of the board toward the chalk; normalised
        pub normal: Direction = default { dir([0.0, 0.0, 1.0]) }, range (), unit "";
        /// coefficient of static friction
        pub mu_static: f64 = default { 0.7 }, range FloatRange::closed(0.0, 100.0), unit "";
        /// coefficient of kinetic friction (paper section 5)
        pub mu_kinetic: f64 = default { 0.634 }, range FloatRange::closed(0.0, 100.0), unit "";
        /// the wear reading's board texture ([board.texture]): RMS height of the surface (a painted or enamelled chalkboard, about a micrometre)
        #[serde(skip_serializing_if = "is_default_roughness")]
        pub roughness_m: f64 = default { DEFAULT_ROUGHNESS_M }, range FloatRange::open(0.0, 1.0e-3), unit "m";
        /// the texture's correlation length ([board.texture]): the grain of the chalk a line shows
        #[serde(skip_serializing_if = "is_default_roughness_length")]
        pub roughness_length_m: f64 = default { DEFAULT_ROUGHNESS_LENGTH_M }, range FloatRange::open(1.0e-6, 0.1), unit "m";
    }
}

section! {
    /// Gravity and the hand.
    pub struct Motion in "motion" {
        /// gravitational acceleration
        pub gravity_m_s2: [f64; 3] = default { [0.0, 0.0, -9.81] }, range MaxAbs(MAX_GRAVITY_M_S2), unit "m/s^2";
        /// the hand: keyframes [t_s, fx_n, fy_n, fz_n], piecewise linear, held after the last and before the first
        pub applied_force: Vec<[f64; 4]> = default { vec![[0.0, 0.5, 0.0, -1.0], [1.0, 0.5, 0.0, -1.0]] }, range (), unit "s, N";
    }
}

section! {
    /// `[hand.strokes]` the hand: it moves the tip along strokes on the board at a speed, pressing,
    /// lifts it between strokes, and holds the stick through a spring and damper
    /// (`[hand.coupling]`). A scene with a hand has no `motion.applied_force`.
    pub struct Hand in "hand" {
        /// strokes in board coordinates [u, v] ([board.frame]): polylines the tip follows, in order
        pub strokes: Vec<Vec<[f64; 2]>> = required, range MaxAbs(MAX_COORD_M), unit "m";
        /// speed of the hand along a stroke, and between strokes
        pub speed_m_s: f64 = default { 0.2 }, range FloatRange::open(0.0, 10.0), unit "m/s";
        /// force the hand presses the stick onto the board with, along -n
        pub press_n: f64 = default { 1.0 }, range FloatRange::closed(0.0, 1.0e3), unit "N";
        /// natural frequency of the grip: k = m (2 pi f)^2 ([hand.coupling])
        pub frequency_hz: f64 = default { DEFAULT_GRIP_HZ }, range FloatRange::open(0.0, 1.0e4), unit "Hz";
        /// damping ratio of the grip: c = 2 zeta m (2 pi f); 1 is critical
        pub damping_ratio: f64 = default { 1.0 }, range FloatRange::closed(0.0, 100.0), unit "";
        /// how far the hand lifts the tip off the board between strokes ([hand.lift])
        pub lift_m: f64 = default { 0.002 }, range FloatRange::open(0.0, 1.0), unit "m";
        /// the wear reading's grip in rotation ([hand.turn]): torque per radian of turn from the held orientation
        #[serde(skip_serializing_if = "is_default_torsion")]
        pub torsion_n_m_rad: f64 = default { DEFAULT_TORSION_N_M_RAD }, range FloatRange::open(0.0, 1.0e6), unit "N m/rad";
        /// damping ratio of the grip in rotation: c = 2 zeta sqrt(k I) with I the stick's transverse moment ([hand.turn])
        #[serde(skip_serializing_if = "is_default_torsion_damping")]
        pub torsion_damping_ratio: f64 = default { 1.0 }, range FloatRange::closed(0.0, 100.0), unit "";
    }
}

section! {
    /// `[fracture.keys]` the stick as an elastic body that snaps (`spec/fracture.md`): the wear
    /// reading only, and only when the scene has a `[fracture]` table.
    pub struct Fracture in "fracture" {
        /// Young's modulus E of the chalk ([fracture.bond]; an estimate, set gypsum plaster's few GPa)
        pub young_modulus_pa: f64 = default { 3.0e9 }, range FloatRange::open(0.0, 1.0e13), unit "Pa";
        /// tensile (flexural) strength sigma_t: a bond whose stress exceeds it breaks ([fracture.break]; an estimate)
        pub strength_pa: f64 = default { 2.0e6 }, range FloatRange::open(0.0, 1.0e12), unit "Pa";
        /// Poisson's ratio nu: G = E / (2 (1 + nu)) ([fracture.bond])
        pub poisson_ratio: f64 = default { 0.25 }, range FloatRange::closed(0.0, 0.499), unit "";
        /// length of the stick the hand holds, from its held end; held stations are clamped ([fracture.grip])
        pub held_length_m: f64 = default { 0.03 }, range FloatRange::open(0.0, 10.0), unit "m";
    }
}

impl Fracture {
    /// `[fracture.keys]` the material the keys give.
    pub fn material(&self) -> crate::model::fracture::Material {
        crate::model::fracture::Material {
            young_modulus_pa: self.young_modulus_pa,
            strength_pa: self.strength_pa,
            poisson_ratio: self.poisson_ratio,
        }
    }
}

/// `[hand.turn]` the default stiffness of the grip in rotation, N m/rad: an estimate, two finger
/// pads about 15 mm apart (`d`), each about 2 N/mm stiff under a load of a newton (`k_p`; Pawluk
/// and Howe 1999, Serina et al. 1997 measure 1 to 4 N/mm), `k_p d^2 / 2` = 0.2 N m/rad: a held
/// stick turns a few degrees under the torque of its contact (1 N at 20 to 40 mm), so a stick laid
/// on its side settles onto the board and a tip conforms to it.
pub const DEFAULT_TORSION_N_M_RAD: f64 = 0.2;

fn is_default_torsion(v: &f64) -> bool {
    *v == DEFAULT_TORSION_N_M_RAD
}

fn is_default_torsion_damping(v: &f64) -> bool {
    *v == 1.0
}

/// `[hand.coupling]` the default natural frequency of the grip, Hz: stiff enough that the lag
/// `mu_k N / k` stays below a millimetre up to a 4 N press. At 100 Hz a critically damped grip
/// on the 9 g stick (k = 3.5 kN/m) lags the hand by 0.2 mm under the default 1 N press (0.7 mm
/// at 4 N, so a stroke's sliding distance hardly depends on the press), and matches the hand's
/// speed to 1 % within 10 ms of a stroke's start ((1 + w t) e^(-w t) at w t = 6.3); the
/// coupling stays stable for timesteps below 2 / (2 pi 100) = 3.2 ms.
pub const DEFAULT_GRIP_HZ: f64 = 100.0;

section! {
    /// How to run.
    pub struct Run in "run" {
        /// timestep (paper section 5: 0.02)
        pub timestep_s: f64 = default { 0.02 }, range FloatRange::open(0.0, 10.0), unit "s";
        /// duration; steps = round(duration_s / timestep_s)
        pub duration_s: f64 = default { 1.0 }, range FloatRange::closed(0.0, 1.0e7), unit "s";
        /// seed of the SplitMix64 generator
        pub seed: u64 = default { 1 }, range IntRange::new(0, i64::MAX), unit "";
        /// literal or physical reading of the paper (spec/errata.md), or the wear model beside them ([wear.reading])
        pub reading: Reading = default { Reading::Literal }, range (), unit "";
        /// bound on push-out corrections in one step
        pub max_corrections_per_step: u32 = default { 10_000 }, range IntRange::new(1, 1_000_000_000), unit "";
    }
}

section! {
    /// Which outputs to produce (`[plan.outputs]`).
    pub struct Output in "output" {
        /// write trace.jsonl
        pub trace: bool = default { true }, range (), unit "";
        /// write board.png
        pub board_png: bool = default { true }, range (), unit "";
        /// write the worn stick's mesh
        pub mesh: bool = default { true }, range (), unit "";
        /// orientation kernel of chalk.obj's convex hull ([hull.kernel]): exact, or the paper's float test
        #[serde(rename = "mesh_exact", serialize_with = "mesh_exact")]
        pub mesh_kernel: MeshKernel = default { MeshKernel::Exact }, range (), unit "";
        /// write render.png: the worn stick on the board at the last step
        #[serde(skip_serializing_if = "is_false")]
        pub render: bool = default { false }, range (), unit "";
    }
}

/// `[scene.start]` the bound on a `[start]` state's centre and velocity: any finite number. A
/// start state is one the model reached from a valid scene, not an input: the literal reading
/// carries the stick far past the 1e3 m and 1e3 m/s an input may ask for (`[scene.ranges]`),
/// and `[run.finite]` stops a run at its first non-finite value, so every finite state is one a
/// run can hand on.
const REACHED: f64 = f64::MAX;

/// `[scene.start]` the bound on a component of a `[start]` frame's unit vectors: 1 and the
/// rounding of a unit vector's norm.
const UNIT_COMPONENT: f64 = 1.0 + 1.0e-12;

section! {
    /// `[scene.start]` the state a run resumes from: the state after `step` steps, as a trace
    /// records it. Absent in an ordinary scene; `chalk conformance --mode step` writes it to
    /// give an implementation the reference state before one step (teacher forcing).
    #[allow(rustdoc::broken_intra_doc_links)] // the keys' docs say "[start]", the table's name
    pub struct Start in "start" {
        /// [start] only (teacher forcing): steps already taken; required in [start]
        pub step: u64 = required, range IntRange::new(0, MAX_STEPS as i64), unit "";
        /// [start] only: the centre after start.step steps; required in [start]
        pub center_m: [f64; 3] = required, range MaxAbs(REACHED), unit "m";
        /// [start] only: the velocity after start.step steps; required in [start]
        pub velocity_m_s: [f64; 3] = required, range MaxAbs(REACHED), unit "m/s";
        /// [start] only: the collision count the next step uses; required in [start]
        pub contacts: u64 = required, range IntRange::new(0, MAX_PARTICLES as i64), unit "";
        /// [start] only: ids flagged with a broken bond in step start.step
        pub flagged: Vec<u32> = default { Vec::new() }, range (), unit "";
        /// [start] only: every recession in steps 1..=start.step, in order, an id once per recession
        pub receded: Vec<u32> = default { Vec::new() }, range (), unit "";
        /// [start] only: steps to take from start.step; defaults to the rest of the run
        pub steps: Option<u64> = default { None }, range IntRange::new(1, MAX_STEPS as i64), unit "";
        /// [start] only, wear reading: ids whose frictional work since their last recession is not zero ([wear.bond])
        #[serde(skip_serializing_if = "Vec::is_empty")]
        pub work_ids: Vec<u32> = default { Vec::new() }, range (), unit "";
        /// [start] only, wear reading: that work, one per id of start.work_ids
        #[serde(skip_serializing_if = "Vec::is_empty")]
        pub work_j: Vec<f64> = default { Vec::new() }, range FloatRange::closed(0.0, 1.0e30), unit "J";
        /// [[start]] after the first of a batch only ([conformance.batch]): the recessions since the previous [[start]], in order, in place of start.receded
        #[serde(skip_serializing_if = "Option::is_none")]
        pub receded_new: Option<Vec<u32>> = default { None }, range (), unit "";
        /// with start.receded_new, wear reading: ids whose work was recorded since the previous [[start]], in id order, in place of start.work_ids
        #[serde(skip_serializing_if = "Vec::is_empty")]
        pub work_new_ids: Vec<u32> = default { Vec::new() }, range (), unit "";
        /// with start.receded_new, wear reading: that work, one per id of start.work_new_ids (0: none left)
        #[serde(skip_serializing_if = "Vec::is_empty")]
        pub work_new_j: Vec<f64> = default { Vec::new() }, range FloatRange::closed(0.0, 1.0e30), unit "J";
        /// [start] only, wear reading with a hand: the body's x axis in the world ([hand.turn]); with start.e2 and start.axis
        #[serde(skip_serializing_if = "Option::is_none")]
        pub e1: Option<[f64; 3]> = default { None }, range MaxAbs(UNIT_COMPONENT), unit "";
        /// [start] only: the body's y axis in the world ([hand.turn])
        #[serde(skip_serializing_if = "Option::is_none")]
        pub e2: Option<[f64; 3]> = default { None }, range MaxAbs(UNIT_COMPONENT), unit "";
        /// [start] only: the stick's axis in the world ([hand.turn])
        #[serde(skip_serializing_if = "Option::is_none")]
        pub axis: Option<[f64; 3]> = default { None }, range MaxAbs(UNIT_COMPONENT), unit "";
        /// [start] only, wear reading with a hand: the angular velocity ([hand.turn])
        #[serde(skip_serializing_if = "Option::is_none")]
        pub omega_rad_s: Option<[f64; 3]> = default { None }, range MaxAbs(REACHED), unit "rad/s";
        /// [start] only, wear reading with a hand: the tip's reference point as an offset from the centre ([wear.patch])
        #[serde(skip_serializing_if = "Option::is_none")]
        pub tip_offset_m: Option<[f64; 3]> = default { None }, range MaxAbs(REACHED), unit "m";
    }
}

impl Motion {
    /// The largest magnitude the hand's force reaches, N: piecewise linear interpolation never
    /// exceeds its keyframes (`[motion.applied]`).
    pub fn max_applied_n(&self) -> f64 {
        self.applied_force.iter().map(|k| norm(&Vec3::new(k[1], k[2], k[3]))).fold(0.0, f64::max)
    }
}

/// A scene as data: every section, unchecked. Build one in code, or take one apart with
/// [`ValidScene::to_scene`]; [`Scene::validate`] makes it runnable.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scene {
    /// The stick.
    pub chalk: Chalk,
    /// The board.
    pub board: Board,
    /// Gravity and the hand's force keyframes.
    pub motion: Motion,
    /// The hand that writes (`[hand.strokes]`); left out of the canonical scene when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hand: Option<Hand>,
    /// The elastic stick that snaps (`[fracture.keys]`); left out of the canonical scene when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fracture: Option<Fracture>,
    /// Timestep, duration, seed, reading.
    pub run: Run,
    /// Outputs.
    pub output: Output,
    /// Where the run resumes (`[scene.start]`); left out of the canonical scene when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<Start>,
}

impl Scene {
    /// Whether `other` is this scene but for its `[start]` (every other section equal): the
    /// starts of one batch file (`[conformance.batch]`).
    pub fn same_but_start(&self, other: &Scene) -> bool {
        // every field named, so that a new section cannot be left out of the comparison
        let Scene { chalk, board, motion, hand, fracture, run, output, start: _ } = self;
        *chalk == other.chalk
            && *board == other.board
            && *motion == other.motion
            && *hand == other.hand
            && *fracture == other.fracture
            && *run == other.run
            && *output == other.output
    }
}

/// A scene that passed every check of `[scene.ranges]` and `[scene.contradictions]`: the only
/// kind [`crate::Simulation`] runs. Read it through `Deref`; change it with
/// [`ValidScene::to_scene`] and [`Scene::validate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct ValidScene(Scene);

impl std::ops::Deref for ValidScene {
    type Target = Scene;
    fn deref(&self) -> &Scene {
        &self.0
    }
}

/// The sections of the scene file, in file order.
pub const SECTIONS: &[&str] =
    &[Chalk::SECTION, Board::SECTION, Motion::SECTION, Hand::SECTION, Fracture::SECTION, Run::SECTION, Output::SECTION, Start::SECTION];

/// Every key of the scene file, in file order: the one table `chalk schema`, the parser, the
/// checks and `spec/scene-keys.md` come from.
pub fn fields() -> Vec<FieldInfo> {
    let mut out = Chalk::fields();
    out.extend(Board::fields());
    out.extend(Motion::fields());
    out.extend(Hand::fields());
    out.extend(Fracture::fields());
    out.extend(Run::fields());
    out.extend(Output::fields());
    out.extend(Start::fields());
    out
}

impl Scene {
    /// The built-in default scene: every key at its default. It reproduces the setup of paper
    /// section 5 (f_bond 0.15 N, timestep 0.02 s, density 1425 kg/m^3, mu_kinetic 0.634).
    pub fn paper() -> ValidScene {
        Scene::from_toml_str("").expect("the empty scene is valid")
    }

    /// Check a scene built in code against the same ranges and contradictions as a parsed one.
    pub fn validate(self) -> Result<ValidScene, SceneErrors> {
        let mut errors = Vec::new();
        self.chalk.check_ranges(&mut errors);
        self.board.check_ranges(&mut errors);
        self.motion.check_ranges(&mut errors);
        if let Some(h) = &self.hand {
            h.check_ranges(&mut errors);
        }
        if let Some(f) = &self.fracture {
            f.check_ranges(&mut errors);
        }
        self.run.check_ranges(&mut errors);
        self.output.check_ranges(&mut errors);
        if let Some(st) = &self.start {
            st.check_ranges(&mut errors);
        }
        if errors.is_empty() {
            errors.extend(self.contradictions().into_iter().map(|(key, message)| SceneError {
                key: key.to_string(),
                line: None,
                column: None,
                message,
            }));
        }
        if errors.is_empty() { Ok(ValidScene(self)) } else { Err(SceneErrors(errors)) }
    }

    /// `[output.writing]` whether this is a writing scene: the wear reading, or a hand drives the
    /// stick. Its summary holds the writing quantities.
    pub fn writes(&self) -> bool {
        self.run.reading == Reading::Wear || self.hand.is_some()
    }

    /// `[plan.stages]` whether the run lays chalk on the board and tracks the area the tip swept
    /// (`board.deposits`, `[wear.deposit]`, `[board.coverage]`): a writing scene whose board is
    /// drawn (`output.board_png`). The plan and the stick both ask this, and nothing else decides it.
    pub fn lays_chalk(&self) -> bool {
        self.writes() && self.output.board_png
    }

    /// Number of steps: `round(duration_s / timestep_s)` (`[run.steps]`).
    pub fn steps(&self) -> u64 {
        (self.run.duration_s / self.run.timestep_s).round() as u64
    }

    /// `[scene.contradictions]`: checks between keys, as `(key, message)`; empty when the
    /// scene is consistent.
    fn contradictions(&self) -> Vec<(&'static str, String)> {
        let c = &self.chalk;
        let mut out = Vec::new();
        if c.particle_radius_m >= c.radius_m {
            out.push((
                "chalk.particle_radius_m",
                format!("must be less than chalk.radius_m = {} m; got {} m", c.radius_m, c.particle_radius_m),
            ));
        }
        if c.particle_radius_m * 2.0 >= c.length_m {
            out.push((
                "chalk.particle_radius_m",
                format!("must be less than chalk.length_m / 2 = {} m; got {} m", c.length_m / 2.0, c.particle_radius_m),
            ));
        }
        if c.representation == Representation::TipRings {
            let n = tip_rings_upper_bound(c);
            if n > MAX_PARTICLES as f64 {
                out.push((
                    "chalk.tip_spacing_m",
                    format!(
                        "with chalk.ring_spacing_m = {} m and chalk.sides = {} this asks for about {:.3e} particles; at most {MAX_PARTICLES} are allowed: increase the spacings or reduce sides",
                        c.ring_spacing_m, c.sides, n
                    ),
                ));
            }
        }
        let steps = self.run.duration_s / self.run.timestep_s;
        if steps.is_nan() || steps.round() > MAX_STEPS as f64 {
            out.push((
                "run.duration_s",
                format!("run.duration_s / run.timestep_s must round to at most {MAX_STEPS} steps; got {steps:.3e}"),
            ));
        }
        out.extend(self.fracture_contradictions());
        out.extend(self.start_contradictions());
        out
    }

    /// `[fracture.keys]` a `[fracture]` table belongs to the wear reading, holds less than the
    /// whole stick, and starts from the intact stick (a `[start]` carries no broken bonds).
    fn fracture_contradictions(&self) -> Option<(&'static str, String)> {
        let f = self.fracture.as_ref()?;
        if self.run.reading != Reading::Wear {
            return Some((
                "fracture",
                format!(
                    "[fracture] is the wear reading's elastic stick ([fracture.keys]); run.reading is \"{}\": set run.reading = \"wear\" or remove [fracture]",
                    self.run.reading.as_str()
                ),
            ));
        }
        if f.held_length_m >= self.chalk.length_m {
            return Some((
                "fracture.held_length_m",
                format!(
                    "must be less than chalk.length_m = {} m: the hand holds part of the stick ([fracture.grip]); got {} m",
                    self.chalk.length_m, f.held_length_m
                ),
            ));
        }
        // [fracture.grip] [fracture.stations] the network must have a station free of the grip's
        // hold and one in it: the wear reading's rings (inset r, [particles.inset])
        let c = &self.chalk;
        let r = c.particle_radius_m;
        let shape = crate::model::fracture::Shape::rings(
            c.radius_m,
            c.length_m,
            c.length_m / 2.0 - r,
            -c.length_m / 2.0 + r,
            c.ring_spacing_m,
            c.sides,
            f.held_length_m,
        );
        if let Err(e) = crate::model::fracture::Network::new(shape, f.material()) {
            let key = match e {
                crate::model::fracture::FractureError::NoClampedStation { .. } => "fracture.held_length_m",
                _ => "chalk.ring_spacing_m",
            };
            return Some((key, e.to_string()));
        }
        if self.start.is_some() {
            return Some((
                "fracture",
                "a fracture run starts from the intact stick: a [start] carries no broken bonds ([fracture.keys])".to_string(),
            ));
        }
        None
    }

    fn start_contradictions(&self) -> Option<(&'static str, String)> {
        let st = self.start.as_ref()?;
        if st.work_ids.len() != st.work_j.len() {
            return Some((
                "start.work_j",
                format!("must have one value per id of start.work_ids ({}); got {}", st.work_ids.len(), st.work_j.len()),
            ));
        }
        // [scene.start] the work a record leaves: ids in id order, each once, no zero values
        if let Some(w) = st.work_ids.windows(2).find(|w| w[0] >= w[1]) {
            return Some(("start.work_ids", format!("must be strictly ascending (id order, each id once): {} then {}", w[0], w[1])));
        }
        if let Some(k) = st.work_j.iter().position(|&j| j <= 0.0) {
            return Some(("start.work_j", format!("must be above 0 (a particle without work is left out): value {k} is {}", st.work_j[k])));
        }
        // [conformance.batch] a later [[start]] of a batch carries its changes in place of the lists
        if st.receded_new.is_some() && !(st.receded.is_empty() && st.work_ids.is_empty()) {
            return Some((
                "start.receded_new",
                "a [[start]] carries either its whole state (start.receded, start.work_ids) or its changes since the previous [[start]] (start.receded_new, start.work_new_ids), not both".to_string(),
            ));
        }
        if st.receded_new.is_none() && !st.work_new_ids.is_empty() {
            return Some((
                "start.work_new_ids",
                "goes with start.receded_new: the changes since the previous [[start]] ([conformance.batch])".to_string(),
            ));
        }
        if st.work_new_ids.len() != st.work_new_j.len() {
            return Some((
                "start.work_new_j",
                format!("must have one value per id of start.work_new_ids ({}); got {}", st.work_new_ids.len(), st.work_new_j.len()),
            ));
        }
        if let Some(w) = st.work_new_ids.windows(2).find(|w| w[0] >= w[1]) {
            return Some(("start.work_new_ids", format!("must be strictly ascending (id order, each id once): {} then {}", w[0], w[1])));
        }
        let frame = [st.e1.is_some(), st.e2.is_some(), st.axis.is_some()];
        if frame.contains(&true) && frame.contains(&false) {
            return Some(("start.e1", "start.e1, start.e2 and start.axis go together: give all three or none".to_string()));
        }
        let turning = [st.e1.is_some(), st.omega_rad_s.is_some(), st.tip_offset_m.is_some()];
        if turning.contains(&true) && (self.run.reading != Reading::Wear || self.hand.is_none()) {
            return Some((
                "start.e1",
                "start.e1, start.e2, start.axis, start.omega_rad_s and start.tip_offset_m are the state of a turning stick: the wear reading with a [hand] only ([hand.turn])".to_string(),
            ));
        }
        if let (Some(a), Some(b), Some(c)) = (st.e1, st.e2, st.axis) {
            let (a, b, c) = (Vec3::from(a), Vec3::from(b), Vec3::from(c));
            let off = [norm(&a) - 1.0, norm(&b) - 1.0, norm(&c) - 1.0, dot(&a, &b), dot(&a, &c), dot(&b, &c)];
            if off.iter().any(|x| x.abs() > 1e-9) || dot(&crate::num::vec::cross(&a, &b), &c) < 0.0 {
                return Some((
                    "start.e1",
                    "start.e1, start.e2 and start.axis must be orthonormal and right-handed (e1 x e2 = axis), to within 1e-9".to_string(),
                ));
            }
        }
        let n = self.steps();
        if st.step >= n {
            return Some((
                "start.step",
                format!("must be less than the run's steps, {n} (run.duration_s / run.timestep_s); got {}", st.step),
            ));
        }
        match st.steps {
            Some(k) if st.step.checked_add(k).is_none_or(|end| end > n) => {
                Some(("start.steps", format!("start.step + start.steps must be at most the run's steps, {n}; got {} + {k}", st.step)))
            }
            _ => None,
        }
    }

    /// `[scene.warnings]`: things that are allowed but probably not meant, as `(key, message)`.
    pub fn warnings(&self) -> Vec<(&'static str, String)> {
        let mut w = Vec::new();
        if self.board.mu_static < self.board.mu_kinetic {
            w.push((
                "board.mu_static",
                format!(
                    "mu_static = {} is below mu_kinetic = {}; real materials have mu_static >= mu_kinetic",
                    self.board.mu_static, self.board.mu_kinetic
                ),
            ));
        }
        if self.steps() == 0 {
            w.push(("run.duration_s", "the run has zero steps".to_string()));
        }
        w
    }

    /// `[trace.scene_hash]`: SHA-256 of the canonical JSON of the scene (sections and keys in
    /// file order, floats as shortest round-trip decimals), as lowercase hex.
    pub fn hash(&self) -> String {
        Sha256::digest(self.hash_input().as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
    }

    /// `[trace.scene_hash]` the bytes [`Scene::hash`] hashes: the scene as compact JSON.
    pub fn hash_input(&self) -> String {
        serde_json::to_string(self).expect("scene serialises")
    }
}

impl ValidScene {
    /// A copy to change (and validate again).
    pub fn to_scene(&self) -> Scene {
        self.0.clone()
    }

    /// The scene.
    pub fn into_scene(self) -> Scene {
        self.0
    }

    /// The same scene resumed from `start` (teacher forcing, `[compare.modes]`): the state is
    /// checked against the run's steps (`[scene.contradictions]`); whether it fits the particle
    /// field is checked when the simulation is set up (`[scene.start]`).
    pub fn with_start(&self, start: Start) -> Result<ValidScene, SceneErrors> {
        if start.receded_new.is_some() {
            let message = "a lone [start] carries its whole state in start.receded ([conformance.batch])".to_string();
            return Err(SceneErrors(vec![SceneError { key: "start.receded_new".to_string(), line: None, column: None, message }]));
        }
        self.with_batch_start(start)
    }

    /// `[conformance.batch]` as [`ValidScene::with_start`], for a start of a batch: one that
    /// carries its changes since the previous start (`start.receded_new`) is accepted too.
    pub fn with_batch_start(&self, start: Start) -> Result<ValidScene, SceneErrors> {
        if self.0.fracture.is_some() {
            // [fracture.keys] as parsing refuses it: a start carries no broken bonds
            let message = "a fracture run starts from the intact stick: a [start] carries no broken bonds ([fracture.keys])".to_string();
            return Err(SceneErrors(vec![SceneError { key: "fracture".to_string(), line: None, column: None, message }]));
        }
        let mut s = self.0.clone();
        s.start = Some(start);
        match s.start_contradictions() {
            None => Ok(ValidScene(s)),
            Some((key, message)) => Err(SceneErrors(vec![SceneError { key: key.to_string(), line: None, column: None, message }])),
        }
    }

    /// A changed copy, validated again: `scene.edit(|s| s.run.seed = 2)`.
    pub fn edit(&self, change: impl FnOnce(&mut Scene)) -> Result<ValidScene, SceneErrors> {
        let mut s = self.0.clone();
        change(&mut s);
        s.validate()
    }

    /// The same scene in another reading (every reading accepts every valid scene).
    pub fn with_reading(&self, reading: Reading) -> ValidScene {
        let mut s = self.0.clone();
        s.run.reading = reading;
        ValidScene(s)
    }
}

/// `[scene.contradictions]` an upper bound on the particle count of the tip-rings
/// representation, computed in floating point so absurd spacings cannot overflow:
/// `(2*floor(R/s)+1)^2 + (floor(L/ring_spacing)+1)*sides`.
pub fn tip_rings_upper_bound(c: &Chalk) -> f64 {
    let m = (c.radius_m / c.tip_spacing_m).floor();
    let disc = (2.0 * m + 1.0) * (2.0 * m + 1.0);
    let rings = (c.length_m / c.ring_spacing_m).floor() + 1.0;
    disc + rings * f64::from(c.sides)
}
