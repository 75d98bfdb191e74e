//! The step of paper section 3.1, deliberately literal: one function per phase, in the paper's
//! order. Where the paper cannot be run as written, or is physically wrong, the `Reading`
//! chooses between the literal reading and the physical one; each such place cites its clause
//! in `spec/model.md` and its erratum in `spec/errata.md`.

use serde::Serialize;

use crate::model::fracture::station_loads;
use crate::model::hand::{HandMode, Target};
use crate::model::scene::Reading;
use crate::model::stick::Driver;
use crate::model::stick::{Pending, Stick};
use crate::model::turn::{next_omega, rotation_vector, turned_frame};
use crate::model::wear::Deposit;
use crate::num::vec::{Vec3, cross, dot, norm, unit_or_zero};

/// Phase 1's result: the forces for this step.
#[derive(Debug, Clone, Copy)]
pub struct Forces {
    /// m g, N.
    pub f_gravity: Vec3,
    /// The hand's force at the start of the step, N.
    pub f_applied: Vec3,
    /// Normal force, N.
    pub f_normal: Vec3,
    /// Friction before the bond test (phase 1's `ffriction`), N.
    pub f_friction: Vec3,
    /// The tangential load `fperp`, N.
    pub f_perp: Vec3,
    /// Whether the stick counted as motionless (`[step.rest]`).
    pub at_rest: bool,
    /// Whether static friction held.
    pub static_hold: bool,
    /// `[hand.schedule]` the hand's target at the start of the step, when a hand drives the stick.
    pub hand: Option<Target>,
}

/// Phase 3's result.
#[derive(Debug, Clone, Default)]
pub struct Evaluation {
    /// Sum of the per-particle resistances, N.
    pub resist: f64,
    /// Ids flagged with a broken bond this step, in visiting order (`[trace.ids]`).
    pub broken: Vec<u32>,
    /// Push-out corrections this step.
    pub corrections: u32,
    /// Passes over the particles (1 + restarts).
    pub passes: u32,
    /// Whether the correction bound was hit.
    pub bound_hit: bool,
    /// Particles through the board when the evaluation began.
    pub crossing: usize,
    /// Particles touching at the end of the evaluation: the next step's collision count.
    pub collisions_after: usize,
}

/// One record of the trace: the state after `step` steps and what happened during that step.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StepRecord {
    /// Steps taken, 1-based.
    pub step: u64,
    /// Time after this step, s: `step * timestep_s`.
    pub t: f64,
    /// Centre after the step, m.
    pub center: [f64; 3],
    /// Velocity after the step, m/s.
    pub velocity: [f64; 3],
    /// Applied force used this step, N.
    pub f_applied: [f64; 3],
    /// Gravity force, N.
    pub f_gravity: [f64; 3],
    /// Normal force, N.
    pub f_normal: [f64; 3],
    /// Friction actually applied (after the bond test: `ffriction = resist`), N.
    pub f_friction: [f64; 3],
    /// Net force, N.
    pub f_net: [f64; 3],
    /// The collision count used this step (from the previous step).
    pub collisions: usize,
    /// Particles through the board at the start of phase 3.
    pub crossing: usize,
    /// Push-out corrections this step.
    pub corrections: u32,
    /// Passes over the particles in phase 3.
    pub passes: u32,
    /// Whether the correction bound was hit.
    pub correction_bound_hit: bool,
    /// Ids flagged with a broken bond this step.
    pub broken: Vec<u32>,
    /// Ids receded this step.
    pub receded: Vec<u32>,
    /// Board points marked this step, m (world), one per receded id, same order.
    pub marks: Vec<[f64; 3]>,
    /// Particles touching after phase 3: the collision count for the next step.
    pub contacts: usize,
    /// `[hand.schedule]` the hand's target for the tip at the start of the step, m (world); only
    /// when a hand drives the stick.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hand: Option<[f64; 3]>,
    /// `[wear.bond]` wear reading only: `[id, J]` for each particle that carried frictional work
    /// this step, its work since its last recession after the step, in id order.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub work: Option<Vec<(u32, f64)>>,
    /// `[hand.turn]` wear reading with a hand: the stick's orientation after the step, the body's
    /// x axis in the world.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub e1: Option<[f64; 3]>,
    /// `[hand.turn]` the body's y axis in the world after the step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub e2: Option<[f64; 3]>,
    /// `[hand.turn]` the stick's axis in the world after the step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axis: Option<[f64; 3]>,
    /// `[hand.turn]` the angular velocity after the step, rad/s (world).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub omega: Option<[f64; 3]>,
    /// `[wear.patch]` the tip's reference point after the step, as an offset from the centre, m
    /// (world).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tip_offset: Option<[f64; 3]>,
    /// `[fracture.record]` fracture runs only: the bonds that broke this step (ids `k n + m` of
    /// `[fracture.bond]`), in the order they broke.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub snapped: Option<Vec<u32>>,
    /// `[fracture.record]` fracture runs only: the pieces the stick is in after the step
    /// (`[fracture.pieces]`; 1 while it is whole).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pieces: Option<usize>,
    /// What the step did that the trace does not record (board deposits, slip, work).
    #[serde(skip)]
    pub extra: StepExtra,
}

/// What one step did beyond its record: the board's deposits and the numbers of the writing
/// summary (`[output.writing]`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepExtra {
    /// `[wear.deposit]` chalk laid on the board (wear reading).
    pub deposits: Vec<Deposit>,
    /// The strips the touching particles swept (every reading; volume 0).
    pub swept: Vec<Deposit>,
    /// Work done against friction this step, J: `max(0, -f_friction . dx)`.
    pub friction_work_j: f64,
    /// Tangential displacement of the stick this step while touching, m (0 when nothing touched).
    pub slip_m: f64,
    /// Particles touching at the end of phase 3 (the ones that slid).
    pub touching: usize,
    /// `[wear.deposit]` chalk worn off this step, m^3 (wear reading): the touching particles'
    /// work over w.
    pub worn_m3: f64,
    /// Distance between the hand's target and the tip in the board's plane at the start of the
    /// step, when the hand was pressing, m.
    pub hand_lag_m: Option<f64>,
}

