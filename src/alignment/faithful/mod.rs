//! A section table that keeps the road's time and energy (issue 20, item 2).
//!
//! The simulator is exact on constant sections (lines and arcs of constant
//! grade). An alignment's clothoids and vertical curves are not constant,
//! so [`faithful_table`] cuts them into constant pieces — as few as keep
//! the table's simulated t_final and e_c within `sections.fidelity_tol`
//! (relative) of the simulator's answer on the alignment itself, the
//! [`reference`] (error-controlled: uniform cuts halved until their
//! Richardson extrapolation settles to a twentieth of the tolerance).
//!
//! Lines and arcs of constant grade stay one section each, so a
//! lines-and-arcs road (Table A1 as an alignment) comes back unchanged.
//! Where curvature or grade varies, the cuts are placed first by the speed
//! envelope (short where the curvature-limited speed changes fast and the
//! car is near it, long on straights and gentle clothoids), then refined
//! where the local error against the reference is largest, a bounded
//! number of times; see docs/MODEL.md, "The faithful section table".

mod pieces;
mod reference;
mod refine;

pub use pieces::{Interval, intervals, run_table};
pub use reference::{Level, Reference, reference};

use crate::alignment::Alignment;
use crate::config::TrackConfig;
use crate::error::{Error, Result};
use crate::sim::Options;
use crate::track::SectionTable;
use crate::vehicle::Vehicle;
use pieces::{Piece, run_cut, table_of};
use refine::FineTrace;

/// The reference is converged to this fraction of `fidelity_tol`.
pub const REFERENCE_SHARE: f64 = 1.0 / 20.0;

/// The reference's finest cut is within this fraction of `fidelity_tol`
/// of its estimate.
pub const FINEST_SHARE: f64 = 1.0 / 4.0;

/// Bounds on the work of [`faithful_table_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Longest piece of the reference's first cut (m).
    pub start_piece_m: f64,
    /// Halvings of the reference's cut at most.
    pub reference_levels: u32,
    /// Sections the reference may simulate in one cut at most.
    pub max_reference_pieces: usize,
    /// Rounds of shrinking the envelope's step at most.
    pub max_refinements: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            start_piece_m: 8.0,
            reference_levels: 10,
            max_reference_pieces: 2_000_000,
            max_refinements: 30,
        }
    }
}

/// The faithful table and how faithful it is.
#[derive(Debug, Clone)]
pub struct Faithful {
    /// The canonical constant-section table.
    pub table: SectionTable,
    /// The reference t_final on the alignment (s).
    pub reference_t_final_s: f64,
    /// The reference e_c on the alignment (J).
    pub reference_e_c_j: f64,
    /// Error bound of the reference t_final (s).
    pub reference_t_bound_s: f64,
    /// Error bound of the reference e_c (J).
    pub reference_e_c_bound_j: f64,
    /// The table's simulated t_final (s).
    pub table_t_final_s: f64,
    /// The table's simulated e_c (J).
    pub table_e_c_j: f64,
    /// (table − reference) / reference, t_final.
    pub t_final_rel_error: f64,
    /// (table − reference) / reference, e_c.
    pub e_c_rel_error: f64,
    /// Sections in the table.
    pub pieces: usize,
    /// Rounds the envelope's step was shrunk before the table passed.
    pub refinements: usize,
    /// Sections in the reference's finest cut.
    pub reference_pieces: usize,
}

/// The faithful table of `alignment` on the `[track]` defaults (grip and
/// posted speed) with the default [`Limits`].
pub fn faithful_table(
    alignment: &Alignment,
    defaults: &TrackConfig,
    vehicle: &Vehicle,
    options: &Options,
    fidelity_tol: f64,
) -> Result<Faithful> {
    faithful_table_with(
        alignment,
        defaults,
        vehicle,
        options,
        fidelity_tol,
        &Limits::default(),
    )
}

/// The simulator's answer on the alignment itself, (t_final s, e_c J), as
/// [`faithful_table`] converges it for `fidelity_tol`, without building a
/// table: what another table is measured against.
pub fn reference_figures(
    alignment: &Alignment,
    defaults: &TrackConfig,
    vehicle: &Vehicle,
    options: &Options,
    fidelity_tol: f64,
) -> Result<(f64, f64)> {
    let r = checked_reference(
        alignment,
        defaults,
        vehicle,
        options,
        fidelity_tol,
        &Limits::default(),
    )?;
    Ok((r.t_final_s, r.e_c_j))
}

/// The reference for a table within `fidelity_tol`, the tolerance checked.
fn checked_reference(
    alignment: &Alignment,
    defaults: &TrackConfig,
    vehicle: &Vehicle,
    options: &Options,
    fidelity_tol: f64,
    limits: &Limits,
) -> Result<reference::Reference> {
    if !(fidelity_tol > 0.0 && fidelity_tol < 1.0) {
        return Err(Error::config(
            "sections.fidelity_tol",
            format!("expected a relative tolerance in (0, 1), got {fidelity_tol}"),
        ));
    }
    reference(
        alignment,
        defaults,
        vehicle,
        options,
        (fidelity_tol * REFERENCE_SHARE, fidelity_tol * FINEST_SHARE),
        limits,
    )
}

