//! The braking law (eq. 40–42): grip-limited below a speed, capped at the
//! deceleration limit above it; braking distances and the backward solve.

use super::bands::{Band, Bands, Limit};
use super::forces::{ModelError, resistance};
use super::law::{Force, Law, Method, Resistance};
use super::quad::solve_bracketed;
use crate::track::TrackSection;
use crate::vehicle::{G, Vehicle};

/// The braking law on [0, ∞): grip-limited below a speed, capped above.
pub type Braking = Bands<2>;

impl Braking {
    /// Builds the braking law of one section alone (the backward pass needs no traction).
    pub fn of_section(
        vehicle: &Vehicle,
        sec: &TrackSection,
        method: Method,
    ) -> Result<Braking, ModelError> {
        let res = resistance(vehicle, sec);
        braking_bands(vehicle, sec, &res, vehicle.effective_mass_kg(), method)
    }

    /// Braking distance from `v_hi` down to `v_lo` (m).
    #[inline]
    pub fn distance(&self, v_hi: f64, v_lo: f64) -> f64 {
        let mut s = 0.0;
        for b in self.as_slice() {
            let top = v_hi.min(b.hi);
            let bottom = v_lo.max(b.lo);
            if top > bottom {
                s += b.law.distance(top, bottom);
            }
        }
        s
    }

    /// The speed from which braking over `d` metres ends at `v_end` (m/s).
    pub fn brake_back(&self, v_end: f64, d: f64, tol: f64) -> f64 {
        let mut v = v_end;
        let mut left = d;
        for b in self.as_slice() {
            if v >= b.hi {
                continue;
            }
            let full = if b.hi.is_finite() {
                b.law.distance(b.hi, v)
            } else {
                f64::INFINITY
            };
            if full >= left {
                return speed_before(&b.law, v, left, b.hi, tol);
            }
            left -= full;
            v = b.hi;
        }
        v
    }
}

/// The speed v ≥ v2 from which `law` (a deceleration) reaches v2 after `d` m.
fn speed_before(law: &Law, v2: f64, d: f64, v_cap: f64, tol: f64) -> f64 {
    if d <= 0.0 {
        return v2;
    }
    // Running the autonomous ODE du/ds = 2a backwards is speed_after with −d
    // for the closed linear form; otherwise bracket and solve.
    if let Some(v) = law.speed_back_closed(v2, d) {
        return v;
    }
    let hi = if v_cap.is_finite() {
        v_cap
    } else {
        let mut hi = (v2 * v2 + 2.0 * (-law.accel_at(v2)).max(1.0) * d).sqrt() + 1.0;
        while law.distance(hi, v2) < d && hi < 1e6 {
            hi *= 2.0;
        }
        hi
    };
    solve_bracketed(
        |v| (law.distance(v, v2) - d, -v / law.accel_at(v)),
        v2,
        hi,
        tol,
    )
    .unwrap_or(hi)
}

/// The braking bands of one section (eq. 40–42), or why it cannot brake.
fn braking_bands(
    vehicle: &Vehicle,
    sec: &TrackSection,
    res: &Resistance,
    m_eff: f64,
    method: Method,
) -> Result<Braking, ModelError> {
    let (_, cos) = sec.grade_sin_cos();
    // F_b = m g μ_x η_b (eq. 40); the grade's normal load factor cos θ is kept.
    let f_b = vehicle.mass_kg * G * sec.mu_x * vehicle.braking_efficiency * cos;
    // R at rest: a, less a tail wind's push (b w|w| under a wind).
    let r_rest = if res.wind_ms == 0.0 {
        res.a
    } else {
        res.at(0.0)
    };
    if f_b + r_rest <= 0.0 {
        return Err(ModelError::CannotBrake { slope: sec.slope });
    }
    let d_cap = vehicle
        .max_braking_decel_ms2
        .min(vehicle.max_long_accel_ms2);
    let grip = Band {
        lo: 0.0,
        hi: f64::INFINITY,
        law: Law::new(
            Force::Poly {
                f0: -f_b,
                f1: 0.0,
                f2: 0.0,
            },
            m_eff,
            *res,
            method,
        ),
        limit: Limit::BrakeGrip,
    };
    let capped = |lo: f64| Band {
        lo,
        hi: f64::INFINITY,
        law: Law::new(Force::Accel { a: -d_cap }, m_eff, *res, method),
        limit: Limit::BrakeLimit,
    };
    // Deceleration (F_b + R(v)) / (m γ) grows with v; it meets the cap where
    // A + B u + C u² = m γ d_cap − F_b.
    let target = m_eff * d_cap - f_b - r_rest;
    if target <= 0.0 {
        return Ok(Bands::new(capped(0.0)));
    }
    if !d_cap.is_finite() {
        return Ok(Bands::new(grip));
    }
    if res.wind_ms != 0.0 {
        // R(v) − R(0) = target, increasing in v: bracket and solve.
        let g = |v: f64| {
            (
                res.at(v) - r_rest - target,
                res.b * res.shape_slope(v) + 4.0 * res.c * v * v * v,
            )
        };
        if res.b <= 0.0 && res.c <= 0.0 {
            return Ok(Bands::new(grip));
        }
        let mut hi = 1.0;
        while g(hi).0 < 0.0 && hi < 1e6 {
            hi *= 2.0;
        }
        let Some(v_bc) = solve_bracketed(g, 0.0, hi, 1e-15) else {
            return Ok(Bands::new(grip));
        };
        let mut bands = Bands::new(Band { hi: v_bc, ..grip });
        bands.push(capped(v_bc));
        return Ok(bands);
    }
    let u = if res.c > 0.0 {
        (-res.b + (res.b * res.b + 4.0 * res.c * target).sqrt()) / (2.0 * res.c)
    } else if res.b > 0.0 {
        target / res.b
    } else {
        f64::INFINITY
    };
    if !u.is_finite() {
        return Ok(Bands::new(grip));
    }
    let v_bc = u.sqrt();
    let mut bands = Bands::new(Band { hi: v_bc, ..grip });
    bands.push(capped(v_bc));
    Ok(bands)
}
