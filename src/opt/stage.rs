//! The `optimize` stage: NSGA-II over the chassis problem, the pick of one
//! design (eq. 4), and its files (pareto.csv, design.toml, design_trace.csv,
//! generations.csv).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::chassis::{ChassisProblem, aux};
use super::cost::{Cost, cost, optimum};
use super::finish::refine_name;
use super::hybrid::figures;
use super::nsga2::{GenerationStats, RunResult};
use super::problem::Problem;
use super::proxy::ProxySummary;
use super::reach::Reach;
use super::robust_stage::RobustSummary;
use super::sensitivity::{Road, SensitivityRow, sensitivities, sensitivity_csv};
pub use super::solve::{PAPER_TIME_TOLERANCE, settings_from_config};
use super::solve::{Solved, meets_target, solve, solve_stage};
use crate::config::{Config, Formulation};
use crate::error::Result;
use crate::io::atomic_write;
use crate::sim::stage::{load_table, simulate_and_trace};
use crate::track::Track;
use crate::vehicle::Vehicle;

/// What `evroute optimize --json` prints (exactly these keys).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimizeSummary {
    /// t_final of the chosen design (s).
    pub t_final_s: f64,
    /// e_c of the chosen design (kWh).
    pub e_c_kwh: f64,
    /// m_b of the chosen design (kg).
    pub battery_mass_kg: f64,
    /// i_t of the chosen design.
    pub gear_ratio: f64,
    /// Generations run (the initial population is the first).
    pub generations: usize,
    /// Simulations spent.
    pub evaluations: usize,
    /// Offspring identical to an earlier design, whose simulation was reused
    /// (evaluations + reused = designs assessed).
    pub reused_evaluations: usize,
    /// Why the search stopped.
    pub stop_reason: String,
    /// Designs on the final non-dominated front.
    pub pareto_size: usize,
    /// Whether the chosen design meets the target (see `meets_target`).
    pub feasible: bool,
    /// `optimization.refine` as run.
    pub refine: String,
    /// Whether the hybrid finish replaced NSGA-II's pick.
    pub refined: bool,
    /// What the hybrid finish did, in a sentence.
    pub refine_note: String,
    /// Simulations the hybrid finish spent.
    pub refine_evaluations: usize,
    /// NSGA-II's pick before the finish: t_final (s).
    pub unrefined_t_final_s: f64,
    /// NSGA-II's pick: e_c (kWh).
    pub unrefined_e_c_kwh: f64,
    /// NSGA-II's pick: m_b (kg).
    pub unrefined_battery_mass_kg: f64,
    /// NSGA-II's pick: i_t.
    pub unrefined_gear_ratio: f64,
    /// ∂e_c/∂t_ref at the refined design (Wh per s of reference time; ≤ 0,
    /// 0 when t_ref does not bind; absent without a refined design).
    pub de_c_dt_ref_wh_per_s: Option<f64>,
    /// The answer in a sentence: the design and that it meets t_ref, or
    /// that none does, the fastest one and what would make t_ref reachable.
    pub headline: String,
    /// The refined design's constraints and their multipliers in the
    /// user's units (absent without a refined design).
    pub cost: Option<Cost>,
    /// The sensitivity of e_c and t_final to every fixed parameter at the
    /// answer (as `out/sensitivity.csv`).
    pub sensitivity: Vec<SensitivityRow>,
    /// When no design meets t_ref: the fastest one and what would reach it.
    pub reach: Option<Reach>,
    /// `[uncertainty]` enabled: the robust design's and the nominal
    /// design's distributions over the scenarios and the price of
    /// robustness (absent otherwise). The figures above are then the
    /// robust design's in the nominal scenario.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustSummary>,
    /// When the table was optimized through a coarse copy of it
    /// (`optimization.proxy`): how (absent otherwise). The figures above are
    /// the table's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub proxy: Option<ProxySummary>,
    /// `[[routes]]` given: every route's figures for the chosen design
    /// (absent otherwise). The top-level t_final_s, e_c_kwh and
    /// design_trace.csv are then the first route's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub routes: Option<super::routes_stage::RoutesSummary>,
    /// The section table the chosen design's trace drove (over routes, the
    /// first route's): what the report draws the road from when there is
    /// no survey.
    #[serde(default)]
    pub sections: String,
}

