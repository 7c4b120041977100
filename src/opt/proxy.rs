//! Multi-fidelity optimization of a long section table
//! (`optimization.proxy`, `optimization.proxy_sections`).
//!
//! A faithful table of a mountain road holds thousands of short sections
//! (issue 20: 12,603 on 5.5 km), and every simulation's cost grows with
//! them. NSGA-II needs some ten thousand simulations; on such a table that
//! is a minute and a half. Here NSGA-II runs on a coarse copy of the table
//! ([`crate::track::coarsen`], a few hundred sections), whose t_final and
//! e_c are biased (a merged bend holds one speed through it) but vary with
//! the design much as the table's do, and the bias is corrected by
//! simulations of the table itself — output space mapping with a
//! multiplicative, zeroth-order correction:
//!
//! 1. c_t = t(x₀) / t̃(x₀), c_e = e(x₀) / ẽ(x₀) at the centre x₀ of the box
//!    (t, e on the table, t̃, ẽ on the copy);
//! 2. NSGA-II and the hybrid finish on the copy with its t̃ and ẽ multiplied
//!    by (c_t, c_e): the answer x₁;
//! 3. at x_k, the factors are re-set so that the corrected copy gives the
//!    table's t and e exactly there, and the finish (KKT polish, from x_k)
//!    moves to x_{k+1}; until the corrected copy at x_k predicts the
//!    table's t and e within [`MAPPING_TOLERANCE`].
//!
//! At that fixed point the answer satisfies the table's constraints, not
//! the copy's: where the optimum has as many active constraints as design
//! variables (the paper's case: t = t_ref and e_c = e_b in m_b and i_t) the
//! constraints alone fix it, and it is the table's optimum exactly. Where
//! fewer are active, the copy's gradients stand in for the table's and the
//! answer is first-order close (the summary's note says which). The answer
//! is always simulated on the table: design.toml, the trace, the
//! sensitivities and the multipliers are the table's.

use std::fmt::Write as _;

use rayon::prelude::*;
use serde::Serialize;

use super::chassis::{ChassisProblem, Correction, aux};
use super::finish::{figures_meet, finish};
use super::hybrid::DesignFigures;
use super::nsga2::{GenerationStats, Individual};
use super::problem::Problem;
use super::sensitivity::Road;
use super::solve::{Solved, conclude, meets_target, settings_from_config, solve, solve_with};
use crate::config::{Config, Refine};
use crate::error::Result;
use crate::track::coarsen::coarsen;

/// Relative mismatch of the corrected copy's t_final and e_c against the
/// table's at the answer below which the mapping has converged: a tenth of
/// the finish's feasibility tolerance on t_ref (1e-6).
pub const MAPPING_TOLERANCE: f64 = 1e-7;

/// Most corrections after the first NSGA-II run (each one table simulation
/// and one finish on the copy); the mappings on issue 20's road take 3–5.
const MAX_MAPPING_STEPS: usize = 12;

/// Most continuations of NSGA-II on a re-corrected copy, when the answer
/// is NSGA-II's pick rather than a refined design (the paper formulation
/// whose refinement uses more energy than the pick).
const MAX_CONTINUATIONS: usize = 4;

/// Generations of each continuation at most: the population is already
/// on the front, which a changed correction moves by a fraction of a
/// per cent.
const CONTINUATION_GENERATIONS: usize = 40;

/// The stall rule of a continuation (generations without progress).
const CONTINUATION_STALL: usize = 10;

