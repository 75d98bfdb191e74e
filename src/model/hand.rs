//! The hand (`[hand.*]`): a model change beyond the paper. The paper's stick is pushed by a
//! force (`motion.applied_force`); measured, a force on a 9 g stick is not a hand: 0.5 N along
//! the board accelerates it at 55 m/s^2, and `scenes/writing.toml` slides 3 m at up to 9 m/s.
//! A hand moves the tip along strokes at a speed and holds the stick through a stiff, damped
//! grip, so the stick follows the hand whatever the friction does.
//!
//! The hand's target is a function of time only (`HandPlan::target`); its force on the stick is
//! a function of that target and the stick's state at the start of the step
//! (`HandPlan::force`), so a run resumed from a recorded state is the same run.

use crate::model::board::BoardFrame;
use crate::num::vec::{Vec3, norm};

/// What the hand does during a segment of its schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HandMode {
    /// Drawing: the tip on the board, the hand pressing with `press_n` along -n.
    Press,
    /// In the air: the hand holds the tip at a height above the board (`[hand.lift]`).
    Hold,
}

/// One straight piece of the schedule: the tip's target moves from `from` to `to`, each
/// `(u, v, h)` (board coordinates and height of the tip above the board, m, as a [`Vec3`]'s
/// x, y, z), over `[t0, t1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start time, s.
    pub t0: f64,
    /// End time, s.
    pub t1: f64,
    /// Target at `t0`.
    pub from: Vec3,
    /// Target at `t1`.
    pub to: Vec3,
    /// Pressing or in the air.
    pub mode: HandMode,
}

/// The hand's target at one time: where the tip should be and how fast it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// `(u, v, h)`, m.
    pub position: Vec3,
    /// Its rate, m/s.
    pub velocity: Vec3,
    /// Pressing or in the air.
    pub mode: HandMode,
}

/// `[hand.schedule]` the whole schedule: approach, then for each stroke lower, draw, lift and
/// travel to the next; after the last stroke the hand stays lifted.
#[derive(Debug, Clone, PartialEq)]
pub struct HandPlan {
    /// The segments, in time order, back to back.
    pub segments: Vec<Segment>,
    /// The press, N.
    pub press_n: f64,
    /// The grip's stiffness k = m w^2, N/m.
    pub stiffness_n_m: f64,
    /// The grip's damping c = 2 zeta m w, N s/m.
    pub damping_n_s_m: f64,
}

/// What the schedule is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct HandInput<'a> {
    /// The strokes, board coordinates, m.
    pub strokes: &'a [Vec<[f64; 2]>],
    /// Speed along strokes and between them, m/s.
    pub speed_m_s: f64,
    /// Height of the lift, m.
    pub lift_m: f64,
    /// Where the tip starts: `(u, v, h)`.
    pub start: Vec3,
}

fn dist3(a: &Vec3, b: &Vec3) -> f64 {
    norm(&(b - a))
}

/// `[hand.schedule]` a dot (a stroke of one point, or of coincident points) is pressed for the
/// time the hand takes to come down (`lift_m / speed_m_s`).
fn dwell(input: &HandInput<'_>) -> f64 {
    input.lift_m / input.speed_m_s
}

impl HandPlan {
    /// Lay out the schedule (`[hand.schedule]`); `mass_kg` sets the grip (`[hand.coupling]`).
    pub fn new(input: &HandInput<'_>, press_n: f64, frequency_hz: f64, damping_ratio: f64, mass_kg: f64) -> HandPlan {
        let mut b = Builder { segments: Vec::new(), t: 0.0, at: input.start, speed: input.speed_m_s };
        for stroke in input.strokes {
            let first = Vec3::new(stroke[0][0], stroke[0][1], 0.0);
            b.go(Vec3::new(first.x, first.y, input.lift_m), HandMode::Hold, 0.0);
            b.go(first, HandMode::Hold, 0.0);
            let before = b.segments.len();
            for p in &stroke[1..] {
                b.go(Vec3::new(p[0], p[1], 0.0), HandMode::Press, 0.0);
            }
            if b.segments.len() == before {
                b.go(b.at, HandMode::Press, dwell(input));
            }
            b.go(Vec3::new(b.at.x, b.at.y, input.lift_m), HandMode::Hold, 0.0);
        }
        let w = std::f64::consts::TAU * frequency_hz;
        HandPlan { segments: b.segments, press_n, stiffness_n_m: mass_kg * w * w, damping_n_s_m: 2.0 * damping_ratio * mass_kg * w }
    }

