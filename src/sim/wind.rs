//! Closed forms of the motion law under a wind w along the route, where the
//! drag is b D(v) with D(v) = (v + w)|v + w| (docs/MODEL.md, "Wind").
//!
//! On each side of the kink v = −w (a tail wind faster than the car puts it
//! at a positive speed) the air speed x = v + w has one sign σ and
//! D = σ x². So the laws keep closed forms in x:
//! * a held acceleration: u = v² is linear in s whatever R is; only the
//!   drag's work ∫ b D ds = (b/a) ∫ D(v) v dv changes, a cubic in v per side;
//! * F = f0 + f1 D(v) (torque, grip with weight transfer, full braking) with
//!   C = 0: a = k0 + σ k1 x², the still-air form in x instead of v, so
//!   t = ∫ dx / a and ∫ x dx / a are the still-air arctangent / logarithm,
//!   and s = ∫ (x − w) dx / a;
//! * F = P / v with C = 0, B > 0, on the side v ≥ −w: m a v = P − A v −
//!   B v (v + w)² = B (r − v)(v² + β v + γ), the still-air partial fractions
//!   with a v² term in the cubic.
//!
//! Where a form would lose digits (speeds far below |w|, a drag weight
//! transfer that nearly cancels the drag, the power law's side below the
//! kink) the caller falls back to the quadrature.

use super::closed::{Closed, LinearSpan, cube_root_from_above};
use super::law::{Force, Integrals, Law, Resistance};

/// 1/√3, the two-point Gauss–Legendre node.
const NODE: f64 = 0.577_350_269_189_625_8;

/// Above this ratio of |w t| to |s| (the s = ∫ x/a dx − w t form loses that
/// many digits), the Poly form gives way to the quadrature: 4 digits.
const MAX_CANCEL: f64 = 1e4;

/// ∫ D(v) v dv from v1 to v2 with D(v) = (v + w)|v + w|.
///
/// On each side of the kink the integrand σ (v + w)² v is a cubic in v, which
/// the two-point Gauss–Legendre rule integrates exactly; both nodes lie on
/// that side, so the two terms have one sign and nothing cancels. A held
/// acceleration a gives ∫ D ds = (1/a) of this (ds = v dv / a).
pub(super) fn drag_moment(w: f64, v1: f64, v2: f64) -> f64 {
    let f = |v: f64| {
        let x = v + w;
        x * x.abs() * v
    };
    let piece = |p: f64, q: f64| {
        let (mid, half) = (0.5 * (p + q), 0.5 * (q - p));
        half * (f(mid - half * NODE) + f(mid + half * NODE))
    };
    let kink = -w;
    if (kink - v1) * (kink - v2) < 0.0 {
        piece(v1, kink) + piece(kink, v2)
    } else {
        piece(v1, v2)
    }
}

