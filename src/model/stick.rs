//! The stick between steps: the particle field placed in the world (paper section 2,
//! `[place.transform]`), its centre and velocity, its mass, which particles take part in
//! contact, and the contact queries the four phases (`super::step`) ask. The body frame and the
//! caches derived from it (offsets, heights, the height order) change together, only here.

use crate::model::board::BoardFrame;
use crate::model::fracture::{FractureError, Network, Shape};
use crate::model::hand::{HandInput, HandPlan};
use crate::model::particles::{self, ParticleField, hull_surface};
use crate::model::scene::{Reading, Representation, Scene, Start};
use crate::model::texture::{TEXTURE_SEED_MIX, Texture};
use crate::model::turn::{Frame, cylinder_inertia, turned};
use crate::model::wear::WearModel;
use crate::num::vec::{Vec3, combine, dot, is_finite, norm, orthonormal_basis};

/// `[contact.slack]` A particle within this many particle radii of the contact level counts as
/// *on* the surface. It exists only to absorb the rounding of the push-out translation (a few
/// ulps of the stick's centre coordinate, about 1e-17 m at the default scale); it is six orders
/// of magnitude above that and far below any physical length of the model. Shrinking it toward
/// the rounding error makes a pushed-out particle miss its own recount (the paper's "painted
/// line showed up randomly"); growing it toward 1 merges distinct contact heights.
pub const CONTACT_SLACK_PER_PARTICLE_RADIUS: f64 = 1.0e-6;

/// Above one moved particle in this many, the height order is rebuilt by a full sort (each
/// insertion moves O(n) ids; a sort costs O(n log n) once).
const RESORT_FULL_FRACTION: usize = 32;

/// How far above `REDERIVE_TILT` times the longest lever the height order reaches past the lowest
/// cached height, m: beyond the deepest press and the contact slack, so a query of a stick in
/// contact reads only the sorted prefix.
const WINDOW_MARGIN_M: f64 = 3.0e-3;

/// `[wear.patch]` the depth of the contact patch below the board's contact level, in particle
/// diameters (2r): the model's resolution across the board's normal. A particle recedes by one
/// diameter along the axis, so one that just receded from a facet parallel to the board lies
/// about one diameter (times the axis's slope to the board) above it: the patch's weights fall to
/// zero over the same depth, so a facet levels itself as it wears. Smaller concentrates the load on
/// fewer particles (1/2: a just-receded particle carries nothing until the others catch up);
/// larger spreads it beyond the facet's edge.
pub const PATCH_DEPTH_PER_DIAMETER: f64 = 1.0;

/// `[wear.trail]` how long the contact may be lost, s, and the trail still continue: the stick
/// falls the 2r of a recession in 2.6 ms under the default 1 N press on 9 g, and in 3.7 ms under
/// half that; a lift between strokes takes 10 ms (2 mm at 0.2 m/s), so it always ends the trail.
pub const TRAIL_S: f64 = 0.005;

/// Why a recorded state does not fit the stick (`[scene.start]`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct StartError {
    /// The `[start]` key at fault.
    pub key: &'static str,
    /// What is wrong (it names the key).
    pub message: String,
}

fn start_error(key: &'static str, message: String) -> StartError {
    StartError { key, message }
}

/// The stick's state between steps and the constants of the scene it runs.
///
/// The body frame and whether a particle takes part in contact can only change through the
/// phases (and `set_state`), so the offsets, heights and height order derived from them never
/// fall out of step:
///
/// ```compile_fail
/// let scene = chalk::Scene::paper();
/// let field = chalk::model::particles::generate(&scene.chalk, scene.run.reading, 1);
/// let mut stick = chalk::model::stick::Stick::new(&scene, &field);
/// stick.body[0].z = 1.0; // private: the cached heights would no longer match
/// ```
#[derive(Debug, Clone)]
pub struct Stick {
    /// Which reading.
    pub(super) reading: Reading,
    /// Centre, m (world).
    pub center: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Ids flagged with a broken bond in the previous step, in flag order.
    pub flagged: Vec<u32>,
    /// `[mass.chalk]` mass used in F = m a, kg.
    pub(super) mass: f64,
    /// Body-frame positions, m.
    body: Vec<Vec3>,
    /// Whether each particle takes part in contact (surface and not worn away).
    active: Vec<bool>,
    /// Collisions counted by the previous step (or, before step 1, in the initial state).
    pub(super) prev_collisions: usize,
    /// Steps taken.
    pub(super) steps_taken: u64,
    pub(super) c: Constants,
    /// `[wear.bond]` frictional work each particle has carried since its last recession, J
    /// (wear reading only; empty otherwise).
    pub(super) work: Vec<f64>,
    /// `[hand.coupling]` the tip's reference point relative to the centre, m (world): the
    /// centroid of the particles lowest when the stick was placed.
    pub(super) tip_offset: Vec3,
    /// `[wear.trail]` the touching particles' strip ends of the last step that touched, and that
    /// step (board coordinates; for the deposits only, never the dynamics).
    pub(super) trail: (Vec<(u32, [f64; 2])>, u64),
    /// `[wear.deposit]` the wear reading's strips being laid, one per patch particle, in id order
    /// (for the board only, never the dynamics).
    pub(super) pending: Vec<Pending>,
    /// `[hand.turn]` the orientation now (the held one unless the stick turns).
    pub(super) frame: Frame,
    /// `[hand.turn]` the angular velocity, rad/s (world; 0 unless the stick turns).
    pub(super) omega: Vec3,
    /// The orientation the cached offsets, heights and height order were derived in.
    ref_frame: Frame,
    /// `[hand.turn]` how far the stick has tilted from the frame the caches were derived in,
    /// `|m - m_ref|` (`m` the board's normal in the frame's components): 0 while the frame is the
    /// cached one.
    drift: f64,
    /// `[hand.turn]` the height change of the tip point `tip_point` since the caches were
    /// derived, `(m - m_ref) . tip_point`, m: every particle near the tip moves nearly by it.
    shift: f64,
    /// A bound on every particle's distance from the centre, m (the rounding allowance's scale).
    rho: f64,
    /// The body point the drift's bound is taken about: the tip end of the axis, `(0, 0, z_max)`.
    tip_point: Vec3,
    // derived per particle from `body`, in `ref_frame`
    offset: Vec<Vec3>,
    height: Vec<f64>,
    by_height: Vec<u32>,
    /// For each tilt level j and position k of `by_height`, the least over positions k.. of
    /// `height - tilt_level(j) |body - tip_point|`: a floor under the cached heights minus what a
    /// tilt within that bound can take off them beyond the shift, so a query reads only the
    /// prefix whose floor (at the least level at or above the drift) lies within its limit.
    floor: [Vec<f64>; TILT_LEVELS],
    /// `|body - tip_point|` per particle, m (the lever of the drift's bound).
    lever: Vec<f64>,
    /// The active particles left out of `by_height` (cached height above `sorted_to`), in no order:
    /// the height order is kept for the particles a query can reach (those near the board), and a
    /// query that could reach one of these reads them too (a speed choice, never a result).
    rest: Vec<u32>,
    /// Whether each particle is in `rest`.
    in_rest: Vec<bool>,
    /// The cached height up to which every active particle is in `by_height`, m.
    sorted_to: f64,
    /// At most the least cached height in `rest` (infinite when it is empty), m.
    rest_height: f64,
    /// Per tilt level, at most the least `height - tilt_level(j) |body - tip_point|` in `rest`, m.
    rest_floor: [f64; TILT_LEVELS],
    /// How far above the lowest cached height `sorted_to` lies, m (widened when a query read `rest`).
    window: f64,
    /// Whether a query has read `rest` since the height order was last built.
    widen: std::cell::Cell<bool>,
    /// `[fracture.run]` the elastic stick of a fracture run (the wear reading with `[fracture]`;
    /// None otherwise).
    pub(super) snap: Option<Box<Network>>,
    /// `[fracture.run]` whether each particle left the run with a piece cut off (empty unless
    /// fracture is on).
    cut: Vec<bool>,
    /// `[fracture.pieces.shown]` each cut-off particle's world position when its piece was cut
    /// off (where the piece is left; zero for the others; empty unless fracture is on).
    cut_world: Vec<Vec3>,
    /// `[fracture.conditioning]` why the network could not be solved: the run stops.
    pub(super) fracture_error: Option<FractureError>,
}