    /// When the last segment ends, s: after it the hand holds its last target.
    pub fn end_s(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.t1)
    }

    /// `[hand.schedule]` the target at time t: linear within the segment holding t (the first
    /// whose end is after t), held before the first and after the last.
    pub fn target(&self, t: f64) -> Target {
        let Some(last) = self.segments.last() else {
            return Target { position: Vec3::zeros(), velocity: Vec3::zeros(), mode: HandMode::Hold };
        };
        if t >= last.t1 {
            return Target { position: last.to, velocity: Vec3::zeros(), mode: HandMode::Hold };
        }
        let i = self.segments.partition_point(|s| s.t1 <= t);
        let s = &self.segments[i];
        let span = s.t1 - s.t0;
        let w = ((t - s.t0) / span).max(0.0);
        let mut position = Vec3::zeros();
        let mut velocity = Vec3::zeros();
        for k in 0..3 {
            position[k] = s.from[k] + (s.to[k] - s.from[k]) * w;
            velocity[k] = if t < s.t0 { 0.0 } else { (s.to[k] - s.from[k]) / span };
        }
        Target { position, velocity, mode: s.mode }
    }

    /// `[hand.coupling]` `[hand.normal]` the hand's force on the stick, N (world): in the board's
    /// plane a spring and damper from the tip to the target, `k (x_hand - x) + c (v_hand - v)`;
    /// along the normal the press (`Press`) or the same spring and damper on the tip's height
    /// (`Hold`). `tip` is the tip's `(u, v, h)` now and `velocity` the stick's (world), taken
    /// into the board's components (`BoardFrame::components`).
    pub fn force(&self, target: &Target, tip: &Vec3, velocity: &Vec3, board: &BoardFrame) -> Vec3 {
        let (bu, bv, n) = (&board.u, &board.v, &board.n);
        let vel = board.components(velocity);
        let spring = |k: usize| self.stiffness_n_m * (target.position[k] - tip[k]) + self.damping_n_s_m * (target.velocity[k] - vel[k]);
        let f_n = match target.mode {
            HandMode::Press => -self.press_n,
            HandMode::Hold => spring(2),
        };
        bu * spring(0) + bv * spring(1) + n * f_n
    }
}

impl HandPlan {
    /// `[hand.implicit]` the wear reading's grip, integrated implicitly (backward Euler in the
    /// grip): the stick's velocity after a step of `dt` when the other forces `other` (gravity,
    /// normal force and friction, N) act on it and the hand grips it. In the board's components
    /// (`BoardFrame::components`), for each axis the grip holds (u and v; also n while the hand
    /// holds the tip's height, `Hold`): `v'_k = (m v_k + dt (F_k + k (x*_k - x_k) + c r*_k)) / (m +
    /// c dt + k dt dt)` (`x*`, `r*` the target and its rate, `x` the tip now; each sum left to
    /// right, `c dt` and `(k dt) dt` first), the velocity at which the spring and damper evaluated
    /// at the end of the step balance; along n while pressing, `v'_n = v_n + (F_n - press) dt / m`.
    /// Then `v' = ((bu v'_u + bv v'_v) + n v'_n)`. Stable for every grip frequency and timestep.
    #[allow(clippy::too_many_arguments)]
    pub fn implicit_velocity(
        &self,
        target: &Target,
        tip: &Vec3,
        velocity: &Vec3,
        other: &Vec3,
        mass: f64,
        dt: f64,
        board: &BoardFrame,
    ) -> Vec3 {
        let v = board.components(velocity);
        let f = board.components(other);
        let (k, c) = (self.stiffness_n_m, self.damping_n_s_m);
        let den = mass + c * dt + k * dt * dt;
        let held = |a: usize| (mass * v[a] + dt * (f[a] + k * (target.position[a] - tip[a]) + c * target.velocity[a])) / den;
        let vn = match target.mode {
            HandMode::Press => v[2] + (f[2] - self.press_n) * dt / mass,
            HandMode::Hold => held(2),
        };
        board.u * held(0) + board.v * held(1) + board.n * vn
    }
}

/// The schedule being laid out: segments so far, the time and the target at their end.
struct Builder {
    segments: Vec<Segment>,
    t: f64,
    at: Vec3,
    speed: f64,
}

impl Builder {
    /// Move the target to `to` at the hand's speed (taking at least `min_time`); a move of zero
    /// length and zero time adds nothing.
    fn go(&mut self, to: Vec3, mode: HandMode, min_time: f64) {
        let dt = (dist3(&self.at, &to) / self.speed).max(min_time);
        if dt > 0.0 {
            self.segments.push(Segment { t0: self.t, t1: self.t + dt, from: self.at, to, mode });
            self.t += dt;
        }
        self.at = to;
    }
}
