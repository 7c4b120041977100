//! The example configurations under `examples/` run as their headers say,
//! and their answers hold the physics they illustrate.

mod common;

use std::path::Path;

fn evroute(args: &[&str]) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_evroute"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("the evroute binary runs");
    assert!(
        out.status.success(),
        "evroute {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("--json prints one JSON object")
}

/// The bus line: 12 stops, an opportunity-charged pack sized for one trip.
/// The optimizer must meet the timetable, and the battery it picks must be
/// the smallest that holds the trip's energy in its usable window
/// (e_b · usable_fraction = e_c when the energy constraint binds).
#[test]
fn bus_line_meets_its_timetable_with_a_battery_sized_for_one_trip() {
    let out = common::temp_dir("bus-line");
    let out_dir = format!("project.out_dir={:?}", out.display().to_string());
    let config = Path::new("examples/bus_line.toml");
    let toml = std::fs::read_to_string(config).unwrap();
    assert_eq!(
        toml.matches("dwell_s").count(),
        12,
        "a bus line with 12 stops"
    );

    let summary = evroute(&[
        "optimize",
        "--config",
        "examples/bus_line.toml",
        "--set",
        &out_dir,
        "--json",
    ]);
    let t_ref = 960.0;
    let t = summary["t_final_s"].as_f64().unwrap();
    let e_c = summary["e_c_kwh"].as_f64().unwrap();
    let m_b = summary["battery_mass_kg"].as_f64().unwrap();
    assert_eq!(summary["feasible"], true, "{summary}");
    assert!(
        t <= t_ref * (1.0 + 1e-6),
        "t_final {t} s over t_ref {t_ref} s"
    );
    // The time constraint binds: a slower design would use less energy.
    assert!(t > t_ref - 1.0, "t_final {t} s: t_ref is not active");
    // Usable energy 0.5 x 150 Wh/kg per kg of battery.
    let usable_kwh = m_b * 0.150 * 0.5;
    assert!(
        (usable_kwh - e_c).abs() < 0.01 * e_c,
        "battery {m_b} kg holds {usable_kwh} kWh usable for a trip of {e_c} kWh"
    );
    // Every stop is a rest in the trace.
    let trace = std::fs::read_to_string(out.join("design_trace.csv")).unwrap();
    let mut rows = trace.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let v_col = header
        .iter()
        .position(|h| h.starts_with("v_"))
        .expect("a speed column");
    let s_col = header
        .iter()
        .position(|h| h.starts_with("s_") || h.starts_with("x_"))
        .expect("a chainage column");
    let points: Vec<(f64, f64)> = rows
        .map(|r| {
            let f: Vec<f64> = r
                .split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect();
            (f[s_col], f[v_col])
        })
        .collect();
    for at_m in [250.0, 650.0, 1150.0, 3250.0, 6100.0] {
        let near = points
            .iter()
            .filter(|(s, _)| (s - at_m).abs() <= 1.0)
            .map(|(_, v)| *v)
            .fold(f64::INFINITY, f64::min);
        assert!(near < 1.0, "stop at {at_m} m: slowest speed nearby {near}");
    }
}