/// `[hand.turn]` when the stick has tilted by more than this (`|m - m_ref|`, about the angle in
/// radians) since the cached offsets, heights and height order were derived, they are derived
/// again in the frame now: a speed choice (between, each query reads the particles the bound
/// admits and computes their heights in the frame now), never a change of any result. The bound
/// is taken about the tip: a particle's height changes by `(m - m_ref) . b`, the same
/// `(m - m_ref) . tip_point` for the whole tip plus at most `|m - m_ref| |b - tip_point|`, so the
/// particles near the tip (the only ones a query reads) move together and the order can go
/// unrebuilt five times longer than with a bound about the centre (0.01 rad at a diameter of
/// drift over a 40 mm lever), which cost 22 % of a writing run.
pub const REDERIVE_TILT: f64 = 0.05;

/// How many drift bounds the floors are kept for: `REDERIVE_TILT / 2^(TILT_LEVELS - 1 - j)` for
/// level j, so a query takes the tightest bound at or above the drift now and reads a prefix
/// about as long as the drift needs, not as the rederive bound allows.
const TILT_LEVELS: usize = 4;

/// The drift bound of tilt level `j` (the last is [`REDERIVE_TILT`]).
fn tilt_level(j: usize) -> f64 {
    REDERIVE_TILT / f64::from(1u32 << (TILT_LEVELS - 1 - j))
}

/// `[hand.turn]` the rounding allowance of the drift bound, as a fraction of the lever: far above
/// the rounding of a height (a few ulps of the lever), so no particle the bound should admit is
/// missed.
pub const DRIFT_ROUNDING: f64 = 1e-9;

/// `[wear.deposit]` the strip a patch particle is laying: from where it began to where its contact
/// point is now, the chalk laid on it so far and its pressures (summed over its steps).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Pending {
    /// The particle.
    pub(super) id: u32,
    /// Board coordinates where the strip began, m.
    pub(super) from: [f64; 2],
    /// Board coordinates of its contact point now, m.
    pub(super) to: [f64; 2],
    /// Chalk laid on it, m^3.
    pub(super) volume_m3: f64,
    /// `[board.contact]` its steps' contact levels weighted by their chalk, summed (RMS heights
    /// times m^3).
    pub(super) level_sum: f64,
    /// Steps laid.
    pub(super) steps: u32,
}

/// The scene's constants, as the phases use them.
#[derive(Debug, Clone)]
pub(super) struct Constants {
    pub(super) dt: f64,
    pub(super) r: f64,
    pub(super) f_bond: f64,
    pub(super) mu_static: f64,
    pub(super) mu_kinetic: f64,
    pub(super) gravity: Vec3,
    /// `[board.frame]` the board.
    pub(super) board: BoardFrame,
    pub(super) e1: Vec3,
    pub(super) e2: Vec3,
    pub(super) axis: Vec3,
    /// `[contact.touching]` the contact level: 0 (literal) or r (physical).
    pub(super) level: f64,
    /// `[contact.slack]`.
    pub(super) slack: f64,
    /// `[step.recede.consumed]` the body z below which a particle is worn away.
    pub(super) z_back: f64,
    /// `[particles.surface]` whether the surface is the hull of the live particles, recomputed
    /// after every step with a recession (the physical uniform field).
    pub(super) hull_surface: bool,
    pub(super) max_corrections: u32,
    /// What moves the stick: the keyframes, or a hand.
    pub(super) driver: Driver,
    /// `[wear.volume]` the wear model's constants (used for the board's deposits in every
    /// reading, for the bonds in the wear reading).
    pub(super) wear: WearModel,
    /// `[plan.stages]` whether the strips the touching particles sweep are tracked (the wear
    /// reading and scenes with a hand, when the board is drawn: `board.deposits`).
    pub(super) strips: bool,
    /// `[wear.trail]` steps within which a new contact continues the last trail: [`TRAIL_S`].
    pub(super) trail_steps: u64,
    /// `[wear.trail]` farthest a trail is continued, m: the stick's radius.
    pub(super) trail_m: f64,
    /// `[wear.patch]` the depth of the contact patch, m: [`PATCH_DEPTH_PER_DIAMETER`] times 2r.
    pub(super) patch_depth: f64,
    /// `[board.texture]` the board's surface.
    pub(super) texture: Texture,
    /// `[hand.turn]` whether the stick turns: the wear reading, driven by a hand.
    pub(super) turns: bool,
    /// `[hand.turn]` the moments of inertia about the centre along `[e1, e2, a]`, kg m^2.
    pub(super) inertia: [f64; 3],
    /// `[hand.turn]` the grip's stiffness in rotation, N m/rad, and its damping, N m s/rad.
    pub(super) torsion: (f64, f64),
}

/// What moves the stick (`[motion.applied]` or `[hand.coupling]`).
#[derive(Debug, Clone)]
pub(super) enum Driver {
    /// The paper's applied force, piecewise linear in time.
    Keyframes(Vec<[f64; 4]>),
    /// A hand following strokes.
    Hand(Box<HandPlan>),
}

