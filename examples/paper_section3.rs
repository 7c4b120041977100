//! Reproduces the paper's Section 3 and its baselines; prints the tables of
//! docs/RESULTS.md.
//!
//! `cargo run --release --example paper_section3`

use std::time::Instant;

use evroute::config::{Config, Formulation, Profile};
use evroute::opt::chassis::{ChassisProblem, aux};
use evroute::opt::nsga2::run;
use evroute::opt::stage::settings_from_config;
use evroute::sim::stage::{J_PER_KWH, load_table};
use evroute::sim::{Options, simulate};
use evroute::track::{Section, SectionTable, Track};
use evroute::vehicle::Vehicle;

const CALIBRATED_MU: f64 = 1.891;

/// pipeline.toml with `sets`, at the usable fraction docs/RESULTS.md's
/// tables were measured with (0.9, the default until 2026-12-18).
fn config(sets: &[String]) -> Config {
    let text = std::fs::read_to_string("pipeline.toml").expect("run from the repository root");
    let mut all = vec!["battery.usable_fraction=0.9".to_string()];
    all.extend_from_slice(sets);
    Config::from_toml_str(&text, "pipeline.toml".as_ref(), &all).expect("config")
}

fn grip(mu: f64) -> Vec<String> {
    vec![format!("track.mu_x={mu}"), format!("track.mu_y={mu}")]
}

struct Design {
    m_b: f64,
    i_t: f64,
    t: f64,
    e_c: f64,
    meets: bool,
    generations: usize,
    evaluations: usize,
    stop: &'static str,
    wall_s: f64,
}

fn eval_design(c: &Config, track: &Track, m_b: f64, i_t: f64) -> (f64, f64) {
    let mut c = c.clone();
    c.battery.mass_kg = m_b;
    c.powertrain.gear_ratio = i_t;
    let v = Vehicle::from_config(&c);
    match simulate(track, &v, &Options::from_config(&c)) {
        Ok(o) => (o.t_final_s, o.e_c_j / J_PER_KWH),
        Err(_) => (f64::INFINITY, f64::INFINITY),
    }
}

/// Runs the configured optimization through the library stage logic.
fn optimize(c: &Config, track: &Track) -> Design {
    let problem = ChassisProblem::new(c, track.clone()).expect("problem");
    let settings = settings_from_config(c);
    let start = Instant::now();
    let result = run(&problem, &settings, |_, _| {});
    let wall_s = start.elapsed().as_secs_f64();
    let t_ref = c.driving.reference_time_s;
    let front = result.front();
    let meets = |a: &[f64]| match c.optimization.formulation {
        Formulation::Paper => {
            a[aux::T_FINAL_S] <= t_ref * 1.0001 && a[aux::E_C_KWH] <= a[aux::E_B_KWH]
        }
        Formulation::Constrained => {
            a[aux::T_FINAL_S] <= t_ref && a[aux::E_C_KWH] <= a[aux::USABLE_KWH]
        }
    };
    let pool: Vec<_> = front
        .iter()
        .copied()
        .filter(|i| meets(&i.eval.aux))
        .collect();
    let pool = if pool.is_empty() { front.clone() } else { pool };
    let (k, _) = evroute::opt::select::pick(&pool, &c.optimization.weights, t_ref).expect("front");
    let best = pool[k];
    let a = &best.eval.aux;
    Design {
        m_b: a[aux::BATTERY_KG],
        i_t: best.x[1],
        t: a[aux::T_FINAL_S],
        e_c: a[aux::E_C_KWH],
        meets: meets(a),
        generations: result.generations,
        evaluations: result.evaluations,
        stop: result.stop_reason.name(),
        wall_s,
    }
}

fn row(name: &str, d: &Design) {
    println!(
        "| {name} | {:.3} | {:.2} | {:.3} | {:.3} | {} | {} / {} ({}) | {:.2} |",
        d.t, d.m_b, d.i_t, d.e_c, d.meets, d.generations, d.evaluations, d.stop, d.wall_s
    );
}

