//! Tests of the closed-form clothoid against the Fresnel closed form of
//! the unit clothoid, a quadrature, exact arcs and lines, and its symmetries.

use super::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Gauss–Legendre nodes and weights on [−1, 1], 5 points.
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_08),
    (0.906_179_845_938_664, 0.236_926_885_056_189_08),
];

/// The reference: ∫₀ᵘ (cos θ, sin θ) dt by 5-point Gauss–Legendre on pieces
/// turning at most 0.02 rad each (error per piece ~ 0.02¹⁰/10!, far below
/// rounding), summed with compensation.
fn quadrature(pose: (f64, f64, f64), k0: f64, k1: f64, length_m: f64, u: f64) -> (f64, f64) {
    let (x0, y0, h0) = pose;
    let rate = (k1 - k0) / length_m;
    let heading = |t: f64| h0 + k0 * t + 0.5 * rate * t * t;
    let turn = k0.abs().max(k1.abs()) * u.abs();
    let pieces = ((turn / 0.02).ceil() as usize).max(4);
    let h = u / pieces as f64;
    let (mut x, mut y) = (0.0, 0.0);
    for i in 0..pieces {
        let mid = (i as f64 + 0.5) * h;
        for (node, w) in GL5 {
            let (s, c) = heading(mid + 0.5 * h * node).sin_cos();
            x += 0.5 * h * w * c;
            y += 0.5 * h * w * s;
        }
    }
    (x0 + x, y0 + y)
}