/// `[hand.turn]` a bound on the distance of any particle from the centre, m, now or after any
/// recession: the largest of the particles' distances and of the held end's `z_back`'s, plus a
/// rounding allowance.
fn lever(body: &[Vec3], z_back: f64) -> f64 {
    let far = body.iter().map(norm).fold(0.0, f64::max);
    let back = body.iter().map(|b| (b.x * b.x + b.y * b.y + z_back * z_back).sqrt()).fold(0.0, f64::max);
    far.max(back) * (1.0 + DRIFT_ROUNDING)
}

/// `[board.texture]` the board's texture of a scene: seeded with `run.seed ^ TEXTURE_SEED_MIX`.
pub fn texture_of(scene: &Scene) -> Texture {
    Texture {
        seed: scene.run.seed ^ TEXTURE_SEED_MIX,
        length_m: scene.board.roughness_length_m,
        roughness_m: scene.board.roughness_m,
        stiffness_pa_m: scene.chalk.layer_stiffness_pa_m,
    }
}

/// `[mass.chalk]` the chalk's mass in each reading, kg.
pub fn chalk_mass(scene: &Scene, total_particles: usize) -> f64 {
    let c = &scene.chalk;
    match scene.run.reading {
        // literal: the paper's inputs are "particle mass & radius (i.e. density)": the stick's
        // mass is the sum of its particles' masses, each a sphere of radius r.
        Reading::Literal => {
            let r = c.particle_radius_m;
            let particle = c.density_kg_m3 * (4.0 / 3.0) * std::f64::consts::PI * r * r * r;
            total_particles as f64 * particle
        }
        // physical: density times the volume of the cylinder.
        Reading::Physical | Reading::Wear => c.density_kg_m3 * std::f64::consts::PI * c.radius_m * c.radius_m * c.length_m,
    }
}

impl Constants {
    fn new(scene: &Scene) -> Constants {
        let reading = scene.run.reading;
        let axis = scene.chalk.axis.vec3();
        let (e1, e2) = orthonormal_basis(&axis);
        let r = scene.chalk.particle_radius_m;
        Constants {
            dt: scene.run.timestep_s,
            r,
            f_bond: scene.chalk.bond_force_n,
            mu_static: scene.board.mu_static,
            mu_kinetic: scene.board.mu_kinetic,
            gravity: Vec3::from(scene.motion.gravity_m_s2),
            driver: Driver::Keyframes(scene.motion.applied_force.clone()),
            wear: WearModel::new(&scene.chalk, reading),
            strips: scene.lays_chalk(),
            trail_steps: (TRAIL_S / scene.run.timestep_s).ceil() as u64,
            trail_m: scene.chalk.radius_m,
            patch_depth: PATCH_DEPTH_PER_DIAMETER * (2.0 * r),
            texture: texture_of(scene),
            turns: reading == Reading::Wear && scene.hand.is_some(),
            inertia: [0.0; 3],
            torsion: (0.0, 0.0),
            board: BoardFrame::new(Vec3::from(scene.board.point_m), scene.board.normal.vec3()),
            e1,
            e2,
            axis,
            level: match reading {
                Reading::Literal => 0.0,
                Reading::Physical | Reading::Wear => r,
            },
            slack: CONTACT_SLACK_PER_PARTICLE_RADIUS * r,
            z_back: particles::z_back(&scene.chalk, reading),
            hull_surface: scene.chalk.representation == Representation::Uniform && reading != Reading::Literal,
            max_corrections: scene.run.max_corrections_per_step,
        }
    }
}

impl Stick {
    /// Place the field in the scene (`[place.transform]`) and count the initial contacts
    /// (`[step.collisions.initial]`).
    pub fn new(scene: &Scene, field: &ParticleField) -> Stick {
        let mut s = Stick {
            reading: scene.run.reading,
            center: Vec3::from(scene.chalk.center_m),
            velocity: Vec3::from(scene.chalk.velocity_m_s),
            mass: chalk_mass(scene, field.len()),
            body: field.body.clone(),
            active: field.surface.clone(),
            flagged: Vec::new(),
            prev_collisions: 0,
            steps_taken: 0,
            c: Constants::new(scene),
            work: if scene.run.reading == Reading::Wear { vec![0.0; field.len()] } else { Vec::new() },
            tip_offset: Vec3::zeros(),
            trail: (Vec::new(), 0),
            pending: Vec::new(),
            frame: [Vec3::zeros(); 3],
            omega: Vec3::zeros(),
            ref_frame: [Vec3::zeros(); 3],
            drift: 0.0,
            shift: 0.0,
            rho: 0.0,
            tip_point: Vec3::zeros(),
            offset: Vec::new(),
            height: Vec::new(),
            by_height: Vec::new(),
            floor: Default::default(),
            lever: Vec::new(),
            rest: Vec::new(),
            in_rest: Vec::new(),
            sorted_to: f64::INFINITY,
            rest_height: f64::INFINITY,
            rest_floor: [f64::INFINITY; TILT_LEVELS],
            window: f64::INFINITY,
            widen: std::cell::Cell::new(false),
            snap: None,
            cut: Vec::new(),
            cut_world: Vec::new(),
            fracture_error: None,
        };
        s.frame = [s.c.e1, s.c.e2, s.c.axis];
        s.rho = lever(&s.body, s.c.z_back);
        // the tip end: particles recede toward -z, the held end ([step.recede])
        s.tip_point = Vec3::new(0.0, 0.0, s.body.iter().map(|b| b.z).fold(f64::NEG_INFINITY, f64::max).max(0.0));
        let tp = s.tip_point;
        s.lever = s.body.iter().map(|b| norm(&(b - tp))).collect();
        s.window = REDERIVE_TILT * s.lever.iter().copied().fold(0.0, f64::max) + WINDOW_MARGIN_M;
        s.in_rest = vec![false; s.body.len()];
        let c = &scene.chalk;
        s.c.inertia = cylinder_inertia(s.mass, c.radius_m, c.length_m);
        if let Some(h) = &scene.hand {
            s.c.torsion = (h.torsion_n_m_rad, 2.0 * h.torsion_damping_ratio * (h.torsion_n_m_rad * s.c.inertia[0]).sqrt());
        }
        if let (Reading::Wear, Some(f)) = (scene.run.reading, &scene.fracture) {
            // [fracture.run] the network of the intact field's rings, checked when the scene was
            // validated ([scene.contradictions])
            let z_tip = c.length_m / 2.0 - particles::inset(c, Reading::Wear);
            let shape = Shape::rings(c.radius_m, c.length_m, z_tip, s.c.z_back, c.ring_spacing_m, c.sides, f.held_length_m);
            s.snap = Some(Box::new(Network::new(shape, f.material()).expect("a valid scene's network")));
            s.cut = vec![false; s.body.len()];
            s.cut_world = vec![Vec3::zeros(); s.body.len()];
        }
        s.derive_all();
        s.prev_collisions = s.touching(s.base());
        s.tip_offset = s.lowest_centroid();
        if let Some(h) = &scene.hand {
            let tip = s.tip();
            let input = HandInput { strokes: &h.strokes, speed_m_s: h.speed_m_s, lift_m: h.lift_m, start: tip };
            s.c.driver = Driver::Hand(Box::new(HandPlan::new(&input, h.press_n, h.frequency_hz, h.damping_ratio, s.mass)));
        }
        s
    }

