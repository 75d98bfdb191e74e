//! Runs a scene: plan, particles, steps, board, trace (`[run.loop]`). The caller drives the
//! steps (so the CLI can show progress); the library keeps no clock.

use serde::Serialize;

use crate::board::Marks;
use crate::particles::{ParticleField, generate};
use crate::plan::{Plan, plan};
use crate::scene::Scene;
use crate::step::{StepRecord, Stick};
use crate::trace::{Header, Initial, TRACE_VERSION, Units};
use crate::vec::Vec3;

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
    /// False if any non-finite value appeared (the run then stops).
    pub finite: bool,
    /// Particles, and those that take part in contact.
    pub particles: usize,
    /// Surface particles.
    pub surface_particles: usize,
    /// The chalk's mass, kg.
    pub mass_kg: f64,
    /// `literal` or `physical`.
    pub reading: String,
}

/// A run in progress.
#[derive(Debug, Clone)]
pub struct Simulation {
    scene: Scene,
    plan: Plan,
    field: ParticleField,
    stick: Stick,
    marks: Marks,
    initial: Initial,
    steps: u64,
    summary: Summary,
    crossing_sum: f64,
}

impl Simulation {
    /// Set up a run of a validated scene.
    pub fn new(scene: &Scene) -> Simulation {
        let plan = plan(scene);
        let field = generate(&scene.chalk, scene.run.reading, scene.run.seed);
        let stick = Stick::new(scene, &field);
        let initial = Initial {
            step: 0,
            t: 0.0,
            center: [stick.center.x, stick.center.y, stick.center.z],
            velocity: [stick.velocity.x, stick.velocity.y, stick.velocity.z],
            contacts: stick.prev_collisions,
        };
        let surface = field.surface.iter().filter(|&&s| s).count();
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
            particles: field.len(),
            surface_particles: surface,
            mass_kg: stick.mass,
            reading: scene.run.reading.as_str().to_string(),
        };
        Simulation {
            scene: scene.clone(),
            plan,
            steps: scene.steps(),
            field,
            stick,
            marks: Marks::default(),
            initial,
            summary,
            crossing_sum: 0.0,
        }
    }

    /// The plan of this run.
    pub fn plan(&self) -> &Plan {
        &self.plan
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
            mass_kg: self.stick.mass,
            particles: self.summary.particles,
            surface_particles: self.summary.surface_particles,
            initial: self.initial.clone(),
        }
    }

    /// Steps the run will take.
    pub fn total_steps(&self) -> u64 {
        self.steps
    }

    /// Whether the run is over (all steps taken, or stopped on a non-finite value).
    pub fn done(&self) -> bool {
        self.stick.steps_taken >= self.steps || !self.summary.finite
    }

    /// Take one step; `None` when the run is over.
    pub fn step(&mut self) -> Option<StepRecord> {
        if self.done() {
            return None;
        }
        let last = self.stick.steps_taken + 1 == self.steps;
        let rec = self.stick.step(last);
        let frame = self.stick.board_frame();
        for m in &rec.marks {
            self.marks.add(&Vec3::from(*m), &frame);
        }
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
        s.crossing_per_step_mean = self.crossing_sum / rec.step as f64;
        let forces_finite = rec.f_net.iter().chain(&rec.f_friction).chain(&rec.f_normal).all(|x| x.is_finite());
        if !self.stick.is_finite() || !forces_finite {
            s.finite = false;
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

    /// Marks so far, in board coordinates.
    pub fn marks(&self) -> &Marks {
        &self.marks
    }

    /// The stick's current state.
    pub fn stick(&self) -> &Stick {
        &self.stick
    }

    /// The scene being run.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The generated particle field (initial, body frame).
    pub fn field(&self) -> &ParticleField {
        &self.field
    }

    /// Board coordinates of the stick's initial centre projected on the board (where an empty
    /// raster is centred).
    pub fn initial_uv(&self) -> [f64; 2] {
        let (o, u, v) = self.stick.board_frame();
        let c = Vec3::from(self.initial.center) - o;
        [crate::vec::dot(&c, &u), crate::vec::dot(&c, &v)]
    }
}

/// The worn stick's mesh: the convex hull of the particles' current world positions
/// (`[output.mesh]`), with the scene's kernel.
#[derive(Debug, Clone)]
pub struct StickMesh {
    /// Particle world positions, m, in particle order.
    pub points: Vec<[f64; 3]>,
    /// The hull over them.
    pub hull: crate::geom::hull::Hull,
    /// Kernel name.
    pub kernel: &'static str,
}

impl Simulation {
    /// `[output.mesh]` the convex hull of the stick as it is now.
    pub fn mesh(&self) -> Result<StickMesh, crate::geom::hull::HullError> {
        use crate::geom::hull::convex_hull;
        use crate::geom::predicates::{Exact, Float, Kernel};
        let points: Vec<[f64; 3]> = self.stick().world_positions().iter().map(|p| [p.x, p.y, p.z]).collect();
        let (hull, kernel) = if self.scene().output.mesh_exact {
            (convex_hull::<Exact>(&points)?, Exact::NAME)
        } else {
            (convex_hull::<Float>(&points)?, Float::NAME)
        };
        Ok(StickMesh { points, hull, kernel })
    }
}
