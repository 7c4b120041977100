//! The motion law within one speed band, and its exact integrals.
//!
//! Within a band the wheel force F(v) has one closed form and the resistance is
//! R(v) = A + B v² + C v⁴ (rolling + grade, aerodynamic, tyre curve resistance;
//! eq. 10–12). Newton (eq. 14) gives the net acceleration
//! a(v) = (F(v) − R(v)) / (m_t γ). Distance, time and wheel work between two
//! speeds are integrals over v:
//!
//! ```text
//! s = ∫ v / a(v) dv,   t = ∫ 1 / a(v) dv,   W = ∫ F ds = m_t γ Δ(v²)/2 + ∫ R ds
//! ```
//!
//! They have closed forms in the two cases that cover the default model:
//! * F = f0 + f1 v² (torque or grip limit, full braking) or a held acceleration,
//!   with C = 0: a is linear in u = v², so u(s) is an exponential and t an
//!   arctangent or area-tangent;
//! * F = P / v (power limit) with B > 0 and C = 0: a = (P − A v − B v³)/(m_t γ v);
//!   partial fractions over the cubic's real root give logarithms and an arctangent.
//!
//! Under a wind w (drag b D(v), D = (v + w)|v + w|) the same three laws have
//! closed forms in the air speed v + w on each side of the kink v = −w
//! (`src/sim/wind.rs`).
//!
//! Everything else (curve resistance on, or a forced cross-check) uses composite
//! Gauss–Legendre quadrature in v, with the substitution y = ln|v_r − v| next to
//! a terminal speed v_r so that the logarithmic singularity is integrated exactly.
//! There is no time step anywhere: switching points are roots of smooth
//! functions, so t_final and e_c are smooth in every parameter.

use super::closed::{Closed, LinearSpan, cubic, time_linear};
use super::quad::{expm1_over, gauss_legendre, log1p_over, log1p_rem, solve_bracketed, solve_from};
use super::wind::{closed_under_wind, drag_moment, poly_st, poly_zero};

/// Resistance R(v) = a + b D(v) + c v⁴ (N), with the drag shape
/// D(v) = (v + w)|v + w| for a head wind w along the route (eq. 10 with the
/// air speed v + w in place of v); without wind D(v) = v².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resistance {
    /// Rolling + grade: m g (f_r + sin θ) (eq. 11–12).
    pub a: f64,
    /// Aerodynamic: ½ ρ C_x A_f (eq. 10).
    pub b: f64,
    /// Tyre curve resistance: m² / (r² C_α), or 0.
    pub c: f64,
    /// w, head wind speed along the route (m/s; negative: tail wind).
    pub wind_ms: f64,
}

impl Resistance {
    /// R(v) (N).
    #[inline]
    pub fn at(&self, v: f64) -> f64 {
        if self.wind_ms == 0.0 {
            let u = v * v;
            self.a + u * (self.b + self.c * u)
        } else {
            let u = v * v;
            self.a + self.b * self.shape(v) + self.c * u * u
        }
    }

    /// The drag shape D(v) = (v + w)|v + w| (v² without wind).
    #[inline]
    pub fn shape(&self, v: f64) -> f64 {
        let r = v + self.wind_ms;
        r * r.abs()
    }

    /// dD/dv = 2|v + w|.
    #[inline]
    pub fn shape_slope(&self, v: f64) -> f64 {
        2.0 * (v + self.wind_ms).abs()
    }

    /// The aerodynamic force b D(v) (N).
    #[inline]
    pub fn drag(&self, v: f64) -> f64 {
        if self.wind_ms == 0.0 {
            self.b * v * v
        } else {
            self.b * self.shape(v)
        }
    }
}

