//! The run-level checks of a valid scene (`[num.stability]`): the reach guard, which refuses a
//! trajectory that could overflow binary64, and the timestep limits, which warn when one step
//! can carry the stick further than a particle diameter or the hand's grip is unstable.

use crate::model::scene::Scene;
use crate::num::vec::{Vec3, norm};

/// `[num.stability]` the largest distance, m, a run may be able to cover and still be kept finite.
pub const MAX_REACH_M: f64 = 1e150;

/// `[num.stability]` how many times the reach of the hand and gravity alone the literal
/// reading's own forces are allowed (its normal force points into the board, E4
/// `[step.normal]`, and its friction along the load, E7 `[step.friction.kinetic]`, so they add
/// to the load).
pub const LITERAL_REACH_FACTOR: f64 = 4.0;

/// `[num.stability]` a scene whose trajectory could overflow binary64 (refused).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "chalk.density_kg_m3: the chalk's mass is {mass_kg:e} kg ([mass.chalk]), so the hand's {force_n:e} N and gravity could carry it about {reach_m:e} m within the run's {duration_s} s; at most {MAX_REACH_M:e} m stays finite: raise chalk.density_kg_m3 or chalk.particle_radius_m, or lower motion.applied_force or run.duration_s"
)]
pub struct ReachError {
    /// The chalk's mass, kg.
    pub mass_kg: f64,
    /// The hand's largest force, N.
    pub force_n: f64,
    /// The reach, m (may be infinite or NaN).
    pub reach_m: f64,
    /// The run's duration, s.
    pub duration_s: f64,
}

/// `[num.stability]` refuse a scene whose forces could carry the stick beyond [`MAX_REACH_M`]
/// within the run (a mass so small, or a force or a duration so large, that the trajectory
/// would overflow binary64): `reach = LITERAL_REACH_FACTOR * (|v0| + (max |F_applied| / m + |g|) T) T`
/// with `T = steps * timestep_s`, evaluated in that order.
pub fn reachable(scene: &Scene, mass: f64) -> Result<(), ReachError> {
    let reach = reach_m(scene, mass);
    if mass.is_finite() && mass > 0.0 && reach.is_finite() && reach <= MAX_REACH_M {
        return Ok(());
    }
    let t = scene.steps() as f64 * scene.run.timestep_s;
    Err(ReachError { mass_kg: mass, force_n: drive_bound_n(scene, mass), reach_m: reach, duration_s: t })
}

/// `[num.stability]` `[run.finite]` the reach of [`reachable`], m: the farthest the scene's
/// forces could carry the stick within the run.
pub fn reach_m(scene: &Scene, mass: f64) -> f64 {
    let t = scene.steps() as f64 * scene.run.timestep_s;
    let f = drive_bound_n(scene, mass);
    let v0 = start_speed(scene);
    let g = norm(&Vec3::from(scene.motion.gravity_m_s2));
    LITERAL_REACH_FACTOR * (v0 + (f / mass + g) * t) * t
}

