//! Regenerative braking bounded as a drivetrain bounds it.
//!
//! The paper has no regeneration (e_c counts traction only, eq. 59). With
//! `battery.regen_efficiency` = η_r > 0 the motor takes the part of the
//! braking force F_b(v) it can, and the friction brakes the rest:
//!
//! ```text
//! F_regen(v) = min(F_b(v), T_max i_t / r_w, p_max / v, μ_x W_d(v))
//! ```
//!
//! the motor's torque at the wheel (eq. 23–24), its power (eq. 26) and the
//! grip of the driven axle only, whose normal load W_d comes from eq. 30–31
//! (34–35) with the braking deceleration a(v) < 0 of the law:
//!
//! ```text
//! W_r = [m g l1 cos θ + h (m a + R_a + m g sin θ)] / L     (rear drive)
//! W_f = [m g l2 cos θ − h (m a + R_a + m g sin θ)] / L     (front drive)
//! W   = m g cos θ                                          (all wheels)
//! ```
//!
//! Weight moves onto the front axle under braking, so a rear-drive car can
//! regenerate less than its static share. The battery receives
//! η_r ∫ F_regen ds. Each piece between the speeds where the binding limit
//! changes has a closed form from the braking law's own integrals (s, t,
//! wheel work): F_b gives −work, the torque F_T s, the power p_max t, and the
//! axle ∫ μ W ds uses ∫ a ds = Δ(v²)/2 and ∫ R ds = work − m γ Δ(v²)/2. The
//! switching speeds are found by bisection to 1e-13 of the speed.

use super::law::{Law, Resistance};
use crate::config::Drive;
use crate::track::TrackSection;
use crate::vehicle::{G, Vehicle};

/// Samples per braking piece at which the binding limit is looked at before
/// its switches are bisected (each limit is monotone in v, so a switch pair
/// closer than a sample interval is the only thing this can miss).
const SAMPLES: usize = 8;

/// What bounds the regenerative force.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RegenLimit {
    /// All of the braking force is regenerated.
    Brake,
    /// The motor's torque at the wheel, T_max i_t / r_w.
    Torque,
    /// The motor's power, p_max / v.
    Power,
    /// The driven axle's grip, μ_x W_d.
    Grip,
    /// The driven axle has lifted off: nothing is regenerated.
    Lift,
}

/// The regeneration bounds of one section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regen {
    /// η_r, share of the regenerated wheel work that reaches the battery.
    pub efficiency: f64,
    /// T_max i_t / r_w (N).
    pub torque_force_n: f64,
    /// p_max (W).
    pub max_power_w: f64,
    /// μ_x of the section.
    pub mu_x: f64,
    /// Driven axle load without the inertia and drag transfer (N).
    pub static_load_n: f64,
    /// ±h / L: the load transfer per newton of m a + R_a (0 for all wheels).
    pub transfer_per_m: f64,
    /// m_t (kg).
    pub mass_kg: f64,
    /// m_t γ (kg).
    pub m_eff_kg: f64,
    /// R(v) on the section.
    pub res: Resistance,
}

impl Regen {
    /// The bounds on `sec` for `vehicle` (resistance `res`).
    pub fn of_section(vehicle: &Vehicle, sec: &TrackSection, res: &Resistance) -> Regen {
        let (sin, cos) = sec.grade_sin_cos();
        let m = vehicle.mass_kg;
        let (h, l) = (vehicle.cg_height_m, vehicle.wheelbase_m);
        // Moments about the other axle's contact point (eq. 30–31).
        let (static_load_n, transfer_per_m) = match vehicle.drive {
            Drive::All => (m * G * cos, 0.0),
            Drive::Rear => (
                m * G * (vehicle.cg_to_front_axle_m * cos + h * sin) / l,
                h / l,
            ),
            Drive::Front => (
                m * G * (vehicle.cg_to_rear_axle_m() * cos - h * sin) / l,
                -h / l,
            ),
        };
        Regen {
            efficiency: vehicle.regen_efficiency,
            torque_force_n: vehicle.torque_force_n(),
            max_power_w: vehicle.max_power_w,
            mu_x: sec.mu_x,
            static_load_n,
            transfer_per_m,
            mass_kg: m,
            m_eff_kg: vehicle.effective_mass_kg(),
            res: *res,
        }
    }

    /// W_d at speed `v` and acceleration `a` (N), eq. 30–31.
    pub fn axle_load_n(&self, v: f64, a: f64) -> f64 {
        self.static_load_n + self.transfer_per_m * (self.mass_kg * a + self.res.drag(v))
    }

