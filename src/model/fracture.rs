//! The stick as an elastic body (`spec/fracture.md`): rigid sections at the field's rings joined
//! by cemented sectors, its static deflection solved as a sparse symmetric system with faer's
//! sparse Cholesky, the stress of each bond, the break rule and the pieces.
//!
//! Values in, values out: no files, no clock. Stations and bonds are visited in id order, the
//! stiffness is assembled in a stated order (`[fracture.system]`), so the same stick and loads
//! give the same bits. `tests/it/fracture.rs` checks it against the closed forms of a
//! cantilever (`[fracture.cantilever]`), which it reproduces by construction of the bond
//! (`[fracture.bond]`) up to the discretisation of its length and its grip.

use std::collections::BTreeMap;

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};

use crate::num::vec::{Vec3, cross};

/// `[fracture.conditioning]` the largest relative residual `|K x - f| / (|K| |x| + |f|)` (infinity
/// norms) a solve may leave, dimensionless. A backward-stable Cholesky of the diagonally scaled
/// system leaves about `1e-16` times its condition number; the intact default stick (200
/// stations) leaves below `1e-15`. Above `1e-8` the displacements have lost half their digits and
/// the stresses the break rule compares are no longer a measurement. Raising it lets a nearly
/// cut stick report stresses that are noise.
pub const FRACTURE_RESIDUAL_LIMIT: f64 = 1.0e-8;

/// `[fracture.conditioning]` the largest condition number (estimated, of the diagonally scaled
/// K) a factorisation may have, dimensionless. A solve loses about `log10` of it of its 16
/// digits: at `1e12` the stresses keep four, enough for the break rule's comparison; above it a
/// nearly cut stick's stresses would be noise. The intact default stick's is about 1e7 (its
/// length over its spacing, to the fourth, over the scaling). Raising it lets noise break bonds.
pub const FRACTURE_CONDITION_LIMIT: f64 = 1.0e12;

/// `[fracture.conditioning]` iterations of the power and inverse iterations that estimate the
/// condition number: an order-of-magnitude estimate (a lower bound) is all the limit needs, and
/// each inverse iteration is one re-solve.
pub const CONDITION_ITERATIONS: u32 = 12;

/// Unknowns per station: three of displacement (m), three of rotation (rad) (`[fracture.stations]`).
pub const STATION_DOFS: usize = 6;

/// `[fracture.keys]` the elastic and strength constants of the chalk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus E, Pa.
    pub young_modulus_pa: f64,
    /// Tensile (flexural) strength sigma_t, Pa.
    pub strength_pa: f64,
    /// Poisson's ratio nu, dimensionless.
    pub poisson_ratio: f64,
}

impl Material {
    /// `[fracture.keys]` the defaults, estimates for blackboard chalk: E = 3 GPa, sigma_t = 2 MPa,
    /// nu = 0.25.
    pub fn chalk() -> Material {
        Material { young_modulus_pa: 3.0e9, strength_pa: 2.0e6, poisson_ratio: 0.25 }
    }

    /// The shear modulus `G = E / (2 (1 + nu))`, Pa.
    pub fn shear_modulus_pa(&self) -> f64 {
        self.young_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }
}

/// `[fracture.stations]` `[fracture.grip]` the geometry of the network: the stick's radius, the
/// sectors per interface and the stations along the axis (body z, from the tip down).
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// The stick's radius R, m.
    pub radius_m: f64,
    /// Sectors per interface n (`chalk.sides`).
    pub sectors: u32,
    /// Station z, m, station 0 at the tip, descending by the spacing.
    pub stations_z_m: Vec<f64>,
    /// The spacing s, m.
    pub spacing_m: f64,
    /// The grip's edge: stations with `z <= grip_edge_z_m` are clamped, m.
    pub grip_edge_z_m: f64,
}

impl Shape {
    /// `[fracture.stations]` the stations of the rings of `[particles.tip-rings]`: `z_k = z_tip - k s`
    /// for `k = 0 ..= floor((z_tip - z_back) / s)`; the grip holds `held_length_m` from the
    /// stick's held end `-length_m / 2` (`[fracture.grip]`).
    pub fn rings(radius_m: f64, length_m: f64, z_tip: f64, z_back: f64, spacing_m: f64, sectors: u32, held_length_m: f64) -> Shape {
        let k_max = ((z_tip - z_back) / spacing_m).floor() as i64;
        let stations_z_m = (0..=k_max.max(0)).map(|k| z_tip - k as f64 * spacing_m).collect();
        Shape { radius_m, sectors, stations_z_m, spacing_m, grip_edge_z_m: -length_m / 2.0 + held_length_m }
    }

