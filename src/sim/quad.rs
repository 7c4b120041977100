//! Small numerical kernels: Gauss–Legendre nodes, series-safe log/exp
//! quotients, and a safeguarded Newton root finder.

/// 8-point Gauss–Legendre nodes on [-1, 1] (positive half; symmetric).
const GL8_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
/// Weights matching [`GL8_X`].
const GL8_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// ∫ f over [a, b] by `panels` composite 8-point Gauss–Legendre panels.
/// `f` returns several integrands at once (N of them).
pub fn gauss_legendre<const N: usize>(
    a: f64,
    b: f64,
    panels: usize,
    mut f: impl FnMut(f64) -> [f64; N],
) -> [f64; N] {
    let mut acc = [0.0; N];
    let panels = panels.max(1);
    let h = (b - a) / panels as f64;
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * h;
        let half = 0.5 * h;
        for k in 0..4 {
            for x in [mid - half * GL8_X[k], mid + half * GL8_X[k]] {
                let vals = f(x);
                for (acc_i, val) in acc.iter_mut().zip(vals) {
                    *acc_i += GL8_W[k] * half * val;
                }
            }
        }
    }
    acc
}

/// ln(1 + x) / x, continuous at x = 0 (value 1).
pub fn log1p_over(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x / 2.0 + x * x / 3.0 - x * x * x / 4.0
    } else {
        x.ln_1p() / x
    }
}

/// (x − ln(1 + x)) / x², continuous at x = 0 (value 1/2).
pub fn log1p_rem(x: f64) -> f64 {
    if x.abs() < 1e-3 {
        0.5 - x / 3.0 + x * x / 4.0 - x * x * x / 5.0 + x * x * x * x / 6.0
    } else {
        (x - x.ln_1p()) / (x * x)
    }
}

/// (eˣ − 1) / x, continuous at x = 0 (value 1).
pub fn expm1_over(x: f64) -> f64 {
    if x.abs() < 1e-5 {
        1.0 + x / 2.0 + x * x / 6.0
    } else {
        x.exp_m1() / x
    }
}

/// Root of a continuous `f` on [lo, hi] where f(lo) and f(hi) differ in sign
/// (or one is zero). Newton steps with `df` where they stay inside the bracket,
/// bisection otherwise. `tol` is relative to the bracket's magnitude.
pub fn solve_bracketed(
    mut f: impl FnMut(f64) -> (f64, f64),
    lo: f64,
    hi: f64,
    tol: f64,
) -> Option<f64> {
    let (f_lo, _) = f(lo);
    let (f_hi, _) = f(hi);
    if f_lo == 0.0 {
        return Some(lo);
    }
    if f_hi == 0.0 {
        return Some(hi);
    }
    if f_lo.is_nan() || f_hi.is_nan() || f_lo.signum() == f_hi.signum() {
        return None;
    }
    Some(solve_from(
        f,
        lo,
        hi,
        f_lo.signum(),
        0.5 * (lo + hi),
        tol,
        f64::INFINITY,
    ))
}

/// Root of `f` in [lo, hi] when the caller knows the sign of f(lo)
/// (`sign_lo`, ±1) and that f(hi) has the other sign; starts from `x0`.
/// Safeguarded Newton: a step that leaves the bracket is replaced by bisection.
/// Converged when the step is below `tol` (relative to the bracket) and
/// |f| ≤ `ftol`, or when the step reaches rounding.
pub fn solve_from(
    mut f: impl FnMut(f64) -> (f64, f64),
    lo: f64,
    hi: f64,
    sign_lo: f64,
    x0: f64,
    tol: f64,
    ftol: f64,
) -> f64 {
    solve_from_halley(
        |x| {
            let (v, d) = f(x);
            (v, d, 0.0)
        },
        lo,
        hi,
        sign_lo,
        x0,
        tol,
        ftol,
    )
}