/// The wheel force within a band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Force {
    /// F = f0 + f1 v² + f2 v⁴: torque limit (eq. 26, f1 = f2 = 0), grip limit
    /// with weight transfer (eq. 36–39), full braking −F_b (eq. 40). Under a
    /// wind, f1 multiplies the drag shape D(v) of the law's resistance (the
    /// weight transfer of the drag), not v².
    Poly {
        /// Constant term (N).
        f0: f64,
        /// v² coefficient (N s²/m²).
        f1: f64,
        /// v⁴ coefficient.
        f2: f64,
    },
    /// F = P / v: power limit (eq. 26, v ≥ v_c).
    Power {
        /// Power at the wheel (W).
        p: f64,
    },
    /// F = m_t γ a + R(v): the net acceleration is held at `a` (comfort limit,
    /// braking deceleration limit; negative when braking).
    Accel {
        /// Net acceleration (m/s²).
        a: f64,
    },
}

/// How the integrals are evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Closed forms where they exist, quadrature with this many panels otherwise.
    Exact(usize),
    /// Quadrature everywhere with this many panels.
    Quadrature(usize),
}

/// Distance, time and wheel work between two speeds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Integrals {
    /// Distance (m).
    pub s: f64,
    /// Time (s).
    pub t: f64,
    /// ∫ F ds, the wheel work (J); negative while braking.
    pub work: f64,
}

/// The motion law of one band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Law {
    /// Wheel force.
    pub force: Force,
    /// m_t γ (kg).
    pub m_eff: f64,
    /// Resistance.
    pub res: Resistance,
    /// A speed at an end of the band where a(v) = 0 (terminal speed), if any.
    pub root: Option<f64>,
    closed: Closed,
}

impl Law {
    /// Builds a law; `method` chooses closed forms or quadrature.
    pub fn new(force: Force, m_eff: f64, res: Resistance, method: Method) -> Self {
        let (closed_forms, panels) = match method {
            Method::Exact(p) => (true, p),
            Method::Quadrature(p) => (false, p),
        };
        // A wind puts a term linear in v into R(v) (and D(v) has a kink at
        // v = −w under a tail wind): a is no longer linear in u = v², nor P/v −
        // R the still-air cubic; such laws have their own forms (`wind.rs`).
        let closed = if !closed_forms {
            Closed::None(panels)
        } else if res.wind_ms != 0.0 {
            closed_under_wind(force, m_eff, &res, panels)
        } else {
            match force {
                // A held acceleration is linear in u (c1 = 0) whatever R(v) is.
                Force::Accel { a } => Closed::LinearU { c0: a, c1: 0.0 },
                Force::Poly { f0, f1, f2 } if f2 == 0.0 && res.c == 0.0 => Closed::LinearU {
                    c0: (f0 - res.a) / m_eff,
                    c1: (f1 - res.b) / m_eff,
                },
                Force::Power { p } if res.c == 0.0 && res.b > 0.0 => cubic(p, res.a, res.b),
                _ => Closed::None(panels),
            }
        };
        Law {
            force,
            m_eff,
            res,
            root: None,
            closed,
        }
    }

    /// Wheel force F(v) (N).
    #[inline]
    pub fn force_at(&self, v: f64) -> f64 {
        match self.force {
            Force::Poly { f0, f1, f2 } if self.res.wind_ms == 0.0 => {
                let u = v * v;
                f0 + u * (f1 + f2 * u)
            }
            Force::Poly { f0, f1, f2 } => {
                let u = v * v;
                f0 + f1 * self.res.shape(v) + f2 * u * u
            }
            Force::Power { p } => p / v,
            Force::Accel { a } => self.m_eff * a + self.res.at(v),
        }
    }

    /// da/dv (1/s), for second-order root finding.
    #[inline]
    pub fn accel_slope(&self, v: f64) -> f64 {
        if self.res.wind_ms != 0.0 {
            let ds = self.res.shape_slope(v);
            let dr = self.res.b * ds + 4.0 * self.res.c * v * v * v;
            return match self.force {
                Force::Accel { .. } => 0.0,
                Force::Poly { f1, f2, .. } => (f1 * ds + 4.0 * f2 * v * v * v - dr) / self.m_eff,
                Force::Power { p } => (-p / (v * v) - dr) / self.m_eff,
            };
        }
        let dr = 2.0 * v * (self.res.b + 2.0 * self.res.c * v * v);
        match self.force {
            Force::Accel { .. } => 0.0,
            Force::Poly { f1, f2, .. } => (2.0 * f1 * v + 4.0 * f2 * v * v * v - dr) / self.m_eff,
            Force::Power { p } => (-p / (v * v) - dr) / self.m_eff,
        }
    }

