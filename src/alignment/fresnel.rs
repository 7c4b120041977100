//! The Fresnel integrals C(x) = ∫₀ˣ cos(πt²/2) dt and S(x) = ∫₀ˣ sin(πt²/2) dt
//! (Abramowitz & Stegun 7.3.1–7.3.2), to about 1e-16 absolute for every x.
//!
//! Method (A&S chapter 7, the standard pair):
//! * |x| ≤ 1.6: the power series A&S 7.3.11 and 7.3.13; its terms peak
//!   near (πx²/2)ᵏ/k! ≤ 4.1, so cancellation costs under one digit;
//! * |x| > 1.6: C + iS = (1 + i)/2 · erf(√π(1 − i)x/2) (A&S 7.3.22), with
//!   erfc by its continued fraction (A&S 7.1.14, contracted to its even
//!   part) evaluated by the modified Lentz method: 50 terms at x = 1.6, 4
//!   at x = 100. It gives the auxiliary functions f and g of A&S 7.3.5–7.3.6
//!   at once: x·h = g + i f.
//!
//! Checked against A&S Table 7.7 (to 20 digits from an arbitrary-precision
//! evaluation) in the tests below.

use nalgebra::Complex;
use std::f64::consts::{FRAC_PI_2, PI};

/// Below this |x| the power series is used, above it the continued fraction.
const SERIES_LIMIT: f64 = 1.6;

/// Beyond this |x| f and g are below 1e-100: C = S = ±½ to the last bit.
const FLAT_LIMIT: f64 = 1e100;

/// (C(x), S(x)). Both are odd; NaN gives NaN and ±∞ gives ±½.
pub fn fresnel(x: f64) -> (f64, f64) {
    if x.is_nan() {
        return (f64::NAN, f64::NAN);
    }
    let ax = x.abs();
    let (c, s) = if ax <= SERIES_LIMIT {
        series(ax)
    } else if ax < FLAT_LIMIT {
        continued_fraction(ax)
    } else {
        (0.5, 0.5)
    };
    (c.copysign(x), s.copysign(x))
}

/// A&S 7.3.11 / 7.3.13 merged: with z = πx²/2, the k-th term x·zᵏ/(k!(2k+1))
/// goes to C for even k and to S for odd k, signs + + − − repeating.
fn series(x: f64) -> (f64, f64) {
    let z = FRAC_PI_2 * x * x;
    let (mut c, mut s) = (0.0, 0.0);
    let mut term = x; // x·zᵏ/k!
    for k in 0..80u32 {
        let add = term / f64::from(2 * k + 1);
        match k % 4 {
            0 => c += add,
            1 => s += add,
            2 => c -= add,
            _ => s -= add,
        }
        term *= z / f64::from(k + 1);
        if k > 2 && term < 1e-18 * x {
            break;
        }
    }
    (c, s)
}

/// C + iS = (1 + i)/2 − x·e^{iπx²/2}·h(x), where
/// h = 1/(b₁ − 1·2/(b₂ − 3·4/(b₃ − …))), bⱼ = 4j − 3 − iπx².
///
/// Derivation: with w = √π(1 − i)x/2, w² = −iπx²/2, so erfc w =
/// (2w/√π)e^{−w²}·h = (1 − i)x·e^{iπx²/2}·h (A&S 7.1.14's even part), and
/// (1 + i)(1 − i) = 2 folds the prefactor.
fn continued_fraction(x: f64) -> (f64, f64) {
    // Small, yet its square (in `inv`) stays normal.
    const TINY: f64 = 1e-150;
    let b1 = Complex::new(1.0, -PI * x * x);
    // Modified Lentz: f = b₀ + a₁/(b₁ + a₂/(b₂ + …)) with b₀ = 0, a₁ = 1,
    // aⱼ = −(2j − 3)(2j − 2).
    let nonzero = |v: Complex<f64>| {
        if v.norm_sqr() == 0.0 {
            Complex::new(TINY, 0.0)
        } else {
            v
        }
    };
    let mut f = Complex::new(TINY, 0.0);
    let (mut c, mut d) = (f, Complex::new(0.0, 0.0));
    for j in 1..400u32 {
        let a = if j == 1 {
            1.0
        } else {
            -f64::from(2 * j - 3) * f64::from(2 * j - 2)
        };
        let b = b1 + f64::from(4 * (j - 1));
        d = nonzero(b + d * a).inv();
        c = nonzero(b + c.inv() * a);
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).norm() < 1e-16 {
            break;
        }
    }
    let v = Complex::new(0.5, 0.5) - Complex::from_polar(x, half_pi_square_phase(x)) * f;
    (v.re, v.im)
}

