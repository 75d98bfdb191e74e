//! Runs a scene: plan, particles, steps, board, trace (`[run.loop]`). The caller drives the
//! steps (so the CLI can show progress); the library keeps no clock.

mod estimate;
mod mesh;
mod plan;

use serde::Serialize;

use crate::model::Deposit;
use crate::model::StepRecord;
use crate::model::{Deposits, Marks};
use crate::model::{ParticleField, generate};
use crate::model::{ReachError, reach_m, reachable, stability_warning};
use crate::model::{Reading, Start, ValidScene};
use crate::model::{StartError, Stick};
use crate::num::vec::Vec3;
use crate::trace::{Header, Initial, TRACE_VERSION, Units};
pub use estimate::{Estimate, estimate};
pub use mesh::StickMesh;
pub use plan::{Plan, Stage, StageId, plan};

/// `[output.writing]` what a run wrote: the quantities of the wear study and of `summary.json`
/// for writing runs.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct WritingSummary {
    /// Volume worn off the stick, m^3: the chalk laid on the board (wear reading), or the
    /// recessions times the volume one removes (`[wear.volume]`; the paper's readings).
    pub worn_volume_m3: f64,
    /// The tangential path of the stick while it touched the board, m.
    pub sliding_distance_m: f64,
    /// Work done against friction, J.
    pub friction_work_j: f64,
    /// Sliding distance over the time the stick touched, m/s.
    pub mean_speed_m_s: f64,
    /// Largest distance between the hand's target and the tip while pressing, m (with a hand).
    pub hand_lag_max_m: Option<f64>,
    /// `[board.coverage]` the board area that shows chalk over the area the tip swept.
    pub coverage: Option<f64>,
    /// Time the stick touched the board, s.
    pub touching_s: f64,
    /// The mean normal force while touching, N: the load of Archard's law.
    pub mean_normal_n: f64,
}

/// Running totals behind [`WritingSummary`].
#[derive(Debug, Clone, Default)]
struct Writing {
    sliding_m: f64,
    friction_work_j: f64,
    touching_s: f64,
    normal_impulse_n_s: f64,
    worn_m3: f64,
    hand_lag_max_m: Option<f64>,
}

/// Why a valid scene cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The `[start]` state does not fit the scene's particle field (`[scene.start]`).
    #[error(transparent)]
    Start(#[from] StartError),
    /// The trajectory could overflow binary64 (`[num.stability]`).
    #[error(transparent)]
    Unreachable(#[from] ReachError),
}

/// Totals of a run (the library's part of `summary.json`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Summary {
    /// Steps taken.
    pub steps: u64,
    /// Marks made.
    pub marks: u64,
    /// Bonds broken.
    pub broken: u64,
    /// Particles receded.
    pub receded: u64,
    /// Push-out corrections.
    pub corrections: u64,
    /// The most push-out corrections in one step.
    pub max_correction_iterations: u32,
    /// Steps in which the correction bound was hit.
    pub correction_bound_hits: u64,
    /// Mean particles through the board per step.
    pub crossing_per_step_mean: f64,
    /// Most particles through the board in one step.
    pub crossing_per_step_max: usize,
    /// False if any non-finite value appeared, or the stick left the reach of its forces (the
    /// run then stops).
    pub finite: bool,
    /// `[run.finite]` `[num.stability]` when the run stopped because a held stick went farther
    /// from where it started than the scene's forces can carry it (`reach_m`, a grip whose
    /// explicit integration is unstable): that distance, m. Absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_reach_m: Option<f64>,
    /// Particles, and those that take part in contact.
    pub particles: usize,
    /// Surface particles.
    pub surface_particles: usize,
    /// The chalk's mass, kg.
    pub mass_kg: f64,
    /// `literal` or `physical`.
    pub reading: String,
}

impl Summary {
    /// `[run.finite]` why a run that is not finite stopped, for a message after "the run stopped
    /// at step N": on a non-finite value, or when the held stick left the reach of its forces.
    pub fn stop_reason(&self) -> String {
        match self.left_reach_m {
            Some(d) => format!(
                "when the held stick was {d:e} m from its start, farther than the hand and gravity can carry it ([num.stability]): the grip's integration ran off"
            ),
            None => "on a non-finite value".to_string(),
        }
    }
}