    /// `[fracture.stations]` the station a particle at body z belongs to:
    /// `clamp(round((z_tip - z) / s), 0, K)`.
    pub fn station_of(&self, z: f64) -> usize {
        let k = ((self.stations_z_m[0] - z) / self.spacing_m).round();
        if k.is_nan() || k <= 0.0 { 0 } else { (k as usize).min(self.stations_z_m.len() - 1) }
    }

    /// Interfaces, one between each pair of neighbouring stations.
    pub fn interfaces(&self) -> usize {
        self.stations_z_m.len().saturating_sub(1)
    }

    /// Bonds: sectors times interfaces; bond id `k n + m` (`[fracture.bond]`).
    pub fn bonds(&self) -> usize {
        self.interfaces() * self.sectors as usize
    }
}

/// `[fracture.load]` what one station carries: a force and a moment about its centre, body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationLoad {
    /// Force, N.
    pub force_n: Vec3,
    /// Moment about the station's centre `(0, 0, z_k)`, N m.
    pub moment_n_m: Vec3,
}

impl StationLoad {
    /// No load.
    pub fn zero() -> StationLoad {
        StationLoad { force_n: Vec3::zeros(), moment_n_m: Vec3::zeros() }
    }
}

/// `[fracture.load]` each particle's force (body frame) carried by its station as a force and the
/// moment `(p - c_k) x f`, summed in id order from `+0`.
pub fn station_loads(shape: &Shape, body_points: &[Vec3], body_forces: &[Vec3]) -> Vec<StationLoad> {
    assert_eq!(body_points.len(), body_forces.len(), "one force per particle");
    let mut loads = vec![StationLoad::zero(); shape.stations_z_m.len()];
    for (p, f) in body_points.iter().zip(body_forces) {
        let k = shape.station_of(p.z);
        let arm = Vec3::new(p.x, p.y, p.z - shape.stations_z_m[k]);
        let l = &mut loads[k];
        l.force_n = Vec3::new(l.force_n.x + f.x, l.force_n.y + f.y, l.force_n.z + f.z);
        let m = cross(&arm, f);
        l.moment_n_m = Vec3::new(l.moment_n_m.x + m.x, l.moment_n_m.y + m.y, l.moment_n_m.z + m.z);
    }
    loads
}

/// The thinnest neck of the held piece (`[fracture.conditioning]`): the interface with the fewest
/// unbroken sectors and how many it has (the first such interface from the tip).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Neck {
    /// Interface id k.
    pub interface: usize,
    /// Unbroken sectors left there.
    pub sectors_left: u32,
    /// Sectors of an intact interface.
    pub sectors: u32,
}

/// Why the network cannot be built or solved (`[fracture.grip]`, `[fracture.conditioning]`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FractureError {
    /// A value out of its range.
    #[error("fracture: {what} must be {allowed}; got {value}")]
    Input {
        /// The quantity.
        what: &'static str,
        /// What it may be.
        allowed: &'static str,
        /// What it was.
        value: f64,
    },
    /// The grip clamps no station.
    #[error(
        "fracture.held_length_m clamps no station: the grip's edge is at body z = {edge_z_m} m and the last station at {last_z_m} m; hold a longer length"
    )]
    NoClampedStation {
        /// The grip's edge, body z, m.
        edge_z_m: f64,
        /// The station nearest the held end, body z, m.
        last_z_m: f64,
    },
    /// A load is not finite.
    #[error("fracture: the load on station {station} is not finite")]
    NonFiniteLoad {
        /// The station.
        station: usize,
    },
    /// The factorisation failed: the stiffness is not positive definite to working precision.
    #[error(
        "fracture: the stiffness is not positive definite to working precision; thinnest neck: interface {} with {} of {} sectors",
        neck.interface,
        neck.sectors_left,
        neck.sectors
    )]
    NotPositiveDefinite {
        /// The thinnest neck.
        neck: Neck,
    },
    /// The factorisation's condition estimate is above [`FRACTURE_CONDITION_LIMIT`], or the solve
    /// left a residual above [`FRACTURE_RESIDUAL_LIMIT`] or a non-finite solution.
    #[error(
        "fracture: the solve is ill-conditioned: condition estimate {condition:e} (limit {FRACTURE_CONDITION_LIMIT:e}), relative residual {residual:e} (limit {FRACTURE_RESIDUAL_LIMIT:e}); thinnest neck: interface {} with {} of {} sectors",
        neck.interface,
        neck.sectors_left,
        neck.sectors
    )]
    IllConditioned {
        /// The condition estimate of the scaled K.
        condition: f64,
        /// The relative residual (infinity when the solution is not finite; 0 when no solve was done).
        residual: f64,
        /// The thinnest neck.
        neck: Neck,
    },
    /// `[fracture.conditioning]` the solve went through, but a displacement or a bond's stress
    /// overflowed (a load near `f64::MAX`): not a number the break rule can compare.
    #[error(
        "fracture: the load overflows: a displacement or a stress is not a finite number (largest load component {load_n:e}); thinnest neck: interface {} with {} of {} sectors",
        neck.interface,
        neck.sectors_left,
        neck.sectors
    )]
    Overflow {
        /// The largest absolute load component, N or N m.
        load_n: f64,
        /// The thinnest neck.
        neck: Neck,
    },
}