/// Phase 4's result.
#[derive(Debug, Clone)]
pub struct Integration {
    /// The hand's force actually applied, N: phase 1's, or the implicit grip's (`[hand.implicit]`).
    pub f_applied: Vec3,
    /// The friction actually applied, N.
    pub f_friction: Vec3,
    /// The net force, N.
    pub f_net: Vec3,
    /// What the step did beyond its record.
    pub extra: StepExtra,
    /// `[wear.bond]` the particles that carried work, with their work after the step.
    pub work: Option<Vec<(u32, f64)>>,
    /// `[fracture.load]` fracture runs: each patch particle's share of the contact force, body
    /// frame, N, in id order (empty otherwise).
    pub contact: Vec<(u32, Vec3)>,
}

/// `[motion.applied]` the hand's force at time t: piecewise linear between keyframes, held
/// before the first and after the last; zero without keyframes (a valid scene has at least one).
pub fn applied_force(keys: &[[f64; 4]], t: f64) -> Vec3 {
    let f = |k: &[f64; 4]| Vec3::new(k[1], k[2], k[3]);
    let (Some(first), Some(last)) = (keys.first(), keys.last()) else { return Vec3::zeros() };
    if t <= first[0] {
        return f(first);
    }
    if t >= last[0] {
        return f(last);
    }
    let i = keys.partition_point(|k| k[0] <= t) - 1;
    let (a, b) = (&keys[i], &keys[i + 1]);
    let w = (t - a[0]) / (b[0] - a[0]);
    f(a) + (f(b) - f(a)) * w
}

impl Stick {
    /// `[motion.applied]` or `[hand.coupling]` the force that drives the stick at time t, and the
    /// hand's target when a hand drives it.
    fn driving_force(&self, t: f64) -> (Vec3, Option<Target>) {
        match &self.c.driver {
            Driver::Keyframes(keys) => (applied_force(keys, t), None),
            Driver::Hand(plan) => {
                let target = plan.target(t);
                (plan.force(&target, &self.tip(), &self.velocity, &self.c.board), Some(target))
            }
        }
    }

    /// Phase 1 (`[step.normal]`, `[step.perp]`, `[step.rest]`, `[step.friction.static]`,
    /// `[step.friction.breakaway]`, `[step.friction.kinetic]`): normal and friction from the
    /// previous step's collision count.
    pub fn phase1_forces(&self) -> Forces {
        let t = self.steps_taken as f64 * self.c.dt;
        let f_gravity = self.c.gravity * self.mass;
        let (f_applied, hand) = self.driving_force(t);
        let zero = Vec3::zeros();
        let mut out =
            Forces { f_gravity, f_applied, f_normal: zero, f_friction: zero, f_perp: zero, at_rest: false, static_hold: false, hand };
        if self.prev_collisions == 0 {
            return out;
        }
        let n = self.c.board.n;
        let load = f_gravity + f_applied;
        let load_n = dot(&load, &n);
        out.f_normal = match self.reading {
            // literal: fnormal = (fgravity + fapplied).Dot(cbnormal) * cbnormal, the load's own
            // normal component, which points into the board (erratum E4, `[step.normal]`).
            Reading::Literal => n * load_n,
            // physical: the board pushes back on a load into it, and never pulls.
            Reading::Physical | Reading::Wear => n * (-load_n.min(0.0)),
        };
        // fperp: the tangential component of the load (erratum E5, `[step.perp]`).
        let f_perp = load - n * load_n;
        out.f_perp = f_perp;
        let n_mag = norm(&out.f_normal);
        // [hand.turn] a turning stick slides at its contact point: v + omega x (tip - r n)
        let v_c = if self.c.turns { self.velocity + cross(&self.omega, &(self.tip_offset - n * self.c.r)) } else { self.velocity };
        let v_t = v_c - n * dot(&v_c, &n);
        out.at_rest = match self.reading {
            // literal: vel == 0, every component exactly zero (erratum E8, `[step.rest]`).
            Reading::Literal => self.velocity.x == 0.0 && self.velocity.y == 0.0 && self.velocity.z == 0.0,
            // physical: kinetic friction would stop the tangential motion within this step.
            Reading::Physical | Reading::Wear => norm(&v_t) <= self.c.mu_kinetic * n_mag * self.c.dt / self.mass,
        };
        let perp_mag = norm(&f_perp);
        out.f_friction = if out.at_rest {
            if perp_mag <= n_mag * self.c.mu_static {
                out.static_hold = true;
                -f_perp
            } else {
                match self.reading {
                    // literal: ffriction = fperp.Norm() * |fnormal| * mustatic (erratum E7,
                    // `[step.friction.breakaway]`).
                    Reading::Literal => unit_or_zero(&f_perp) * (n_mag * self.c.mu_static),
                    // physical: the contact slips; kinetic friction opposes the load.
                    Reading::Physical | Reading::Wear => unit_or_zero(&f_perp) * (-(n_mag * self.c.mu_kinetic)),
                }
            }
        } else {
            match self.reading {
                // literal: ffriction = fperpendicular.Norm() * |fnormal| * mukinetic.
                Reading::Literal => unit_or_zero(&f_perp) * (n_mag * self.c.mu_kinetic),
                // physical: kinetic friction opposes the tangential velocity.
                Reading::Physical | Reading::Wear => unit_or_zero(&v_t) * (-(n_mag * self.c.mu_kinetic)),
            }
        };
        out
    }

    /// Phase 2 (`[step.recede]`, `[board.mark]`): every particle flagged last step marks the
    /// board at its contact point and recedes by 2r anti-parallel to the axis.
    /// Returns the receded ids and the marks (world), in flag order.
    pub fn phase2_recede(&mut self) -> (Vec<u32>, Vec<[f64; 3]>) {
        let flagged = std::mem::take(&mut self.flagged);
        if flagged.is_empty() {
            return (flagged, Vec::new());
        }
        let base = self.base();
        let mut marks = Vec::with_capacity(flagged.len());
        for &id in &flagged {
            let i = id as usize;
            let p = self.world(i);
            let s = self.distance(base, i);
            marks.push((p - self.c.board.n * s).into());
            self.recede_one(i);
        }
        if !self.refresh_surface() {
            self.resort(&flagged);
        }
        (flagged, marks)
    }

