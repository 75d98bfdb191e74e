//! `[hand.turn]` the stick turns (the wear reading, driven by a hand): its orientation, an
//! orthonormal frame `(e1, e2, a)` (the body's x, y and axis in the world), turns with an
//! angular velocity under the torque of its contact with the board and the torque of a grip that
//! is compliant in rotation, integrated implicitly so that any grip is stable. A model change
//! beyond the paper: its rigid stick never turns, so a stick laid on its side but rolled a degree
//! touches the board at one end only, and a pressed tip never conforms to the board.

use crate::num::vec::{Vec3, cross, dot, norm, unit_or_zero};

/// An orientation: the body's axes in the world, `[e1, e2, a]`, right-handed (`e1 x e2 = a`).
pub type Frame = [Vec3; 3];

/// `[hand.turn]` the moments of inertia of a solid cylinder of mass `m`, radius `R` and length `L`
/// about its centre, along `[e1, e2, a]`: `m (3 R R + L L) / 12` twice, then `m R R / 2`.
pub fn cylinder_inertia(mass: f64, radius: f64, length: f64) -> [f64; 3] {
    let t = mass * (3.0 * radius * radius + length * length) / 12.0;
    [t, t, mass * radius * radius / 2.0]
}

/// `[hand.turn]` the rotation vector (axis times angle, rad) that turns `held` onto `now`:
/// `s = ((h1 x f1) + (h2 x f2) + (h3 x f3)) / 2` (the axial vector of `R - R^T` over 2, `R` the
/// turn, so `|s|` is the sine of the angle), `c = ((f1 . h1 + f2 . h2) + f3 . h3 - 1) / 2` its
/// cosine, the angle `atan2(|s|, c)` (CORE-MATH, correctly rounded); the vector `s * (angle / |s|)`, or 0 when `|s| = 0`.
pub fn rotation_vector(now: &Frame, held: &Frame) -> Vec3 {
    let s = (cross(&held[0], &now[0]) + cross(&held[1], &now[1]) + cross(&held[2], &now[2])) / 2.0;
    let c = (dot(&now[0], &held[0]) + dot(&now[1], &held[1]) + dot(&now[2], &held[2]) - 1.0) / 2.0;
    let sin = norm(&s);
    if sin == 0.0 {
        return Vec3::zeros();
    }
    s * (core_math::atan2(sin, c) / sin)
}

/// `[hand.turn]` `x` turned by the rotation vector `phi` (Rodrigues): with `t = |phi|` and
/// `k = phi / t`, `(x cos t + (k x x) sin t) + k ((k . x) (1 - cos t))` (CORE-MATH's sin and
/// cos); `x` itself when `t = 0`.
pub fn turned(x: &Vec3, phi: &Vec3) -> Vec3 {
    let t = norm(phi);
    if t == 0.0 {
        return *x;
    }
    let k = *phi / t;
    let (s, c) = (core_math::sin(t), core_math::cos(t));
    *x * c + cross(&k, x) * s + k * (dot(&k, x) * (1.0 - c))
}

/// `[hand.turn]` a frame turned by `phi` and made orthonormal again: `a = unit(turned a)`,
/// `e1 = unit(turned e1 - a (a . turned e1))`, `e2 = a x e1`.
pub fn turned_frame(f: &Frame, phi: &Vec3) -> Frame {
    let a = unit_or_zero(&turned(&f[2], phi));
    let t1 = turned(&f[0], phi);
    let e1 = unit_or_zero(&(t1 - a * dot(&a, &t1)));
    [e1, cross(&a, &e1), a]
}