    /// Net acceleration a(v) (m/s²), eq. 14.
    #[inline]
    pub fn accel_at(&self, v: f64) -> f64 {
        match self.force {
            Force::Accel { a } => a,
            _ => (self.force_at(v) - self.res.at(v)) / self.m_eff,
        }
    }

    /// The speed in (lo, hi) where a(v) = 0, if a changes sign there.
    pub fn zero_in(&self, lo: f64, hi: f64) -> Option<f64> {
        match self.closed {
            Closed::LinearU { c0, c1 } => {
                if c1 == 0.0 {
                    return None;
                }
                let u = -c0 / c1;
                (u > lo * lo && u < hi * hi).then(|| u.sqrt())
            }
            Closed::Cubic { r, .. } => (r > lo && r < hi).then_some(r),
            Closed::WindPoly { k0, k1, .. } => poly_zero(k0, k1, self.res.wind_ms, lo, hi),
            // Above the kink the cubic's root is the only zero; below it
            // (a tail wind faster than the car) the search decides.
            Closed::WindCubic { cubic, .. } if cubic.r > lo && cubic.r < hi => Some(cubic.r),
            Closed::WindCubic { .. } if lo >= -self.res.wind_ms => None,
            Closed::WindCubic { .. } | Closed::None(_) => {
                let (a_lo, a_hi) = (self.accel_at(lo.max(1e-9)), self.accel_at(hi));
                if a_lo.signum() == a_hi.signum() || a_lo == 0.0 || a_hi == 0.0 {
                    return None;
                }
                solve_bracketed(
                    |v| {
                        let h = 1e-7 * v.max(1.0);
                        let a = self.accel_at(v);
                        (a, (self.accel_at(v + h) - self.accel_at(v - h)) / (2.0 * h))
                    },
                    lo.max(1e-9),
                    hi,
                    1e-15,
                )
            }
        }
    }

    /// Distance from speed v1 to v2 (m); +inf if v2 is the terminal speed.
    #[inline]
    pub fn distance(&self, v1: f64, v2: f64) -> f64 {
        if v1 == v2 {
            return 0.0;
        }
        match self.closed {
            Closed::LinearU { c0, c1 } => {
                let l = LinearSpan::new(c0, c1, v1, v2);
                if l.x <= -1.0 {
                    return f64::INFINITY;
                }
                l.distance()
            }
            Closed::Cubic { .. } => self.cubic(v1, v2).1 * self.m_eff / self.res.b,
            Closed::WindPoly { k0, k1, panels } => {
                if self.at_root(v1, v2) {
                    return f64::INFINITY;
                }
                poly_st(k0, k1, self.res.wind_ms, v1, v2)
                    .map_or_else(|| self.quad(v1, v2, panels).s, |(s, _)| s)
            }
            Closed::WindCubic { cubic, .. } if v1.min(v2) >= -self.res.wind_ms => {
                cubic.ts(v1, v2).1 * self.m_eff / self.res.b
            }
            Closed::WindCubic { panels, .. } | Closed::None(panels) => self.quad(v1, v2, panels).s,
        }
    }