    /// The centroid of the active particles within the contact slack of the lowest one (offsets
    /// from the centre, summed in id order).
    fn lowest_centroid(&self) -> Vec3 {
        let Some(&low) = self.by_height.first() else { return Vec3::zeros() };
        let lim = self.height[low as usize] + self.c.slack;
        let mut ids: Vec<u32> = self.by_height.iter().copied().take_while(|&i| self.height[i as usize] <= lim).collect();
        ids.extend(self.rest_if(self.rest_height <= lim).iter().copied().filter(|&i| self.height[i as usize] <= lim));
        ids.sort_unstable();
        let mut sum = Vec3::zeros();
        for &i in &ids {
            sum += self.offset[i as usize];
        }
        sum / ids.len() as f64
    }

    /// `[hand.coupling]` the tip's `[u, v, h]` now: its reference point in board coordinates,
    /// and the height of the lowest active particle above the contact level.
    pub fn tip(&self) -> Vec3 {
        let [u, v] = self.c.board.uv(&(self.center + self.tip_offset));
        let h = match self.lowest_id() {
            Some(i) => self.distance(self.base(), i as usize) - self.c.level,
            None => self.base(),
        };
        Vec3::new(u, v, h)
    }

    /// The hand's plan, if a hand drives the stick.
    pub fn hand(&self) -> Option<&HandPlan> {
        match &self.c.driver {
            Driver::Hand(h) => Some(h),
            Driver::Keyframes(_) => None,
        }
    }

    /// `[wear.volume]` the wear model's constants.
    pub fn wear(&self) -> &WearModel {
        &self.c.wear
    }

    /// Offsets and heights of every particle in the frame now, then the height order; the drift
    /// is 0 again.
    fn derive_all(&mut self) {
        self.ref_frame = self.frame;
        self.drift = 0.0;
        self.shift = 0.0;
        let f = self.frame;
        let n = self.c.board.n;
        // in place: the buffers are the field's size, and fresh ones cost page faults
        self.offset.resize(self.body.len(), Vec3::zeros());
        self.height.resize(self.body.len(), 0.0);
        for ((o, h), b) in self.offset.iter_mut().zip(self.height.iter_mut()).zip(&self.body) {
            *o = combine(&f[0], &f[1], &f[2], b);
            *h = dot(o, &n);
        }
        self.sort_by_height();
    }

    /// `[hand.turn]` particle i's offset from the centre in the frame now.
    fn offset_now(&self, i: usize) -> Vec3 {
        if self.drift == 0.0 {
            return self.offset[i];
        }
        let f = &self.frame;
        combine(&f[0], &f[1], &f[2], &self.body[i])
    }

    /// `[hand.turn]` particle i's height above the centre (along n) in the frame now.
    fn height_now(&self, i: usize) -> f64 {
        if self.drift == 0.0 { self.height[i] } else { dot(&self.offset_now(i), &self.c.board.n) }
    }

    /// `[hand.turn]` turn the stick to `frame` (its orientation after a step): the tilt since the
    /// caches `|m - m_ref|` (`m` the board's normal in the frame's components) and the tip's shift
    /// `(m - m_ref) . tip_point`; past [`REDERIVE_TILT`] the caches are derived again; the tip's
    /// reference offset turns with the stick.
    pub(super) fn turn_to(&mut self, frame: Frame, phi: &Vec3) {
        self.tip_offset = turned(&self.tip_offset, phi);
        self.frame = frame;
        if frame == self.ref_frame {
            self.drift = 0.0;
            self.shift = 0.0;
            return;
        }
        let n = self.c.board.n;
        let m = |f: &Frame| Vec3::new(dot(&f[0], &n), dot(&f[1], &n), dot(&f[2], &n));
        let dm = m(&frame) - m(&self.ref_frame);
        // a frame that differs in a bit but not in its normal's components still reads heights
        // now: the drift is never 0 for a frame that is not the cached one
        self.drift = norm(&dm).max(f64::MIN_POSITIVE);
        self.shift = dot(&dm, &self.tip_point);
        if self.drift > REDERIVE_TILT {
            self.derive_all();
        }
    }

    /// The rounding allowance of a drift bound, m: [`DRIFT_ROUNDING`] of the lever.
    fn rounding(&self) -> f64 {
        self.rho * DRIFT_ROUNDING
    }

    /// The positions of `by_height` a query of cached-frame limit `x` must read while the stick
    /// is turned: every particle beyond them has a height now above `x` (`floor + shift` less
    /// the rounding allowance exceeds it).
    fn admitted(&self, x: f64) -> usize {
        let (shift, round) = (self.shift, self.rounding());
        self.floor[self.level()].partition_point(|&f| (f + shift) - round <= x)
    }

    /// The particles of `rest` a query must read besides the sorted prefix: none unless one of
    /// them could pass it (`reach`, from the rest's bounds).
    fn rest_if(&self, reach: bool) -> &[u32] {
        if reach {
            self.widen.set(true);
            &self.rest
        } else {
            &[]
        }
    }

    /// `[plan.records-only]` lay no strips (a run that keeps its records only): no record reads them.
    pub fn leave_out_strips(&mut self) {
        self.c.strips = false;
    }

    /// Build the height order again with a wider window if a query had to read `rest`.
    pub(super) fn widen_if_needed(&mut self) {
        if self.widen.get() {
            self.window *= 4.0;
            self.sort_by_height();
        }
    }

    /// Refresh [`Stick::floor`] after the height order or the cached heights changed.
    fn refresh_floor(&mut self) {
        let n = self.by_height.len();
        let mut run = [f64::INFINITY; TILT_LEVELS];
        for f in self.floor.iter_mut() {
            f.resize(n, 0.0);
        }
        for k in (0..n).rev() {
            let i = self.by_height[k] as usize;
            for (j, r) in run.iter_mut().enumerate() {
                *r = r.min(self.height[i] - tilt_level(j) * self.lever[i]);
                self.floor[j][k] = *r;
            }
        }
    }

    /// The least tilt level at or above the drift now (the first while the stick is not turned,
    /// when no query reads the floors; the last past [`REDERIVE_TILT`], which a turn never
    /// leaves standing).
    fn level(&self) -> usize {
        (0..TILT_LEVELS).find(|&j| self.drift <= tilt_level(j)).unwrap_or(TILT_LEVELS - 1)
    }

