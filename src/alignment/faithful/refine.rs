//! Placing the faithful table's cuts by the speed envelope.

use super::pieces::{Piece, Run, curvature_breaks, dyadic_cut};
use super::reference::Reference;
use crate::alignment::Alignment;
use crate::config::TrackConfig;
use crate::vehicle::G;

/// The car counts as near a piece's curve limit above this fraction of it.
const NEAR_LIMIT: f64 = 0.95;

/// The reference's finest run, located along the road.
pub struct FineTrace<'a> {
    /// Chainage of the start of each fine section (m).
    starts_m: Vec<f64>,
    run: &'a Run,
}

impl<'a> FineTrace<'a> {
    /// The trace of the reference's finest cut.
    pub fn new(reference: &'a Reference) -> Self {
        let pieces = dyadic_cut(&reference.intervals, |k| reference.finest_depth[k]);
        let starts_m = pieces
            .iter()
            .map(|p| p.span_m(&reference.intervals).0)
            .collect();
        FineTrace {
            starts_m,
            run: &reference.finest,
        }
    }

    /// Fine sections inside [a, b): their index range (the cuts are dyadic,
    /// so a piece's ends are fine sections' starts exactly).
    fn range(&self, a: f64, b: f64) -> std::ops::Range<usize> {
        let lo = self.starts_m.partition_point(|&s| s < a);
        let hi = self.starts_m.partition_point(|&s| s < b);
        lo..hi.max(lo)
    }

    /// Highest speed entering a fine section in [a, b] (m/s), the next
    /// section's entry included so the piece's end counts.
    fn v_max_ms(&self, a: f64, b: f64) -> f64 {
        let r = self.range(a, b);
        let v = &self.run.per_section.v_in_ms;
        let end = (r.end + 1).min(v.len());
        v[r.start..end].iter().copied().fold(0.0, f64::max)
    }
}

/// The speed envelope's cut: each variable interval bisected until, over
/// each piece, the curvature-limited speed √(μ_y g / |κ|) (capped at the
/// reference's peak speed and the posted speed) changes by at most
/// `step` (relative) and the grade by at most `step`, unless the
/// reference car stays below [`NEAR_LIMIT`] of the piece's lowest limit
/// (it is then held back by power or braking, not by this curve).
pub fn envelope_cut(
    alignment: &Alignment,
    reference: &Reference,
    trace: &FineTrace,
    defaults: &TrackConfig,
    step: f64,
) -> Vec<Piece> {
    let v_cap = reference
        .finest
        .outcome
        .v_peak_ms
        .min(defaults.v_posted_kmh / 3.6);
    let limit = |k: f64| -> f64 {
        if k == 0.0 {
            v_cap
        } else {
            (defaults.mu_y * G / k).sqrt().min(v_cap)
        }
    };
    let accept = |p: &Piece| -> bool {
        let (a, b) = p.span_m(&reference.intervals);
        let mid = 0.5 * (a + b);
        let ks = curvature_breaks(alignment, a, b);
        let k_max = ks.iter().fold(0.0f64, |m, k| m.max(k.abs()));
        let crosses = ks.iter().any(|k| *k > 0.0) && ks.iter().any(|k| *k < 0.0);
        let k_min = if crosses {
            0.0
        } else {
            ks.iter().fold(f64::INFINITY, |m, k| m.min(k.abs()))
        };
        let (v_lo, v_hi) = (limit(k_max), limit(k_min));
        let speed_ok = v_hi - v_lo <= step * v_lo || trace.v_max_ms(a, b) < NEAR_LIMIT * v_lo;
        let v = &alignment.profile()[alignment.profile_index(mid)];
        let grade_ok = (v.grade_at(b - v.s_ini_m) - v.grade_at(a - v.s_ini_m)).abs() <= step;
        speed_ok && grade_ok
    };
    let mut out = Vec::new();
    for (k, iv) in reference.intervals.iter().enumerate() {
        let root = Piece {
            interval: k,
            depth: 0,
            index: 0,
        };
        if !iv.variable {
            out.push(root);
            continue;
        }
        bisect(root, reference.finest_depth[k], &accept, &mut out);
    }
    out
}

/// Pushes `p`, or its halves recursively, until `accept` or `max_depth`.
fn bisect(p: Piece, max_depth: u32, accept: &impl Fn(&Piece) -> bool, out: &mut Vec<Piece>) {
    if p.depth >= max_depth || accept(&p) {
        out.push(p);
    } else {
        for h in p.halves() {
            bisect(h, max_depth, accept, out);
        }
    }
}
