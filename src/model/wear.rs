//! The wear model (`[wear.*]`, `run.reading = "wear"`): a model change beyond the paper, beside
//! its two readings. It is the physical reading with three changes, each fixing a defect measured
//! in the paper's model (`spec/wear.md`):
//!
//! - `[wear.bond]` a bond breaks when the frictional work its particle has carried reaches the
//!   bond energy `w V` (specific wear energy times the volume one recession removes), not when
//!   friction per touching particle reaches `f_bond`: in the paper's model wear stops for good
//!   once about `mu_k N / f_bond` particles touch, ignores sliding distance (exponent 0.00) and
//!   goes as r^2.4 with the particle radius;
//! - `[wear.friction]` friction stays Coulomb friction while bonds break: in the paper's model a
//!   breaking particle resists only `f_bond`, so writing removed 74 to 92 % of the friction;
//! - `[wear.deposit]` the chalk a particle loses is laid on the board along its slip: the paper's
//!   model leaves one 0.4 mm dot per recession, never a line.

use crate::model::particles::inset;
use crate::model::scene::{Chalk, Reading, Representation};

/// The wear model's constants for one stick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WearModel {
    /// Specific wear energy w, J/m^3.
    pub wear_energy_j_m3: f64,
    /// `[wear.volume]` the volume one recession removes, m^3.
    pub volume_m3: f64,
    /// `[wear.bond]` the bond energy `w V`, J.
    pub bond_energy_j: f64,
    /// `[wear.deposit]` the width of the strip one particle lays down, m.
    pub width_m: f64,
}

impl WearModel {
    /// `[wear.volume]` a particle stands for a column of the stick along the axis, and one
    /// recession (by 2r) removes its slice: tip-rings, the tip grid's cell, `V = s^2 2r`
    /// (`s = tip_spacing_m`; a rim particle of the rings is given the same cell); uniform, an
    /// equal share of the stick, `V = pi Rd^2 L / n`. The strip a particle lays down is as wide
    /// as its column, `sqrt(V / 2r)`: `s` for tip-rings, so neighbouring particles' strips tile.
    pub fn new(chalk: &Chalk, reading: Reading) -> WearModel {
        let r = chalk.particle_radius_m;
        let (volume_m3, width_m) = match chalk.representation {
            Representation::TipRings => {
                let s = chalk.tip_spacing_m;
                (s * s * (2.0 * r), s)
            }
            Representation::Uniform => {
                let rd = chalk.radius_m - inset(chalk, reading);
                let v = std::f64::consts::PI * rd * rd * chalk.length_m / f64::from(chalk.particles);
                (v, (v / (2.0 * r)).sqrt())
            }
        };
        let w = chalk.wear_energy_j_m3;
        WearModel { wear_energy_j_m3: w, volume_m3, bond_energy_j: w * volume_m3, width_m }
    }
}

/// `[wear.deposit]` chalk laid on the board in one step by one particle: `volume_m3` spread
/// evenly over the strip of width `width_m` that the particle's contact point swept from `from`
/// to `to` (board coordinates, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deposit {
    /// Where the contact point was at the start of the step, `[u, v]`, m.
    pub from: [f64; 2],
    /// Where it is at the end, m.
    pub to: [f64; 2],
    /// Chalk volume laid down, m^3.
    pub volume_m3: f64,
    /// Width of the strip, m.
    pub width_m: f64,
    /// `[board.contact]` how deep into the board's texture the stick reached while it laid this
    /// strip, in RMS heights (`-inf`: every cell, the paper's readings' marks and swept strips).
    pub level: f64,
}