/// `[fracture.pieces]` one run of connected stations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Piece {
    /// The station nearest the tip.
    pub first_station: usize,
    /// The station nearest the held end.
    pub last_station: usize,
    /// Whether the grip holds it.
    pub held: bool,
}

/// The solved state of the held piece.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Per station: `(u_x, u_y, u_z)` m and `(theta_x, theta_y, theta_z)` rad, zero for clamped
    /// and cut-off stations.
    pub displacement: Vec<[f64; STATION_DOFS]>,
    /// Per bond (id `k n + m`): the stress of `[fracture.stress]`, Pa (0 for a broken bond or
    /// one of a cut-off piece).
    pub stress_pa: Vec<f64>,
    /// The relative residual of `[fracture.conditioning]`.
    pub residual: f64,
    /// The condition estimate of the scaled K (`[fracture.conditioning]`; 1 when nothing moves).
    pub condition: f64,
    /// The thinnest neck of the held piece.
    pub neck: Neck,
}

impl Solution {
    /// The largest bond stress of each interface, Pa (tension positive).
    pub fn interface_stress_pa(&self, sectors: u32) -> Vec<f64> {
        self.stress_pa.chunks(sectors as usize).map(|c| c.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))).collect()
    }

    /// The unbroken bond with the largest stress (ties: the lowest id) and its stress.
    pub fn largest(&self) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for (id, &s) in self.stress_pa.iter().enumerate() {
            if best.is_none_or(|(_, b)| s > b) {
                best = Some((id, s));
            }
        }
        best
    }
}

/// What loading the network until no bond exceeds the strength did (`[fracture.break]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    /// The last solve (after the last break).
    pub solution: Solution,
    /// The solve before any bond broke (the stress that broke the first bond).
    pub first: Solution,
    /// The bonds broken, in the order they broke.
    pub broken: Vec<usize>,
    /// The pieces after (`[fracture.pieces]`), from the tip.
    pub pieces: Vec<Piece>,
    /// Factorisations done (the first solve's, if it needed one, and one per break).
    pub factorizations: u32,
}

/// `[fracture.bond]` the area, first and second moments of a region of the interface:
/// `[integral 1, x, y, x^2, x y, y^2 dA]`.
type Moments = [f64; 6];

/// `[fracture.bond]` the moments of sector m of n of a disc of radius R, in closed form in its
/// angles `a = 2 pi (m - 1/2) / n`, `b = 2 pi (m + 1/2) / n` (sin and cos correctly rounded).
fn sector_moments(radius_m: f64, m: u32, n: u32) -> Moments {
    let tau = std::f64::consts::TAU;
    let a = tau * (m as f64 - 0.5) / n as f64;
    let b = tau * (m as f64 + 0.5) / n as f64;
    let (sa, ca, sb, cb) = (core_math::sin(a), core_math::cos(a), core_math::sin(b), core_math::cos(b));
    let (s2a, s2b) = (core_math::sin(2.0 * a), core_math::sin(2.0 * b));
    let r2 = radius_m * radius_m;
    let r3 = r2 * radius_m;
    let r4 = r2 * r2;
    let w = b - a;
    [
        r2 / 2.0 * w,
        r3 / 3.0 * (sb - sa),
        r3 / 3.0 * (ca - cb),
        r4 / 4.0 * (w / 2.0 + (s2b - s2a) / 4.0),
        r4 / 4.0 * ((sb * sb - sa * sa) / 2.0),
        r4 / 4.0 * (w / 2.0 - (s2b - s2a) / 4.0),
    ]
}

/// `[fracture.bond]` `(cos a, sin a, cos b, sin b)` of sector m's angles `a = 2 pi (m - 1/2) / n`,
/// `b = 2 pi (m + 1/2) / n`.
fn sector_ends(m: u32, n: u32) -> [f64; 4] {
    let tau = std::f64::consts::TAU;
    let a = tau * (m as f64 - 0.5) / n as f64;
    let b = tau * (m as f64 + 0.5) / n as f64;
    [core_math::cos(a), core_math::sin(a), core_math::cos(b), core_math::sin(b)]
}