/// πx²/2 reduced modulo 2π without losing the digits of a large x²: x² is
/// split exactly into hi + lo (a fused multiply-add), and hi mod 4 is exact
/// in floating point, so the angle's error stays near 1e-16 rad whatever x.
fn half_pi_square_phase(x: f64) -> f64 {
    let hi = x * x;
    let lo = x.mul_add(x, -hi);
    FRAC_PI_2 * ((hi % 4.0) + lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (x, C(x), S(x)): A&S Table 7.7's points and some beyond it, to 20
    /// significant digits from a 40-digit evaluation (mpmath 1.3).
    #[allow(clippy::excessive_precision)]
    const TABLE: [(f64, f64, f64); 16] = [
        (0.0, 0.0, 0.0),
        (0.1, 0.099997532627085073601, 0.00052358954761221068668),
        (0.5, 0.49234422587144639288, 0.064732432859999277611),
        (1.0, 0.77989340037682282947, 0.43825914739035476608),
        (1.5, 0.44526117603982153506, 0.69750496008209301308),
        (1.6, 0.36546168344048765296, 0.63888768350938083462),
        (1.7, 0.32382687600390026138, 0.5491959403215685448),
        (2.0, 0.4882534060753407545, 0.3434156783636982422),
        (2.5, 0.45741300964177704525, 0.61918175581959293611),
        (3.0, 0.60572078929768562956, 0.4963129989673750361),
        (4.0, 0.49842603303817761553, 0.42051575424692842445),
        (5.0, 0.5636311887040122311, 0.49919138191711688675),
        (7.5, 0.51601825015233634634, 0.46070123294683061084),
        (10.0, 0.49989869420551572361, 0.4681699785848822404),
        (50.0, 0.49999918943072796796, 0.49363380258593874145),
        (1000.0, 0.49999999989867881636, 0.49968169011381630608),
    ];

    #[test]
    fn matches_the_table_to_1e_15() {
        for (x, c, s) in TABLE {
            let (fc, fs) = fresnel(x);
            assert!((fc - c).abs() < 1e-15, "C({x}) = {fc}, table {c}");
            assert!((fs - s).abs() < 1e-15, "S({x}) = {fs}, table {s}");
            // Odd functions.
            assert_eq!(fresnel(-x), (-fc, -fs));
        }
    }

    #[test]
    fn both_methods_agree_where_they_meet() {
        for k in 0..=40 {
            let x = 1.2 + 0.0125 * f64::from(k);
            let (a, b) = (series(x), continued_fraction(x));
            assert!(
                (a.0 - b.0).abs() < 2e-15 && (a.1 - b.1).abs() < 2e-15,
                "x = {x}"
            );
        }
    }

    #[test]
    fn derivative_is_the_integrand() {
        // Central differences of C and S against cos, sin(πx²/2): the
        // functions are the integrals they claim to be, at every scale.
        for x in [0.3, 1.59, 1.61, 3.7, 12.0, 140.0] {
            let h = 1e-5 / (1.0 + x);
            let (c1, s1) = fresnel(x + h);
            let (c0, s0) = fresnel(x - h);
            let (s, c) = (FRAC_PI_2 * x * x).sin_cos();
            let tol = 1e-9 * (1.0 + x * x);
            assert!(((c1 - c0) / (2.0 * h) - c).abs() < tol, "C' at {x}");
            assert!(((s1 - s0) / (2.0 * h) - s).abs() < tol, "S' at {x}");
        }
    }

    #[test]
    fn limits_and_bad_values() {
        assert_eq!(fresnel(f64::INFINITY), (0.5, 0.5));
        assert_eq!(fresnel(f64::NEG_INFINITY), (-0.5, -0.5));
        assert!(fresnel(f64::NAN).0.is_nan());
        let (c, s) = fresnel(1e12);
        assert!((c - 0.5).abs() < 1e-12 && (s - 0.5).abs() < 1e-12);
        assert_eq!(fresnel(1e200), (0.5, 0.5));
    }
}