    /// Put particle `i` in the rest, lowering the rest's bounds to take its cached height.
    fn put_in_rest(&mut self, i: usize) {
        let h = self.height[i];
        self.in_rest[i] = true;
        self.rest.push(i as u32);
        self.rest_height = self.rest_height.min(h);
        for (j, r) in self.rest_floor.iter_mut().enumerate() {
            *r = r.min(h - tilt_level(j) * self.lever[i]);
        }
    }

    /// `[step.recede.consumed]` whether a body z is past the held end ([`particles::past_the_back`]).
    fn past_the_back(&self, z: f64) -> bool {
        particles::past_the_back(z, self.c.z_back)
    }

    /// `[step.recede.consumed]` whether particle `i` is worn away: receded past the held end.
    fn worn_away(&self, i: usize) -> bool {
        self.past_the_back(self.body[i].z)
    }

    /// `[step.recede]` move particle `i` by 2r anti-parallel to the axis (body z), refresh its
    /// offset and height, and wear it away past the held end (`[step.recede.consumed]`). The
    /// height order is refreshed by the caller once all recessions of a step are done.
    pub(super) fn recede_one(&mut self, i: usize) {
        self.body[i].z -= 2.0 * self.c.r;
        self.lever[i] = norm(&(self.body[i] - self.tip_point));
        let f = &self.ref_frame;
        self.offset[i] = combine(&f[0], &f[1], &f[2], &self.body[i]);
        self.height[i] = dot(&self.offset[i], &self.c.board.n);
        if self.worn_away(i) {
            self.active[i] = false;
        }
    }

    /// `[particles.surface]` after recessions: in the physical uniform field, the surface
    /// becomes the exact hull's vertices of the particles not worn away, at their body
    /// positions now (a receded vertex may leave the hull and expose interior particles), and
    /// the height order is rebuilt. Returns whether it did (elsewhere every surface particle
    /// stays one until it is worn away).
    pub(super) fn refresh_surface(&mut self) -> bool {
        if !self.c.hull_surface {
            return false;
        }
        let live: Vec<bool> = (0..self.body.len()).map(|k| !self.worn_away(k) && !self.is_cut(k)).collect();
        self.active = hull_surface(&self.body, &live);
        self.sort_by_height();
        true
    }

    /// `[particles.surface.recede]` for a replayed recession of particle `i` that is not a
    /// surface particle at the start: whether it is not worn away and is a surface particle of
    /// the body positions after some prefix of the recessions `done` before it (`prior_z`: each
    /// one's body z before it). The record has no step boundaries, so every prefix is tried, the
    /// longest first (the step boundary is among the last few). Only the hull surface exposes
    /// particles.
    fn exposed_after_a_prefix(&self, done: &[u32], prior_z: &[f64], i: usize) -> bool {
        if !self.c.hull_surface || self.worn_away(i) {
            return false;
        }
        let mut body = self.body.clone();
        for m in (1..=done.len()).rev() {
            let live: Vec<bool> = body.iter().map(|b| !self.past_the_back(b.z)).collect();
            if hull_surface(&body, &live)[i] {
                return true;
            }
            body[done[m - 1] as usize].z = prior_z[m - 1];
        }
        false
    }

    /// World positions of all particles, m.
    pub fn world_positions(&self) -> Vec<Vec3> {
        (0..self.body.len()).map(|i| self.center + self.offset_now(i)).collect()
    }

    /// `[fracture.run]` world positions of the particles the hand holds, m, in id order: every
    /// particle but those of a cut-off piece (all of them unless the stick snapped).
    pub fn held_world_positions(&self) -> Vec<Vec3> {
        (0..self.body.len()).filter(|&i| !self.is_cut(i)).map(|i| self.center + self.offset_now(i)).collect()
    }

    /// World position of particle `i`, m.
    pub(super) fn world(&self, i: usize) -> Vec3 {
        self.center + self.offset_now(i)
    }

    /// Particle `i`'s offset from the centre, m (world).
    pub(super) fn offset_of(&self, i: usize) -> Vec3 {
        self.offset_now(i)
    }

    /// The tip's `[u, v]` reference point with the centre at `center`, and its current height.
    pub(super) fn tip_at(&self, center: &Vec3) -> Vec3 {
        let uv = self.c.board.uv(&(center + self.tip_offset));
        Vec3::new(uv[0], uv[1], self.tip().z)
    }

    /// Body-frame positions, m, in id order.
    pub fn body(&self) -> &[Vec3] {
        &self.body
    }

    /// Whether each particle takes part in contact (a surface particle not worn away).
    pub fn active(&self) -> &[bool] {
        &self.active
    }

    /// `[hand.turn]` the stick's axis now (the held one unless it turns).
    pub fn axis_now(&self) -> Vec3 {
        self.frame[2]
    }

    /// `[hand.turn]` the angular velocity now, rad/s.
    pub fn omega_now(&self) -> Vec3 {
        self.omega
    }

    /// `[mass.chalk]` the mass, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Steps taken.
    pub fn steps_taken(&self) -> u64 {
        self.steps_taken
    }

    /// The collision count the next step uses.
    pub fn collisions(&self) -> usize {
        self.prev_collisions
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.body.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.body.is_empty()
    }

    /// `[board.frame]` the board's frame.
    pub fn board(&self) -> &BoardFrame {
        &self.c.board
    }

    /// `[contact.distance]` the signed distance of the stick's centre from the board plane; a
    /// particle's signed distance is `base + height[i]` with `height[i] = dot(offset[i], n)`.
    pub(super) fn base(&self) -> f64 {
        self.c.board.height(&self.center)
    }

    /// `[contact.distance]` particle `i`'s signed distance from the board at `base`.
    pub(super) fn distance(&self, base: f64, i: usize) -> f64 {
        base + self.height_now(i)
    }

    /// Refresh the height order after the particles `moved` changed height (or were worn away):
    /// taken out and put back by binary search when they are few, a full sort otherwise. Both
    /// give the one order of (height, id), so the choice never changes a result.
    pub(super) fn resort(&mut self, moved: &[u32]) {
        if moved.len() * RESORT_FULL_FRACTION > self.by_height.len() + self.rest.len() {
            self.sort_by_height();
            return;
        }
        let mut m = moved.to_vec();
        m.sort_unstable();
        m.dedup();
        self.by_height.retain(|id| m.binary_search(id).is_err());
        if m.iter().any(|&id| self.in_rest[id as usize]) {
            self.rest.retain(|id| m.binary_search(id).is_err());
        }
        for &id in &m {
            let i = id as usize;
            self.in_rest[i] = false;
            if !self.active[i] {
                continue;
            }
            let h = self.height[i];
            if h <= self.sorted_to {
                let pos = self.by_height.partition_point(|&j| self.height[j as usize].total_cmp(&h).then(j.cmp(&id)).is_lt());
                self.by_height.insert(pos, id);
            } else {
                // the rest's bounds stay lower bounds: one that left it only raises its least
                self.put_in_rest(i);
            }
        }
        if self.by_height.is_empty() && !self.rest.is_empty() {
            // every sorted particle left the window: the lowest is in the rest, so the order is
            // built again about it (the first of `by_height` must be the lowest)
            self.sort_by_height();
            return;
        }
        self.refresh_floor();
    }

