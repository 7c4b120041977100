//! The closed forms behind [`super::law`]: a law linear in u = v² (torque,
//! grip, braking, a held acceleration) and the power law's cubic
//! P − A v − B v³ = B (r − v)(v² + r v + q), with its positive root r found
//! to rounding.

use super::quad::log1p_over;
use super::wind::WindCubic;

/// Closed-form data precomputed for a law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Closed {
    /// a = c0 + c1 u.
    LinearU { c0: f64, c1: f64 },
    /// a = (P − A v − B v³) / (m v) = B (r − v)(v² + r v + q) / (m v).
    Cubic {
        r: f64,
        q: f64,
        alpha: f64,
        disc: f64,
    },
    /// Under a wind: a = k0 + k1 D(v) (`super::wind::poly_st`); the
    /// quadrature with `panels` where the form would lose digits.
    WindPoly { k0: f64, k1: f64, panels: usize },
    /// Under a wind: the power law's cubic (`super::wind::WindCubic`) on
    /// v ≥ −w; the quadrature with `panels` below the kink.
    WindCubic { cubic: WindCubic, panels: usize },
    /// No closed form: quadrature with this many panels.
    None(usize),
}

/// A speed interval under a law linear in u = v²: a(u) = c0 + c1 u.
pub(super) struct LinearSpan {
    pub(super) u1: f64,
    pub(super) u2: f64,
    pub(super) du: f64,
    /// a(u1).
    pub(super) a1: f64,
    /// c1 Δu / a(u1), the argument of the series-safe logarithms.
    pub(super) x: f64,
}

impl LinearSpan {
    #[inline]
    pub(super) fn new(c0: f64, c1: f64, v1: f64, v2: f64) -> Self {
        let (u1, u2) = (v1 * v1, v2 * v2);
        let a1 = c0 + c1 * u1;
        let du = u2 - u1;
        LinearSpan {
            u1,
            u2,
            du,
            a1,
            x: c1 * du / a1,
        }
    }

    /// s = ∫ du / (2 a(u)) = Δu / (2 a1) · ln(1 + x) / x.
    #[inline]
    pub(super) fn distance(&self) -> f64 {
        self.du / (2.0 * self.a1) * log1p_over(self.x)
    }
}

/// ∫ dv / (c0 + c1 v²) from v1 to v2, in forms without cancellation.
#[inline]
pub(super) fn time_linear(c0: f64, c1: f64, v1: f64, v2: f64) -> f64 {
    if c1 == 0.0 {
        return (v2 - v1) / c0;
    }
    if c0 == 0.0 {
        return (1.0 / v1 - 1.0 / v2) / c1;
    }
    let k = c1 / c0;
    let ks = k.abs().sqrt();
    let (x1, x2) = (ks * v1, ks * v2);
    if k > 0.0 {
        ((x2 - x1) / (1.0 + x1 * x2)).atan() / (c0 * ks)
    } else {
        let d = (x2 - x1) / (1.0 - x1 * x2);
        0.5 * (2.0 * d / (1.0 - d)).ln_1p() / (c0 * ks)
    }
}

/// Precomputes the partial fractions of P − A v − B v³ = B (r − v)(v² + r v + q).
pub(super) fn cubic(p: f64, a: f64, b: f64) -> Closed {
    // Q is concave for v > 0 with Q(0) = P > 0: Newton from the right of the
    // (unique positive) root converges monotonically.
    let mut r = cube_root_from_above(p / b) + if a < 0.0 { (-a / b).sqrt() } else { 0.0 };
    for _ in 0..60 {
        let q = p - a * r - b * r * r * r;
        let dq = -a - 3.0 * b * r * r;
        let step = q / dq;
        // From the right the iterates decrease (step > 0). Near the root
        // |Q″ / 2Q′| ≤ 1.5 / r, so a step under 1e-8 r leaves an error below
        // 1.5e-16 r: rounding. Stopping there skips the step that would only
        // confirm it; a step of the wrong sign ends the iteration too.
        r -= step.max(0.0);
        if !(step > 1e-8 * r) {
            break;
        }
    }
    let q = p / (b * r);
    let alpha = r / (2.0 * r * r + q);
    Closed::Cubic {
        r,
        q,
        alpha,
        disc: 4.0 * q - r * r,
    }
}

/// An upper bound of ∛x (x > 0) within about 1e-6 of it: the exponent
/// divided by three in the bits (a few % off), then two Newton steps on
/// y³ = x, which land on or above the root because y³ is convex. Enough to
/// start [`cubic`]'s Newton iteration from the right, for a fifth of the
/// cost of `cbrt`.
#[inline]
pub(super) fn cube_root_from_above(x: f64) -> f64 {
    if !(x > 0.0 && x.is_finite() && x >= f64::MIN_POSITIVE) {
        return x.cbrt();
    }
    let mut y = f64::from_bits(x.to_bits() / 3 + 0x2a9f_7893_782d_a1ce);
    for _ in 0..2 {
        y = (2.0 * y + x / (y * y)) / 3.0;
    }
    // Rounding can leave y a hair below the root: nudge it above.
    y * (1.0 + 4.0 * f64::EPSILON)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_root_from_above_bounds_the_root_closely() {
        let mut x = 1e-12;
        while x < 1e24 {
            for f in [1.0, 1.37, 2.9, 7.77] {
                let v = x * f;
                let (y, exact) = (cube_root_from_above(v), v.cbrt());
                assert!(y >= exact, "{v}: {y} < {exact}");
                assert!(y <= exact * (1.0 + 2e-6), "{v}: {y} vs {exact}");
            }
            x *= 10.0;
        }
        assert_eq!(cube_root_from_above(0.0), 0.0);
        assert!(cube_root_from_above(f64::NAN).is_nan());
    }

    /// The power band's terminal speed to rounding: against bisection on the
    /// sign of Q(v) = P − A v − B v³ run until the bracket cannot shrink, over
    /// uphill and downhill A and four decades of P / B.
    #[test]
    fn cubic_root_is_the_positive_root_to_rounding() {
        for p in [2e3, 6e4, 3e5, 2e6] {
            for a in [-2500.0, -400.0, -1.0, 0.0, 15.0, 375.0, 4000.0] {
                for b in [0.05, 0.2224, 1.3] {
                    let Closed::Cubic { r, .. } = cubic(p, a, b) else {
                        panic!("no cubic for P {p}, A {a}, B {b}");
                    };
                    let q = |v: f64| p - a * v - b * v * v * v;
                    let (mut lo, mut hi) = (0.0, 1.0);
                    while q(hi) > 0.0 {
                        hi *= 2.0;
                    }
                    loop {
                        let mid = 0.5 * (lo + hi);
                        if mid <= lo || mid >= hi {
                            break;
                        }
                        if q(mid) > 0.0 { lo = mid } else { hi = mid }
                    }
                    assert!(
                        (r - lo).abs() <= 8.0 * f64::EPSILON * lo,
                        "P {p}, A {a}, B {b}: {r} vs bisection {lo}"
                    );
                }
            }
        }
    }
}