fn main() {
    let appendix = |c: &Config| {
        let t = load_table(c, None).expect("table");
        (Track::from_table(&t.table, &c.track), t.table)
    };
    println!("## The paper's optimization (gamultiobj profile, paper formulation)\n");
    println!(
        "| case | t_final (s) | m_b (kg) | i_t | e_c (kWh) | meets target | generations / evaluations (stop) | wall (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    println!("| paper, Table 3 | 168.4999999999947 | 35.12 | 4.011 | 2.73 | yes | 102 / – | – |");
    let mut designs = Vec::new();
    for (label, sets) in [
        ("model defaults (μ = 1.5)", grip(1.5)),
        ("μ = 1.891 (Table 3 reaches t_ref)", grip(CALIBRATED_MU)),
    ] {
        let c = config(&sets);
        let (track, _) = appendix(&c);
        let d = optimize(&c, &track);
        row(&format!("evroute, {label}"), &d);
        let mut cc = c.clone();
        cc.optimization.formulation = Formulation::Constrained;
        let dc = optimize(&cc, &track);
        row(&format!("evroute constrained, {label}"), &dc);
        designs.push((c, track, d, dc));
    }
    let (c, track, _paper_design, route) = &designs[1];

    println!("\n## Battery mass by design method (μ = 1.891)\n");
    // Averaged track: one section with the mean grade and the length-weighted
    // mean curvature.
    let total: f64 = track.sections.iter().map(|s| s.length_m).sum();
    let rise: f64 = track.sections.iter().map(|s| s.slope * s.length_m).sum();
    let kappa: f64 = track
        .sections
        .iter()
        .map(|s| s.radius_m.map_or(0.0, |r| s.length_m / r.abs()))
        .sum::<f64>()
        / total;
    let avg_table = SectionTable::new(
        vec![Section {
            id: 1,
            x_ini_m: 0.0,
            x_final_m: total,
            z_ini_m: 0.0,
            z_final_m: rise,
            radius_m: Some(1.0 / kappa),
            mu_x: None,
            mu_y: None,
            v_posted_kmh: None,
        }],
        "averaged".as_ref(),
    )
    .expect("table");
    let avg_track = Track::from_table(&avg_table, &c.track);
    let mut ca = c.clone();
    ca.optimization.formulation = Formulation::Constrained;
    ca.optimization.profile = Profile::Gamultiobj;
    let avg = optimize(&ca, &avg_track);
    let (t_on_route, e_on_route) = eval_design(c, track, avg.m_b, avg.i_t);
    let needed =
        e_on_route / (c.battery.energy_density_wh_per_kg / 1000.0 * c.battery.usable_fraction);
    println!(
        "Averaged track: {:.1} m at a mean grade of {:.2} % with one radius of {:.1} m (length-weighted mean curvature).\n",
        total,
        100.0 * rise / total,
        1.0 / kappa
    );

    // Single-variable (sequential) method: the gear ratio that minimizes e_c
    // while meeting t_ref with a 50 kg starting battery, then the battery sized
    // to that e_c.
    let m0 = 50.0;
    let mut best: Option<(f64, f64, f64)> = None;
    for k in 0..=900 {
        let i_t = 1.0 + k as f64 * 0.01;
        let (t, e) = eval_design(c, track, m0, i_t);
        if t <= c.driving.reference_time_s && best.is_none_or(|b| e < b.2) {
            best = Some((i_t, t, e));
        }
    }
    let usable_per_kg = c.battery.energy_density_wh_per_kg / 1000.0 * c.battery.usable_fraction;
    println!(
        "| method | m_b (kg) | i_t | t on the route (s) | e_c on the route (kWh) | meets target on the route | m_b vs route-specific |"
    );
    println!("|---|---|---|---|---|---|---|");
    let saving = |m: f64| format!("{:+.1} %", 100.0 * (m - route.m_b) / route.m_b);
    println!(
        "| averaged track (designed there) | {:.2} | {:.3} | {t_on_route:.3} | {e_on_route:.3} | {} | {} |",
        avg.m_b,
        avg.i_t,
        t_on_route <= c.driving.reference_time_s && e_on_route <= avg.m_b * usable_per_kg,
        saving(avg.m_b)
    );
    println!(
        "| averaged track, battery resized to the route's e_c | {needed:.2} | {:.3} | | | | {} |",
        avg.i_t,
        saving(needed)
    );
    match best {
        Some((i_t, _, e)) => {
            let m_b = e / usable_per_kg;
            let (t2, e2) = eval_design(c, track, m_b, i_t);
            println!(
                "| single-variable (i_t at m_b = 50 kg, then battery sized) | {m_b:.2} | {i_t:.2} | {t2:.3} | {e2:.3} | {} | {} |",
                t2 <= c.driving.reference_time_s && e2 <= m_b * usable_per_kg,
                saving(m_b)
            );
        }
        None => println!("| single-variable | – | – | – | – | no i_t meets t_ref at 50 kg | – |"),
    }
    println!(
        "| route-specific (constrained NSGA-II) | {:.2} | {:.3} | {:.3} | {:.3} | {} | – |",
        route.m_b, route.i_t, route.t, route.e_c, route.meets
    );
}