/// A run in progress.
#[derive(Clone)]
pub struct Simulation {
    scene: ValidScene,
    plan: Plan,
    field: ParticleField,
    stick: Stick,
    marks: Marks,
    deposits: Deposits,
    writing: Writing,
    initial: Initial,
    steps: u64,
    stop: u64,
    field_hash: String,
    summary: Summary,
    crossing_sum: f64,
    /// `[run.finite]` with a hand, the farthest the stick may be from its start: the reach of
    /// `[num.stability]` plus the push-out of a stick that starts through the board
    /// (`[step.pushout]`), which can move it by its own size (its length and diameter, twice).
    hand_reach: Option<f64>,
}

impl std::fmt::Debug for Simulation {
    /// A short account (the field and the stick run to millions of particles).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("scene_hash", &self.scene.hash())
            .field("step", &self.stick.steps_taken())
            .field("stop", &self.stop)
            .field("summary", &self.summary)
            .finish_non_exhaustive()
    }
}

/// `[conformance.batch]` the starts of a batch set up one after another, each from the replay of
/// the one before it: a start that carries its changes (`start.receded_new`) is replayed on the
/// previous start's body frame and work, so a batch of k starts costs one field and k small
/// replays, not k whole ones. A start that carries its whole state begins again from a placed
/// stick (the field is generated again only when the chalk, reading or seed differ).
#[derive(Default)]
pub struct Batch {
    /// The scene whose field and replay are kept, its field and its stick after the replay
    /// (before the motion state of `[scene.start]`).
    kept: Option<(ValidScene, ParticleField, Stick)>,
}

impl Batch {
    /// An empty batch: its first start must carry its whole state.
    pub fn new() -> Batch {
        Batch::default()
    }

    /// Set up the run of the next start of the batch, `scene` (a scene with a `[start]`; without
    /// one, an ordinary run). The error names the `[start]` key that does not fit. The header of
    /// a run from a start that carries its changes lists no recessions and no work as
    /// `initial.receded` and `initial.work` (a batch prints its first start's header alone).
    pub fn next(&mut self, scene: &ValidScene) -> Result<Simulation, RunError> {
        let Some(st) = &scene.start else { return Simulation::new(scene) };
        // the field depends on the chalk, reading and seed ([particles.order]); a kept stick on
        // every key but the start (its constants, board, hand and run)
        let field_of = |s: &ValidScene| s.chalk == scene.chalk && s.run.reading == scene.run.reading && s.run.seed == scene.run.seed;
        let same = |s: &ValidScene| s.same_but_start(scene);
        if st.receded_new.is_some() {
            let Some((_, field, base)) = self.kept.as_mut().filter(|(s, _, _)| same(s)) else {
                let message =
                    "start.receded_new: the changes of a [[start]] need the previous [[start]] of the same scene ([conformance.batch])"
                        .to_string();
                return Err(StartError { key: "start.receded_new", message }.into());
            };
            if let Err(e) = base.replay_changes(st) {
                // a replay that stopped part way is no state to go on from
                self.kept = None;
                return Err(e.into());
            }
            let mut stick = base.clone();
            stick.resume(st)?;
            return Ok(Simulation::assemble(scene, field.clone(), stick));
        }
        let field = match self.kept.take() {
            Some((s, f, _)) if field_of(&s) => f,
            _ => generate(&scene.chalk, scene.run.reading, scene.run.seed),
        };
        let mut base = Stick::new(scene, &field);
        reachable(scene, base.mass())?;
        base.replay_whole(st)?;
        let mut stick = base.clone();
        stick.resume(st)?;
        let sim = Simulation::assemble(scene, field.clone(), stick);
        self.kept = Some((scene.clone(), field, base));
        Ok(sim)
    }
}

impl Simulation {
    /// Set up a run: generate the field (`[run.loop]`), place it, resume from `[start]` if the
    /// scene has one. The error names the `[start]` key that does not fit the field, or the
    /// reach guard (`[num.stability]`).
    pub fn new(scene: &ValidScene) -> Result<Simulation, RunError> {
        let field = generate(&scene.chalk, scene.run.reading, scene.run.seed);
        Simulation::with_field(scene, field)
    }

    /// Set up a run on a field generated earlier for the same scene (teacher forcing reuses one).
    pub fn with_field(scene: &ValidScene, field: ParticleField) -> Result<Simulation, RunError> {
        let mut stick = Stick::new(scene, &field);
        reachable(scene, stick.mass())?;
        if let Some(st) = &scene.start {
            stick.set_state(st)?;
        }
        Ok(Simulation::assemble(scene, field, stick))
    }