/// How the multi-fidelity optimization went (`proxy` in `--json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProxySummary {
    /// Sections of the table.
    pub table_sections: usize,
    /// Sections of the coarse copy NSGA-II ran on.
    pub proxy_sections: usize,
    /// Corrections applied after the first NSGA-II run.
    pub mapping_steps: usize,
    /// Whether the corrected copy predicts the table at the answer within
    /// [`MAPPING_TOLERANCE`].
    pub converged: bool,
    /// Largest relative mismatch at the answer, t_final or e_c.
    pub mismatch: f64,
    /// The final factors on the copy's t_final and e_c.
    pub t_final_factor: f64,
    /// See `t_final_factor`.
    pub e_c_factor: f64,
    /// Simulations of the coarse copy (NSGA-II and every finish).
    pub proxy_evaluations: usize,
    /// Simulations of the table.
    pub table_evaluations: usize,
    /// What happened, in a sentence.
    pub note: String,
}

/// The factors that make `coarse` give `fine`'s t_final and e_c at `x`;
/// `None` when either cannot drive it.
fn factors_at(fine: &ChassisProblem, coarse: &ChassisProblem, x: &[f64]) -> Option<Correction> {
    let f = fine.simulate(x).ok()?;
    let c = coarse.simulate(x).ok()?;
    let ok = |v: f64| v.is_finite() && v > 0.0;
    (ok(f.t_final_s) && ok(c.t_final_s) && ok(f.e_c_j) && ok(c.e_c_j)).then(|| Correction {
        t_final: f.t_final_s / c.t_final_s,
        e_c: f.e_c_j / c.e_c_j,
    })
}

fn mismatch(a: Correction, b: Correction) -> f64 {
    (a.t_final / b.t_final - 1.0)
        .abs()
        .max((a.e_c / b.e_c - 1.0).abs())
}

/// The centre of the design box.
fn centre(problem: &ChassisProblem) -> Vec<f64> {
    problem
        .bounds()
        .iter()
        .map(|&(lo, hi)| 0.5 * (lo + hi))
        .collect()
}