    /// The regenerative wheel force (N, ≥ 0) when the brakes ask for
    /// `brake_n` (≥ 0) at speed `v` and acceleration `a`, and what binds it.
    pub fn force_n(&self, brake_n: f64, v: f64, a: f64) -> (f64, RegenLimit) {
        let power = if v > 0.0 {
            self.max_power_w / v
        } else {
            f64::INFINITY
        };
        let grip = self.mu_x * self.axle_load_n(v, a);
        let mut best = (brake_n.max(0.0), RegenLimit::Brake);
        for (f, limit) in [
            (self.torque_force_n, RegenLimit::Torque),
            (power, RegenLimit::Power),
            (grip, RegenLimit::Grip),
        ] {
            if f < best.0 {
                best = (f, limit);
            }
        }
        if best.0 < 0.0 {
            return (0.0, RegenLimit::Lift);
        }
        best
    }

    /// The battery power (W, ≤ 0) while braking on `law` at speed `v`.
    pub fn battery_power_w(&self, law: &Law, v: f64) -> f64 {
        let (f, _) = self.force_n(-law.force_at(v), v, law.accel_at(v));
        -self.efficiency * f * v
    }

    /// The battery energy (J, ≤ 0) of braking on `law` from `v0` down to
    /// `v1`, whose integrals are `work_j` (the whole wheel work) etc.;
    /// `panels` is the quadrature used only with curve resistance on.
    pub fn energy_j(&self, law: &Law, v0: f64, v1: f64, work_j: f64, panels: usize) -> f64 {
        if self.efficiency == 0.0 {
            // Exactly the unbounded expression: regeneration off stays byte
            // for byte what it was.
            return -self.efficiency * (-work_j).max(0.0);
        }
        let limit_at = |v: f64| self.force_n(-law.force_at(v), v, law.accel_at(v)).1;
        let mut cuts = vec![v0];
        let mut prev = (v0, limit_at(v0));
        for k in 1..=SAMPLES {
            let v = v0 + (v1 - v0) * k as f64 / SAMPLES as f64;
            let here = (v, limit_at(v));
            switches(&limit_at, prev, here, &mut cuts);
            prev = here;
        }
        cuts.push(v1);
        let wheel_j: f64 = cuts
            .windows(2)
            .map(|w| self.piece_j(law, w[0], w[1], limit_at(0.5 * (w[0] + w[1])), panels))
            .sum();
        -self.efficiency * wheel_j
    }

    /// ∫ F_regen ds from `a` to `b` under one binding `limit` (J, ≥ 0).
    fn piece_j(&self, law: &Law, a: f64, b: f64, limit: RegenLimit, panels: usize) -> f64 {
        if a == b {
            return 0.0;
        }
        let int = law.integrals(a, b);
        match limit {
            RegenLimit::Brake => (-int.work).max(0.0),
            RegenLimit::Torque => self.torque_force_n * int.s,
            RegenLimit::Power => self.max_power_w * int.t,
            RegenLimit::Lift => 0.0,
            RegenLimit::Grip => {
                // ∫ a ds = Δu/2; ∫ R ds = work − m γ Δu/2; the drag part
                // ∫ b u ds is R's less its constant and v⁴ terms.
                let du = b * b - a * a;
                let r_j = int.work - self.m_eff_kg * du / 2.0;
                let c = self.res.c;
                let curve_j = if c == 0.0 {
                    0.0
                } else {
                    law.integrate_dt(a, b, panels, |v| c * v.powi(5))
                };
                let drag_j = r_j - self.res.a * int.s - curve_j;
                let inertia_j = self.mass_kg * du / 2.0;
                self.mu_x
                    * (self.static_load_n * int.s + self.transfer_per_m * (inertia_j + drag_j))
            }
        }
    }
}

/// Pushes to `cuts` every speed between `lo` and `hi` where the binding limit
/// changes, bisected down to 1e-13 of the speed.
fn switches(
    limit_at: &dyn Fn(f64) -> RegenLimit,
    lo: (f64, RegenLimit),
    hi: (f64, RegenLimit),
    cuts: &mut Vec<f64>,
) {
    if lo.1 == hi.1 {
        return;
    }
    let mid = 0.5 * (lo.0 + hi.0);
    if (hi.0 - lo.0).abs() <= 1e-13 * lo.0.abs().max(hi.0.abs()).max(1e-300) || mid == lo.0 {
        cuts.push(mid);
        return;
    }
    let m = (mid, limit_at(mid));
    switches(limit_at, lo, m, cuts);
    switches(limit_at, m, hi, cuts);
}