/// [`solve_from`] with the second derivative too: Halley's step
/// x − 2 f f′ / (2 f′² − f f″), cubically convergent (Newton's when f″ = 0).
pub fn solve_from_halley(
    mut f: impl FnMut(f64) -> (f64, f64, f64),
    mut lo: f64,
    mut hi: f64,
    sign_lo: f64,
    x0: f64,
    tol: f64,
    ftol: f64,
) -> f64 {
    let scale = lo.abs().max(hi.abs()).max(1e-300);
    let mut x = if x0 > lo && x0 < hi {
        x0
    } else {
        0.5 * (lo + hi)
    };
    for _ in 0..200 {
        let (fx, dfx, d2fx) = f(x);
        if fx == 0.0 || fx.is_nan() {
            return x;
        }
        if fx.signum() == sign_lo {
            lo = x;
        } else {
            hi = x;
        }
        let denom = 2.0 * dfx * dfx - fx * d2fx;
        let third_order = d2fx != 0.0
            && denom.is_finite()
            && denom != 0.0
            && denom.signum() == (dfx * dfx).signum();
        let halley = if third_order {
            x - 2.0 * fx * dfx / denom
        } else {
            x - fx / dfx
        };
        // A step below x's last digit: x is the root to rounding. (Without
        // this the step "leaves the bracket" at its own end, and the
        // bisection fallback would move x away from the root it has.)
        if halley == x {
            return x;
        }
        let inside = halley.is_finite() && halley > lo && halley < hi;
        let next = if inside { halley } else { 0.5 * (lo + hi) };
        let step = (next - x).abs();
        // A Halley step leaves an error of order step³ / scale² (cubic
        // convergence, the constant of order 1/scale² for the smooth laws
        // here): once that error, and |f′| times it, are a tenth of the
        // tolerances, the evaluation that would only confirm convergence is
        // skipped.
        let cubic_done = third_order && inside && {
            let rel = step / scale;
            let err = rel * rel * rel;
            err <= 0.1 * tol && err * scale * dfx.abs() <= 0.1 * ftol
        };
        if (step <= tol * scale && fx.abs() <= ftol)
            || cubic_done
            || step <= 2e-16 * scale
            || (hi - lo) <= 2e-16 * scale
        {
            return next;
        }
        x = next;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_below_the_last_digit_keeps_the_root() {
        // The case that left half of a 3.6 µm braking section undriven: the
        // first guess is the root to rounding, f there is 1.5e-13 and the
        // Newton step 1.3e-14, under half an ulp of 154.6. The solver used
        // to bisect from there and return the bracket's midpoint.
        let (lo, hi, root) = (77.5624589589558, 154.60454586204642, 154.60454555779947);
        let f = |x: f64| (-11.9 * (x - root) + 1.5e-13, -11.9);
        let x = solve_from(f, lo, hi, 1.0, root, 1e-9, 1e-9);
        assert!((x - root).abs() < 1e-12, "{x} vs {root}");
    }

    #[test]
    fn gl_integrates_polynomials_exactly() {
        // 8-point GL is exact for degree ≤ 15.
        let [i] = gauss_legendre(0.0, 2.0, 1, |x| [x.powi(15)]);
        assert!((i - 2f64.powi(16) / 16.0).abs() < 1e-9);
        let [a, b] = gauss_legendre(-1.0, 3.0, 3, |x| [1.0, x * x]);
        assert!((a - 4.0).abs() < 1e-14);
        assert!((b - (27.0 + 1.0) / 3.0).abs() < 1e-12);
    }

    #[test]
    fn series_match_direct_forms() {
        for x in [-0.5, -1e-3, -1e-6, 0.0, 1e-7, 1e-4, 0.3, 2.0] {
            let direct = |x: f64| if x == 0.0 { 1.0 } else { x.ln_1p() / x };
            assert!((log1p_over(x) - direct(x)).abs() < 1e-12, "{x}");
            if x.abs() > 1e-2 {
                assert!((log1p_rem(x) - (x - x.ln_1p()) / (x * x)).abs() < 1e-12);
            }
            let e = if x == 0.0 { 1.0 } else { x.exp_m1() / x };
            assert!((expm1_over(x) - e).abs() < 1e-12);
        }
        // Continuity across the series switch.
        assert!((log1p_rem(0.999e-3) - log1p_rem(1.001e-3)).abs() < 1e-6);
    }

    #[test]
    fn halley_converges_where_newton_does() {
        // x³ − 2 on [0, 3]: the same root with and without f″.
        let f = |x: f64| (x * x * x - 2.0, 3.0 * x * x, 6.0 * x);
        let h = solve_from_halley(f, 0.0, 3.0, -1.0, 2.5, 1e-15, 1e-14);
        let n = solve_from(|x| (f(x).0, f(x).1), 0.0, 3.0, -1.0, 2.5, 1e-15, 1e-14);
        assert!((h - 2f64.cbrt()).abs() < 1e-15 && (n - 2f64.cbrt()).abs() < 1e-15);
    }

    /// The early stop after a small Halley step still meets both tolerances:
    /// smooth roots at several scales and tolerances, counted evaluations
    /// show the confirming one is skipped.
    #[test]
    fn halley_early_stop_keeps_the_tolerance() {
        for (scale, tol) in [(1.0, 1e-9), (50.0, 1e-9), (50.0, 1e-6), (3e3, 1e-12)] {
            let root = 0.37 * scale;
            let mut evals = 0;
            let f = |x: f64| {
                evals += 1;
                let y = x / scale;
                // e^y − e^0.37: convex, not a polynomial Halley solves exactly.
                let e = y.exp();
                ((e - 0.37f64.exp()) * scale, e, e / scale)
            };
            let ftol = 1e-9 * scale;
            let x = solve_from_halley(f, 0.0, scale, -1.0, 0.9 * scale, tol, ftol);
            assert!(
                (x - root).abs() <= tol * scale,
                "{scale} {tol}: {x} vs {root}"
            );
            let fx = ((x / scale).exp() - 0.37f64.exp()) * scale;
            assert!(fx.abs() <= ftol, "{scale} {tol}: f = {fx}");
            assert!(evals <= 3, "{scale} {tol}: {evals} evaluations");
        }
    }

    #[test]
    fn bracketed_root() {
        let r = solve_bracketed(|x| (x * x - 2.0, 2.0 * x), 0.0, 2.0, 1e-15).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-14);
        assert!(solve_bracketed(|x| (x * x + 1.0, 2.0 * x), 0.0, 2.0, 1e-15).is_none());
    }
}