/// NSGA-II and the finish through a coarse copy of `fine`'s track of
/// `proxy_sections` sections, corrected to `fine` (see the module doc).
/// When no design of the copy meets the target, the fastest design and
/// what would reach t_ref are searched on the table from the copy's
/// population. `Ok(Err(why))` when the mapping cannot go on (a design
/// cannot be driven on the table or the copy, or a design of the copy's
/// population meets t_ref on the table after all): the caller then
/// optimizes on the table itself.
pub(super) fn solve_through_proxy(
    config: &Config,
    fine: &ChassisProblem,
    road: &Road,
    proxy_sections: usize,
    progress: impl FnMut(&GenerationStats, Option<f64>),
) -> Result<std::result::Result<(Solved, ProxySummary), String>> {
    let coarse_track = coarsen(fine.track(), proxy_sections);
    let raw = ChassisProblem::new(config, coarse_track)?;
    let x0 = centre(fine);
    let Some(mut correction) = factors_at(fine, &raw, &x0) else {
        return Ok(Err("the centre of the design box cannot be driven".into()));
    };
    let mut table_evaluations = 1;
    let proxy = raw.clone().with_correction(correction);
    let mut solved = solve(config, &proxy, road, progress);
    let mut proxy_evaluations = solved.result.evaluations + solved.finish.evaluations + 1;
    if solved.reached.is_some() {
        // No design of the copy meets t_ref: the table's own answer is its
        // fastest design and what would reach t_ref, which the finish finds
        // on the table from the copy's population (re-simulated there),
        // without NSGA-II on the table.
        let mut result = solved.result;
        let table_evaluations = 1 + resimulate(fine, &mut result.population, |_| true);
        let on_table = conclude(config, fine, road, result);
        if on_table.reached.is_none() {
            return Ok(Err(
                "no design of the copy meets t_ref, but one of its population does on the table"
                    .into(),
            ));
        }
        let summary = ProxySummary {
            table_sections: fine.track().sections.len(),
            proxy_sections: raw.track().sections.len(),
            mapping_steps: 0,
            converged: true,
            mismatch: 0.0,
            t_final_factor: correction.t_final,
            e_c_factor: correction.e_c,
            proxy_evaluations,
            table_evaluations: table_evaluations + on_table.finish.evaluations,
            note: format!(
                "no design of the coarse copy of {} sections meets t_ref: the fastest design and what would reach t_ref were found on the table (its {} sections) from the copy's population",
                raw.track().sections.len(),
                fine.track().sections.len()
            ),
        };
        return Ok(Ok((on_table, summary)));
    }
    let t_ref = config.driving.reference_time_s;
    let formulation = fine.formulation();
    let mut x = solved.finish.x.clone();
    let mut steps = 0;
    let mut continued = 0;
    // The finish could not bring the last answer onto the target under the
    // new correction: the copy then agrees with the table at an answer that
    // misses, which is no convergence.
    let mut stuck = false;
    let last = loop {
        let Some(at_x) = factors_at(fine, &raw, &x) else {
            return Ok(Err(format!(
                "the design {x:?} cannot be driven on the table or its copy"
            )));
        };
        table_evaluations += 1;
        proxy_evaluations += 1;
        let gap = mismatch(at_x, correction);
        correction = at_x;
        if (gap <= MAPPING_TOLERANCE && !stuck) || steps == MAX_MAPPING_STEPS {
            break gap;
        }
        stuck = false;
        steps += 1;
        let proxy = raw.clone().with_correction(correction);
        if solved.finish.refined.is_none() && continued < MAX_CONTINUATIONS {
            // The answer is NSGA-II's own pick (the finish kept it), which
            // the new correction has moved off the target: NSGA-II goes on
            // from its population on the corrected copy.
            continued += 1;
            let next = continue_nsga2(config, &proxy, road, &solved, continued as u64);
            if next.reached.is_some() {
                return Ok(Err("no design of the corrected copy meets t_ref".into()));
            }
            proxy_evaluations += next.result.evaluations + next.finish.evaluations;
            solved = append(solved, next);
        } else {
            let pick = Individual {
                eval: proxy.evaluate(&x),
                x: x.clone(),
                rank: 0,
                crowding: 0.0,
            };
            let f = finish(config, &proxy, &pick, &[], t_ref, formulation);
            proxy_evaluations += f.evaluations + 1;
            solved.finish.evaluations += f.evaluations;
            solved.finish.x = f.x;
            if f.refined.is_some() {
                solved.finish.refined = f.refined;
                solved.finish.note = f.note;
            } else if !meets_target(&pick, t_ref, formulation) {
                // Stuck off the target: NSGA-II goes on from its
                // population on the corrected copy (next step).
                solved.finish.refined = None;
                solved.finish.note = "the refined design left t_ref under the copy's new correction and the finish could not bring it back: not refined".into();
                stuck = continued < MAX_CONTINUATIONS;
            }
        }
        x = solved.finish.x.clone();
    };
    let converged = last <= MAPPING_TOLERANCE;
    // The answer's figures are the table's: one evaluation gives both them
    // and what the stage judges a design by.
    let at_answer = Individual {
        eval: fine.evaluate(&x),
        x: x.clone(),
        rank: 0,
        crowding: 0.0,
    };
    table_evaluations += 1;
    let a = &at_answer.eval.aux;
    if a[aux::FAILED] != 0.0 {
        return Ok(Err(format!(
            "the design {x:?} cannot be driven on the table"
        )));
    }
    let on_table = DesignFigures {
        t_final_s: a[aux::T_FINAL_S],
        e_c_kwh: a[aux::E_C_KWH],
        e_c_bound_kwh: a[aux::E_C_KWH],
        e_b_kwh: a[aux::E_B_KWH],
        usable_kwh: a[aux::USABLE_KWH],
    };
    if let Some(r) = solved.finish.refined.as_mut() {
        r.x = x.clone();
        r.figures = on_table;
    }
    // As the stage judges a design on the table itself: a refined design
    // by the finish's rule, NSGA-II's pick by the population's.
    let meets = match solved.finish.refined {
        Some(_) => figures_meet(&on_table, t_ref, formulation),
        None => meets_target(&at_answer, t_ref, formulation),
    };
    solved.finish.x = x;
    solved.finish.feasible = Some(meets);
    table_evaluations += on_table_front(fine, &mut solved);
    let note = format!(
        "NSGA-II on a coarse copy of {} sections (of the table's {}), corrected to the table in {steps} steps ({}; mismatch {last:.1e}): t_final x{:.5}, e_c x{:.5}; {table_evaluations} simulations of the table",
        raw.track().sections.len(),
        fine.track().sections.len(),
        if converged {
            "converged"
        } else {
            "NOT converged"
        },
        correction.t_final,
        correction.e_c,
    );
    let mut finish_note = std::mem::take(&mut solved.finish.note);
    let _ = write!(finish_note, "; {note}");
    solved.finish.note = finish_note;
    let summary = ProxySummary {
        table_sections: fine.track().sections.len(),
        proxy_sections: raw.track().sections.len(),
        mapping_steps: steps,
        converged,
        mismatch: last,
        t_final_factor: correction.t_final,
        e_c_factor: correction.e_c,
        proxy_evaluations,
        table_evaluations,
        note,
    };
    Ok(Ok((solved, summary)))
}