    /// `[wear.settle]` the wear reading: when the recessions of phase 2 leave a stick that was
    /// touching and is pressed into the board touching nothing, it settles along -n onto its
    /// lowest active particle (the gap a recession opens is the discretisation's, not the
    /// chalk's), velocity unchanged.
    pub fn settle(&mut self, forces: &Forces) {
        let pressed = dot(&(forces.f_gravity + forces.f_applied), &self.c.board.n) < 0.0;
        if self.prev_collisions == 0 || !pressed || self.touching(self.base()) > 0 {
            return;
        }
        let Some(low) = self.lowest_id() else { return };
        // touching nothing: the lowest particle is above level + slack, so the gap is positive
        let gap = self.distance(self.base(), low as usize) - self.c.level;
        debug_assert!(gap > 0.0, "touching nothing leaves a gap");
        self.center -= self.c.board.n * gap;
    }

    /// Phase 3 (`[step.evaluate]`, `[step.bond]`, `[step.pushout]`, `[step.recount]`,
    /// `[step.loop]`, `[step.correction.bound]`, `[step.pushout.velocity]`).
    pub fn phase3_evaluate(&mut self, forces: &Forces) -> Evaluation {
        let mut ev = Evaluation::default();
        let friction_mag = norm(&forces.f_friction);
        let per = |count: usize| if count > 0 { friction_mag / count as f64 } else { 0.0 };
        let mut base = self.base();
        ev.crossing = self.through(base);
        // [step.share] literal: ff = ffriction / numcollisions, the previous step's count.
        // physical: the particles touching now share the friction, so that resist can never
        // exceed it (erratum E15: the paper's "always less resistance than the friction").
        let mut ff = match self.reading {
            Reading::Literal => per(self.prev_collisions),
            Reading::Physical | Reading::Wear => per(self.touching(base)),
        };
        loop {
            ev.passes += 1;
            let candidates = self.touching_ids(base);
            let mut restart = false;
            for &id in &candidates {
                let s = self.distance(base, id as usize);
                if s > self.c.level + self.c.slack {
                    continue; // not collided (any more)
                }
                // [wear.bond] in the wear reading no bond breaks by force: every touching particle
                // keeps its bond here (and may be pushed out); work decides in phase 4.
                if ff < self.c.f_bond || self.reading == Reading::Wear {
                    if s < self.c.level - self.c.slack {
                        if ev.corrections >= self.c.max_corrections {
                            ev.bound_hit = true;
                        } else {
                            // Determine translation T between p and the closest point on the
                            // surface; apply T to all particles (the centre carries them).
                            self.center += self.c.board.n * (self.c.level - s);
                            ev.corrections += 1;
                            if self.reading.physical() {
                                self.velocity = without_inward(self.velocity, self.c.board.n);
                            }
                            base = self.base();
                            ev.resist = 0.0;
                            ff = per(self.touching(base));
                            if self.reading.physical() {
                                ev.broken.clear();
                                restart = true;
                                break;
                            }
                        }
                    }
                    ev.resist += ff;
                } else {
                    ev.broken.push(id);
                    ev.resist += self.c.f_bond;
                }
            }
            if !restart {
                break;
            }
        }
        ev.collisions_after = self.touching(base);
        ev
    }

    /// Phase 4 (`[step.resist]`, `[step.net]`, `[step.integrate]`; `[wear.friction]`,
    /// `[wear.bond]`, `[wear.deposit]`): the friction actually applied, the net force,
    /// semi-implicit Euler, the translation, and what the touching particles did on the board.
    pub fn phase4_integrate(&mut self, forces: &Forces, ev: &Evaluation) -> Integration {
        let touching = self.touching_ids(self.base());
        let f_friction = match self.reading {
            // [wear.friction] Coulomb friction is kept while bonds break, and acts only while a
            // particle touches (so all of its work goes to the touching particles, [wear.bond])
            Reading::Wear if touching.is_empty() => Vec3::zeros(),
            Reading::Wear => forces.f_friction,
            // ffriction = resist: the magnitude becomes resist, the direction is kept (erratum E14,
            // `[step.resist]`).
            Reading::Literal | Reading::Physical => unit_or_zero(&forces.f_friction) * ev.resist,
        };
        let before = self.center;
        let (f_applied, f_net) = match (self.reading, &self.c.driver, &forces.hand) {
            // [hand.implicit] the wear reading's grip, integrated implicitly: the force it applied
            // is what the velocity change says, less the other forces
            (Reading::Wear, Driver::Hand(plan), Some(target)) => {
                let other = forces.f_gravity + forces.f_normal + f_friction;
                let v_new = plan.implicit_velocity(target, &self.tip(), &self.velocity, &other, self.mass, self.c.dt, &self.c.board);
                let f_applied = (v_new - self.velocity) * (self.mass / self.c.dt) - other;
                self.velocity = v_new;
                (f_applied, other + f_applied)
            }
            _ => {
                let f_net = forces.f_gravity + forces.f_applied + forces.f_normal + f_friction;
                let accel = f_net / self.mass;
                self.velocity += accel * self.c.dt;
                (forces.f_applied, f_net)
            }
        };
        if self.reading.physical() && forces.static_hold && ev.broken.is_empty() {
            // [step.stick] static friction held and no bond broke: the contact sticks.
            self.velocity = self.c.board.n * dot(&self.velocity, &self.c.board.n);
        }
        // Translation T = velocity * timestep (the paper's "timestamp", erratum E16,
        // `[step.integrate]`).
        self.center += self.velocity * self.c.dt;
        let dx = self.center - before;
        let mut extra = StepExtra { friction_work_j: (-dot(&f_friction, &dx)).max(0.0), ..StepExtra::default() };
        extra.touching = touching.len();
        if !touching.is_empty() {
            let dx_t = dx - self.c.board.n * dot(&dx, &self.c.board.n);
            extra.slip_m = norm(&dx_t);
        }
        extra.hand_lag_m = forces.hand.filter(|h| h.mode == HandMode::Press).map(|h| {
            let tip = self.tip_at(&before);
            norm(&Vec3::new(h.position[0] - tip[0], h.position[1] - tip[1], 0.0))
        });
        let mut contact = Vec::new();
        let work = if self.reading == Reading::Wear {
            let patch = self.patch_before(&before);
            if self.snap.is_some() {
                contact = self.contact_shares(&patch, &(forces.f_normal + f_friction));
            }
            let starts: Vec<[f64; 2]> = patch.iter().map(|&(id, _)| self.c.board.uv(&(before + self.offset_of(id as usize)))).collect();
            self.follow_pressure(&patch);
            if self.c.turns {
                // [hand.turn] the contact point moved with the turn too: its slip, and the work
                let cop = self.tip_offset - self.c.board.n * self.c.r;
                let phi = self.turn(&patch, &(forces.f_normal + f_friction));
                let dx_c = dx + (crate::model::turn::turned(&cop, &phi) - cop);
                extra.friction_work_j = (-dot(&f_friction, &dx_c)).max(0.0);
                if !touching.is_empty() {
                    extra.slip_m = norm(&(dx_c - self.c.board.n * dot(&dx_c, &self.c.board.n)));
                }
            }
            let work = self.wear_patch(&patch, &starts, &forces.f_normal, &mut extra);
            Some(work)
        } else {
            self.strips(&touching, &before, &mut extra)
        };
        Integration { f_applied, f_friction, f_net, extra, work, contact }
    }