    pub(super) fn sort_by_height(&mut self) {
        self.widen.set(false);
        let low = (0..self.body.len()).filter(|&i| self.active[i]).map(|i| self.height[i]).fold(f64::INFINITY, f64::min);
        self.sorted_to = low + self.window;
        let mut ids = Vec::with_capacity(self.by_height.len() + 64);
        self.rest.clear();
        self.rest_height = f64::INFINITY;
        self.rest_floor = [f64::INFINITY; TILT_LEVELS];
        for i in 0..self.body.len() {
            self.in_rest[i] = false;
            if !self.active[i] {
                continue;
            }
            let h = self.height[i];
            if h <= self.sorted_to {
                ids.push(i as u32);
            } else {
                self.put_in_rest(i);
            }
        }
        // the order of (height, id), in linear time (crate::num::order)
        self.by_height = crate::num::order::by_key(ids, |i| self.height[i as usize]);
        self.refresh_floor();
    }

    /// `[contact.touching]` how many active particles touch or cross the board at `base`.
    /// Float addition is monotone, so the touching particles are a prefix of `by_height`.
    pub(super) fn touching(&self, base: f64) -> usize {
        let lim = self.c.level + self.c.slack;
        if self.drift == 0.0 {
            let far = self.rest_if(base + self.rest_height <= lim);
            return self.by_height.partition_point(|&i| base + self.height[i as usize] <= lim)
                + far.iter().filter(|&&i| base + self.height[i as usize] <= lim).count();
        }
        self.count_near(base, lim, false)
    }

    /// Whether a turned query of cached-frame limit `x` ([`Stick::admitted`]) could reach a
    /// particle of `rest`.
    fn admits_rest(&self, x: f64) -> bool {
        (self.rest_floor[self.level()] + self.shift) - self.rounding() <= x
    }

    /// `[hand.turn]` how many particles [`Stick::near`] would return, without listing them.
    fn count_near(&self, base: f64, lim: f64, strict: bool) -> usize {
        let x = lim - base + self.rounding();
        let count = self.admitted(x);
        let pass = |&&i: &&u32| {
            let s = self.distance(base, i as usize);
            if strict { s < lim } else { s <= lim }
        };
        self.by_height[..count].iter().filter(pass).count() + self.rest_if(self.admits_rest(x)).iter().filter(pass).count()
    }

    /// `[hand.turn]` the active particles whose signed distance now is at most `lim` (below it,
    /// when `strict`), in id order: a prefix of the height order while the frame is the cached
    /// one; else the prefix the drift bound admits ([`Stick::admitted`]), each tested with its
    /// height now.
    pub(super) fn near(&self, base: f64, lim: f64, strict: bool) -> Vec<u32> {
        let within = |s: f64| if strict { s < lim } else { s <= lim };
        let mut ids: Vec<u32> = if self.drift == 0.0 {
            let count = self.by_height.partition_point(|&i| base + self.height[i as usize] <= lim);
            let far = self.rest_if(base + self.rest_height <= lim);
            self.by_height[..count].iter().chain(far).copied().filter(|&i| within(base + self.height[i as usize])).collect()
        } else {
            // base + floor + shift - round > lim, with a rounding allowance for the sum's order
            let x = lim - base + self.rounding();
            let count = self.admitted(x);
            let far = self.rest_if(self.admits_rest(x));
            self.by_height[..count].iter().chain(far).copied().filter(|&i| within(self.distance(base, i as usize))).collect()
        };
        ids.sort_unstable();
        ids
    }

    /// The lowest active particle (by height now, then id), if any.
    pub(super) fn lowest_id(&self) -> Option<u32> {
        let &first = self.by_height.first()?;
        if self.drift == 0.0 {
            return Some(first);
        }
        // every particle past the admitted prefix is above the first's height now
        let x = self.height_now(first as usize);
        let count = self.admitted(x).max(1);
        let far = self.rest_if(self.admits_rest(x));
        self.by_height[..count]
            .iter()
            .chain(far)
            .copied()
            .min_by(|&a, &b| self.height_now(a as usize).total_cmp(&self.height_now(b as usize)).then(a.cmp(&b)))
    }

    /// The ids of the active particles touching at `base`, in id order.
    pub(super) fn touching_ids(&self, base: f64) -> Vec<u32> {
        self.near(base, self.c.level + self.c.slack, false)
    }

    /// `[wear.patch]` the contact patch when a particle touches the board (none otherwise): the
    /// active particles whose signed distance `s` is below `level + h` (`h` the patch depth), each
    /// with its weight `min(1, (level + h - s) / h)` (`level + h` evaluated once), in id order.
    pub(super) fn patch(&self) -> Vec<(u32, f64)> {
        let base = self.base();
        if self.touching(base) == 0 {
            return Vec::new();
        }
        let (h, lim) = (self.c.patch_depth, self.c.level + self.c.patch_depth);
        self.near(base, lim, true).into_iter().map(|i| (i, ((lim - self.distance(base, i as usize)) / h).min(1.0))).collect()
    }

    /// `[hand.coupling]` `[wear.patch]` the tip's reference point follows the patch's centre of
    /// pressure: its offset from the centre becomes `(sum of w_i o_i) / (sum of w_i)` over the
    /// patch (sums in id order; `o_i` particle i's offset), and is kept while nothing touches.
    pub(super) fn follow_pressure(&mut self, patch: &[(u32, f64)]) {
        if patch.is_empty() {
            return;
        }
        let (mut sum, mut total) = (Vec3::zeros(), 0.0);
        for &(id, w) in patch {
            sum += self.offset_now(id as usize) * w;
            total += w;
        }
        self.tip_offset = sum / total;
    }

    /// `[contact.through]` how many active particles are through the board at `base`.
    pub(super) fn through(&self, base: f64) -> usize {
        let lim = self.c.level - self.c.slack;
        if self.drift == 0.0 {
            let far = self.rest_if(base + self.rest_height <= lim);
            return self.by_height.partition_point(|&i| base + self.height[i as usize] < lim)
                + far.iter().filter(|&&i| base + self.height[i as usize] < lim).count();
        }
        self.count_near(base, lim, true)
    }