/// `[fracture.stress]` the largest of the linear field `c0 + cx x + cy y` over a sector of radius
/// R (angle below pi): at its apex, at its arc's ends, or on the arc where the field's gradient
/// points (when it points into the sector).
fn sector_max([c0, cx, cy]: [f64; 3], radius_m: f64, &[ca, sa, cb, sb]: &[f64; 4]) -> f64 {
    let mut best = c0.max(c0 + radius_m * (cx * ca + cy * sa)).max(c0 + radius_m * (cx * cb + cy * sb));
    let inside = ca * cy - sa * cx >= 0.0 && cx * sb - cy * cb >= 0.0;
    if inside && (cx != 0.0 || cy != 0.0) {
        best = best.max(c0 + radius_m * (cx * cx + cy * cy).sqrt());
    }
    best
}

/// `[fracture.bond]` the jump `delta(p)` at `p = (x, y)` for the interface unknowns `q = (u_k,
/// theta_k, u_{k+1}, theta_{k+1})`: `(u_k + theta_k x r_k) - (u_{k+1} + theta_{k+1} x r_{k+1})`,
/// `r_k = (x, y, -s/2)`, `r_{k+1} = (x, y, s/2)`.
fn jump(q: &[f64; 12], x: f64, y: f64, half: f64) -> [f64; 3] {
    let side = |u: &[f64], t: &[f64], rz: f64| [u[0] + (t[1] * rz - t[2] * y), u[1] + (t[2] * x - t[0] * rz), u[2] + (t[0] * y - t[1] * x)];
    let a = side(&q[0..3], &q[3..6], -half);
    let b = side(&q[6..9], &q[9..12], half);
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The map `delta = (B0 + x Bx + y By) q`: its three 3 by 12 parts, each entry 0 or +-1 (or +-s/2).
#[derive(Debug, Clone)]
struct JumpMap {
    b0: [[f64; 12]; 3],
    bx: [[f64; 12]; 3],
    by: [[f64; 12]; 3],
}

impl JumpMap {
    fn new(spacing_m: f64) -> JumpMap {
        let half = spacing_m / 2.0;
        let mut m = JumpMap { b0: [[0.0; 12]; 3], bx: [[0.0; 12]; 3], by: [[0.0; 12]; 3] };
        for j in 0..12 {
            let mut e = [0.0; 12];
            e[j] = 1.0;
            let (d0, dx, dy) = (jump(&e, 0.0, 0.0, half), jump(&e, 1.0, 0.0, half), jump(&e, 0.0, 1.0, half));
            for c in 0..3 {
                m.b0[c][j] = d0[c];
                m.bx[c][j] = dx[c] - d0[c];
                m.by[c][j] = dy[c] - d0[c];
            }
        }
        m
    }

    /// `[fracture.bond]` `integral B^T D B dA` over a region with moments `mo`, `D = diag(G, G, E) / s`.
    fn stiffness(&self, mo: &Moments, d: [f64; 3]) -> [[f64; 12]; 12] {
        let [a, sx, sy, ixx, ixy, iyy] = *mo;
        let mut k = [[0.0; 12]; 12];
        for (i, row) in k.iter_mut().enumerate() {
            for (j, kij) in row.iter_mut().enumerate() {
                let mut sum = 0.0;
                for (c, dc) in d.iter().enumerate() {
                    let (p0, px, py) = (self.b0[c][i], self.bx[c][i], self.by[c][i]);
                    let (q0, qx, qy) = (self.b0[c][j], self.bx[c][j], self.by[c][j]);
                    let v = a * (p0 * q0)
                        + sx * (p0 * qx + px * q0)
                        + sy * (p0 * qy + py * q0)
                        + ixx * (px * qx)
                        + ixy * (px * qy + py * qx)
                        + iyy * (py * qy);
                    sum += dc * v;
                }
                *kij = sum;
            }
        }
        k
    }
}

/// The kept factorisation (`[fracture.system]`): the unknowns, the unscaled lower triangle, the
/// scaling and faer's factors.
#[derive(Debug, Clone)]
struct Factor {
    /// Per station: the index of its first unknown, None when clamped or cut off.
    dof_of: Vec<Option<usize>>,
    /// The unscaled lower triangle of K, as (row, column, value), column then row order.
    lower: Vec<(usize, usize, f64)>,
    /// `D^-1/2`, per unknown.
    scale: Vec<f64>,
    symbolic: SymbolicLlt<usize>,
    llt: Llt<usize, f64>,
    /// The condition estimate of the scaled K.
    condition: f64,
}

/// `[fracture.stations]` .. `[fracture.pieces]` the elastic network of a stick.
#[derive(Debug, Clone)]
pub struct Network {
    shape: Shape,
    material: Material,
    sector_moments: Vec<Moments>,
    sector_ends: Vec<[f64; 4]>,
    jump: JumpMap,
    broken: Vec<bool>,
    clamped: Vec<bool>,
    factor: Option<Factor>,
    factorizations: u32,
    /// `[fracture.figure]` the first solve of the last [`Network::load`] (before any bond of it
    /// broke): what a study reads after a run's step.
    last_first: Option<Box<Solution>>,
}

impl Network {
    /// Build the intact network of `shape` in `material`; errors name what is out of range and a
    /// grip that clamps nothing (`[fracture.grip]`).
    pub fn new(shape: Shape, material: Material) -> Result<Network, FractureError> {
        check("the radius (m)", "finite and above 0", shape.radius_m, shape.radius_m > 0.0)?;
        check("the spacing (m)", "finite and above 0", shape.spacing_m, shape.spacing_m > 0.0)?;
        check("the sectors", "at least 3", shape.sectors as f64, shape.sectors >= 3)?;
        check("the stations", "at least 2", shape.stations_z_m.len() as f64, shape.stations_z_m.len() >= 2)?;
        check("young_modulus_pa", "finite and above 0", material.young_modulus_pa, material.young_modulus_pa > 0.0)?;
        check("strength_pa", "finite and above 0", material.strength_pa, material.strength_pa > 0.0)?;
        check("poisson_ratio", "in [0, 0.5)", material.poisson_ratio, (0.0..0.5).contains(&material.poisson_ratio))?;
        let clamped: Vec<bool> = shape.stations_z_m.iter().map(|&z| z <= shape.grip_edge_z_m).collect();
        if !clamped.iter().any(|&c| c) {
            return Err(FractureError::NoClampedStation {
                edge_z_m: shape.grip_edge_z_m,
                last_z_m: *shape.stations_z_m.last().expect("two stations"),
            });
        }
        let sector_moments = (0..shape.sectors).map(|m| sector_moments(shape.radius_m, m, shape.sectors)).collect();
        let sector_ends = (0..shape.sectors).map(|m| sector_ends(m, shape.sectors)).collect();
        let jump = JumpMap::new(shape.spacing_m);
        let broken = vec![false; shape.bonds()];
        Ok(Network {
            shape,
            material,
            sector_moments,
            sector_ends,
            jump,
            broken,
            clamped,
            factor: None,
            factorizations: 0,
            last_first: None,
        })
    }

    /// The geometry.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The material.
    pub fn material(&self) -> &Material {
        &self.material
    }

    /// Whether each bond is broken, by id.
    pub fn broken(&self) -> &[bool] {
        &self.broken
    }

    /// Whether each station is clamped by the grip.
    pub fn clamped(&self) -> &[bool] {
        &self.clamped
    }

    /// `[fracture.figure]` the first solve of the last [`Network::load`] whose first solve
    /// succeeded, before any bond of that load broke (in a run: the step's stress along the stick
    /// before its breaks); None before the first.
    pub fn last_first_solve(&self) -> Option<&Solution> {
        self.last_first.as_deref()
    }

    /// Factorisations done so far (`[fracture.system]`).
    pub fn factorizations(&self) -> u32 {
        self.factorizations
    }

    /// `[fracture.break]` break one bond by hand (a notch, a test's nearly cut stick); the kept
    /// factorisation is dropped.
    pub fn break_bond(&mut self, id: usize) {
        assert!(id < self.broken.len(), "bond {id} of {}", self.broken.len());
        if !self.broken[id] {
            self.broken[id] = true;
            self.factor = None;
        }
    }

    fn sectors_left(&self, k: usize) -> u32 {
        let n = self.shape.sectors as usize;
        self.broken[k * n..(k + 1) * n].iter().filter(|&&b| !b).count() as u32
    }

    /// `[fracture.pieces]` the runs of connected stations, from the tip.
    pub fn pieces(&self) -> Vec<Piece> {
        let mut pieces = Vec::new();
        let mut first = 0;
        let last = self.shape.stations_z_m.len() - 1;
        for k in 0..=last {
            if k == last || self.sectors_left(k) == 0 {
                let held = self.clamped[first..=k].iter().any(|&c| c);
                pieces.push(Piece { first_station: first, last_station: k, held });
                first = k + 1;
            }
        }
        pieces
    }

    /// The held piece: the run of connected stations with the clamped ones (the clamped stations
    /// are the back run, so one piece holds them all).
    fn held_piece(&self) -> Piece {
        *self.pieces().iter().find(|p| p.held).expect("the clamped stations are in a piece")
    }

    /// `[fracture.conditioning]` the thinnest neck of the held piece.
    pub fn neck(&self) -> Neck {
        let held = self.held_piece();
        let n = self.shape.sectors;
        let mut neck = Neck { interface: held.first_station, sectors_left: n, sectors: n };
        for k in held.first_station..held.last_station {
            let left = self.sectors_left(k);
            if left < neck.sectors_left {
                neck = Neck { interface: k, sectors_left: left, sectors: n };
            }
        }
        neck
    }

    /// `[fracture.bond]` the moments of interface k's unbroken sectors, summed in sector order from +0.
    fn interface_moments(&self, k: usize) -> Moments {
        let n = self.shape.sectors as usize;
        let mut mo = [0.0; 6];
        for m in 0..n {
            if !self.broken[k * n + m] {
                for (t, s) in mo.iter_mut().zip(&self.sector_moments[m]) {
                    *t += s;
                }
            }
        }
        mo
    }

    fn traction_factors(&self) -> [f64; 3] {
        let s = self.shape.spacing_m;
        let g = self.material.shear_modulus_pa();
        [g / s, g / s, self.material.young_modulus_pa / s]
    }

    /// `[fracture.system]` the unknowns: the held piece's stations that are not clamped, in order.
    fn dofs(&self) -> (Vec<Option<usize>>, usize) {
        let held = self.held_piece();
        let mut dof_of = vec![None; self.shape.stations_z_m.len()];
        let mut next = 0;
        for (k, d) in dof_of.iter_mut().enumerate() {
            if k >= held.first_station && k <= held.last_station && !self.clamped[k] {
                *d = Some(next);
                next += STATION_DOFS;
            }
        }
        (dof_of, next)
    }

    /// `[fracture.system]` the lower triangle of K over the unknowns `dof_of`, interface by
    /// interface in id order, entry by entry; returned in column then row order.
    fn assemble(&self, dof_of: &[Option<usize>]) -> Vec<(usize, usize, f64)> {
        let d = self.traction_factors();
        let mut entries: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        for k in 0..self.shape.interfaces() {
            if self.sectors_left(k) == 0 || (dof_of[k].is_none() && dof_of[k + 1].is_none()) {
                continue;
            }
            let ke = self.jump.stiffness(&self.interface_moments(k), d);
            let global = |i: usize| if i < STATION_DOFS { dof_of[k].map(|b| b + i) } else { dof_of[k + 1].map(|b| b + i - STATION_DOFS) };
            for (i, row) in ke.iter().enumerate() {
                for (j, &v) in row.iter().enumerate() {
                    if let (Some(gi), Some(gj)) = (global(i), global(j))
                        && gi >= gj
                    {
                        *entries.entry((gj, gi)).or_insert(0.0) += v;
                    }
                }
            }
        }
        entries.into_iter().map(|((col, row), v)| (row, col, v)).collect()
    }

    /// `[fracture.system]` factor K (scaled by its diagonal), keeping the symbolic analysis when
    /// the unknowns are the same as the last factorisation's.
    fn factor(&mut self) -> Result<(), FractureError> {
        let (dof_of, n) = self.dofs();
        let lower = self.assemble(&dof_of);
        let mut diag = vec![0.0; n];
        for &(r, c, v) in &lower {
            if r == c {
                diag[r] = v;
            }
        }
        let neck = self.neck();
        if diag.iter().any(|&v| !(v > 0.0 && v.is_finite())) {
            return Err(FractureError::NotPositiveDefinite { neck });
        }
        let scale: Vec<f64> = diag.iter().map(|&v| 1.0 / v.sqrt()).collect();
        let triplets: Vec<Triplet<usize, usize, f64>> =
            lower.iter().map(|&(r, c, v)| Triplet::new(r, c, v * scale[r] * scale[c])).collect();
        let matrix =
            SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets).map_err(|_| FractureError::NotPositiveDefinite { neck })?;
        let reuse = self.factor.as_ref().filter(|f| f.dof_of == dof_of).map(|f| f.symbolic.clone());
        let symbolic = match reuse {
            Some(s) => s,
            None => SymbolicLlt::try_new(matrix.symbolic(), Side::Lower).map_err(|_| FractureError::NotPositiveDefinite { neck })?,
        };
        let llt = Llt::try_new_with_symbolic(symbolic.clone(), matrix.as_ref(), Side::Lower)
            .map_err(|_| FractureError::NotPositiveDefinite { neck })?;
        self.factorizations += 1;
        let condition = condition_estimate(&triplets, &llt, n);
        if condition.is_nan() || condition > FRACTURE_CONDITION_LIMIT {
            self.factor = None;
            return Err(FractureError::IllConditioned {
                condition: if condition.is_nan() { f64::INFINITY } else { condition },
                residual: 0.0,
                neck,
            });
        }
        self.factor = Some(Factor { dof_of, lower, scale, symbolic, llt, condition });
        Ok(())
    }

    /// `[fracture.system]` `[fracture.stress]` `[fracture.conditioning]` the static deflection
    /// under `loads` (one per station, body frame; clamped and cut-off stations' loads are taken by
    /// the grip or leave with their piece), factoring only when K changed since the last solve.
    pub fn solve(&mut self, loads: &[StationLoad]) -> Result<Solution, FractureError> {
        assert_eq!(loads.len(), self.shape.stations_z_m.len(), "one load per station");
        for (k, l) in loads.iter().enumerate() {
            let all = [l.force_n.x, l.force_n.y, l.force_n.z, l.moment_n_m.x, l.moment_n_m.y, l.moment_n_m.z];
            if all.iter().any(|v| !v.is_finite()) {
                return Err(FractureError::NonFiniteLoad { station: k });
            }
        }
        if self.dofs().1 == 0 {
            // the grip holds all that is left: nothing moves, nothing is stressed
            let displacement = vec![[0.0; STATION_DOFS]; loads.len()];
            return Ok(Solution {
                displacement,
                stress_pa: vec![0.0; self.shape.bonds()],
                residual: 0.0,
                condition: 1.0,
                neck: self.neck(),
            });
        }
        if self.factor.is_none() {
            self.factor()?;
        }
        let f = self.factor.as_ref().expect("factored");
        let n = f.scale.len();
        let mut rhs = Mat::<f64>::zeros(n, 1);
        for (k, base) in f.dof_of.iter().enumerate() {
            if let Some(b) = base {
                let l = &loads[k];
                let v = [l.force_n.x, l.force_n.y, l.force_n.z, l.moment_n_m.x, l.moment_n_m.y, l.moment_n_m.z];
                for (i, vi) in v.iter().enumerate() {
                    rhs[(b + i, 0)] = vi * f.scale[b + i];
                }
            }
        }
        let f_unscaled: Vec<f64> = (0..n).map(|i| rhs[(i, 0)] / f.scale[i]).collect();
        f.llt.solve_in_place(rhs.as_mut());
        let x: Vec<f64> = (0..n).map(|i| rhs[(i, 0)] * f.scale[i]).collect();
        let residual = relative_residual(&f.lower, &x, &f_unscaled);
        let neck = self.neck();
        if residual.is_nan() || residual > FRACTURE_RESIDUAL_LIMIT {
            return Err(FractureError::IllConditioned {
                condition: f.condition,
                residual: if residual.is_nan() { f64::INFINITY } else { residual },
                neck,
            });
        }
        let mut displacement = vec![[0.0; STATION_DOFS]; loads.len()];
        for (k, base) in f.dof_of.iter().enumerate() {
            if let Some(b) = base {
                displacement[k].copy_from_slice(&x[*b..b + STATION_DOFS]);
            }
        }
        let stress_pa = self.stresses(&displacement, &f.dof_of);
        // [fracture.conditioning] a residual within its limit does not rule out an overflow: a
        // load near f64::MAX gives infinite displacements or stresses (and inf - inf a NaN)
        if displacement.iter().flatten().chain(&stress_pa).any(|v| !v.is_finite()) {
            let load_n = loads
                .iter()
                .flat_map(|l| [l.force_n.x, l.force_n.y, l.force_n.z, l.moment_n_m.x, l.moment_n_m.y, l.moment_n_m.z])
                .fold(0.0f64, |a, v| a.max(v.abs()));
            return Err(FractureError::Overflow { load_n, neck });
        }
        Ok(Solution { displacement, stress_pa, residual, condition: f.condition, neck })
    }

    /// `[fracture.stress]` each bond's stress: the largest normal traction `E delta_z / s` over its
    /// sector; 0 for a broken bond or one with no unknown on either side.
    fn stresses(&self, displacement: &[[f64; STATION_DOFS]], dof_of: &[Option<usize>]) -> Vec<f64> {
        let n = self.shape.sectors as usize;
        let e_over_s = self.material.young_modulus_pa / self.shape.spacing_m;
        let mut out = vec![0.0; self.shape.bonds()];
        for k in 0..self.shape.interfaces() {
            if dof_of[k].is_none() && dof_of[k + 1].is_none() {
                continue;
            }
            let mut q = [0.0; 12];
            q[..STATION_DOFS].copy_from_slice(&displacement[k]);
            q[STATION_DOFS..].copy_from_slice(&displacement[k + 1]);
            let row = |b: &[[f64; 12]; 3]| b[2].iter().zip(&q).fold(0.0, |acc, (bi, qi)| acc + bi * qi);
            let field = [e_over_s * row(&self.jump.b0), e_over_s * row(&self.jump.bx), e_over_s * row(&self.jump.by)];
            for m in 0..n {
                if !self.broken[k * n + m] {
                    out[k * n + m] = sector_max(field, self.shape.radius_m, &self.sector_ends[m]);
                }
            }
        }
        out
    }

    /// `[fracture.break]` `[fracture.pieces]` solve under `loads`, break the most stressed bond
    /// above the strength, refactor and solve again, until no bond exceeds it.
    pub fn load(&mut self, loads: &[StationLoad]) -> Result<Loaded, FractureError> {
        let before = self.factorizations;
        let first = self.solve(loads)?;
        self.last_first = Some(Box::new(first.clone()));
        let mut solution = first.clone();
        let mut broken = Vec::new();
        while let Some((id, s)) = solution.largest() {
            if s.is_nan() || s <= self.material.strength_pa {
                break;
            }
            self.break_bond(id);
            broken.push(id);
            solution = self.solve(loads)?;
        }
        Ok(Loaded { solution, first, broken, pieces: self.pieces(), factorizations: self.factorizations - before })
    }

    /// `[fracture.system]` the unknowns' count and the lower triangle of the current K (row,
    /// column, value; unscaled), for a dense solve to compare with.
    pub fn lower_triangle(&self) -> (usize, Vec<(usize, usize, f64)>) {
        let (dof_of, n) = self.dofs();
        (n, self.assemble(&dof_of))
    }
}