    /// A run of `scene` on `field`, its stick placed and in the start state.
    fn assemble(scene: &ValidScene, field: ParticleField, stick: Stick) -> Simulation {
        let plan = plan(scene);
        let initial = Initial {
            step: stick.steps_taken(),
            t: stick.steps_taken() as f64 * scene.run.timestep_s,
            center: [stick.center.x, stick.center.y, stick.center.z],
            velocity: [stick.velocity.x, stick.velocity.y, stick.velocity.z],
            contacts: stick.collisions(),
            flagged: stick.flagged.clone(),
            receded: scene.start.as_ref().map(|s| s.receded.clone()).unwrap_or_default(),
            work: scene.start.as_ref().map(|s| s.work_ids.iter().copied().zip(s.work_j.iter().copied()).collect()).unwrap_or_default(),
            frame: scene.start.as_ref().and_then(|s| Some([s.e1?, s.e2?, s.axis?])),
            omega: scene.start.as_ref().and_then(|s| s.omega_rad_s),
            tip_offset: scene.start.as_ref().and_then(|s| s.tip_offset_m),
        };
        let stop = match &scene.start {
            Some(Start { step, steps: Some(k), .. }) => step + k,
            _ => scene.steps(),
        };
        let surface = field.surface.iter().filter(|&&s| s).count();
        let c = &scene.chalk;
        let hand_reach = scene.hand.as_ref().map(|_| reach_m(scene, stick.mass()) + 2.0 * (c.length_m + 2.0 * c.radius_m));
        let summary = Summary {
            steps: 0,
            marks: 0,
            broken: 0,
            receded: 0,
            corrections: 0,
            max_correction_iterations: 0,
            correction_bound_hits: 0,
            crossing_per_step_mean: 0.0,
            crossing_per_step_max: 0,
            finite: stick.is_finite(),
            left_reach_m: None,
            particles: field.len(),
            surface_particles: surface,
            mass_kg: stick.mass(),
            reading: scene.run.reading.as_str().to_string(),
        };
        Simulation {
            scene: scene.clone(),
            plan,
            steps: scene.steps(),
            stop,
            field_hash: field_hash(&field),
            field,
            stick,
            marks: Marks::default(),
            deposits: if scene.run.reading == Reading::Wear {
                Deposits::with_texture(crate::model::texture_of(scene))
            } else {
                Deposits::default()
            },
            writing: Writing::default(),
            initial,
            summary,
            crossing_sum: 0.0,
            hand_reach,
        }
    }

    /// `[scene.warnings]` `[num.stability]` the scene's warnings and the timestep limit's.
    pub fn warnings(&self) -> Vec<(&'static str, String)> {
        let mut w = self.scene.warnings();
        w.extend(stability_warning(&self.scene, self.stick.mass()));
        w
    }

    /// `[output.mesh]` the convex hull of the stick as it is now.
    pub fn mesh(&self) -> Result<StickMesh, crate::geom::HullError> {
        mesh::stick_mesh(self.stick.held_world_positions(), self.scene.output.mesh_kernel)
    }

    /// The plan of this run.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// `[plan.records-only]` a run whose caller keeps its records only (`chalk trace`): the board's
    /// deposits and image are left out (no strips are laid, no contact level is found), which no
    /// record reads, so the records are the same; the summary then has no `coverage`. Call it
    /// before the first step.
    pub fn records_only(mut self) -> Simulation {
        for st in &mut self.plan.stages {
            if matches!(st.id, StageId::BoardDeposits | StageId::BoardRaster) && st.kept {
                st.kept = false;
                st.why = "the caller keeps the records only (chalk trace): no deposit map, no image".to_string();
            }
        }
        self.stick.leave_out_strips();
        self.deposits = Deposits::default();
        self
    }

    /// The trace header.
    pub fn header(&self) -> Header {
        Header {
            format: "chalk-trace".to_string(),
            version: TRACE_VERSION,
            units: Units { length: "m".into(), time: "s".into(), force: "N".into(), velocity: "m/s".into(), mass: "kg".into() },
            scene_hash: self.scene.hash(),
            seed: self.scene.run.seed,
            reading: self.scene.run.reading.as_str().to_string(),
            steps: self.steps,
            timestep_s: self.scene.run.timestep_s,
            mass_kg: self.stick.mass(),
            particles: self.summary.particles,
            surface_particles: self.summary.surface_particles,
            field_hash: self.field_hash.clone(),
            initial: self.initial.clone(),
        }
    }

