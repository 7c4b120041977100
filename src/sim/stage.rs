//! The `simulate` stage: section table + config in, summary and trace out.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{Options, SegmentLog, Violation, simulate_with, trace};
use crate::config::Config;
use crate::error::Result;
use crate::io::atomic_write;
use crate::track::{Finish, SectionTable, Track};
use crate::vehicle::Vehicle;

/// The figures `evroute simulate` prints (and `--json` emits, exactly these keys).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// t_final (s).
    pub t_final_s: f64,
    /// e_c, consumed battery energy (kWh), eq. 59.
    pub e_c_kwh: f64,
    /// e_b = m_b β, stored energy (kWh), eq. 2.
    pub e_b_kwh: f64,
    /// ε_t = |t_ref − t_final| (s), eq. 1.
    pub time_error_s: f64,
    /// ε_e = |e_c − e_b| (kWh), eq. 3.
    pub energy_error_kwh: f64,
    /// Highest speed reached (km/h).
    pub v_max_reached_kmh: f64,
}

/// Everything the stage produced.
#[derive(Debug, Clone)]
pub struct SimulateOutput {
    /// The headline figures.
    pub summary: Summary,
    /// Boundaries entered too fast (paper braking rule only).
    pub violations: Vec<Violation>,
    /// Warnings from reading the table.
    pub warnings: Vec<String>,
    /// Files written.
    pub written: Vec<PathBuf>,
    /// Sections simulated.
    pub sections: usize,
    /// Track length (m).
    pub length_m: f64,
}

/// J per kWh.
pub const J_PER_KWH: f64 = 3.6e6;

/// Reads the table named by `sections` (or `track.sections`).
pub fn load_table(
    config: &Config,
    sections: Option<&Path>,
) -> Result<crate::track::table::ReadTable> {
    let path = sections.unwrap_or(&config.track.sections);
    SectionTable::read(
        path,
        Finish {
            x_m: config.track.finish_m,
            z_m: config.track.finish_z_m,
        },
    )
}

/// Computes the summary of a run.
pub fn summarize(
    t_final_s: f64,
    e_c_j: f64,
    v_peak_ms: f64,
    vehicle: &Vehicle,
    t_ref_s: f64,
) -> Summary {
    let e_c_kwh = e_c_j / J_PER_KWH;
    let e_b_kwh = vehicle.stored_energy_j / J_PER_KWH;
    Summary {
        t_final_s,
        e_c_kwh,
        e_b_kwh,
        time_error_s: (t_ref_s - t_final_s).abs(),
        energy_error_kwh: (e_c_kwh - e_b_kwh).abs(),
        v_max_reached_kmh: v_peak_ms * 3.6,
    }
}

/// Simulates `vehicle` on `track` with a segment log and writes the trace to
/// `path`; returns the outcome.
pub fn simulate_and_trace(
    config: &Config,
    track: &Track,
    vehicle: &Vehicle,
    path: &Path,
) -> Result<super::Outcome> {
    let opts = Options::from_config(config);
    let mut log = SegmentLog::default();
    let outcome = simulate_with(track, vehicle, &opts, &mut log)?;
    let rows = trace::sample(
        &log,
        track,
        vehicle,
        config.simulation.trace_step_m,
        opts.tol,
        opts.panels,
    );
    trace::write_csv(&rows, path)?;
    Ok(outcome)
}

/// Runs the stage: simulate, write `out_dir/trace.csv` and `out_dir/summary.json`.
pub fn run(config: &Config, sections: Option<&Path>) -> Result<SimulateOutput> {
    let read = load_table(config, sections)?;
    let track = Track::from_table(&read.table, &config.track);
    let vehicle = Vehicle::from_config(config);
    let out_dir = &config.project.out_dir;
    let trace_path = out_dir.join("trace.csv");
    // The trace is written only after a successful simulation.
    let outcome = simulate_and_trace(config, &track, &vehicle, &trace_path)?;
    let summary = summarize(
        outcome.t_final_s,
        outcome.e_c_j,
        outcome.v_peak_ms,
        &vehicle,
        config.driving.reference_time_s,
    );
    let summary_path = out_dir.join("summary.json");
    let detail = serde_json::json!({
        "t_final_s": summary.t_final_s,
        "e_c_kwh": summary.e_c_kwh,
        "e_b_kwh": summary.e_b_kwh,
        "time_error_s": summary.time_error_s,
        "energy_error_kwh": summary.energy_error_kwh,
        "v_max_reached_kmh": summary.v_max_reached_kmh,
        "sections": track.sections.len(),
        "length_m": track.length_m(),
        "battery_mass_kg": config.battery.mass_kg,
        "gear_ratio": config.powertrain.gear_ratio,
        "boundary_violations": outcome.violations.iter().map(|v| serde_json::json!({
            "chainage_m": v.chainage_m,
            "section_id": v.section_id,
            "speed_kmh": v.speed_ms * 3.6,
            "limit_kmh": v.limit_ms * 3.6,
        })).collect::<Vec<_>>(),
    });
    let mut detail = detail;
    // Only when configured: a run without them writes the same file as before.
    if !track.stops.is_empty() {
        detail["stops"] = serde_json::json!(track.stops);
        detail["dwell_s"] = track.stops.iter().map(|s| s.dwell_s).sum::<f64>().into();
    }
    if let Some(v_f) = config.driving.final_speed_kmh {
        detail["final_speed_kmh"] = v_f.into();
    }
    let text = serde_json::to_string_pretty(&detail).unwrap_or_default() + "\n";
    atomic_write(&summary_path, text.as_bytes())?;
    Ok(SimulateOutput {
        summary,
        violations: outcome.violations,
        warnings: read.warnings,
        written: vec![trace_path, summary_path],
        sections: track.sections.len(),
        length_m: track.length_m(),
    })
}