    /// `[fracture.load]` the contact force `f` (normal and friction, world) shared over the patch
    /// as the wear reading shares the load (`[wear.patch]`: particle i's share `f w_i / S`, `S`
    /// the weights' sum in id order), each turned into the body frame now.
    fn contact_shares(&self, patch: &[(u32, f64)], f: &Vec3) -> Vec<(u32, Vec3)> {
        let total: f64 = patch.iter().map(|p| p.1).sum();
        let [e1, e2, a] = self.frame;
        patch
            .iter()
            .map(|&(id, w)| {
                let share = *f * (w / total);
                (id, Vec3::new(dot(&share, &e1), dot(&share, &e2), dot(&share, &a)))
            })
            .collect()
    }

    /// `[fracture.run]` load the network with the step's contact (`contact`, body frame), break
    /// bonds by `[fracture.break]`, and cut off what the grip no longer holds: the particles of
    /// the stations outside the held piece leave the run. Returns the bonds broken this step and
    /// the pieces after it; None when fracture is off.
    fn snap_step(&mut self, contact: &[(u32, Vec3)]) -> Option<(Vec<u32>, usize)> {
        let mut net = self.snap.take()?;
        let mut snapped = Vec::new();
        if !contact.is_empty() && self.fracture_error.is_none() {
            let points: Vec<Vec3> = contact.iter().map(|&(id, _)| self.body()[id as usize]).collect();
            let shares: Vec<Vec3> = contact.iter().map(|c| c.1).collect();
            let loads = station_loads(net.shape(), &points, &shares);
            match net.load(&loads) {
                Err(e) => self.fracture_error = Some(e),
                Ok(loaded) if !loaded.broken.is_empty() => {
                    snapped = loaded.broken.iter().map(|&b| b as u32).collect();
                    let held = *loaded.pieces.iter().find(|p| p.held).expect("the grip holds a piece");
                    let shape = net.shape();
                    let gone: Vec<u32> = (0..self.body().len())
                        .filter(|&i| {
                            !self.is_cut(i) && {
                                let k = shape.station_of(self.body()[i].z);
                                k < held.first_station || k > held.last_station
                            }
                        })
                        .map(|i| i as u32)
                        .collect();
                    if !gone.is_empty() {
                        self.cut_off(&gone);
                    }
                }
                Ok(_) => {}
            }
        }
        let pieces = net.pieces().len();
        self.snap = Some(net);
        Some((snapped, pieces))
    }

    /// The board strips the touching particles swept this step (from the centre `before` to
    /// now) and, in the wear reading, their work, flags and deposits (`[wear.bond]`,
    /// `[wear.deposit]`): the step's friction work is shared equally among them. A particle that
    /// starts touching continues the nearest end of the last trail (`[wear.trail]`).
    fn strips(&mut self, touching: &[u32], before: &Vec3, extra: &mut StepExtra) -> Option<Vec<(u32, f64)>> {
        let wear_on = self.reading == Reading::Wear;
        if !self.c.strips && !wear_on {
            return None;
        }
        let wear = self.c.wear;
        let share = if touching.is_empty() { 0.0 } else { extra.friction_work_j / touching.len() as f64 };
        let mut work = Vec::new();
        if self.c.strips {
            self.lay_strips(touching, before, share, extra);
        }
        if wear_on {
            extra.worn_m3 = share * touching.len() as f64 / wear.wear_energy_j_m3;
            for &id in touching {
                let i = id as usize;
                self.work[i] += share;
                if self.work[i] >= wear.bond_energy_j {
                    self.work[i] -= wear.bond_energy_j;
                    self.flagged.push(id);
                }
                work.push((id, self.work[i]));
            }
        }
        wear_on.then_some(work)
    }

    /// `[hand.turn]` the wear reading's turn in phase 4, after the translation: the contact's
    /// force `f` (normal force and friction) acts at the patch's centre of pressure, its contact
    /// points `o_i - r n` weighted as the patch's (`(sum of w_i (o_i - r n)) / (sum of w_i)`, in
    /// id order; no torque without a patch), so its torque is `r_cop x f`; the grip pulls toward
    /// the held orientation; the angular velocity is stepped implicitly and the frame turned by
    /// `omega dt`.
    fn turn(&mut self, patch: &[(u32, f64)], f: &Vec3) -> Vec3 {
        let mut torque = Vec3::zeros();
        if !patch.is_empty() {
            let n = self.c.board.n * self.c.r;
            let (mut sum, mut total) = (Vec3::zeros(), 0.0);
            for &(id, w) in patch {
                sum += (self.offset_of(id as usize) - n) * w;
                total += w;
            }
            torque = cross(&(sum / total), f);
        }
        let held = [self.c.e1, self.c.e2, self.c.axis];
        let theta = rotation_vector(&self.frame, &held);
        let (k, c) = self.c.torsion;
        self.omega = next_omega(&self.frame, &self.c.inertia, &self.omega, &torque, &theta, k, c, self.c.dt);
        let phi = self.omega * self.c.dt;
        let frame = turned_frame(&self.frame, &phi);
        self.turn_to(frame, &phi);
        phi
    }

