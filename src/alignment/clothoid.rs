//! Position and heading along an element whose curvature is linear in
//! length (line, arc or clothoid), in closed form.
//!
//! With κ(t) = κ₀ + ct, c = (κ₁ − κ₀)/L, the heading is
//! θ(t) = θ₀ + κ₀t + ct²/2 and the position is ∫₀ᵘ e^{iθ(t)} dt. Three
//! regimes, each exact to rounding:
//! * c = 0 (line, arc): the chord, u·sinc(κ₀u) along and u·(κ₀u/2)·sinc²(κ₀u/2)
//!   across (no division by κ₀, so a line is the κ₀ → 0 limit);
//! * the point where κ = 0 (the spiral's origin) within a few element
//!   lengths: a piece of the standard spiral, the difference of two
//!   Fresnel integrals ([`super::fresnel`]);
//! * the origin far away (|κ|/|c| large, nearly an arc): there the Fresnel
//!   arguments and phases grow without bound and their difference loses
//!   digits, so a series in the small quadratic phase is summed instead
//!   (see [`near_arc_piece`]).

use super::fresnel::fresnel;
use std::f64::consts::PI;

/// The Fresnel form is used while the spiral's origin lies within this
/// many lengths of the element's ends: its relative error is about
/// 1e-16 times this.
const ORIGIN_LIMIT: f64 = 8.0;

/// A near-arc element is summed in pieces that turn by at most this (rad),
/// so the series of each converges in about ten terms.
const PIECE_TURN_RAD: f64 = 2.0;

/// More pieces than this means a wound-up input (millions of radians):
/// still no panic, only lost digits.
const MAX_PIECES: f64 = 1e6;