    /// `[scene.start]` put the stick in a recorded state: the recessions replayed in order
    /// (each exactly as phase 2 does it, so the body frame is bit-identical to the run that
    /// recorded them), then the centre, velocity, collision count and flags.
    pub fn set_state(&mut self, st: &Start) -> Result<(), StartError> {
        check_ids("start.flagged", &st.flagged, self.body.len())?;
        self.replay_whole(st)?;
        self.resume(st)
    }

    /// `[conformance.batch]` the changes a later `[[start]]` of a batch carries
    /// (`start.receded_new`, `start.work_new_ids` / `start.work_new_j`), replayed on a stick that
    /// holds the previous start's replay (this method's or [`Stick::replay_whole`]'s result, not
    /// a stick that has stepped or resumed since): the recessions as `start.receded` does, each of
    /// a particle active now or exposed by the ones before it in the list, and each listed
    /// work set. The body frame and work are then bit-identical to a replay of the whole lists.
    pub fn replay_changes(&mut self, st: &Start) -> Result<(), StartError> {
        self.replay(st.receded_new.as_deref().unwrap_or_default(), "start.receded_new")?;
        self.set_work(&st.work_new_ids, &st.work_new_j, "start.work_new_ids")
    }

    /// `[conformance.batch]` the first half of [`Stick::set_state`]: the whole state's
    /// recessions and work, replayed on a placed stick, before [`Stick::resume`].
    pub fn replay_whole(&mut self, st: &Start) -> Result<(), StartError> {
        self.replay(&st.receded, "start.receded")?;
        self.set_work(&st.work_ids, &st.work_j, "start.work_ids")
    }

    /// `[scene.start]` recessions replayed in order on the body frame as it is, each of a
    /// particle that is active at that point, then the surface recomputed once.
    fn replay(&mut self, ids: &[u32], key: &'static str) -> Result<(), StartError> {
        check_ids(key, ids, self.body.len())?;
        // the body z of each replayed particle before its recession
        let mut prior_z = Vec::with_capacity(ids.len());
        for (k, &id) in ids.iter().enumerate() {
            let exposed = || self.exposed_after_a_prefix(&ids[..k], &prior_z, id as usize);
            if !self.active[id as usize] && !exposed() {
                return Err(start_error(
                    key,
                    format!(
                        "{key}: particle {id} recedes after it was worn away or while it takes no part in contact ([step.recede.consumed], [particles.surface])"
                    ),
                ));
            }
            prior_z.push(self.body[id as usize].z);
            self.recede_one(id as usize);
        }
        if !ids.is_empty() {
            self.refresh_surface();
        }
        Ok(())
    }

    /// `[scene.start]` the second half of [`Stick::set_state`], after the replay: the flags
    /// (each of an active particle), the collision count, the orientation, spin and tip
    /// reference of a turning stick, the centre and velocity, and the step count.
    pub fn resume(&mut self, st: &Start) -> Result<(), StartError> {
        let n = self.body.len();
        check_ids("start.flagged", &st.flagged, n)?;
        if st.contacts > n as u64 {
            return Err(start_error("start.contacts", format!("start.contacts = {} is more than the scene's {n} particles", st.contacts)));
        }
        if let Some(&id) = st.flagged.iter().find(|&&id| !self.active[id as usize]) {
            return Err(start_error(
                "start.flagged",
                format!("start.flagged: particle {id} is worn away or takes no part in contact, so it cannot be flagged"),
            ));
        }
        self.sort_by_height();
        // [hand.turn] a turning stick's orientation, spin and tip reference (the scene checked
        // that they belong to one)
        if let (Some(e1), Some(e2), Some(a)) = (st.e1, st.e2, st.axis) {
            self.frame = [Vec3::from(e1), Vec3::from(e2), Vec3::from(a)];
            self.derive_all();
        }
        if let Some(w) = st.omega_rad_s {
            self.omega = Vec3::from(w);
        }
        if let Some(t) = st.tip_offset_m {
            self.tip_offset = Vec3::from(t);
        }
        self.center = Vec3::from(st.center_m);
        self.velocity = Vec3::from(st.velocity_m_s);
        self.prev_collisions = st.contacts as usize;
        self.flagged = st.flagged.clone();
        self.steps_taken = st.step;
        Ok(())
    }

    /// `[wear.bond]` the work each listed particle has carried (`start.work_ids` /
    /// `start.work_j`, or a batch's changes), set.
    fn set_work(&mut self, ids: &[u32], work: &[f64], key: &'static str) -> Result<(), StartError> {
        check_ids(key, ids, self.body.len())?;
        if ids.is_empty() {
            return Ok(());
        }
        if self.work.is_empty() {
            return Err(start_error(key, format!("{key}: work is carried only in the wear reading ([wear.bond])")));
        }
        for (&id, &j) in ids.iter().zip(work) {
            self.work[id as usize] = j;
        }
        Ok(())
    }

    /// `[run.finite]` whether the state is finite (and, in a fracture run, the network solved:
    /// `[fracture.conditioning]`).
    pub fn is_finite(&self) -> bool {
        is_finite(&self.center) && is_finite(&self.velocity) && self.fracture_error.is_none()
    }

    /// `[fracture.conditioning]` why a fracture run's network could not be solved, if it could not.
    pub fn fracture_error(&self) -> Option<&FractureError> {
        self.fracture_error.as_ref()
    }

    /// `[fracture.run]` whether particle `i` left the run with a cut-off piece.
    pub fn is_cut(&self, i: usize) -> bool {
        self.cut.get(i).copied().unwrap_or(false)
    }

    /// `[fracture.run]` the elastic network of a fracture run (its broken bonds, its last
    /// solve); None in other runs.
    pub fn network(&self) -> Option<&Network> {
        self.snap.as_deref()
    }

    /// `[fracture.pieces.shown]` the pieces cut off so far, from the tip (the network's pieces
    /// that are not held, `[fracture.pieces]`), each its particles' world positions, m, in id
    /// order, where the piece was cut off: it is left there. Empty unless the stick snapped.
    pub fn cut_off_pieces(&self) -> Vec<Vec<Vec3>> {
        let Some(net) = &self.snap else { return Vec::new() };
        let shape = net.shape();
        net.pieces()
            .iter()
            .filter(|p| !p.held)
            .map(|p| {
                (0..self.body.len())
                    .filter(|&i| self.is_cut(i) && (p.first_station..=p.last_station).contains(&shape.station_of(self.body[i].z)))
                    .map(|i| self.cut_world[i])
                    .collect::<Vec<Vec3>>()
            })
            .filter(|v| !v.is_empty())
            .collect()
    }