    /// Steps the run has in all (`[run.steps]`), counted from step 0.
    pub fn total_steps(&self) -> u64 {
        self.steps
    }

    /// The step after which this simulation stops: the run's last, or `start.step +
    /// start.steps`.
    pub fn stop_step(&self) -> u64 {
        self.stop
    }

    /// Whether the run is over (all steps taken, or stopped on a non-finite value).
    pub fn done(&self) -> bool {
        self.stick.steps_taken() >= self.stop || !self.summary.finite
    }

    /// Take one step; `None` when the run is over.
    pub fn step(&mut self) -> Option<StepRecord> {
        if self.done() {
            return None;
        }
        let last = self.stick.steps_taken() + 1 == self.steps;
        let rec = self.stick.step(last);
        for m in &rec.marks {
            self.marks.add(&Vec3::from(*m), self.stick.board());
        }
        self.record_writing(&rec);
        let s = &mut self.summary;
        s.steps = rec.step;
        s.marks += rec.marks.len() as u64;
        s.broken += rec.broken.len() as u64;
        s.receded += rec.receded.len() as u64;
        s.corrections += u64::from(rec.corrections);
        s.max_correction_iterations = s.max_correction_iterations.max(rec.corrections);
        s.correction_bound_hits += u64::from(rec.correction_bound_hit);
        s.crossing_per_step_max = s.crossing_per_step_max.max(rec.crossing);
        self.crossing_sum += rec.crossing as f64;
        s.crossing_per_step_mean = self.crossing_sum / (rec.step - self.initial.step) as f64;
        let forces_finite = rec.f_net.iter().chain(&rec.f_friction).chain(&rec.f_normal).all(|x| x.is_finite());
        // [run.finite] what the summary reports of the writing is a result too: a worn volume or
        // a friction work that overflowed is not a success
        let w = &self.writing;
        let writing_finite = w.worn_m3.is_finite() && w.friction_work_j.is_finite() && w.sliding_m.is_finite();
        if !self.stick.is_finite() || !forces_finite || !writing_finite {
            s.finite = false;
        }
        // [run.finite] a held stick farther from its start than the hand and gravity can carry it
        // within the run (`[num.stability]`'s reach) has left every bound the model keeps: a
        // grip whose explicit integration is unstable runs off towards overflow, and a result
        // on its way there is not a success even while its numbers are finite
        if let Some(reach) = self.hand_reach
            && s.finite
        {
            let d = crate::num::vec::norm(&(self.stick.center - Vec3::from(self.initial.center)));
            if d > reach {
                s.finite = false;
                s.left_reach_m = Some(d);
            }
        }
        Some(rec)
    }

    /// Run every remaining step, collecting the records.
    pub fn run_to_end(&mut self) -> Vec<StepRecord> {
        let mut out = Vec::new();
        while let Some(r) = self.step() {
            out.push(r);
        }
        out
    }

    /// Totals so far.
    pub fn summary(&self) -> &Summary {
        &self.summary
    }

    /// `[wear.deposit]` the chalk on the board so far.
    pub fn deposits(&self) -> &Deposits {
        &self.deposits
    }

    /// `[output.writing]` what the run wrote so far.
    pub fn writing(&self) -> WritingSummary {
        let w = &self.writing;
        let wear = self.stick.wear();
        let worn = if self.scene.run.reading == Reading::Wear { w.worn_m3 } else { self.summary.receded as f64 * wear.volume_m3 };
        WritingSummary {
            worn_volume_m3: worn,
            sliding_distance_m: w.sliding_m,
            friction_work_j: w.friction_work_j,
            mean_speed_m_s: if w.touching_s > 0.0 { w.sliding_m / w.touching_s } else { 0.0 },
            hand_lag_max_m: w.hand_lag_max_m,
            coverage: self.deposits.coverage(),
            touching_s: w.touching_s,
            mean_normal_n: if w.touching_s > 0.0 { w.normal_impulse_n_s / w.touching_s } else { 0.0 },
        }
    }