    /// `[wear.patch]` the patch as it was at the start of phase 4, with the centre at `before`
    /// (phase 4 has moved the stick since).
    fn patch_before(&mut self, before: &Vec3) -> Vec<(u32, f64)> {
        let now = self.center;
        self.center = *before;
        let patch = self.patch();
        self.center = now;
        patch
    }

    /// `[wear.patch]` `[wear.bond]` `[wear.deposit]` the wear reading's phase 4 on the board: the
    /// step's friction work `W` is shared over the patch in proportion to the weights (particle
    /// i's share `(W w_i) / S`, `S` the weights' sum in id order); each particle's work grows by its
    /// share, and a particle whose work reaches `w V` is flagged and its work drops by `w V`; each
    /// lays its share's chalk (`share / w`) along the strip its contact point sweeps. Returns each
    /// patch particle with its work after the step.
    fn wear_patch(&mut self, patch: &[(u32, f64)], starts: &[[f64; 2]], f_normal: &Vec3, extra: &mut StepExtra) -> Vec<(u32, f64)> {
        let wear = self.c.wear;
        let total: f64 = patch.iter().map(|p| p.1).sum();
        let shares: Vec<(u32, f64)> = patch.iter().map(|&(id, w)| (id, extra.friction_work_j * w / total)).collect();
        extra.worn_m3 = extra.friction_work_j / wear.wear_energy_j_m3;
        extra.touching = patch.len();
        let mut work = Vec::with_capacity(shares.len());
        let mut flagged = Vec::new();
        for &(id, share) in &shares {
            let i = id as usize;
            self.work[i] += share;
            if self.work[i] >= wear.bond_energy_j {
                self.work[i] -= wear.bond_energy_j;
                self.flagged.push(id);
                flagged.push(id);
            }
            work.push((id, self.work[i]));
        }
        if self.c.strips {
            // [board.contact] the patch's mean pressure, the normal force over the weighted area of
            // its particles' columns (`S b b`), and how deep into the texture it reaches
            let level = self.c.texture.contact_level(norm(f_normal) / (total * (wear.width_m * wear.width_m)));
            let laid: Vec<(u32, f64)> = shares.iter().map(|&(id, share)| (id, share / wear.wear_energy_j_m3)).collect();
            self.lay_pending(&laid, starts, level, &flagged, extra);
        }
        work
    }

    /// `[wear.deposit]` `[board.coverage]` the patch particles' strips (`laid`: id and chalk this
    /// step, in id order; `level` the step's contact level): each particle's strip goes on from where it began while it
    /// is in the patch; it is laid on the board (a [`Deposit`]) once it is [`STRIP_M`] long, when
    /// its particle leaves the patch or recedes (`flagged`), and at the run's end.
    fn lay_pending(&mut self, laid: &[(u32, f64)], starts: &[[f64; 2]], level: f64, flagged: &[u32], extra: &mut StepExtra) {
        let width = self.c.wear.width_m;
        let old = std::mem::take(&mut self.pending);
        let mut next = Vec::with_capacity(laid.len());
        let (mut a, mut b) = (old.into_iter().peekable(), laid.iter().zip(starts).peekable());
        loop {
            let take_old = match (a.peek(), b.peek()) {
                (None, None) => break,
                (Some(_), None) => true,
                (None, Some(_)) => false,
                (Some(p), Some(l)) => p.id < l.0.0,
            };
            if take_old {
                // left the patch: its strip is laid where it ended
                let p = a.next().expect("peeked");
                if p.steps > 0 {
                    extra.deposits.push(strip_of(&p, width));
                }
                continue;
            }
            let (&(id, volume), &start) = b.next().expect("peeked");
            let to = self.c.board.uv(&self.world(id as usize));
            let mut p = match a.peek() {
                Some(p) if p.id == id => a.next().expect("peeked"),
                _ => Pending { id, from: start, to, volume_m3: 0.0, level_sum: 0.0, steps: 0 },
            };
            p.to = to;
            p.volume_m3 += volume;
            p.level_sum += volume * level;
            p.steps += 1;
            if flagged.binary_search(&id).is_ok() || strip_done(p.from, p.to) {
                extra.deposits.push(strip_of(&p, width));
                if flagged.binary_search(&id).is_err() {
                    next.push(Pending { from: p.to, volume_m3: 0.0, level_sum: 0.0, steps: 0, ..p });
                }
            } else {
                next.push(p);
            }
        }
        self.pending = next;
    }

    /// `[wear.deposit]` lay every strip still being laid (the run's end).
    pub(super) fn flush_pending(&mut self) -> Vec<Deposit> {
        let width = self.c.wear.width_m;
        std::mem::take(&mut self.pending).iter().filter(|p| p.steps > 0).map(|p| strip_of(p, width)).collect()
    }

    /// `[wear.deposit]` `[board.coverage]` the strips the touching particles swept, and in the
    /// wear reading the chalk each lays (`share / w`).
    fn lay_strips(&mut self, touching: &[u32], before: &Vec3, share: f64, extra: &mut StepExtra) {
        let wear = self.c.wear;
        let step = self.steps_taken + 1;
        let recent = step.saturating_sub(self.trail.1) <= self.c.trail_steps;
        let mut ends = Vec::with_capacity(touching.len());
        for &id in touching {
            let i = id as usize;
            let own = self.c.board.uv(&(before + self.offset_of(i)));
            let to = self.c.board.uv(&self.world(i));
            let from = if recent && !self.trail.0.iter().any(|e| e.0 == id) { self.trail_from(own) } else { own };
            ends.push((id, to));
            extra.swept.push(Deposit { from, to, volume_m3: 0.0, width_m: wear.width_m, level: f64::NEG_INFINITY });
            if self.reading == Reading::Wear {
                extra.deposits.push(Deposit {
                    from,
                    to,
                    volume_m3: share / wear.wear_energy_j_m3,
                    width_m: wear.width_m,
                    level: f64::NEG_INFINITY,
                });
            }
        }
        // a contact that carried no work (the step it lands) laid nothing: the trail goes on
        if !ends.is_empty() && (share > 0.0 || self.reading != Reading::Wear) {
            self.trail = (ends, step);
        }
    }