impl OptimizeSummary {
    /// The answer in a sentence (see `headline`).
    fn make_headline(&self, keys: &[String], x: &[f64], t_ref: f64) -> String {
        if let Some(r) = &self.reach {
            return r.message.clone();
        }
        let design: Vec<String> = keys
            .iter()
            .zip(x)
            .map(|(k, v)| format!("{k} = {v:.4}"))
            .collect();
        let verdict = if self.feasible {
            format!("meets t_ref = {t_ref} s")
        } else {
            format!("NO DESIGN MEETS t_ref = {t_ref} s; closest")
        };
        format!(
            "{verdict}: {} -> t_final {:.3} s, e_c {:.4} kWh{}",
            design.join(", "),
            self.t_final_s,
            self.e_c_kwh,
            if self.refined { " (refined)" } else { "" }
        )
    }
}

/// Everything the stage produced.
#[derive(Debug, Clone)]
pub struct OptimizeOutput {
    /// The headline figures.
    pub summary: OptimizeSummary,
    /// The chosen design's full config.
    pub chosen: Config,
    /// When no design meets t_ref: the one that comes closest (its t_final and
    /// e_c shortfall are smallest), with its variables.
    pub closest: Option<(Vec<f64>, f64, f64)>,
    /// The design variables' keys.
    pub keys: Vec<String>,
    /// Files written.
    pub written: Vec<PathBuf>,
}

/// Runs the stage. `progress` sees every generation with the best eq. 4
/// value of its front. With `[uncertainty].enabled` the problem is the
/// robust one, and the nominal problem is solved as well for the price of
/// robustness (`robust` in the summary).
pub fn run(
    config: &Config,
    sections: Option<&Path>,
    progress: impl FnMut(&GenerationStats, Option<f64>),
) -> Result<OptimizeOutput> {
    // The table of [track] (or `sections`), read unless every route has
    // its own.
    let track = || -> Result<Track> {
        let read = load_table(config, sections)?;
        Ok(Track::from_table(&read.table, &config.track))
    };
    let road_path = sections.map_or_else(|| config.track.sections.clone(), Path::to_path_buf);
    let road = Road::new(&road_path);
    let robust = config.uncertainty.enabled;
    let (problem, nominal) = if !config.routes.is_empty() {
        // Over routes (robust when [uncertainty] is enabled): no nominal
        // twin for the price of robustness.
        let routes = super::routes::Routes::load(config, sections, robust)?;
        (ChassisProblem::over_routes(config, routes)?, None)
    } else if robust {
        let track = track()?;
        let nominal = ChassisProblem::new(config, track.clone())?;
        let solved = solve(config, &nominal, &road, |_, _| {});
        (
            ChassisProblem::robust(config, track)?,
            Some((nominal, solved)),
        )
    } else {
        (ChassisProblem::new(config, track()?)?, None)
    };
    let t_ref = problem.reference_time_s();
    let formulation = problem.formulation();
    let (solved, proxy) = solve_stage(config, &problem, &road, progress)?;
    let Solved {
        result,
        chosen: chosen_ind,
        feasible,
        closest,
        finish,
        reached,
    } = solved;
    let chosen_ind = &chosen_ind;
    let unrefined = problem.config_for(&chosen_ind.x);
    let feasible = finish.feasible.unwrap_or(feasible);
    let chosen = problem.config_for(&finish.x);
    let out_dir = &config.project.out_dir;
    let mut written = Vec::new();

    // The chosen design's trace first: if it fails, nothing else is written.
    let trace_path = out_dir.join("design_trace.csv");
    let vehicle = Vehicle::from_config(&chosen);
    let outcome = simulate_and_trace(&chosen, problem.track(), &vehicle, &trace_path)?;
    written.push(trace_path);

    let pareto_path = out_dir.join("pareto.csv");
    atomic_write(
        &pareto_path,
        pareto_csv(&problem, &result, t_ref, formulation).as_bytes(),
    )?;
    written.push(pareto_path);

    let routes = super::routes_stage::outputs(&problem, &chosen)?;
    let design_path = out_dir.join("design.toml");
    let mut text = String::from(
        "# The design chosen by `evroute optimize` (eq. 4 pick from the final front).\n# Use it as a config: evroute simulate --config out/design.toml\n",
    );
    if let Some((r, files)) = &routes {
        text.push_str(&r.toml_comment());
        written.extend(files.iter().cloned());
    }
    text.push_str(&chosen.to_toml_string());
    atomic_write(&design_path, text.as_bytes())?;
    written.push(design_path);

    let gen_path = out_dir.join("generations.csv");
    let mut g = String::from("generation,evaluations,front_size,feasible,spread\n");
    for h in &result.history {
        let spread = h.spread.map(|s| s.to_string()).unwrap_or_default();
        let _ = writeln!(
            g,
            "{},{},{},{},{spread}",
            h.generation, h.evaluations, h.front_size, h.feasible
        );
    }
    atomic_write(&gen_path, g.as_bytes())?;
    written.push(gen_path);

    // What the answer costs: sensitivities at the answer, multipliers and
    // the optimum's sensitivities when it was refined.
    let opt = finish.refined.as_ref().map(|r| optimum(&problem, r));
    // The sensitivities perturb the nominal scenario: not the robust
    // problem's (its multipliers are in `cost`).
    // Over routes they would perturb one route: not computed.
    let sensitivity = match robust || routes.is_some() {
        true => Vec::new(),
        false => figures(&problem, &finish.x).map_or_else(Vec::new, |at| {
            sensitivities(&chosen, &at, &road, problem.keys(), opt.as_ref())
        }),
    };
    let sens_path = out_dir.join("sensitivity.csv");
    atomic_write(&sens_path, sensitivity_csv(&sensitivity).as_bytes())?;
    written.push(sens_path);
    let cost = finish
        .refined
        .as_ref()
        .map(|r| cost(&problem, r, &sensitivity));

    let mut summary = OptimizeSummary {
        t_final_s: outcome.t_final_s,
        e_c_kwh: outcome.e_c_j / crate::sim::stage::J_PER_KWH,
        battery_mass_kg: chosen.battery.mass_kg,
        gear_ratio: chosen.powertrain.gear_ratio,
        generations: result.generations,
        evaluations: result.evaluations,
        reused_evaluations: result.reused,
        stop_reason: result.stop_reason.name().to_string(),
        pareto_size: result.front().len(),
        feasible,
        refine: refine_name(config.optimization.refine).into(),
        refined: finish.refined.is_some(),
        refine_note: finish.note,
        refine_evaluations: finish.evaluations,
        unrefined_t_final_s: chosen_ind.eval.aux[aux::T_FINAL_S],
        unrefined_e_c_kwh: chosen_ind.eval.aux[aux::E_C_KWH],
        unrefined_battery_mass_kg: unrefined.battery.mass_kg,
        unrefined_gear_ratio: unrefined.powertrain.gear_ratio,
        de_c_dt_ref_wh_per_s: finish
            .refined
            .as_ref()
            .map(|r| r.de_c_dt_ref_kwh_per_s * 1000.0),
        headline: String::new(),
        cost,
        sensitivity,
        reach: reached,
        robust: nominal.map(|(nominal, solved)| {
            super::robust_stage::summary(&problem, &finish.x, &nominal, &solved.finish.x)
        }),
        proxy,
        routes: routes.map(|(r, _)| r),
        sections: config
            .routes
            .first()
            .and_then(|r| r.sections.clone())
            .unwrap_or_else(|| road_path.clone())
            .display()
            .to_string(),
    };
    summary.headline = match &summary.routes {
        Some(r) => r.headline(problem.keys(), &finish.x, feasible, summary.refined),
        None => summary.make_headline(problem.keys(), &finish.x, t_ref),
    };
    let json_path = out_dir.join("optimize.json");
    let json = serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n";
    atomic_write(&json_path, json.as_bytes())?;
    written.push(json_path);
    if let Some(front) = finish.front {
        let path = out_dir.join("pareto_refined.csv");
        atomic_write(&path, front.as_bytes())?;
        written.push(path);
    }
    Ok(OptimizeOutput {
        summary,
        chosen,
        closest,
        keys: problem.keys().to_vec(),
        written,
    })
}