/// [`faithful_table`] with explicit work bounds.
pub fn faithful_table_with(
    alignment: &Alignment,
    defaults: &TrackConfig,
    vehicle: &Vehicle,
    options: &Options,
    fidelity_tol: f64,
    limits: &Limits,
) -> Result<Faithful> {
    let reference = checked_reference(alignment, defaults, vehicle, options, fidelity_tol, limits)?;
    let trace = FineTrace::new(&reference);
    let scale = (
        reference.t_final_s.abs(),
        reference.e_c_j.abs().max(f64::MIN_POSITIVE),
    );
    let attempt = |step: f64| -> Result<Attempt> {
        let cut = refine::envelope_cut(alignment, &reference, &trace, defaults, step);
        let run = run_cut(
            alignment,
            &reference.intervals,
            &cut,
            defaults,
            vehicle,
            options,
        )?;
        let errors = (
            (run.outcome.t_final_s - reference.t_final_s) / scale.0,
            (run.outcome.e_c_j - reference.e_c_j) / scale.1,
        );
        let ok = errors.0.abs() <= fidelity_tol && errors.1.abs() <= fidelity_tol;
        Ok(Attempt {
            cut,
            run,
            errors,
            ok,
        })
    };
    // Refinement: the envelope's step shrinks until the table is within
    // the tolerance, then is bisected (geometrically) back towards the last
    // step that failed, keeping the coarsest table that passes.
    let mut step = START_STEP;
    let mut best = attempt(step)?;
    let mut rounds = 0;
    let mut failed_step = step;
    while !best.ok {
        if rounds == limits.max_refinements || best.cut.len() == reference_pieces(&reference) {
            return Err(unmet(fidelity_tol, best.cut.len(), rounds, best.errors));
        }
        rounds += 1;
        failed_step = step;
        step *= STEP_SHRINK;
        best = attempt(step)?;
    }
    let mut passed_step = step;
    if rounds > 0 {
        for _ in 0..BISECTIONS {
            let trial = (passed_step * failed_step).sqrt();
            let a = attempt(trial)?;
            if a.ok && a.cut.len() <= best.cut.len() {
                passed_step = trial;
                best = a;
            } else {
                failed_step = trial;
            }
        }
    }
    finish(alignment, &reference, &best, rounds)
}

/// One envelope cut, simulated.
struct Attempt {
    cut: Vec<Piece>,
    run: pieces::Run,
    errors: (f64, f64),
    ok: bool,
}

/// The envelope's first relative speed (and grade) step per piece.
const START_STEP: f64 = 0.2;
/// Each refinement round multiplies the step by this.
const STEP_SHRINK: f64 = 0.7;
/// Bisections of the step between the last failing and the first passing one.
const BISECTIONS: usize = 3;

/// Sections of the reference's finest cut: no table on its grid is finer.
fn reference_pieces(reference: &Reference) -> usize {
    reference.levels.last().map_or(0, |l| l.pieces)
}

fn finish(
    alignment: &Alignment,
    reference: &Reference,
    best: &Attempt,
    refinements: usize,
) -> Result<Faithful> {
    Ok(Faithful {
        table: table_of(alignment, &reference.intervals, &best.cut)?,
        reference_t_final_s: reference.t_final_s,
        reference_e_c_j: reference.e_c_j,
        reference_t_bound_s: reference.t_bound_s,
        reference_e_c_bound_j: reference.e_c_bound_j,
        table_t_final_s: best.run.outcome.t_final_s,
        table_e_c_j: best.run.outcome.e_c_j,
        t_final_rel_error: best.errors.0,
        e_c_rel_error: best.errors.1,
        pieces: best.cut.len(),
        refinements,
        reference_pieces: reference_pieces(reference),
    })
}

fn unmet(fidelity_tol: f64, pieces: usize, rounds: usize, errors: (f64, f64)) -> Error {
    Error::Numerical {
        what: "faithful table",
        message: format!(
            "after {rounds} refinements of the speed envelope's step the table ({pieces} sections) is still off the alignment's own simulation by \
             {:+.3e} in t_final and {:+.3e} in e_c (relative), beyond sections.fidelity_tol = {fidelity_tol:e}; raise it",
            errors.0, errors.1
        ),
    }
}

/// The uniform cut: every variable interval in equal pieces of at most
/// `piece_m`, constant intervals whole (for comparisons with the faithful
/// table).
pub fn uniform_table(alignment: &Alignment, piece_m: f64) -> Result<SectionTable> {
    if !(piece_m > 0.0 && piece_m.is_finite()) {
        return Err(Error::Argument {
            what: "uniform_table piece_m",
            message: format!("expected a finite length > 0 m, got {piece_m}"),
        });
    }
    let ivs = intervals(alignment);
    let mut sections = Vec::new();
    let mut id = 0u32;
    for iv in &ivs {
        let n = if iv.variable {
            (iv.length_m() / piece_m).ceil().max(1.0) as u64
        } else {
            1
        };
        for i in 0..n {
            let a = iv.s0_m + iv.length_m() * (i as f64 / n as f64);
            let b = if i + 1 == n {
                iv.s1_m
            } else {
                iv.s0_m + iv.length_m() * ((i + 1) as f64 / n as f64)
            };
            id += 1;
            sections.push(pieces::section(alignment, id, a, b));
        }
    }
    SectionTable::new(sections, "uniform table".as_ref())
}