/// The law a = k0 + k1 D(v) (F = f0 + f1 D(v), C = 0) with k0 = (f0 − A)/m,
/// k1 = (f1 − b)/m: (s, t) from v1 to v2, or `None` where the form would
/// lose more than 4 digits (speeds under 1e-4 |w|).
///
/// Per side σ, with x = v + w and κ = σ k1, a = k0 + κ x²:
///
/// ```text
/// t = ∫ dx / (k0 + κ x²)                  (arctangent or area tangent)
/// s = ∫ (x − w) dx / (k0 + κ x²) = ∫ dX / (2 (k0 + κ X)) − w t,   X = x²
/// ```
///
/// the first two being the still-air forms of [`time_span`] and
/// [`LinearSpan::distance`] in x. An interval across the kink is split there.
pub(super) fn poly_st(k0: f64, k1: f64, w: f64, v1: f64, v2: f64) -> Option<(f64, f64)> {
    let kink = -w;
    let (mut s, mut t) = (0.0, 0.0);
    let mut side = |p: f64, q: f64| {
        // Δx is the exact Δv, not x2 − x1 (each x rounded: for a short
        // interval their difference would lose digits).
        let (x1, x2, dx) = (p + w, q + w, q - p);
        let sigma = if x1 + x2 >= 0.0 { 1.0 } else { -1.0 };
        let kappa = sigma * k1;
        // LinearSpan in X = x², its ΔX factored (exact for x1 ≈ x2).
        let (u1, du) = (x1 * x1, dx * (x2 + x1));
        let a1 = k0 + kappa * u1;
        let l = LinearSpan {
            u1,
            u2: x2 * x2,
            du,
            a1,
            x: kappa * du / a1,
        };
        if l.x <= -1.0 {
            s = f64::INFINITY;
            t = f64::INFINITY;
            return;
        }
        let tp = time_span(k0, kappa, x1, x2, dx);
        s += l.distance() - w * tp;
        t += tp;
    };
    if (kink - v1) * (kink - v2) < 0.0 {
        side(v1, kink);
        side(kink, v2);
    } else {
        side(v1, v2);
    }
    // NaN (v1 on the root unrecorded: a(v1) = 0) or cancellation: the
    // quadrature decides.
    if s.is_nan() || t.is_nan() || (s.is_finite() && !(w.abs() * t.abs() <= MAX_CANCEL * s.abs())) {
        return None;
    }
    Some((s, t))
}

/// ∫ dx / (c0 + c1 x²) from x1 to x2 = x1 + dx (c0 ≠ 0), in forms without
/// cancellation: `super::closed::time_linear` given the exact dx.
///
/// ```text
/// k = c1/c0 > 0:  atan(√k x2) − atan(√k x1) = atan(√k dx / (1 + k x1 x2))
/// k < 0:          atanh(..) difference = ½ ln((1 + d)/(1 − d)),  d = √|k| dx / (1 − |k| x1 x2)
/// ```
fn time_span(c0: f64, c1: f64, x1: f64, x2: f64, dx: f64) -> f64 {
    if c1 == 0.0 {
        return dx / c0;
    }
    let k = c1 / c0;
    let ks = k.abs().sqrt();
    if k > 0.0 {
        (ks * dx / (1.0 + k * x1 * x2)).atan() / (c0 * ks)
    } else {
        let d = ks * dx / (1.0 + k * x1 * x2);
        0.5 * (2.0 * d / (1.0 - d)).ln_1p() / (c0 * ks)
    }
}

/// The speed in (lo, hi) where k0 + k1 D(v) = 0, if there is exactly one:
/// D(v) = −k0/k1 gives x = σ √(|k0/k1|) on the side σ = −sign(k0/k1).
pub(super) fn poly_zero(k0: f64, k1: f64, w: f64, lo: f64, hi: f64) -> Option<f64> {
    if k1 == 0.0 {
        return None;
    }
    let d = -k0 / k1;
    let x = d.signum() * d.abs().sqrt();
    let v = x - w;
    (v > lo && v < hi && v >= 0.0).then_some(v)
}

/// The power law under a wind on the side v ≥ −w (air speed ≥ 0):
/// m a v = P − A v − B v (v + w)² = B (r − v)(v² + β v + γ), with r its
/// only root on that side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct WindCubic {
    /// The terminal speed r (m/s).
    pub(super) r: f64,
    /// β = r + 2w.
    beta: f64,
    /// γ = P / (B r).
    gamma: f64,
    /// α = r / (r² + β r + γ), the residue at r.
    alpha: f64,
    /// 4γ − β², the quadratic's discriminant (negated).
    disc: f64,
}