    /// `[wear.trail]` where a new contact's strip starts: the last trail's end nearest to its
    /// own start (the first on ties), if within the stick's radius; else its own start.
    fn trail_from(&self, own: [f64; 2]) -> [f64; 2] {
        nearest_end(self.trail.0.iter().map(|e| &e.1), own, self.c.trail_m)
    }

    /// One whole step. When `last` is true the run ends after it, and bonds broken in it are
    /// completed at once (`[run.end.flush]`).
    pub fn step(&mut self, last: bool) -> StepRecord {
        self.widen_if_needed();
        let forces = self.phase1_forces();
        let collisions = self.prev_collisions;
        let (mut receded, mut marks) = self.phase2_recede();
        if self.reading == Reading::Wear {
            self.settle(&forces);
        }
        let ev = self.phase3_evaluate(&forces);
        self.flagged = ev.broken.clone();
        self.prev_collisions = ev.collisions_after;
        let mut integration = self.phase4_integrate(&forces, &ev);
        let snap = self.snap_step(&integration.contact);
        if last {
            integration.extra.deposits.extend(self.flush_pending());
        }
        let broken = self.flagged.clone();
        self.steps_taken += 1;
        if last {
            let (r2, m2) = self.phase2_recede();
            receded.extend(r2);
            marks.extend(m2);
        }
        StepRecord {
            step: self.steps_taken,
            t: self.steps_taken as f64 * self.c.dt,
            center: self.center.into(),
            velocity: self.velocity.into(),
            f_applied: integration.f_applied.into(),
            f_gravity: forces.f_gravity.into(),
            f_normal: forces.f_normal.into(),
            f_friction: integration.f_friction.into(),
            f_net: integration.f_net.into(),
            collisions,
            crossing: ev.crossing,
            corrections: ev.corrections,
            passes: ev.passes,
            correction_bound_hit: ev.bound_hit,
            broken,
            receded,
            marks,
            contacts: ev.collisions_after,
            hand: forces.hand.map(|h| self.c.board.world(&h.position).into()),
            work: integration.work,
            e1: self.c.turns.then(|| self.frame[0].into()),
            e2: self.c.turns.then(|| self.frame[1].into()),
            axis: self.c.turns.then(|| self.frame[2].into()),
            omega: self.c.turns.then(|| self.omega.into()),
            tip_offset: self.c.turns.then(|| self.tip_offset.into()),
            pieces: snap.as_ref().map(|s| s.1),
            snapped: snap.map(|s| s.0),
            extra: integration.extra,
        }
    }
}

/// `[wear.deposit]` the length of a patch particle's strip before it is laid, m: 0.4 mm, the tip
/// grid's spacing at the defaults (a step's own strip is shorter: 0.1 mm at 0.2 m/s and 0.5 ms).
/// A speed choice: the same chalk is laid, in fewer, longer strips; a strip shorter than a deposit
/// cell or two would cost a cell visit per cell of its width every step.
pub const STRIP_M: f64 = 4.0e-4;

/// `[wear.deposit]` a pending strip as laid chalk: its volume over its path, at its mean contact
/// level weighted by chalk (`level_sum / volume`; a strip without chalk reaches every cell: it
/// lays nothing, and is only swept). A step that lays no chalk (the landing step, whose phase 1
/// saw no contact and so no normal force, has a level of +38) does not move the strip's level.
fn strip_of(p: &Pending, width_m: f64) -> Deposit {
    Deposit {
        from: p.from,
        to: p.to,
        volume_m3: p.volume_m3,
        width_m,
        level: if p.volume_m3 > 0.0 { p.level_sum / p.volume_m3 } else { f64::NEG_INFINITY },
    }
}

/// `[wear.trail]` the end nearest to `own` (the first on ties) among `ends`, if within
/// `radius`; else `own`.
fn nearest_end<'a>(ends: impl Iterator<Item = &'a [f64; 2]>, own: [f64; 2], radius: f64) -> [f64; 2] {
    let d = |p: &[f64; 2]| (p[0] - own[0]).hypot(p[1] - own[1]);
    let mut best: Option<[f64; 2]> = None;
    for p in ends {
        if d(p) <= radius && best.is_none_or(|b| d(p) < d(&b)) {
            best = Some(*p);
        }
    }
    best.unwrap_or(own)
}

/// `[step.pushout.velocity]` `v` without its component into the board (`v - n dot(v, n)` when
/// `dot(v, n) < 0`), unchanged otherwise.
fn without_inward(v: Vec3, n: Vec3) -> Vec3 {
    let vn = dot(&v, &n);
    if vn < 0.0 { v - n * vn } else { v }
}

/// `[wear.deposit]` whether a strip from `from` to `to` is [`STRIP_M`] long: CORE-MATH's hypot
/// of the two differences at least `STRIP_M`. The sum of squares decides first when it lies
/// more than a thousandth of `STRIP_M` from it (its rounding is some 1e-16 of it), so the
/// correctly rounded hypot is taken only near the boundary; the answer is the hypot's.
fn strip_done(from: [f64; 2], to: [f64; 2]) -> bool {
    let (du, dv) = (to[0] - from[0], to[1] - from[1]);
    let d2 = du * du + dv * dv;
    if d2 < (STRIP_M * 0.999) * (STRIP_M * 0.999) {
        return false;
    }
    if d2 > (STRIP_M * 1.001) * (STRIP_M * 1.001) {
        return true;
    }
    core_math::hypot(du, dv) >= STRIP_M
}

#[cfg(test)]
mod tests {
    use super::{Forces, STRIP_M, StepExtra, nearest_end, strip_done};
    use crate::model::particles::generate;
    use crate::model::scene::{Reading, Scene};
    use crate::model::stick::Stick;
    use crate::num::vec::Vec3;

