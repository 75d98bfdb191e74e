//! `[scene.warnings]` what a run will cost before it runs: its steps, the size of its trace and
//! its time on this machine, so `chalk validate` and `chalk run` can warn about a scene that is
//! valid but would run for hours or write tens of gigabytes.

use serde::Serialize;

use crate::model::ValidScene;

/// `[scene.warnings]` a run's cost, estimated from its steps and its particles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// Steps the run takes (`[run.steps]`).
    pub steps: u64,
    /// Bytes of `trace.jsonl` (0 when the scene writes none): `RECORD_BYTES` a step, more for
    /// the ids a step recedes, which no estimate before the run knows.
    pub trace_bytes: u64,
    /// Seconds of the run in a release build on this machine (2 cores): `SECONDS_PER_STEP`
    /// plus `SECONDS_PER_SURFACE_PARTICLE_STEP` for each particle taking part in contact.
    pub seconds: f64,
}

/// `[scene.warnings]` bytes a step record takes in the trace, without receded ids and marks:
/// the built-in scene's records average 557 bytes (10^6 steps, 557 MB).
pub const RECORD_BYTES: u64 = 560;

/// `[scene.warnings]` seconds a step takes whatever its particles (the loop, the forces, the
/// record), release build, measured on this machine.
pub const SECONDS_PER_STEP: f64 = 2.0e-6;

/// `[scene.warnings]` seconds a step takes per particle that takes part in contact (the contact
/// queries visit them), release build, measured on this machine.
pub const SECONDS_PER_SURFACE_PARTICLE_STEP: f64 = 1.0e-8;

/// `[scene.warnings]` a trace above this many bytes is warned about: 1 GiB.
pub const WARN_TRACE_BYTES: u64 = 1 << 30;

/// `[scene.warnings]` a run above this many seconds is warned about: 60 s.
pub const WARN_SECONDS: f64 = 60.0;

/// `[scene.warnings]` the estimate of a run of `scene` of `steps` steps with `surface_particles`
/// particles taking part in contact (`Simulation::total_steps` and the summary's
/// `surface_particles`, before its first step).
pub fn estimate(scene: &ValidScene, steps: u64, surface_particles: usize) -> Estimate {
    let trace = scene.output.trace;
    let surface = surface_particles as f64;
    Estimate {
        steps,
        trace_bytes: if trace { steps.saturating_mul(RECORD_BYTES) } else { 0 },
        seconds: steps as f64 * (SECONDS_PER_STEP + SECONDS_PER_SURFACE_PARTICLE_STEP * surface),
    }
}

impl Estimate {
    /// `[scene.warnings]` what is above `WARN_TRACE_BYTES` or `WARN_SECONDS`, in words
    /// (empty when neither is).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.trace_bytes > WARN_TRACE_BYTES {
            out.push(format!(
                "run.duration_s: {} steps write a trace of about {:.1} GB (more than {:.1} GB); set output.trace = false, or shorten the run",
                self.steps,
                self.trace_bytes as f64 / 1e9,
                WARN_TRACE_BYTES as f64 / 1e9
            ));
        }
        if self.seconds > WARN_SECONDS {
            out.push(format!(
                "run.duration_s: {} steps take about {:.0} s on a machine like this one's (more than {WARN_SECONDS} s)",
                self.steps, self.seconds
            ));
        }
        out
    }
}