impl WindCubic {
    /// The factorisation, or `None` where it does not hold or would lose
    /// digits: P ≤ 0, B ≤ 0, or Q(v0) = P − A v0 ≤ 0 at v0 = max(0, −w)
    /// (a climb too steep for the power at the tail wind's speed: two or no
    /// roots on the side), or a near-double root.
    ///
    /// Q is concave for v ≥ v0 (Q″ = −B (6v + 4w) < 0 there) with Q(v0) > 0,
    /// so Newton from the right of its one root there converges monotonically;
    /// the start x_s = ∛(P/B) + √(max(0, −A/B)) + max(0, −w) has Q(x_s) ≤ 0
    /// (the still-air bound, shifted by the tail wind).
    pub(super) fn new(p: f64, a: f64, b: f64, w: f64) -> Option<Self> {
        if !(p > 0.0 && b > 0.0 && p.is_finite() && a.is_finite() && w.is_finite()) {
            return None;
        }
        let v0 = (-w).max(0.0);
        if !(p - a * v0 > 1e-9 * p) {
            return None;
        }
        let q = |v: f64| {
            let x = v + w;
            p - a * v - b * v * x * x
        };
        let mut r = cube_root_from_above(p / b) + (-a / b).max(0.0).sqrt() + v0;
        for _ in 0..80 {
            let x = r + w;
            let dq = -a - b * x * (3.0 * r + w);
            let step = q(r) / dq;
            r -= step.max(0.0);
            // Quadratic convergence: a step under 1e-9 r leaves ~1e-18 r.
            if !(step > 1e-9 * r) {
                break;
            }
        }
        if !(r > v0 && r.is_finite()) {
            return None;
        }
        let beta = r + 2.0 * w;
        let gamma = p / (b * r);
        let qr = r * r + beta * r + gamma;
        // q(r) = −Q′(r)/B > 0; near zero the root is nearly double.
        if !(qr > 1e-6 * (r * r + gamma.abs())) {
            return None;
        }
        Some(WindCubic {
            r,
            beta,
            gamma,
            alpha: r / qr,
            disc: 4.0 * gamma - beta * beta,
        })
    }

    /// (t, s) from v1 to v2 divided by m/B, both speeds ≥ −w.
    ///
    /// ```text
    /// v  / ((r − v) q) = α   / (r − v) + α (v − γ/r) / q
    /// v² / ((r − v) q) = α r / (r − v) + ((α r − 1) v − α γ) / q
    /// ∫ (c v + d) / q dv = (c/2) ln(q2/q1) + (d − c β/2) J,  J = ∫ dv / q
    /// ```
    ///
    /// with q = v² + β v + γ; at w = 0 these are [`super::closed::cubic`]'s.
    pub(super) fn ts(&self, v1: f64, v2: f64) -> (f64, f64) {
        let WindCubic {
            r,
            beta,
            gamma,
            alpha,
            disc,
        } = *self;
        if v2 == r || v1 == r {
            return (f64::INFINITY, f64::INFINITY);
        }
        // ln((r − v1)/(r − v2)) and ln(q(v2)/q(v1)) in forms exact for v1 ≈ v2.
        let dv = v2 - v1;
        let lr = (dv / (r - v2)).ln_1p();
        let q1 = v1 * v1 + beta * v1 + gamma;
        let ld = (dv * (v1 + v2 + beta) / q1).ln_1p();
        let scale = 1e-12 * (beta * beta + 4.0 * gamma.abs());
        let j = if disc > scale {
            let sq = disc.sqrt();
            let (x1, x2) = ((2.0 * v1 + beta) / sq, (2.0 * v2 + beta) / sq);
            let dj = if x1 * x2 > -1.0 {
                ((x2 - x1) / (1.0 + x1 * x2)).atan()
            } else {
                x2.atan() - x1.atan()
            };
            2.0 / sq * dj
        } else if disc < -scale {
            let sq = (-disc).sqrt();
            // The roots of q without cancellation (their product is γ).
            let (rp, rm) = if beta >= 0.0 {
                let rm = -0.5 * (beta + sq);
                (gamma / rm, rm)
            } else {
                let rp = 0.5 * (sq - beta);
                (rp, gamma / rp)
            };
            ((dv / (v1 - rp)).ln_1p() - (dv / (v1 - rm)).ln_1p()) / sq
        } else {
            1.0 / (v1 + 0.5 * beta) - 1.0 / (v2 + 0.5 * beta)
        };
        let t = alpha * lr + alpha * (0.5 * ld - (gamma / r + 0.5 * beta) * j);
        let ar = alpha * r;
        let s = ar * lr + 0.5 * (ar - 1.0) * ld - ((ar - 1.0) * 0.5 * beta + alpha * gamma) * j;
        (t, s)
    }
}