    /// `[wear.deposit]` the sum-of-squares shortcut decides every strip as CORE-MATH's hypot
    /// does: lengths drawn around `STRIP_M` (within a few thousandths, where both shortcuts end,
    /// and exactly on it), at random angles and places, and the non-finite ones.
    #[test]
    fn a_strip_is_done_exactly_when_its_hypot_says() {
        let mut g = crate::num::rng::SplitMix64::new(31);
        let mut near = 0;
        for k in 0..200_000 {
            let len = STRIP_M * (1.0 + (g.next_unit() - 0.5) * if k % 2 == 0 { 0.004 } else { 1e-12 });
            let t = std::f64::consts::TAU * g.next_unit();
            let from = [g.next_unit() - 0.5, g.next_unit() - 0.5];
            let to = [from[0] + len * t.cos(), from[1] + len * t.sin()];
            let (du, dv) = (to[0] - from[0], to[1] - from[1]);
            let want = core_math::hypot(du, dv) >= STRIP_M;
            assert_eq!(strip_done(from, to), want, "{from:?} -> {to:?}");
            near += usize::from((core_math::hypot(du, dv) / STRIP_M - 1.0).abs() < 1e-3);
        }
        assert!(near > 50_000, "only {near} lengths near the boundary");
        for to in [[f64::NAN, 0.0], [f64::INFINITY, 0.0], [1e300, 1e300], [1e-300, 0.0], [STRIP_M, 0.0], [0.0, -STRIP_M]] {
            assert_eq!(strip_done([0.0, 0.0], to), core_math::hypot(to[0], to[1]) >= STRIP_M, "{to:?}");
        }
    }

    /// `[wear.trail]` `[wear.deposit]` in the wear reading a contact that carried no work (the
    /// step it lands) lays nothing and the trail goes on; one that carried work becomes the
    /// trail; in the other readings every touching step does.
    #[test]
    fn a_contact_without_work_leaves_the_trail() {
        for reading in [Reading::Wear, Reading::Physical] {
            let s = Scene::paper().with_reading(reading);
            let mut st = Stick::new(&s, &generate(&s.chalk, s.run.reading, s.run.seed));
            let before = st.center;
            let old = (vec![(7u32, [0.01, 0.0])], st.steps_taken());
            st.trail = old.clone();
            let mut extra = StepExtra::default();
            st.lay_strips(&[1], &before, 0.0, &mut extra);
            assert_eq!(extra.swept.len(), 1);
            if reading == Reading::Wear {
                assert_eq!(st.trail, old, "no work: the trail goes on");
                assert_eq!(extra.deposits.iter().map(|d| d.volume_m3).collect::<Vec<_>>(), [0.0]);
            } else {
                assert_eq!((st.trail.0[0].0, st.trail.1), (1, st.steps_taken() + 1), "{reading:?}");
                assert!(extra.deposits.is_empty());
            }
            st.lay_strips(&[1, 2], &before, 1e-3, &mut extra);
            assert_eq!(st.trail.0.iter().map(|e| e.0).collect::<Vec<_>>(), [1, 2], "{reading:?}");
            assert_eq!(st.trail.1, st.steps_taken() + 1);
        }
    }

    /// `[wear.trail]` a new contact's strip starts at the last trail's nearest end while the
    /// trail is recent (within `trail_steps`), at its own start once it is not, and at its own
    /// start when the particle was itself in the trail (it goes on from where it was).
    #[test]
    fn a_new_contact_continues_only_a_recent_trail() {
        let s = Scene::paper().with_reading(Reading::Wear);
        let mut st = Stick::new(&s, &generate(&s.chalk, s.run.reading, s.run.seed));
        let before = st.center;
        let own = st.c.board.uv(&(before + st.offset_of(1)));
        let end = [own[0] + 1e-4, own[1]];
        assert!(1e-4 < st.c.trail_m, "the end is within the trail's reach");
        let from = |st: &mut Stick, trail: Vec<(u32, [f64; 2])>, trail_steps: u64| {
            st.trail = (trail, st.steps_taken());
            st.c.trail_steps = trail_steps;
            let mut extra = StepExtra::default();
            st.lay_strips(&[1], &before, 1e-3, &mut extra);
            extra.swept[0].from
        };
        // the step laid is one after the trail's: recent when trail_steps >= 1
        assert_eq!(from(&mut st, vec![(7, end)], 1), end);
        assert_eq!(from(&mut st, vec![(7, end)], 0), own, "the trail ended");
        assert_eq!(from(&mut st, vec![(1, [own[0] - 2e-4, own[1]]), (7, end)], 1), own, "its own trail");
    }

    /// `[contact.touching]` `[step.evaluate]` a particle exactly at `level + slack` has collided
    /// (`s <= level + slack`): phase 3 evaluates it, and its share of the friction resists. The
    /// literal reading's level is 0, so a slack equal to the lowest particle's distance puts that
    /// particle (and any at its height) exactly at the limit, without rounding.
    #[test]
    fn a_particle_exactly_at_the_limit_is_evaluated() {
        let f = 0.3;
        let (mut st, s_low, forces) = literal_stick_at(1e-4, f);
        assert!(s_low > 0.0, "{s_low:e} above the board");
        st.c.slack = s_low;
        let base = st.base();
        let n = st.touching(base);
        assert!(n >= 1 && st.through(base) == 0);
        st.prev_collisions = n;
        assert!(f / (n as f64) < st.c.f_bond, "no bond breaks");
        let ev = st.phase3_evaluate(&forces);
        assert_eq!((ev.corrections, ev.broken.len(), ev.collisions_after), (0, 0, n));
        approx::assert_relative_eq!(ev.resist, f, max_relative = 1e-12);
    }

