//! When no design meets t_ref (issue 16 item 5): the fastest time any design
//! reaches, that design, and what would make the target reachable — the
//! grip, the motor power or the reference time.
//!
//! * **Fastest design**: min t_final / t_ref over the design box subject to
//!   e_c ≤ the energy budget (usable energy, or e_b under the paper
//!   formulation), by [`super::local`] from NSGA-II's closest design.
//! * **A lever** (grip: μ_x and μ_y scaled together; power: p_max scaled)
//!   that reaches t_ref: solve t_min(s) = t_ref for the scale s by Newton's
//!   method, t_min re-minimized at each s from the last design and its
//!   slope dt_min/ds by the envelope theorem (∂t/∂s + t_ref λ ∂c/∂s at the
//!   design held fixed), so each step costs one warm-started local solve.

use std::fmt::Write as _;

use serde::Serialize;

use super::chassis::ChassisProblem;
use super::hybrid::{DesignFigures, figures, figures_on};
use super::local::{ConstraintKind, LocalSettings, SmoothProblem, minimize};
use super::problem::Problem;
use super::sensitivity::{Road, budget_kwh};
use crate::config::{Config, Formulation};

/// Fastest time within budget: f = t/t_ref, c = e_c/budget − 1 ≤ 0.
struct MinTime<'a> {
    problem: &'a ChassisProblem,
    formulation: Formulation,
}

impl SmoothProblem for MinTime<'_> {
    fn bounds(&self) -> &[(f64, f64)] {
        self.problem.bounds()
    }

    fn constraint_kinds(&self) -> &[ConstraintKind] {
        &[ConstraintKind::AtMost]
    }

    fn evaluate(&self, x: &[f64]) -> Option<(f64, Vec<f64>)> {
        let f = figures(self.problem, x)?;
        let budget = budget_kwh(&f, self.formulation);
        (budget > 0.0).then(|| {
            (
                f.t_final_s / self.problem.reference_time_s(),
                vec![f.e_c_kwh / budget - 1.0],
            )
        })
    }
}

/// The fastest design within the energy budget.
#[derive(Debug, Clone, PartialEq)]
pub struct Fastest {
    /// Its variables.
    pub x: Vec<f64>,
    /// Its figures.
    pub figures: DesignFigures,
    /// λ of its energy constraint (scaled units: t/t_ref per unit of c).
    pub lambda_e: f64,
    /// Simulations spent.
    pub evaluations: usize,
}

/// Minimizes t_final over `problem`'s box within the energy budget, from `x0`.
pub fn fastest(problem: &ChassisProblem, x0: &[f64]) -> Option<Fastest> {
    let p = MinTime {
        problem,
        formulation: problem.formulation(),
    };
    let r = minimize(&p, x0, &LocalSettings::default()).ok()?;
    let f = figures(problem, &r.x)?;
    Some(Fastest {
        x: r.x,
        figures: f,
        lambda_e: r.multipliers[0],
        evaluations: r.evaluations,
    })
}

/// What can be changed to reach t_ref.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lever {
    /// `track.mu_x` and `track.mu_y`, scaled together.
    Grip,
    /// `powertrain.max_power_kw`.
    Power,
}

impl Lever {
    /// `base` with the lever scaled by `s`.
    fn apply(self, base: &Config, s: f64) -> Config {
        let mut c = base.clone();
        match self {
            Lever::Grip => {
                c.track.mu_x *= s;
                c.track.mu_y *= s;
            }
            Lever::Power => c.powertrain.max_power_kw *= s,
        }
        c
    }

    /// Largest scale tried: a grip of 3× or 10× the power.
    fn max_scale(self) -> f64 {
        match self {
            Lever::Grip => 3.0,
            Lever::Power => 10.0,
        }
    }
}

/// A lever's value at which the fastest design meets t_ref.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeverResult {
    /// The scale of the lever (1 = as configured).
    pub scale: Option<f64>,
    /// The fastest time at the last scale tried (s).
    pub t_final_s: f64,
    /// The last scale tried.
    pub last_scale: f64,
    /// Simulations spent.
    pub evaluations: usize,
}

/// The fastest time at `lever` scale `s` (from `x0`) and its slope dt_min/ds.
fn at_scale(
    base: &Config,
    road: &Road,
    lever: Lever,
    s: f64,
    x0: &[f64],
) -> Option<(Fastest, f64)> {
    let config = lever.apply(base, s);
    let problem = ChassisProblem::new(&config, road.track(&config)?).ok()?;
    let best = fastest(&problem, x0)?;
    // Envelope: dt*/ds = ∂t/∂s + t_ref λ ∂c/∂s at the design held fixed.
    let design = problem.config_for(&best.x);
    let h = 0.01;
    let side = |k: f64| -> Option<DesignFigures> {
        let c = lever.apply(&design, 1.0 + k * h);
        figures_on(&c, &road.track(&c)?)
    };
    let (up, down) = (side(1.0)?, side(-1.0)?);
    let formulation = problem.formulation();
    let c_e = |f: &DesignFigures| f.e_c_kwh / budget_kwh(f, formulation);
    let t_ref = problem.reference_time_s();
    let slope = ((up.t_final_s - down.t_final_s) + t_ref * best.lambda_e * (c_e(&up) - c_e(&down)))
        / (2.0 * h * s);
    Some((best, slope))
}