fn check(what: &'static str, allowed: &'static str, value: f64, ok: bool) -> Result<(), FractureError> {
    if ok && value.is_finite() { Ok(()) } else { Err(FractureError::Input { what, allowed, value }) }
}

/// `[fracture.conditioning]` `|K x - f| / (|K| |x| + |f|)`, infinity norms, K from its lower triangle.
fn relative_residual(lower: &[(usize, usize, f64)], x: &[f64], f: &[f64]) -> f64 {
    let n = x.len();
    let mut kx = vec![0.0; n];
    let mut row_abs = vec![0.0; n];
    for &(r, c, v) in lower {
        kx[r] += v * x[c];
        row_abs[r] += v.abs();
        if r != c {
            kx[c] += v * x[r];
            row_abs[c] += v.abs();
        }
    }
    let inf = |v: &[f64]| v.iter().fold(0.0f64, |a, b| if b.is_nan() { f64::NAN } else { a.max(b.abs()) });
    let r: Vec<f64> = kx.iter().zip(f).map(|(a, b)| a - b).collect();
    let denom = inf(&row_abs) * inf(x) + inf(f);
    if denom == 0.0 { if inf(&r) == 0.0 { 0.0 } else { f64::INFINITY } } else { inf(&r) / denom }
}

/// `[fracture.conditioning]` the condition number of the scaled K (lower triangle `a`, factors
/// `llt`), estimated by [`CONDITION_ITERATIONS`] power iterations for its largest eigenvalue and
/// as many inverse iterations (re-solves) for its smallest, each from the unit vector of equal
/// entries.
fn condition_estimate(a: &[Triplet<usize, usize, f64>], llt: &Llt<usize, f64>, n: usize) -> f64 {
    let unit = |v: &mut Mat<f64>| {
        let norm = (0..n).fold(0.0, |acc, i| acc + v[(i, 0)] * v[(i, 0)]).sqrt();
        for i in 0..n {
            v[(i, 0)] /= norm;
        }
        norm
    };
    let start = || Mat::<f64>::from_fn(n, 1, |_, _| 1.0);
    let mut v = start();
    unit(&mut v);
    let mut largest = 0.0;
    for _ in 0..CONDITION_ITERATIONS {
        let mut w = Mat::<f64>::zeros(n, 1);
        for t in a {
            w[(t.row, 0)] += t.val * v[(t.col, 0)];
            if t.row != t.col {
                w[(t.col, 0)] += t.val * v[(t.row, 0)];
            }
        }
        largest = unit(&mut w);
        v = w;
    }
    let mut v = start();
    unit(&mut v);
    let mut inverse_largest = 0.0;
    for _ in 0..CONDITION_ITERATIONS {
        llt.solve_in_place(v.as_mut());
        inverse_largest = unit(&mut v);
    }
    largest * inverse_largest
}