/// W = ∫ F ds = f0 s + f1 ∫ D ds for F = f0 + f1 D(v), with ∫ D ds from the
/// energy balance m Δ(v²)/2 = ∫ (F − R) ds = m (k0 s + k1 ∫ D ds) (eq. 14).
/// `None` where that difference would cost W more than 3 digits (f1 close
/// to b: the weight transfer nearly cancels the drag).
pub(super) fn poly_work(
    f0: f64,
    f1: f64,
    k0: f64,
    k1: f64,
    s: f64,
    v1: f64,
    v2: f64,
) -> Option<f64> {
    if f1 == 0.0 {
        return Some(f0 * s);
    }
    let half_du = 0.5 * (v2 - v1) * (v2 + v1);
    let k0s = k0 * s;
    let drag = (half_du - k0s) / k1;
    let work = f0 * s + f1 * drag;
    (f1.abs() * (half_du.abs() + k0s.abs()) <= 1e3 * (k1 * work).abs()).then_some(work)
}

/// The closed form of a law under a wind, or the quadrature's marker.
pub(super) fn closed_under_wind(
    force: Force,
    m_eff: f64,
    res: &Resistance,
    panels: usize,
) -> Closed {
    match force {
        // A held acceleration is linear in u (c1 = 0) whatever R(v) is.
        Force::Accel { a } => Closed::LinearU { c0: a, c1: 0.0 },
        Force::Poly { f0, f1, f2 } if f2 == 0.0 && res.c == 0.0 => {
            let (k0, k1) = ((f0 - res.a) / m_eff, (f1 - res.b) / m_eff);
            // k0 = 0: a root on the kink (t diverges like 1/x there);
            // k1 = 0: a constant acceleration, left to the quadrature.
            if k0 != 0.0 && k1 != 0.0 && k0.is_finite() && k1.is_finite() {
                Closed::WindPoly { k0, k1, panels }
            } else {
                Closed::None(panels)
            }
        }
        Force::Power { p } if res.c == 0.0 => match WindCubic::new(p, res.a, res.b, res.wind_ms) {
            Some(cubic) => Closed::WindCubic { cubic, panels },
            None => Closed::None(panels),
        },
        _ => Closed::None(panels),
    }
}

impl Law {
    /// v1 or v2 is this law's terminal speed.
    #[inline]
    pub(super) fn at_root(&self, v1: f64, v2: f64) -> bool {
        self.root.is_some_and(|r| r == v1 || r == v2)
    }

    /// [`Law::integrals`] of a = k0 + k1 D(v) under a wind: the closed forms,
    /// the quadrature where they would lose digits (the work alone when only
    /// its energy balance would).
    pub(super) fn wind_poly(&self, v1: f64, v2: f64, k0: f64, k1: f64, panels: usize) -> Integrals {
        if self.at_root(v1, v2) {
            return Integrals {
                s: f64::INFINITY,
                t: f64::INFINITY,
                work: f64::INFINITY,
            };
        }
        let Some((s, t)) = poly_st(k0, k1, self.res.wind_ms, v1, v2) else {
            return self.quad(v1, v2, panels);
        };
        let Force::Poly { f0, f1, .. } = self.force else {
            return self.quad(v1, v2, panels);
        };
        let work =
            if s.is_finite() {
                poly_work(f0, f1, k0, k1, s, v1, v2).unwrap_or_else(|| {
                    let [w] = self.quad_generic(v1, v2, panels, |v| {
                        [self.force_at(v) * v / self.accel_at(v)]
                    });
                    w
                })
            } else {
                f64::INFINITY
            };
        Integrals { s, t, work }
    }
}