    /// Distance, time and wheel work from speed v1 to v2.
    pub fn integrals(&self, v1: f64, v2: f64) -> Integrals {
        if v1 == v2 {
            return Integrals::default();
        }
        match self.closed {
            Closed::LinearU { c0, c1 } => {
                let l = LinearSpan::new(c0, c1, v1, v2);
                let (u1, u2, du, a1, x) = (l.u1, l.u2, l.du, l.a1, l.x);
                let s = l.distance();
                let int_u = (u1 * du * log1p_over(x) + du * du * log1p_rem(x)) / (2.0 * a1);
                let int_u2 = if self.res.c == 0.0 {
                    0.0
                } else {
                    // Only reached with c1 = 0 (held acceleration): ∫u² du / (2 c0).
                    (u2 * u2 * u2 - u1 * u1 * u1) / (6.0 * c0)
                };
                let t = time_linear(c0, c1, v1, v2);
                // Under a wind only a held acceleration (c1 = 0) is linear
                // in u: its drag work is b ∫ D(v) v dv / a.
                let drag = if self.res.wind_ms == 0.0 {
                    int_u
                } else {
                    drag_moment(self.res.wind_ms, v1, v2) / c0
                };
                let work = self.m_eff * du / 2.0
                    + self.res.a * s
                    + self.res.b * drag
                    + self.res.c * int_u2;
                Integrals { s, t, work }
            }
            Closed::Cubic { .. } => {
                let (t, s) = self.cubic(v1, v2);
                self.power_integrals(t, s)
            }
            Closed::WindPoly { k0, k1, panels } => self.wind_poly(v1, v2, k0, k1, panels),
            Closed::WindCubic { cubic, .. } if v1.min(v2) >= -self.res.wind_ms => {
                let (t, s) = cubic.ts(v1, v2);
                self.power_integrals(t, s)
            }
            Closed::WindCubic { panels, .. } | Closed::None(panels) => self.quad(v1, v2, panels),
        }
    }

    /// The speed after travelling `d` ≥ 0 metres from `v1` under this law,
    /// given that the band (or the terminal speed) ends at `v_edge` and
    /// `distance(v1, v_edge) ≥ d`. Returns `None` if v² would fall below 0.
    pub fn speed_after(&self, v1: f64, d: f64, v_edge: f64, tol: f64) -> Option<f64> {
        if d <= 0.0 {
            return Some(v1);
        }
        if let Closed::LinearU { c0, c1 } = self.closed {
            let u1 = v1 * v1;
            let a1 = c0 + c1 * u1;
            let u2 = u1 + 2.0 * a1 * d * expm1_over(2.0 * c1 * d);
            return (u2 >= 0.0).then(|| u2.sqrt());
        }
        let s_edge = self.distance(v1, v_edge);
        Some(self.speed_after_within(v1, d, v_edge, s_edge, tol))
    }

    /// [`Law::speed_after`] when `s_edge = distance(v1, v_edge)` is known and
    /// the law is not linear in u.
    pub fn speed_after_within(&self, v1: f64, d: f64, v_edge: f64, s_edge: f64, tol: f64) -> f64 {
        if let Closed::LinearU { .. } = self.closed {
            return self.speed_after(v1, d, v_edge, tol).unwrap_or(0.0);
        }
        if s_edge <= d {
            return v_edge;
        }
        let (lo, hi) = (v1.min(v_edge), v1.max(v_edge));
        // First guess: constant acceleration over d, taken at the midpoint of
        // a first guess's speed range.
        let g0 = (v1 * v1 + 2.0 * self.accel_at(v1) * d)
            .max(0.0)
            .sqrt()
            .clamp(lo, hi);
        let guess = (v1 * v1 + 2.0 * self.accel_at(0.5 * (v1 + g0)) * d)
            .max(0.0)
            .sqrt();
        // s(v) − d is increasing in v when accelerating, decreasing otherwise.
        let sign_lo = if v_edge > v1 { -1.0 } else { 1.0 };
        // Near a terminal speed ds/dv is large: converge until the distance,
        // not just the speed, is matched.
        solve_from(
            |v| {
                let s = if v == v_edge {
                    s_edge
                } else {
                    self.distance(v1, v)
                };
                (s - d, v / self.accel_at(v))
            },
            lo,
            hi,
            sign_lo,
            guess,
            tol,
            1e-9 * d.max(1.0),
        )
    }

    /// The speed from which this law reaches `v2` after `d` metres, when the
    /// law is linear in u (the ODE du/ds = 2a(u) run backwards); else `None`.
    pub fn speed_back_closed(&self, v2: f64, d: f64) -> Option<f64> {
        match self.closed {
            Closed::LinearU { c0, c1 } => {
                let u2 = v2 * v2;
                let a2 = c0 + c1 * u2;
                let u1 = u2 - 2.0 * a2 * d * expm1_over(-2.0 * c1 * d);
                Some(u1.max(0.0).sqrt())
            }
            _ => None,
        }
    }