    /// Add one step to the writing totals and the board's deposits.
    fn record_writing(&mut self, rec: &StepRecord) {
        let e = &rec.extra;
        let w = &mut self.writing;
        w.friction_work_j += e.friction_work_j;
        w.worn_m3 += e.worn_m3;
        if e.touching > 0 {
            w.sliding_m += e.slip_m;
            w.touching_s += self.scene.run.timestep_s;
            w.normal_impulse_n_s += crate::num::vec::norm(&Vec3::from(rec.f_normal)) * self.scene.run.timestep_s;
        }
        if let Some(lag) = e.hand_lag_m {
            w.hand_lag_max_m = Some(w.hand_lag_max_m.map_or(lag, |m: f64| m.max(lag)));
        }
        if !self.plan.keeps(StageId::BoardDeposits) {
            return;
        }
        for d in &e.swept {
            self.deposits.sweep(d);
        }
        for d in &e.deposits {
            if self.scene.run.reading == Reading::Wear {
                self.deposits.lay(d);
            } else {
                self.deposits.add(d);
            }
        }
        if self.scene.run.reading != Reading::Wear {
            // [board.coverage] the paper's readings lay one particle's volume at each mark
            let wear = *self.stick.wear();
            for m in &rec.marks {
                let uv = self.stick.board().uv(&Vec3::from(*m));
                let r = self.scene.chalk.particle_radius_m;
                self.deposits.add(&Deposit { from: uv, to: uv, volume_m3: wear.volume_m3, width_m: 2.0 * r, level: f64::NEG_INFINITY });
            }
        }
    }

    /// Marks so far, in board coordinates.
    pub fn marks(&self) -> &Marks {
        &self.marks
    }

    /// The stick's current state.
    pub fn stick(&self) -> &Stick {
        &self.stick
    }

    /// The scene being run.
    pub fn scene(&self) -> &ValidScene {
        &self.scene
    }

    /// The generated particle field (initial, body frame).
    pub fn field(&self) -> &ParticleField {
        &self.field
    }

    /// Board coordinates of the stick's initial centre projected on the board (where an empty
    /// raster is centred).
    pub fn initial_uv(&self) -> [f64; 2] {
        self.stick.board().uv(&Vec3::from(self.initial.center))
    }

    /// `board.png`'s pixels: in the wear reading the chalk laid on the board
    /// (`[board.deposit]`), in the paper's readings its marks as discs of the particle radius
    /// (`[board.raster]`), around [`Simulation::initial_uv`] when there are none.
    pub fn board_raster(&self) -> crate::model::Raster {
        if self.scene.run.reading == crate::model::Reading::Wear {
            self.deposits.raster(self.initial_uv())
        } else {
            self.marks.raster(self.scene.chalk.particle_radius_m, self.initial_uv())
        }
    }
}

/// `[trace.field_hash]` SHA-256 over the field's particles in id order: for each, the
/// little-endian bytes of its body-frame x, y, z (binary64) and one byte, 1 if it takes part in
/// contact; lowercase hex.
pub fn field_hash(field: &ParticleField) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for (b, &s) in field.body.iter().zip(&field.surface) {
        for x in [b.x, b.y, b.z] {
            h.update(x.to_le_bytes());
        }
        h.update([u8::from(s)]);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::vec::Vec3;

    /// `[num.stability]` a run stops at the first step that leaves the stick's state (or a force)
    /// non-finite: that step is recorded, the summary says `finite: false`, and there is no next
    /// step. A stick placed at NaN (the state no valid scene reaches: the reach guard refuses
    /// those) feels only finite forces (no contact is found), so the state alone decides.
    #[test]
    fn a_non_finite_state_ends_the_run() {
        let scene = crate::model::Scene::paper();
        let mut sim = Simulation::new(&scene).unwrap();
        assert!(sim.step().is_some() && sim.summary().finite);
        sim.stick.center = Vec3::new(f64::NAN, 0.0, 0.0);
        let rec = sim.step().expect("the step that goes non-finite is taken");
        assert!(rec.f_net.iter().chain(&rec.f_friction).chain(&rec.f_normal).all(|x| x.is_finite()), "{rec:?}");
        assert_eq!((rec.step, sim.summary().finite, sim.summary().steps), (2, false, 2));
        assert!(sim.done() && sim.step().is_none());
        // and a finite run stays so to its end
        let mut fine = Simulation::new(&scene).unwrap();
        assert_eq!(fine.run_to_end().len() as u64, scene.steps());
        assert!(fine.summary().finite);
    }
}