/// `[num.stability]` the timestep limit: the distance one step can carry the stick from rest
/// or from its initial speed under the largest acceleration the hand and gravity give,
/// `|v0| dt + a dt^2 / 2` with `a = max |F_applied| / m + |g|`, should stay below a particle
/// diameter `2r`, or a single step can carry particles through the board and past the
/// push-out's reach. Returns the warning and the largest timestep within the limit.
pub fn stability_warning(scene: &Scene, mass: f64) -> Vec<(&'static str, String)> {
    let mut out: Vec<(&'static str, String)> = travel_warning(scene, mass).into_iter().collect();
    out.extend(grip_warning(scene));
    out
}

/// `[num.stability]` the fastest the stick starts or is driven: its initial speed, or the hand's.
pub fn start_speed(scene: &Scene) -> f64 {
    let v0 = norm(&Vec3::from(scene.chalk.velocity_m_s));
    scene.hand.as_ref().map_or(v0, |h| v0.max(h.speed_m_s))
}

/// `[num.stability]` the largest force that drives the stick, N: the keyframes' largest, or for
/// a hand (`[hand.coupling]`) its press, the pull that drags the stick against static friction
/// `mu_s (press + m |g|)`, and the pull that brings it to the hand's speed within a period of
/// the grip, `m w v`.
pub fn drive_bound_n(scene: &Scene, mass: f64) -> f64 {
    match &scene.hand {
        None => scene.motion.max_applied_n(),
        Some(h) => {
            let g = norm(&Vec3::from(scene.motion.gravity_m_s2));
            let w = std::f64::consts::TAU * h.frequency_hz;
            h.press_n + scene.board.mu_static * (h.press_n + mass * g) + mass * w * h.speed_m_s
        }
    }
}

/// `[num.stability]` the largest acceleration that drives the stick, m/s^2: `max |F| / m + |g|`.
pub fn drive_acceleration(scene: &Scene, mass: f64) -> f64 {
    drive_bound_n(scene, mass) / mass + norm(&Vec3::from(scene.motion.gravity_m_s2))
}

/// `[num.stability]` the largest timestep whose travel `|v0| dt + a dt^2 / 2` is at most a
/// particle diameter `2r` (infinite for a stick neither moving nor driven).
pub fn travel_limit_s(scene: &Scene, mass: f64) -> f64 {
    let (v0, a) = (start_speed(scene), drive_acceleration(scene, mass));
    let d = 2.0 * scene.chalk.particle_radius_m;
    if a > 0.0 { (-v0 + (v0 * v0 + 2.0 * a * d).sqrt()) / a } else { d / v0 }
}

/// `[num.stability]` `[hand.coupling]` the timestep at which the grip's `w dt` reaches
/// [`grip_stability_limit`] of its damping ratio (infinite without a hand, and in the wear
/// reading, whose grip is implicit, `[hand.implicit]`).
pub fn grip_limit_s(scene: &Scene) -> f64 {
    match &scene.hand {
        Some(h) if scene.run.reading != crate::model::scene::Reading::Wear => {
            grip_stability_limit(h.damping_ratio) / (std::f64::consts::TAU * h.frequency_hz)
        }
        _ => f64::INFINITY,
    }
}

/// `[num.stability]` one step's travel against a particle diameter.
fn travel_warning(scene: &Scene, mass: f64) -> Option<(&'static str, String)> {
    let dt = scene.run.timestep_s;
    let v0 = start_speed(scene);
    let a = drive_acceleration(scene, mass);
    let travel = v0 * dt + 0.5 * a * dt * dt;
    let d = 2.0 * scene.chalk.particle_radius_m;
    if travel.is_nan() || travel <= d {
        return None;
    }
    let limit = travel_limit_s(scene, mass);
    Some((
        "run.timestep_s",
        format!(
            "one step can carry the stick {travel:.3e} m (|v0| dt + a dt^2 / 2, a = {a:.3e} m/s^2 from the hand and gravity on {mass:.3e} kg), more than a particle diameter {d:e} m: contact is resolved more coarsely than the particles ([num.stability]); run.timestep_s <= {limit:.3e} s keeps within it"
        ),
    ))
}

/// `[num.stability]` `[hand.coupling]` semi-implicit Euler keeps the grip's damped spring stable
/// only for `w dt` below [`grip_stability_limit`], `w = 2 pi frequency_hz`; the wear reading's
/// implicit grip (`[hand.implicit]`) is stable at any.
fn grip_warning(scene: &Scene) -> Option<(&'static str, String)> {
    let h = scene.hand.as_ref()?;
    if scene.run.reading == crate::model::scene::Reading::Wear {
        return None;
    }
    let wdt = std::f64::consts::TAU * h.frequency_hz * scene.run.timestep_s;
    let limit = grip_stability_limit(h.damping_ratio);
    (wdt >= limit).then(|| {
        (
            "hand.frequency_hz",
            format!(
                "the grip's w dt = {wdt:.3} (w = 2 pi {} Hz, dt = {} s) is at least {limit:.3} (2 / (sqrt(1 + zeta^2) + zeta), zeta = hand.damping_ratio = {}): the hand's spring is unstable at this timestep ([num.stability]); run.timestep_s < {:.3e} s keeps within it, or run.reading = \"wear\", whose grip is implicit",
                h.frequency_hz,
                h.damping_ratio,
                scene.run.timestep_s,
                grip_limit_s(scene)
            ),
        )
    })
}

/// `[num.stability]` the stability bound of an undamped spring under semi-implicit Euler:
/// `w dt < 2`.
pub const GRIP_STABILITY_LIMIT: f64 = 2.0;

/// `[num.stability]` the stability bound of a spring damped at ratio `zeta` under semi-implicit
/// Euler, `w dt < 2 / (sqrt(1 + zeta^2) + zeta)` (the step's matrix `[[1 - a^2, a (1 - 2 zeta a)],
/// [-a, 1 - 2 zeta a]]` in `(w x, v)`, `a = w dt`, has both eigenvalues inside the unit circle
/// exactly when `a^2 + 4 zeta a < 4`): 2 undamped, 0.828 critically damped. Measured before it
/// was used: a critically damped grip at `w dt` 0.85 ran off to 1e10 m with no warning.
pub fn grip_stability_limit(zeta: f64) -> f64 {
    2.0 / ((1.0 + zeta * zeta).sqrt() + zeta)
}