/// The pose `u` metres along an element of length `length_m` from `pose`
/// (x, y, heading), curvature going linearly from `k0` to `k1`. Works for
/// any sign of the curvatures, through an inflection, and for `u` outside
/// [0, L] (the same curve continued). A zero or negative length is an arc
/// of curvature `k0`; a non-finite input gives a NaN pose.
pub fn advance(pose: (f64, f64, f64), k0: f64, k1: f64, length_m: f64, u: f64) -> (f64, f64, f64) {
    let (x0, y0, h0) = pose;
    if ![x0, y0, h0, k0, k1, length_m, u]
        .iter()
        .all(|v| v.is_finite())
    {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    if u == 0.0 {
        return pose;
    }
    let mut rate = if length_m > 0.0 {
        (k1 - k0) / length_m
    } else {
        0.0
    };
    if !rate.is_finite() {
        // A length so short that (κ₁ − κ₀)/L overflows: it cannot turn.
        rate = 0.0;
    }
    let (dx, dy) = local_offset(k0, rate, u);
    let (s, c) = h0.sin_cos();
    (
        x0 + dx * c - dy * s,
        y0 + dx * s + dy * c,
        h0 + k0 * u + 0.5 * rate * u * u,
    )
}

/// ∫₀ᵘ e^{i(κ₀t + ct²/2)} dt as (along, across) the start heading.
fn local_offset(k0: f64, c: f64, u: f64) -> (f64, f64) {
    if c == 0.0 {
        return arc_chord(k0, u);
    }
    let k_end = k0 + c * u;
    let origin_distance = k0.abs().max(k_end.abs()) / c.abs();
    if origin_distance <= ORIGIN_LIMIT * u.abs() {
        fresnel_piece(k0, c, u)
    } else {
        near_arc(k0, c, u)
    }
}

/// The chord of an arc (or line) of curvature `k` over `u`:
/// (sin t/k, (1 − cos t)/k) with t = ku, written through sinc so a line is
/// exact and a tiny curvature loses nothing.
fn arc_chord(k: f64, u: f64) -> (f64, f64) {
    let t = k * u;
    let half = sinc(0.5 * t);
    (u * sinc(t), u * 0.5 * t * half * half)
}

/// sin(t)/t, 1 at 0.
fn sinc(t: f64) -> f64 {
    if t.abs() < 1e-4 {
        // Taylor to t⁴: the next term is below 1e-19 here.
        let t2 = t * t;
        1.0 - t2 / 6.0 * (1.0 - t2 / 20.0)
    } else {
        t.sin() / t
    }
}

/// The standard spiral's difference. Completing the square,
/// κ₀t + ct²/2 = −κ₀²/(2c) + (c/2)(t + κ₀/c)², and τ = a(t + κ₀/c) with
/// a = √(|c|/π) turns (c/2)(t + κ₀/c)² into ±πτ²/2, so the integral is
/// e^{−iκ₀²/(2c)}/a · [C(τ₁) − C(τ₀) ± i(S(τ₁) − S(τ₀))], ± the sign of c.
fn fresnel_piece(k0: f64, c: f64, u: f64) -> (f64, f64) {
    let a = (c.abs() / PI).sqrt();
    let origin = k0 / c; // t + origin = 0 where κ = 0
    let (c0, s0) = fresnel(a * origin);
    let (c1, s1) = fresnel(a * (u + origin));
    let (dc, ds) = ((c1 - c0) / a, c.signum() * (s1 - s0) / a);
    let (sin_p, cos_p) = (-k0 * k0 / (2.0 * c)).sin_cos();
    (dc * cos_p - ds * sin_p, dc * sin_p + ds * cos_p)
}

/// A near-arc element, summed piece by piece ([`near_arc_piece`]), each
/// piece's offset turned by the heading reached at its start.
fn near_arc(k0: f64, c: f64, u: f64) -> (f64, f64) {
    let k_end = k0 + c * u;
    let turn = k0.abs().max(k_end.abs()) * u.abs();
    let pieces = (turn / PIECE_TURN_RAD).ceil().clamp(1.0, MAX_PIECES) as u32;
    let h = u / f64::from(pieces);
    let (mut x, mut y) = (0.0, 0.0);
    for j in 0..pieces {
        let t = f64::from(j) * h;
        let heading = k0 * t + 0.5 * c * t * t;
        let (px, py) = near_arc_piece(k0 + c * t, c, h);
        let (s, co) = heading.sin_cos();
        x += px * co - py * s;
        y += px * s + py * co;
    }
    (x, y)
}

/// One piece of length h from curvature k: about its midpoint (m = h/2,
/// curvature kₘ = k + cm there) the phase is φₘ + kₘσ + cσ²/2 for σ in
/// [−m, m], and expanding e^{icσ²/2} gives
/// ∫ = e^{iφₘ}·2m·Σₙ (iq)ⁿ/n! · jₙ(w), q = cm²/2, w = kₘm,
/// jₙ(w) = ∫₀¹ v²ⁿ cos(wv) dv (the odd part of e^{ikσ} integrates to zero).
/// Pieces keep |w| ≤ 1 and |q| ≤ 1/32, so both series converge fast.
fn near_arc_piece(k: f64, c: f64, h: f64) -> (f64, f64) {
    let m = 0.5 * h;
    let w = (k + c * m) * m;
    let q = 0.5 * c * m * m;
    let (mut re, mut im) = (0.0, 0.0);
    let mut coef = 1.0; // qⁿ/n!
    for n in 0..40u32 {
        let term = coef * cos_moment(n, w);
        // iⁿ cycles 1, i, −1, −i.
        match n % 4 {
            0 => re += term,
            1 => im += term,
            2 => re -= term,
            _ => im -= term,
        }
        coef *= q / f64::from(n + 1);
        if coef.abs() < 1e-18 {
            break;
        }
    }
    let phase_mid = m * (k + 0.5 * c * m);
    let (s, co) = phase_mid.sin_cos();
    let (re, im) = (2.0 * m * re, 2.0 * m * im);
    (re * co - im * s, re * s + im * co)
}

/// jₙ(w) = ∫₀¹ v²ⁿ cos(wv) dv = Σₖ (−1)ᵏ w²ᵏ / ((2k)!(2n + 2k + 1)), for |w| ≲ 1.
fn cos_moment(n: u32, w: f64) -> f64 {
    let w2 = w * w;
    let mut sum = 0.0;
    let mut term = 1.0; // (−1)ᵏ w²ᵏ/(2k)!
    for k in 0..30u32 {
        sum += term / f64::from(2 * n + 2 * k + 1);
        term *= -w2 / f64::from((2 * k + 1) * (2 * k + 2));
        if term.abs() < 1e-18 {
            break;
        }
    }
    sum
}

#[cfg(test)]
#[path = "clothoid_tests.rs"]
mod tests;