/// `[hand.turn]` the angular velocity after a step: in the frame's components (`x_k = f_k . x`),
/// for each axis `w'_k = (I_k w_k + dt (T_k - K th_k)) / (I_k + C dt + K dt dt)` (`T` the
/// contact's torque, `th` the turn from the held orientation, `K` and `C` the grip's stiffness
/// and damping; each sum left to right, `C dt` and `(K dt) dt` first): the grip's spring and
/// damper evaluated at the end of the step (backward Euler), stable for every grip. Then
/// `w' = (f1 w'_1 + f2 w'_2) + f3 w'_3`.
#[allow(clippy::too_many_arguments)]
pub fn next_omega(f: &Frame, inertia: &[f64; 3], omega: &Vec3, torque: &Vec3, theta: &Vec3, k: f64, c: f64, dt: f64) -> Vec3 {
    let mut w = [0.0; 3];
    for (a, wa) in w.iter_mut().enumerate() {
        let (wk, tk, thk) = (dot(&f[a], omega), dot(&f[a], torque), dot(&f[a], theta));
        *wa = (inertia[a] * wk + dt * (tk - k * thk)) / (inertia[a] + c * dt + k * dt * dt);
    }
    f[0] * w[0] + f[1] * w[1] + f[2] * w[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame_of(a: Vec3) -> Frame {
        let a = unit_or_zero(&a);
        let (e1, e2) = crate::num::vec::orthonormal_basis(&a);
        [e1, e2, a]
    }

    /// `[hand.turn]` a turn and its rotation vector: turning a frame by a vector gives back that
    /// vector, the frame stays orthonormal and right-handed, and no turn is the zero vector.
    #[test]
    fn a_frame_turned_by_a_vector_gives_it_back() {
        let f = frame_of(Vec3::new(0.47, 0.17, -0.87));
        for phi in [Vec3::new(0.1, -0.2, 0.05), Vec3::new(0.0, 0.0, 1e-9), Vec3::new(1.2, 0.3, -0.4)] {
            let g = turned_frame(&f, &phi);
            let back = rotation_vector(&g, &f);
            assert!(norm(&(back - phi)) < 1e-12 * (1.0 + norm(&phi)), "{phi:?} -> {back:?}");
            for axis in &g {
                assert!((norm(axis) - 1.0).abs() < 1e-15);
            }
            assert!(dot(&g[0], &g[1]).abs() < 1e-15 && norm(&(cross(&g[0], &g[1]) - g[2])) < 1e-15);
        }
        assert_eq!(rotation_vector(&f, &f), Vec3::zeros());
        assert_eq!(turned(&Vec3::new(1.0, 2.0, 3.0), &Vec3::zeros()), Vec3::new(1.0, 2.0, 3.0));
        // a quarter turn about z takes x to y
        let q = turned(&Vec3::x(), &Vec3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        assert!(norm(&(q - Vec3::y())) < 1e-15, "{q:?}");
    }

    /// `[hand.turn]` the implicit grip: without torque or turn a spin decays and never reverses
    /// (overdamped or critical), whatever the stiffness and step; a steady torque comes to rest
    /// at the turn `T / K`; the solid cylinder's moments are the textbook ones.
    #[test]
    fn the_implicit_grip_settles_at_any_stiffness() {
        let f = frame_of(Vec3::z());
        let inertia = cylinder_inertia(0.009, 0.005, 0.08);
        assert!((inertia[0] - 0.009 * (3.0 * 0.005 * 0.005 + 0.0064) / 12.0).abs() < 1e-20 && inertia[0] == inertia[1]);
        assert!((inertia[2] - 0.009 * 0.005 * 0.005 / 2.0).abs() < 1e-22);
        for k in [1e-3, 0.2, 1e3, 1e6] {
            let c = 2.0 * (k * inertia[0]).sqrt();
            let mut w = Vec3::new(5.0, 0.0, 0.0);
            let w1 = next_omega(&f, &inertia, &w, &Vec3::zeros(), &Vec3::zeros(), k, c, 5e-4);
            assert!(w1.x > 0.0 && w1.x < w.x, "k {k}: {w1:?}");
            // a steady torque about x: the turn settles where the spring balances it
            let (mut th, torque) = (Vec3::zeros(), Vec3::new(0.01, 0.0, 0.0));
            w = Vec3::zeros();
            for _ in 0..200_000 {
                w = next_omega(&f, &inertia, &w, &torque, &th, k, c, 5e-4);
                th += w * 5e-4;
            }
            assert!((th.x - 0.01 / k).abs() < 1e-3 * (0.01 / k), "k {k}: {th:?}");
        }
    }
}