    /// ∫ g(v) dt from v1 to v2 by quadrature (∫ g / a dv), e.g. battery
    /// energy from the eq. 29 map.
    pub fn integrate_dt(&self, v1: f64, v2: f64, panels: usize, g: impl Fn(f64) -> f64) -> f64 {
        if v1 == v2 {
            return 0.0;
        }
        let [x] = self.quad_generic(v1, v2, panels, |v| [g(v) / self.accel_at(v)]);
        x
    }

    /// ∫ f(v) dv over [v1, v2], substituting y = ln|v_r − v| next to a root.
    pub(super) fn quad_generic<const N: usize>(
        &self,
        v1: f64,
        v2: f64,
        panels: usize,
        f: impl Fn(f64) -> [f64; N],
    ) -> [f64; N] {
        match self.root {
            Some(vr) if (vr - v1) * (vr - v2) > 0.0 => {
                let sigma = (vr - v1).signum();
                let (y1, y2) = ((vr - v1).abs().ln(), (vr - v2).abs().ln());
                if !y2.is_finite() {
                    return [f64::INFINITY; N];
                }
                gauss_legendre(y1, y2, panels, |y| {
                    let w = sigma * y.exp();
                    let mut vals = f(vr - w);
                    for x in vals.iter_mut() {
                        *x *= -w;
                    }
                    vals
                })
            }
            _ => gauss_legendre(v1, v2, panels, f),
        }
    }

    /// The power law's integrals from its (t, s) divided by m/B (still air
    /// or wind): the wheel work is P t.
    fn power_integrals(&self, t: f64, s: f64) -> Integrals {
        let k = self.m_eff / self.res.b;
        let p = match self.force {
            Force::Power { p } => p,
            _ => 0.0,
        };
        Integrals {
            s: s * k,
            t: t * k,
            work: p * t * k,
        }
    }

    /// (t, s) of the cubic law divided by m/B.
    #[inline]
    fn cubic(&self, v1: f64, v2: f64) -> (f64, f64) {
        let Closed::Cubic { r, q, alpha, disc } = self.closed else {
            return (f64::NAN, f64::NAN);
        };
        if v2 == r || v1 == r {
            return (f64::INFINITY, f64::INFINITY);
        }
        // ln((r − v1)/(r − v2)) and ln(D(v2)/D(v1)) in forms exact for v1 ≈ v2.
        let dv = v2 - v1;
        let lr = (dv / (r - v2)).ln_1p();
        let d1 = v1 * v1 + r * v1 + q;
        let ld = (dv * (v1 + v2 + r) / d1).ln_1p();
        let j = if disc > 1e-12 * r * r {
            let sq = disc.sqrt();
            let (x1, x2) = ((2.0 * v1 + r) / sq, (2.0 * v2 + r) / sq);
            2.0 / sq * ((x2 - x1) / (1.0 + x1 * x2)).atan()
        } else if disc < -1e-12 * r * r {
            let sq = (-disc).sqrt();
            let (rp, rm) = (0.5 * (-r + sq), 0.5 * (-r - sq));
            (((v2 - rp) / (v1 - rp)).ln() - ((v2 - rm) / (v1 - rm)).ln()) / sq
        } else {
            1.0 / (v1 + 0.5 * r) - 1.0 / (v2 + 0.5 * r)
        };
        let t = alpha * lr + alpha * (0.5 * ld - (q / r + 0.5 * r) * j);
        let ar = alpha * r;
        let s = ar * lr + 0.5 * (ar - 1.0) * ld - ((ar - 1.0) * 0.5 * r + alpha * q) * j;
        (t, s)
    }

    pub(super) fn quad(&self, v1: f64, v2: f64, panels: usize) -> Integrals {
        let [s, t, work] = self.quad_generic(v1, v2, panels, |v| {
            let inv_a = 1.0 / self.accel_at(v);
            [v * inv_a, inv_a, self.force_at(v) * v * inv_a]
        });
        Integrals { s, t, work }
    }
}

#[cfg(test)]
#[path = "law_tests.rs"]
mod tests;

#[cfg(test)]
#[path = "law_wind_tests.rs"]
mod wind_tests;