    /// `[fracture.run]` the particles of a cut-off piece leave the run: inactive (no contact,
    /// no marks), out of the flagged ids (they recede no more), and the caches derived again in
    /// the frame now; the tip's reference point becomes the lowest particles' centroid of what
    /// the hand holds (`[hand.coupling]`).
    pub(super) fn cut_off(&mut self, ids: &[u32]) {
        for &id in ids {
            self.cut_world[id as usize] = self.world(id as usize);
            self.active[id as usize] = false;
            self.cut[id as usize] = true;
        }
        self.flagged.retain(|&id| !self.cut[id as usize]);
        self.derive_all();
        if !self.by_height.is_empty() {
            self.tip_offset = self.lowest_centroid();
        }
    }
}

fn check_ids(key: &'static str, list: &[u32], n: usize) -> Result<(), StartError> {
    match list.iter().position(|&id| id as usize >= n) {
        Some(k) => Err(start_error(
            key,
            format!("{key}[{k}] = {} is not a particle id: allowed 0..={} (the scene has {n} particles)", list[k], n.saturating_sub(1)),
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::particles::generate;
    use crate::model::turn::turned_frame;

    /// `[hand.turn]` the contact queries of a turned stick read only the prefix the tilt bound
    /// admits, and are exactly what a scan of every particle with its height now gives: through
    /// turns that tilt it up to the rebuild bound and past it, at levels from the tip into it.
    #[test]
    fn queries_of_a_turned_stick_are_exact() {
        let s = crate::write::builtin().to_scene();
        let mut st = Stick::new(&s, &generate(&s.chalk, s.run.reading, s.run.seed));
        let brute = |st: &Stick, base: f64, lim: f64, strict: bool| -> Vec<u32> {
            (0..st.body.len() as u32)
                .filter(|&i| st.active[i as usize])
                .filter(|&i| {
                    let d = base + dot(&st.offset_now(i as usize), &st.c.board.n);
                    if strict { d < lim } else { d <= lim }
                })
                .collect()
        };
        let mut derived = 0;
        for k in 0..40 {
            let phi = Vec3::new(0.004, 0.002 * (k % 3) as f64 - 0.002, 0.001);
            let before = st.ref_frame;
            let frame = turned_frame(&st.frame, &phi);
            st.turn_to(frame, &phi);
            derived += usize::from(st.ref_frame != before);
            let base = st.base();
            let low = (0..st.body.len()).filter(|&i| st.active[i]).map(|i| st.distance(base, i)).fold(f64::INFINITY, f64::min);
            for depth in [0.0, 1e-4, 4e-4, 2e-3] {
                let lim = low + depth;
                assert_eq!(st.near(base, lim, false), brute(&st, base, lim, false), "turn {k}, depth {depth}");
                assert_eq!(st.near(base, lim, true), brute(&st, base, lim, true), "turn {k}, depth {depth}");
                assert_eq!(st.count_near(base, lim, false), brute(&st, base, lim, false).len());
            }
            let lowest = (0..st.body.len() as u32)
                .filter(|&i| st.active[i as usize])
                .min_by(|&a, &b| st.height_now(a as usize).total_cmp(&st.height_now(b as usize)).then(a.cmp(&b)));
            assert_eq!(st.lowest_id(), lowest, "turn {k}");
        }
        assert!((2..40).contains(&derived), "the caches were rebuilt {derived} times");
    }

    /// The height order holds only the particles within its window of the lowest; a query that
    /// could reach past it reads the rest too, so every query is what a scan of every particle
    /// gives: at limits from the tip to past the whole stick, unturned and turned, with a narrow
    /// window (most particles in the rest), through recessions (which move particles between the
    /// two) and after the window widens.
    #[test]
    fn queries_past_the_sorted_window_are_exact() {
        let s = crate::write::builtin().to_scene();
        let mut st = Stick::new(&s, &generate(&s.chalk, s.run.reading, s.run.seed));
        st.window = 3e-4;
        st.sort_by_height();
        assert!(st.rest.len() > st.by_height.len() * 4, "{} sorted, {} in the rest", st.by_height.len(), st.rest.len());
        let scan = |st: &Stick, base: f64, lim: f64, strict: bool| -> Vec<u32> {
            (0..st.body.len() as u32)
                .filter(|&i| st.active[i as usize])
                .filter(|&i| {
                    let d = st.distance(base, i as usize);
                    if strict { d < lim } else { d <= lim }
                })
                .collect()
        };
        let mut reached = 0;
        for k in 0..24 {
            if k % 4 == 1 {
                // recede the lowest few particles (as phase 2 does) and refresh the order
                let mut ids: Vec<u32> = (0..st.body.len() as u32).filter(|&i| st.active[i as usize]).collect();
                ids.sort_by(|&a, &b| st.height[a as usize].total_cmp(&st.height[b as usize]).then(a.cmp(&b)));
                let moved: Vec<u32> = ids.into_iter().take(3 + k).collect();
                for &i in &moved {
                    st.recede_one(i as usize);
                }
                st.resort(&moved);
            }
            if k >= 12 {
                let phi = Vec3::new(0.003, -0.002, 0.001 * k as f64);
                let frame = turned_frame(&st.frame, &phi);
                st.turn_to(frame, &phi);
            }
            if k == 18 {
                st.widen_if_needed();
            }
            let base = st.base();
            let low = (0..st.body.len()).filter(|&i| st.active[i]).map(|i| st.distance(base, i)).fold(f64::INFINITY, f64::min);
            for depth in [0.0, 2e-4, 1e-3, 5e-3, 2e-2, 0.2] {
                let lim = low + depth;
                st.widen.set(false);
                let near = st.near(base, lim, false);
                reached += usize::from(st.widen.get());
                assert_eq!(near, scan(&st, base, lim, false), "step {k}, depth {depth}");
                assert_eq!(st.near(base, lim, true), scan(&st, base, lim, true), "step {k}, depth {depth}");
                assert_eq!(st.count_near(base, lim, false), scan(&st, base, lim, false).len(), "step {k}, depth {depth}");
                if st.drift == 0.0 {
                    let (level, slack) = (st.c.level, st.c.slack);
                    let b = base + (level + slack - lim);
                    assert_eq!(st.touching(b), scan(&st, b, level + slack, false).len(), "step {k}, depth {depth}");
                    assert_eq!(st.touching_ids(b), scan(&st, b, level + slack, false), "step {k}, depth {depth}");
                    let b = base + (level - slack - lim);
                    assert_eq!(st.through(b), scan(&st, b, level - slack, true).len(), "step {k}, depth {depth}");
                }
            }
            let lowest = (0..st.body.len() as u32)
                .filter(|&i| st.active[i as usize])
                .min_by(|&a, &b| st.height_now(a as usize).total_cmp(&st.height_now(b as usize)).then(a.cmp(&b)));
            assert_eq!(st.lowest_id(), lowest, "step {k}");
        }
        assert!(reached > 20, "only {reached} queries read the rest");
        assert!(st.window > 3e-4, "the window widened: {}", st.window);
    }
}
