//! What a finished run is measured by (`[study.stability]`, `[study.convergence]`), and why a
//! study's case may not run: what the studies share.

use serde::Serialize;

use crate::model::{SceneErrors, ValidScene};
use crate::num::vec::{Vec3, norm};
use crate::sim::{RunError, Simulation};

/// Why a study case did not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// The case's scene is not valid.
    #[error(transparent)]
    Scene(#[from] SceneErrors),
    /// The scene cannot be run.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The study's stroke cannot be laid out.
    #[error(transparent)]
    Write(#[from] crate::write::WriteError),
}

/// What a finished run is measured by.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Steps the scene asks for.
    pub steps: u64,
    /// Steps taken (fewer when the run stopped on a non-finite value).
    pub steps_taken: u64,
    /// Every value stayed finite (and a held stick within its reach, `[run.finite]`).
    pub finite: bool,
    /// `[run.finite]` how far from its start a held stick was when it left the reach of its
    /// forces and the run stopped; None otherwise.
    pub left_reach_m: Option<f64>,
    /// The most push-out corrections in one step.
    pub max_corrections: u32,
    /// Steps in which the correction bound was hit.
    pub bound_hits: u64,
    /// Particles through the board per step, mean and max.
    pub crossing_mean: f64,
    /// Max of the same.
    pub crossing_max: usize,
    /// Largest kinetic energy over the bound the external forces (hand and gravity) allow
    /// (`[study.stability]`).
    pub ke_growth: f64,
    /// Marks made.
    pub marks: u64,
    /// Recessions.
    pub receded: u64,
    /// Worn volume, m^3 (`[output.writing]`: the wear reading's work over w; the paper's
    /// readings' recessions times the volume one removes, `[wear.volume]`).
    pub worn_volume_m3: f64,
    /// Marked length: the polyline through each step's mark centroid, m.
    pub marked_length_m: f64,
    /// The stick's final centre, m.
    pub final_center: [f64; 3],
    /// The stick's displacement over the run, m.
    pub displacement_m: f64,
    /// The centre's final signed distance from the board, m (negative: behind the board).
    pub final_height_m: f64,
    /// Particles in the field.
    pub particles: usize,
}

/// `[study.stability]` the kinetic-energy ratio `(v / bound)^2` of a speed to its bound; with a
/// bound of 0 (no force has acted), any speed is energy from nowhere (infinite) and rest is 0.
/// A speed that is not a number gives a ratio that is not one.
fn energy_ratio(v: f64, bound: f64) -> f64 {
    if v.is_nan() {
        f64::NAN
    } else if bound > 0.0 {
        (v / bound).powi(2)
    } else if v > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// The larger of the worst so far and a new value, NaN once either is (`f64::max` would drop a
/// NaN and keep the other).
fn worst(acc: f64, x: f64) -> f64 {
    if x.is_nan() || acc.is_nan() { f64::NAN } else { acc.max(x) }
}

/// Run `scene` to the end and measure it.
pub fn run_metrics(scene: &ValidScene) -> Result<Metrics, RunError> {
    let mut sim = Simulation::new(scene)?;
    let c0 = Vec3::from(sim.header().initial.center);
    let hand_speed = scene.hand.as_ref().map_or(0.0, |h| h.speed_m_s);
    let v0 = norm(&Vec3::from(sim.header().initial.velocity)).max(hand_speed);
    let mass = sim.header().mass_kg;
    let drive = crate::model::drive_acceleration(scene, mass);
    let mut ke_growth: f64 = 0.0;
    let mut marked_length = 0.0;
    let mut last_centroid: Option<Vec3> = None;
    while let Some(r) = sim.step() {
        let t = r.t;
        // the fastest the external forces alone could make the stick move by time t
        let v_bound = v0 + drive * t;
        let v = norm(&Vec3::from(r.velocity));
        ke_growth = worst(ke_growth, energy_ratio(v, v_bound));
        if !r.marks.is_empty() {
            let mut c = Vec3::zeros();
            for m in &r.marks {
                c += Vec3::from(*m);
            }
            c /= r.marks.len() as f64;
            if let Some(p) = last_centroid {
                marked_length += norm(&(c - p));
            }
            last_centroid = Some(c);
        }
    }
    let s = sim.summary().clone();
    let stick = sim.stick();
    let board = *stick.board();
    Ok(Metrics {
        steps: sim.total_steps(),
        steps_taken: s.steps,
        finite: s.finite,
        left_reach_m: s.left_reach_m,
        max_corrections: s.max_correction_iterations,
        bound_hits: s.correction_bound_hits,
        crossing_mean: s.crossing_per_step_mean,
        crossing_max: s.crossing_per_step_max,
        ke_growth,
        marks: s.marks,
        receded: s.receded,
        worn_volume_m3: sim.writing().worn_volume_m3,
        marked_length_m: marked_length,
        final_center: [stick.center.x, stick.center.y, stick.center.z],
        displacement_m: norm(&(stick.center - c0)),
        final_height_m: board.height(&stick.center),
        particles: s.particles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[study.stability]` the ratio is the squared quotient under a positive bound; without one
    /// a moving stick's ratio is infinite and a resting one's 0 (no scene reaches the first: the
    /// model makes no speed without a force, which is why this is a unit test).
    #[test]
    fn the_energy_ratio_without_a_bound() {
        assert_eq!(energy_ratio(1.0, 2.0), 0.25);
        assert_eq!(energy_ratio(3.0, 1.0), 9.0);
        assert_eq!(energy_ratio(1e-300, 0.0), f64::INFINITY);
        assert_eq!(energy_ratio(0.0, 0.0), 0.0);
        assert!(energy_ratio(f64::NAN, 0.0).is_nan() && energy_ratio(f64::NAN, 1.0).is_nan());
    }

    /// `[study.stability]` the worst energy ratio of a run: the larger value, and NaN from the
    /// first NaN on, whichever side it is on (a non-finite run stays unstable).
    #[test]
    fn the_worst_ratio_keeps_a_nan() {
        assert_eq!(worst(1.0, 2.0), 2.0);
        assert_eq!(worst(2.0, 1.0), 2.0);
        assert!(worst(1.0, f64::NAN).is_nan() && worst(f64::NAN, 1.0).is_nan());
    }
}
