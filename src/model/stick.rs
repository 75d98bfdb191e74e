//! The stick between steps: the particle field placed in the world (paper section 2,
//! `[place.transform]`), its centre and velocity, its mass, which particles take part in
//! contact, and the contact queries the four phases (`super::step`) ask. The body frame and the
//! caches derived from it (offsets, heights, the height order) change together, only here.

use crate::model::board::BoardFrame;
use crate::model::hand::{HandInput, HandPlan};
use crate::model::particles::{self, ParticleField, hull_surface};
use crate::model::scene::{Reading, Representation, Scene, Start};
use crate::model::wear::WearModel;
use crate::num::vec::{Vec3, combine, dot, is_finite, orthonormal_basis};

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
    // derived per particle from `body`
    offset: Vec<Vec3>,
    height: Vec<f64>,
    by_height: Vec<u32>,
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
}

/// What moves the stick (`[motion.applied]` or `[hand.coupling]`).
#[derive(Debug, Clone)]
pub(super) enum Driver {
    /// The paper's applied force, piecewise linear in time.
    Keyframes(Vec<[f64; 4]>),
    /// A hand following strokes.
    Hand(Box<HandPlan>),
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
            offset: Vec::new(),
            height: Vec::new(),
            by_height: Vec::new(),
        };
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
        let h = match self.by_height.first() {
            Some(&i) => self.distance(self.base(), i as usize) - self.c.level,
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

    /// Offsets and heights of every particle from the body frame, then the height order.
    fn derive_all(&mut self) {
        let c = &self.c;
        self.offset = self.body.iter().map(|b| combine(&c.e1, &c.e2, &c.axis, b)).collect();
        self.height = self.offset.iter().map(|q| dot(q, &c.board.n)).collect();
        self.sort_by_height();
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
        self.offset[i] = combine(&self.c.e1, &self.c.e2, &self.c.axis, &self.body[i]);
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
        let live: Vec<bool> = (0..self.body.len()).map(|k| !self.worn_away(k)).collect();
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
        self.offset.iter().map(|q| self.center + q).collect()
    }

    /// World position of particle `i`, m.
    pub(super) fn world(&self, i: usize) -> Vec3 {
        self.center + self.offset[i]
    }

    /// Particle `i`'s offset from the centre, m (world).
    pub(super) fn offset_of(&self, i: usize) -> Vec3 {
        self.offset[i]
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
        base + self.height[i]
    }

    /// Refresh the height order after the particles `moved` changed height (or were worn away):
    /// taken out and put back by binary search when they are few, a full sort otherwise. Both
    /// give the one order of (height, id), so the choice never changes a result.
    pub(super) fn resort(&mut self, moved: &[u32]) {
        if moved.len() * RESORT_FULL_FRACTION > self.by_height.len() {
            self.sort_by_height();
            return;
        }
        let mut m = moved.to_vec();
        m.sort_unstable();
        m.dedup();
        self.by_height.retain(|id| m.binary_search(id).is_err());
        for &id in &m {
            if self.active[id as usize] {
                let h = self.height[id as usize];
                let pos = self.by_height.partition_point(|&j| self.height[j as usize].total_cmp(&h).then(j.cmp(&id)).is_lt());
                self.by_height.insert(pos, id);
            }
        }
    }

    pub(super) fn sort_by_height(&mut self) {
        let mut ids: Vec<u32> = (0..self.body.len() as u32).filter(|&i| self.active[i as usize]).collect();
        ids.sort_by(|&a, &b| self.height[a as usize].total_cmp(&self.height[b as usize]).then(a.cmp(&b)));
        self.by_height = ids;
    }

    /// `[contact.touching]` how many active particles touch or cross the board at `base`.
    /// Float addition is monotone, so the touching particles are a prefix of `by_height`.
    pub(super) fn touching(&self, base: f64) -> usize {
        let lim = self.c.level + self.c.slack;
        self.by_height.partition_point(|&i| base + self.height[i as usize] <= lim)
    }

    /// The lowest active particle (by height, then id), if any.
    pub(super) fn lowest_id(&self) -> Option<&u32> {
        self.by_height.first()
    }

    /// The ids of the `count` lowest active particles, in id order.
    pub(super) fn lowest_by_id(&self, count: usize) -> Vec<u32> {
        let mut ids = self.by_height[..count].to_vec();
        ids.sort_unstable();
        ids
    }

    /// `[contact.through]` how many active particles are through the board at `base`.
    pub(super) fn through(&self, base: f64) -> usize {
        let lim = self.c.level - self.c.slack;
        self.by_height.partition_point(|&i| base + self.height[i as usize] < lim)
    }

    /// `[scene.start]` put the stick in a recorded state: the recessions replayed in order
    /// (each exactly as phase 2 does it, so the body frame is bit-identical to the run that
    /// recorded them), then the centre, velocity, collision count and flags.
    pub fn set_state(&mut self, st: &Start) -> Result<(), StartError> {
        let n = self.body.len();
        check_ids("start.flagged", &st.flagged, n)?;
        check_ids("start.receded", &st.receded, n)?;
        if st.contacts > n as u64 {
            return Err(start_error("start.contacts", format!("start.contacts = {} is more than the scene's {n} particles", st.contacts)));
        }
        // the body z of each replayed particle before its recession
        let mut prior_z = Vec::with_capacity(st.receded.len());
        for (k, &id) in st.receded.iter().enumerate() {
            let exposed = || self.exposed_after_a_prefix(&st.receded[..k], &prior_z, id as usize);
            if !self.active[id as usize] && !exposed() {
                return Err(start_error(
                    "start.receded",
                    format!(
                        "start.receded: particle {id} recedes after it was worn away or while it takes no part in contact ([step.recede.consumed], [particles.surface])"
                    ),
                ));
            }
            prior_z.push(self.body[id as usize].z);
            self.recede_one(id as usize);
        }
        if !st.receded.is_empty() {
            self.refresh_surface();
        }
        if let Some(&id) = st.flagged.iter().find(|&&id| !self.active[id as usize]) {
            return Err(start_error(
                "start.flagged",
                format!("start.flagged: particle {id} is worn away or takes no part in contact, so it cannot be flagged"),
            ));
        }
        self.sort_by_height();
        self.set_work(st)?;
        self.center = Vec3::from(st.center_m);
        self.velocity = Vec3::from(st.velocity_m_s);
        self.prev_collisions = st.contacts as usize;
        self.flagged = st.flagged.clone();
        self.steps_taken = st.step;
        Ok(())
    }

    /// `[wear.bond]` the work each particle has carried, from `start.work_ids` / `start.work_j`.
    fn set_work(&mut self, st: &Start) -> Result<(), StartError> {
        check_ids("start.work_ids", &st.work_ids, self.body.len())?;
        if st.work_ids.is_empty() {
            return Ok(());
        }
        if self.work.is_empty() {
            return Err(start_error(
                "start.work_ids",
                "start.work_ids: work is carried only in the wear reading ([wear.bond])".to_string(),
            ));
        }
        for (&id, &j) in st.work_ids.iter().zip(&st.work_j) {
            self.work[id as usize] = j;
        }
        Ok(())
    }

    /// `[run.finite]` whether the state is finite.
    pub fn is_finite(&self) -> bool {
        is_finite(&self.center) && is_finite(&self.velocity)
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