/// NSGA-II continued from `last`'s population on `proxy` (a re-corrected
/// copy), and its pick (the finish is not run again). The seed is the config's advanced by
/// `round`, so every continuation draws anew and all of it is reproducible.
fn continue_nsga2(
    config: &Config,
    proxy: &ChassisProblem,
    road: &Road,
    last: &Solved,
    round: u64,
) -> Solved {
    let mut settings = settings_from_config(config);
    settings.seed = config.optimization.seed.wrapping_add(round);
    settings.termination.max_generations = CONTINUATION_GENERATIONS;
    settings.termination.stall = Some((CONTINUATION_STALL, config.optimization.function_tolerance));
    let initial: Vec<Vec<f64>> = last.result.population.iter().map(|i| i.x.clone()).collect();
    // The finish already kept NSGA-II's pick once: it is not tried again.
    let mut unrefined = config.clone();
    unrefined.optimization.refine = Refine::None;
    let mut next = solve_with(&unrefined, proxy, road, &settings, &initial, |_, _| {});
    next.finish.note = last.finish.note.clone();
    next
}

/// `next` as the continuation of `first`: its answer, the two runs'
/// generations and simulations together.
fn append(first: Solved, mut next: Solved) -> Solved {
    let offset = first.result.generations;
    let evaluations = first.result.evaluations;
    for h in &mut next.result.history {
        h.generation += offset;
        h.evaluations += evaluations;
    }
    let mut history = first.result.history;
    history.append(&mut next.result.history);
    next.result.history = history;
    next.result.generations += offset;
    next.result.evaluations += evaluations;
    next.result.reused += first.result.reused;
    next.finish.evaluations += first.finish.evaluations;
    next
}

/// Re-simulates NSGA-II's pick and its final front on the table (their
/// figures were the copy's), so pareto.csv and the unrefined design are the
/// table's; returns the simulations spent.
fn on_table_front(fine: &ChassisProblem, solved: &mut Solved) -> usize {
    let front = resimulate(fine, &mut solved.result.population, |i| i.rank == 0);
    solved.chosen.eval = fine.evaluate(&solved.chosen.x);
    solved.feasible = solved.chosen.eval.aux[aux::FAILED] == 0.0
        && meets_target(&solved.chosen, fine.reference_time_s(), fine.formulation());
    front + 1
}

/// Re-simulates on the table, in parallel, the members of `population`
/// that `which` selects; returns how many.
fn resimulate(
    fine: &ChassisProblem,
    population: &mut [Individual],
    which: impl Fn(&Individual) -> bool + Sync,
) -> usize {
    let mut members: Vec<&mut Individual> = population.iter_mut().filter(|i| which(i)).collect();
    members
        .par_iter_mut()
        .for_each(|i| i.eval = fine.evaluate(&i.x));
    members.len()
}