/// Every design of the final front: variables, objectives, t_final, e_c,
/// e_b and whether it meets the target; sorted by the first objective.
fn pareto_csv(
    problem: &ChassisProblem,
    result: &RunResult,
    t_ref: f64,
    formulation: Formulation,
) -> String {
    let mut front = result.front();
    front.sort_by(|a, b| {
        a.eval.objectives[0]
            .total_cmp(&b.eval.objectives[0])
            .then(a.x.partial_cmp(&b.x).unwrap_or(std::cmp::Ordering::Equal))
    });
    let mut header: Vec<String> = problem.variable_names();
    header.extend(problem.objective_names());
    header.extend(["t_final_s", "e_c_kwh", "e_b_kwh", "meets_target"].map(String::from));
    let mut out = header.join(",") + "\n";
    for ind in front {
        let mut row: Vec<String> = ind.x.iter().map(|v| v.to_string()).collect();
        row.extend(ind.eval.objectives.iter().map(|v| v.to_string()));
        let a = &ind.eval.aux;
        row.push(a[aux::T_FINAL_S].to_string());
        row.push(a[aux::E_C_KWH].to_string());
        row.push(a[aux::E_B_KWH].to_string());
        row.push(meets_target(ind, t_ref, formulation).to_string());
        out += &row.join(",");
        out.push('\n');
    }
    out
}
