//! The simulator's answer on the alignment itself, error-controlled.
//!
//! Every variable interval is cut into equal constant pieces (curvature the
//! piece's mean, grade the chord's) of at most [`Limits::start_piece_m`],
//! then into halves of those, quarters, … Constant intervals stay one piece,
//! which is exact. On the test roads the error of a cut falls linearly with
//! the piece length h (the car brakes for a whole piece's curve at the
//! piece's start, so the braking points move by O(h)), so two successive
//! cuts A(h), A(h/2) give the Richardson estimate 2 A(h/2) − A(h); the
//! estimate is accepted once it changes by less than the reference
//! tolerance between two levels (that change is its error bound) and the
//! finest cut itself is within a quarter of the table's tolerance of it
//! (the table's pieces are unions of the finest cut's, and its refinement
//! compares piece by piece with the finest run).

use super::Limits;
use super::pieces::{Interval, Piece, Run, dyadic_cut, intervals, run_cut};
use crate::alignment::Alignment;
use crate::config::TrackConfig;
use crate::error::{Error, Result};
use crate::sim::Options;
use crate::vehicle::Vehicle;

/// t_final and e_c of one cut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    /// Sections in the cut.
    pub pieces: usize,
    /// Longest piece of a variable interval (m).
    pub piece_m: f64,
    /// t_final (s).
    pub t_final_s: f64,
    /// e_c (J).
    pub e_c_j: f64,
}

/// The reference: extrapolated t_final and e_c with their error bounds.
#[derive(Debug, Clone)]
pub struct Reference {
    /// Estimated t_final on the alignment (s).
    pub t_final_s: f64,
    /// Estimated e_c on the alignment (J).
    pub e_c_j: f64,
    /// Bound on the error of `t_final_s` (s): the last change of the estimate.
    pub t_bound_s: f64,
    /// Bound on the error of `e_c_j` (J).
    pub e_c_bound_j: f64,
    /// Every cut simulated, coarsest first.
    pub levels: Vec<Level>,
    /// The road's intervals.
    pub intervals: Vec<Interval>,
    /// Depth of each interval in the finest cut.
    pub finest_depth: Vec<u32>,
    /// The finest cut, simulated (its per-section times and energies are
    /// the local reference of the table's refinement).
    pub finest: Run,
}

/// The reference of `alignment`: the extrapolation converged to the
/// relative tolerance `tol`, and cuts halved until the finest one is
/// itself within `finest_tol` (relative) of it.
pub fn reference(
    alignment: &Alignment,
    defaults: &TrackConfig,
    vehicle: &Vehicle,
    options: &Options,
    (tol, finest_tol): (f64, f64),
    limits: &Limits,
) -> Result<Reference> {
    let intervals = intervals(alignment);
    let base = base_depths(&intervals, limits.start_piece_m);
    let depth_at = |level: u32| -> Vec<u32> {
        intervals
            .iter()
            .zip(&base)
            .map(|(iv, &b)| if iv.variable { b + level } else { 0 })
            .collect()
    };
    let simulate_level = |level: u32| -> Result<(Level, Run, Vec<u32>)> {
        let depth = depth_at(level);
        let pieces: Vec<Piece> = dyadic_cut(&intervals, |k| depth[k]);
        let run = run_cut(alignment, &intervals, &pieces, defaults, vehicle, options)?;
        let piece_m = longest_variable_piece_m(&intervals, &depth);
        let level = Level {
            pieces: pieces.len(),
            piece_m,
            t_final_s: run.outcome.t_final_s,
            e_c_j: run.outcome.e_c_j,
        };
        Ok((level, run, depth))
    };

    let (first, run, depth) = simulate_level(0)?;
    if !intervals.iter().any(|iv| iv.variable) {
        // Lines and arcs of constant grade: one cut is exact.
        return Ok(Reference {
            t_final_s: first.t_final_s,
            e_c_j: first.e_c_j,
            t_bound_s: 0.0,
            e_c_bound_j: 0.0,
            levels: vec![first],
            intervals,
            finest_depth: depth,
            finest: run,
        });
    }
    let mut levels = vec![first];
    let mut estimates: Vec<(f64, f64)> = Vec::new();
    for level in 1..=limits.reference_levels {
        let (next, run, depth) = simulate_level(level)?;
        if next.pieces > limits.max_reference_pieces {
            break;
        }
        let prev = levels[levels.len() - 1];
        levels.push(next);
        // First-order Richardson: A(h/2) + (A(h/2) − A(h)) / (2¹ − 1).
        let estimate = (
            2.0 * next.t_final_s - prev.t_final_s,
            2.0 * next.e_c_j - prev.e_c_j,
        );
        if let Some(&(t_prev, e_prev)) = estimates.last() {
            let (dt, de) = ((estimate.0 - t_prev).abs(), (estimate.1 - e_prev).abs());
            let settled = dt <= tol * estimate.0.abs() && de <= tol * estimate.1.abs();
            // The finest cut is the refinement's local reference: it must
            // itself be close to the estimate, or no table on its grid is.
            let near = (next.t_final_s - estimate.0).abs() <= finest_tol * estimate.0.abs()
                && (next.e_c_j - estimate.1).abs() <= finest_tol * estimate.1.abs();
            if settled && near {
                return Ok(Reference {
                    t_final_s: estimate.0,
                    e_c_j: estimate.1,
                    t_bound_s: dt,
                    e_c_bound_j: de,
                    levels,
                    intervals,
                    finest_depth: depth,
                    finest: run,
                });
            }
        }
        estimates.push(estimate);
    }
    let last = levels[levels.len() - 1];
    Err(Error::Numerical {
        what: "faithful reference",
        message: format!(
            "the extrapolated t_final and e_c did not settle to {tol:.1e} (relative), with the finest cut within {finest_tol:.1e} of them, \
             by pieces of {:.3} m ({} sections); raise sections.fidelity_tol (the reference is converged to a twentieth of it) \
             or check the alignment for curvature spikes",
            last.piece_m, last.pieces
        ),
    })
}

/// Depth at which every piece of each interval is at most `start_piece_m`.
fn base_depths(intervals: &[Interval], start_piece_m: f64) -> Vec<u32> {
    intervals
        .iter()
        .map(|iv| {
            let mut d = 0;
            while iv.length_m() / (1u64 << d) as f64 > start_piece_m && d < 20 {
                d += 1;
            }
            d
        })
        .collect()
}

/// Longest piece of a variable interval in a cut (m); 0 when none varies.
fn longest_variable_piece_m(intervals: &[Interval], depth: &[u32]) -> f64 {
    intervals
        .iter()
        .zip(depth)
        .filter(|(iv, _)| iv.variable)
        .map(|(iv, &d)| iv.length_m() / (1u64 << d) as f64)
        .fold(0.0, f64::max)
}
