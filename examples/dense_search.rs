//! An independent check of the hybrid finish: the constrained optimum of the
//! two-variable chassis problem (battery mass, gear ratio) by dense search,
//! at the grip and efficiencies of issue 16 (docs/RESULTS.md).
//!
//! For each gear ratio on a fine grid, the lightest battery whose usable
//! energy covers its own consumption (e_c(m_b) ≤ u β m_b, found by
//! bisection: a heavier battery consumes more, but stores more still) is the
//! least e_c at that ratio; a ratio counts when that design also meets t_ref.
//!
//! ```sh
//! cargo run --release --example dense_search
//! ```

use evroute::config::Config;
use evroute::opt::chassis::ChassisProblem;
use evroute::opt::hybrid::figures;
use evroute::sim::stage::load_table;
use evroute::track::Track;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sets: Vec<String> = [
        "track.mu_x=1.889",
        "track.mu_y=1.889",
        "vehicle.cg_height_m=0.30",
        "powertrain.motor_efficiency=0.90",
        "battery.discharge_efficiency=0.95",
        "driving.braking_efficiency=0.9",
        "battery.usable_fraction=1.0",
        "vehicle.air_density_kg_m3=1.2",
        "track.finish_m=5274.028",
        "track.finish_z_m=359.0",
        "optimization.formulation=\"constrained\"",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let c = Config::from_toml_str("", "dense_search".as_ref(), &sets)?;
    let table = load_table(&c, None)?;
    let p = ChassisProblem::new(&c, Track::from_table(&table.table, &c.track))?;
    let t_ref = c.driving.reference_time_s;
    // Variables in key order: battery.mass_kg, powertrain.gear_ratio.
    let lightest_battery = |i_t: f64| -> Option<f64> {
        let covers = |m_b: f64| figures(&p, &[m_b, i_t]).is_some_and(|f| f.e_c_kwh <= f.usable_kwh);
        let (mut lo, mut hi) = (5.0, 100.0);
        if !covers(hi) {
            return None;
        }
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if covers(mid) { hi = mid } else { lo = mid }
        }
        Some(hi)
    };
    let mut best: Option<(f64, f64, f64, f64)> = None;
    let mut grid = 0;
    let mut i_t = 5.0;
    while i_t <= 8.0 + 1e-9 {
        grid += 1;
        if let Some(m_b) = lightest_battery(i_t)
            && let Some(f) = figures(&p, &[m_b, i_t])
            && f.t_final_s <= t_ref
            && best.is_none_or(|b| f.e_c_kwh < b.2)
        {
            best = Some((m_b, i_t, f.e_c_kwh, f.t_final_s));
        }
        i_t += 0.001;
    }
    match best {
        Some((m_b, i_t, e_c, t)) => println!(
            "dense search over {grid} gear ratios (5.000-8.000 by 0.001): m_b {m_b:.4} kg, i_t {i_t:.3}, e_c {e_c:.6} kWh, t_final {t:.4} s"
        ),
        None => println!("no gear ratio in 5-8 meets t_ref = {t_ref} s"),
    }
    Ok(())
}