fn dist(a: (f64, f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

#[test]
fn unit_clothoid_against_its_fresnel_closed_form() {
    // κ = t (A = 1): x(u) = ∫₀ᵘ cos(t²/2) dt = √π C(u/√π), y likewise with S;
    // values to 20 digits from a 40-digit quadrature (mpmath 1.3).
    // The reference digits as computed, beyond what an f64 holds.
    #[allow(clippy::excessive_precision)]
    let table = [
        (0.5, 0.49921931493660255782, 0.020810093401773634289),
        (1.0, 0.97528768820034454498, 0.16371404737570058525),
        (2.0, 1.3351936962943366222, 0.99762371132542129799),
        (3.0, 0.57648924917175973229, 0.98635161075101877579),
        (5.0, 0.86521623015695021611, 0.68809709023376708011),
    ];
    for (u, x, y) in table {
        let p = advance((0.0, 0.0, 0.0), 0.0, 5.0, 5.0, u);
        assert!(
            (p.0 - x).abs() < 2e-15 && (p.1 - y).abs() < 2e-15,
            "u = {u}: {p:?}"
        );
        assert_eq!(p.2, 0.5 * u * u);
        // Mirrored (curving right) and scaled to A = 60 m: x, y scale by A.
        let a = 60.0;
        let q = advance((0.0, 0.0, 0.0), 0.0, -5.0 / a, 5.0 * a, u * a);
        assert!((q.0 - a * x).abs() < 1e-12 * a && (q.1 + a * y).abs() < 1e-12 * a);
        assert!((q.2 + 0.5 * u * u).abs() < 1e-14);
    }
}

#[test]
fn random_elements_against_quadrature() {
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let mut worst = 0.0_f64;
    for case in 0..400 {
        let length = 10f64.powf(rng.random_range(-1.0..2.7));
        let k0 = rng.random_range(-0.1..0.1);
        // A quarter each: general, through an inflection, nearly an arc,
        // from a line.
        let k1 = match case % 4 {
            0 => rng.random_range(-0.1..0.1),
            1 => -k0 * rng.random_range(0.1..3.0),
            2 => k0 * (1.0 + 10f64.powf(rng.random_range(-9.0..-0.5))),
            _ => 0.0,
        };
        let (k0, k1) = if case % 8 == 3 { (k1, k0) } else { (k0, k1) };
        let pose = (
            rng.random_range(-1e3..1e3),
            rng.random_range(-1e3..1e3),
            rng.random_range(-4.0..4.0),
        );
        for u in [0.3 * length, length] {
            let p = advance(pose, k0, k1, length, u);
            let err = dist(p, quadrature(pose, k0, k1, length, u));
            let scale = 1.0 + k0.abs().max(k1.abs()) * u;
            worst = worst.max(err / (u * scale));
            assert!(
                err < 1e-12 * u * scale + 1e-15 * 1e3,
                "case {case}: k {k0}→{k1}, L {length}, u {u}: {err:e} m"
            );
            let heading = pose.2 + k0 * u + 0.5 * (k1 - k0) / length * u * u;
            assert!((p.2 - heading).abs() < 1e-12 * (1.0 + heading.abs()));
        }
    }
    eprintln!("worst error / (u·(1 + |κ|u)): {worst:e}");
    assert!(worst.is_finite());
}

#[test]
fn exact_lines_and_arcs() {
    let pose = (3.0, -2.0, 0.7);
    let p = advance(pose, 0.0, 0.0, 100.0, 42.0);
    assert!(dist(p, (3.0 + 42.0 * 0.7f64.cos(), -2.0 + 42.0 * 0.7f64.sin())) < 1e-13);
    assert_eq!(p.2, 0.7);
    for r in [-500.0, -12.0, 12.0, 1e7] {
        let k = 1.0 / r;
        let u = 80.0;
        let p = advance(pose, k, k, 100.0, u);
        // Centre r to the left of the start; the end is there at heading + u/r.
        let (cx, cy) = (pose.0 - r * pose.2.sin(), pose.1 + r * pose.2.cos());
        let h = pose.2 + u / r;
        let end = (cx + r * h.sin(), cy - r * h.cos());
        assert!(dist(p, end) < 1e-12 * (1.0 + r.abs()), "r = {r}");
        assert!((p.2 - h).abs() < 1e-15);
    }
}

#[test]
fn continuous_as_the_curvatures_meet() {
    let pose = (0.0, 0.0, 0.0);
    let (k0, l) = (0.01, 150.0);
    let arc = advance(pose, k0, k0, l, l);
    for e in 4..=15 {
        let dk = 10f64.powi(-e);
        let p = advance(pose, k0, k0 + dk, l, l);
        // The end moves by about Δκ·L²/3 sideways.
        let moved = (p.0 - arc.0).hypot(p.1 - arc.1);
        assert!(moved < dk * l * l + 1e-13, "Δκ = {dk:e}: moved {moved:e}");
        assert!(
            moved > 0.1 * dk * l * l - 1e-13,
            "Δκ = {dk:e}: moved {moved:e}"
        );
    }
}

#[test]
fn the_two_clothoid_forms_agree_where_they_meet() {
    // The spiral's origin ORIGIN_LIMIT lengths away: both forms are valid.
    for (k0, l) in [(0.02, 100.0), (-0.05, 30.0), (0.001, 400.0)] {
        let c = k0 / (ORIGIN_LIMIT * l);
        let a = fresnel_piece(k0, c, l);
        let b = near_arc(k0, c, l);
        assert!(
            (a.0 - b.0).hypot(a.1 - b.1) < 1e-13 * l,
            "κ₀ = {k0}: {a:?} {b:?}"
        );
    }
}

#[test]
fn reversing_an_element_comes_back() {
    // Driven backwards (heading + π, curvatures negated and swapped) an
    // element leads from its end to its start.
    let cases = [
        (0.0, 0.02, 120.0),
        (-0.03, 0.04, 80.0),
        (0.05, 0.0501, 60.0),
        (0.01, 0.01, 50.0),
    ];
    for (k0, k1, l) in cases {
        let start = (10.0, 20.0, 0.3);
        let end = advance(start, k0, k1, l, l);
        let back = advance((end.0, end.1, end.2 + PI), -k1, -k0, l, l);
        assert!(dist(back, (start.0, start.1)) < 1e-12 * l, "{k0}→{k1}");
        assert!((back.2 - PI - start.2).abs() < 1e-13);
    }
    // An S-curve symmetric about its inflection: the end mirrors the start.
    let p = advance((0.0, 0.0, 0.0), -0.02, 0.02, 100.0, 100.0);
    assert!(p.2.abs() < 1e-15);
    let half = advance((0.0, 0.0, 0.0), -0.02, 0.02, 100.0, 50.0);
    assert!((p.1 - 2.0 * half.1).abs() < 1e-12);
}

#[test]
fn bad_and_degenerate_inputs_do_not_panic() {
    let pose = (1.0, 2.0, 0.5);
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for args in [
            (v, 0.0, 1.0, 1.0),
            (0.0, v, 1.0, 1.0),
            (0.0, 0.0, v, 1.0),
            (0.0, 0.0, 1.0, v),
        ] {
            let p = advance(pose, args.0, args.1, args.2, args.3);
            assert!(p.0.is_nan() && p.1.is_nan() && p.2.is_nan(), "{args:?}");
        }
    }
    // Zero length: an arc of κ₀; u = 0: the pose itself.
    let arc = advance(pose, 0.01, 0.01, 10.0, 10.0);
    assert_eq!(advance(pose, 0.01, 0.5, 0.0, 10.0), arc);
    assert_eq!(advance(pose, 0.01, 0.5, 10.0, 0.0), pose);
    // A length whose Δκ/L overflows: no turn to speak of.
    let p = advance(pose, 0.0, 1e10, 1e-300, 1e-300);
    assert!(p.0.is_finite() && (p.0 - 1.0).abs() < 1e-15);
    // Wound-up inputs stay finite.
    let p = advance(pose, 1e3, 1e3 + 1e-9, 1e6, 1e6);
    assert!(p.0.is_finite() && p.1.is_finite());
    let p = advance(pose, -1e2, 1e2, 1e5, 1e5);
    assert!(p.0.is_finite() && p.1.is_finite());
}