/// Solves t_min(s) = t_ref for `lever`'s scale, from the fastest design
/// `start` at s = 1 (t_min > t_ref there).
pub fn lever_needed(base: &Config, road: &Road, lever: Lever, start: &Fastest) -> LeverResult {
    let t_ref = base.driving.reference_time_s;
    let mut s = 1.0;
    let mut x = start.x.clone();
    let mut t = start.figures.t_final_s;
    let mut evaluations = 0;
    for _ in 0..10 {
        let Some((best, d)) = at_scale(base, road, lever, s, &x) else {
            break;
        };
        evaluations += best.evaluations + 2;
        t = best.figures.t_final_s;
        x = best.x;
        if t <= t_ref && t > t_ref - 0.01 {
            return LeverResult {
                scale: Some(s),
                t_final_s: t,
                last_scale: s,
                evaluations,
            };
        }
        if d >= 0.0 {
            break;
        }
        // Newton's step, aimed 2 ms under t_ref so the answer meets it.
        let next = s - (t - (t_ref - 0.002)) / d;
        if s >= lever.max_scale() && next > s {
            break;
        }
        s = next.clamp(0.5 * s, lever.max_scale()).max(1.0);
    }
    LeverResult {
        scale: None,
        t_final_s: t,
        last_scale: s,
        evaluations,
    }
}

/// The infeasible case's answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reach {
    /// t_ref (s).
    pub reference_time_s: f64,
    /// The fastest time any design reaches within its energy budget (s).
    pub fastest_t_final_s: f64,
    /// Its e_c (kWh).
    pub fastest_e_c_kwh: f64,
    /// Its design: (key, value) of every variable.
    pub fastest_design: Vec<(String, f64)>,
    /// μ_x and μ_y at which the fastest design reaches t_ref (`None`: not
    /// within 3× the configured grip).
    pub grip_needed: Option<(f64, f64)>,
    /// p_max (kW) at which it does (`None`: not within 10×, or p_max is a
    /// design variable).
    pub power_needed_kw: Option<f64>,
    /// When power cannot: the largest p_max tried (kW) and the fastest
    /// time there (s).
    pub power_limited: Option<(f64, f64)>,
    /// Simulations spent on all of it.
    pub evaluations: usize,
    /// The headline, in a sentence.
    pub message: String,
}

/// What would make t_ref reachable, from the fastest design `best` (which
/// misses it).
pub fn reach(problem: &ChassisProblem, road: &Road, best: &Fastest) -> Reach {
    let base = problem.base();
    let t_ref = problem.reference_time_s();
    let mut evaluations = best.evaluations;
    let grip = lever_needed(base, road, Lever::Grip, best);
    evaluations += grip.evaluations;
    let grip_needed = grip
        .scale
        .map(|s| (base.track.mu_x * s, base.track.mu_y * s));
    let power_is_variable = problem
        .keys()
        .iter()
        .any(|k| k == "powertrain.max_power_kw");
    let power = (!power_is_variable).then(|| lever_needed(base, road, Lever::Power, best));
    evaluations += power.as_ref().map_or(0, |p| p.evaluations);
    let power_needed_kw = power
        .as_ref()
        .and_then(|p| p.scale)
        .map(|s| base.powertrain.max_power_kw * s);
    let power_limited = power
        .as_ref()
        .filter(|p| p.scale.is_none())
        .map(|p| (base.powertrain.max_power_kw * p.last_scale, p.t_final_s));
    let fastest_design: Vec<(String, f64)> = problem
        .keys()
        .iter()
        .cloned()
        .zip(best.x.iter().copied())
        .collect();
    let mut r = Reach {
        reference_time_s: t_ref,
        fastest_t_final_s: best.figures.t_final_s,
        fastest_e_c_kwh: best.figures.e_c_kwh,
        fastest_design,
        grip_needed,
        power_needed_kw,
        power_limited,
        evaluations,
        message: String::new(),
    };
    r.message = message(&r, base);
    r
}

/// "No design meets t_ref = …: the fastest reachable is …; reachable with …".
pub fn message(r: &Reach, base: &Config) -> String {
    let design: Vec<String> = r
        .fastest_design
        .iter()
        .map(|(k, v)| format!("{k} = {v:.4}"))
        .collect();
    let mut ways = Vec::new();
    if let Some((mx, my)) = r.grip_needed {
        ways.push(format!(
            "grip track.mu_x = {:.3}, track.mu_y = {:.3} (now {}, {})",
            ceil3(mx),
            ceil3(my),
            base.track.mu_x,
            base.track.mu_y
        ));
    }
    if let Some(p) = r.power_needed_kw {
        ways.push(format!(
            "powertrain.max_power_kw = {:.1} (now {})",
            (p * 10.0).ceil() / 10.0,
            base.powertrain.max_power_kw
        ));
    }
    ways.push(format!(
        "driving.reference_time_s = {:.2}",
        ceil2(r.fastest_t_final_s)
    ));
    let mut m = format!(
        "NO DESIGN MEETS t_ref = {} s: the fastest reachable is {:.3} s ({}; e_c {:.4} kWh). Reachable with {}",
        r.reference_time_s,
        r.fastest_t_final_s,
        design.join(", "),
        r.fastest_e_c_kwh,
        ways.join(", or ")
    );
    if let Some((kw, t)) = r.power_limited {
        let _ = write!(
            m,
            "; more power alone does not reach it ({kw:.0} kW: {t:.3} s)"
        );
    }
    m
}

fn ceil3(v: f64) -> f64 {
    (v * 1000.0).ceil() / 1000.0
}

fn ceil2(v: f64) -> f64 {
    (v * 100.0).ceil() / 100.0
}