    /// `[wear.settle]` a stick that touched and now touches nothing settles onto its lowest
    /// particle only when the load points into the board (`load . n < 0`): a load along the
    /// board (`load . n = 0`, a vertical board's gravity with no press) leaves it where it is.
    #[test]
    fn only_a_load_into_the_board_settles_the_stick() {
        let s = Scene::paper().with_reading(Reading::Wear);
        let mut st = Stick::new(&s, &generate(&s.chalk, s.run.reading, s.run.seed));
        let n = st.c.board.n;
        st.center += n * 1e-3;
        assert_eq!(st.touching(st.base()), 0, "lifted clear of the board");
        st.prev_collisions = 1;
        let load = |f_applied: Vec3| only(f_applied, Vec3::zeros());
        let lifted = st.center;
        let along = if n.x.abs() < 0.9 { Vec3::new(1.0, 0.0, 0.0) } else { Vec3::new(0.0, 1.0, 0.0) };
        let along = along - n * crate::num::vec::dot(&along, &n);
        assert_eq!(crate::num::vec::dot(&along, &n), 0.0, "a load exactly along the board");
        st.settle(&load(along));
        assert_eq!(st.center, lifted, "a load along the board does not press the stick");
        st.settle(&load(n * -0.5));
        let low = st.lowest_id().expect("particles") as usize;
        let gap = st.distance(st.base(), low) - st.c.level;
        assert!(gap.abs() < 1e-15 && st.center != lifted, "settled onto its lowest particle: {gap:e}");
    }

    /// A literal-reading stick of the paper's scene moved `dz` along z, its lowest particle's
    /// distance, and forces of friction `f` alone (the literal reading's level is 0).
    fn literal_stick_at(dz: f64, f: f64) -> (Stick, f64, Forces) {
        let s = Scene::paper().with_reading(Reading::Literal);
        let mut st = Stick::new(&s, &generate(&s.chalk, s.run.reading, s.run.seed));
        st.center += Vec3::new(0.0, 0.0, dz);
        let low = st.lowest_id().expect("particles") as usize;
        let s_low = st.distance(st.base(), low);
        assert_eq!(st.c.level, 0.0);
        (st, s_low, only(Vec3::zeros(), Vec3::new(f, 0.0, 0.0)))
    }

    /// Forces of the hand's push `f_applied` and friction `f_friction` alone.
    fn only(f_applied: Vec3, f_friction: Vec3) -> Forces {
        let z = Vec3::zeros();
        Forces { f_gravity: z, f_applied, f_normal: z, f_friction, f_perp: z, at_rest: false, static_hold: false, hand: None }
    }

    /// `[step.bond]` a share `ff` exactly equal to the bond force breaks the bond (`ff <
    /// bond_force_n` keeps it): every touching particle is flagged and resists with the bond
    /// force.
    #[test]
    fn a_share_equal_to_the_bond_force_breaks_it() {
        let (mut st, s_low, _) = literal_stick_at(1e-4, 0.0);
        assert!(s_low > 0.0, "{s_low:e} above the board");
        st.c.slack = s_low;
        let n = st.touching(st.base());
        st.prev_collisions = n;
        let mut f = st.c.f_bond * n as f64;
        while f / (n as f64) < st.c.f_bond {
            f = f.next_up();
        }
        while f / (n as f64) > st.c.f_bond {
            f = f.next_down();
        }
        assert_eq!(f / n as f64, st.c.f_bond, "the share is the bond force exactly");
        let ev = st.phase3_evaluate(&only(Vec3::zeros(), Vec3::new(f, 0.0, 0.0)));
        assert_eq!((ev.broken.len(), ev.corrections), (n, 0));
        approx::assert_relative_eq!(ev.resist, n as f64 * st.c.f_bond, max_relative = 1e-12);
    }

    /// `[contact.through]` `[step.pushout]` a particle exactly at `level - slack` is not through
    /// the board (`s < level - slack` is): no push-out. The stick is pushed 1e-3 into the board
    /// and the slack made its lowest particle's depth, so that particle is exactly at the limit.
    #[test]
    fn a_particle_exactly_at_minus_the_slack_is_not_pushed_out() {
        let (mut st, s_low, forces) = literal_stick_at(-1e-3, 1e-9);
        assert!(s_low < 0.0, "{s_low:e}: into the board");
        st.c.slack = -s_low;
        let n = st.touching(st.base());
        st.prev_collisions = n;
        assert_eq!(st.through(st.base()), 0);
        let before = st.center;
        let ev = st.phase3_evaluate(&forces);
        assert_eq!((ev.corrections, ev.broken.len(), ev.collisions_after), (0, 0, n));
        assert_eq!(st.center, before);
    }

    /// `[step.pushout.velocity]` the physical push-out removes the velocity's component into the
    /// board (`dot(v, n) < 0`) and leaves any other velocity unchanged, bit for bit: at `dot(v, n)
    /// = 0` it subtracts nothing, not `n * 0` (which would turn a `-0` component into `+0`
    /// where n's is negative, and traces print the sign of zero).
    #[test]
    fn the_push_out_leaves_a_velocity_along_the_board_as_it_is() {
        let n = Vec3::new(-0.6, 0.0, 0.8);
        let v = Vec3::new(-0.0, 1.0, 0.0);
        assert_eq!(crate::num::vec::dot(&v, &n), 0.0);
        let kept = super::without_inward(v, n);
        assert!(kept == v && kept.x.is_sign_negative(), "{kept:?}");
        let into = Vec3::new(0.6, 0.0, -0.8) * 2.0 + Vec3::new(0.0, 1.0, 0.0);
        assert_eq!(super::without_inward(into, n), Vec3::new(0.0, 1.0, 0.0));
    }

    /// `[wear.trail]` a new strip continues the nearest end within the radius (not the first
    /// listed), the first of two at the same distance, an end exactly at the radius, and its
    /// own start when no end is within it.
    #[test]
    fn a_strip_continues_the_nearest_end_within_the_radius() {
        let own = [0.0, 0.0];
        let ends = [[0.0, 3.0], [2.0, 0.0], [0.0, -2.0], [1.5, 0.0]];
        assert_eq!(nearest_end(ends.iter(), own, 5.0), [1.5, 0.0]);
        assert_eq!(nearest_end(ends[..3].iter(), own, 5.0), [2.0, 0.0]);
        assert_eq!(nearest_end(ends[..1].iter(), own, 3.0), [0.0, 3.0]);
        assert_eq!(nearest_end(ends.iter(), own, 1.0), own);
        assert_eq!(nearest_end([[0.0, 3.0], [1.0, 9.0], [0.5, 0.5]].iter(), own, 2.0), [0.5, 0.5]);
    }
}
