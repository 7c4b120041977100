//! What `evroute calibrate` reports: the summary (terminal and `--json`),
//! out/calibrated.toml, out/calibration.csv and out/calibration.svg.

use std::fmt::Write as _;
use std::path::PathBuf;

use serde_json::{Value, json};

use super::CalibrateOutput;
use super::fit::{Fit, Status};
use crate::config::Config;
use crate::error::Result;
use crate::io::atomic_write;

/// Correlation and weak-key remarks on a fit.
pub fn remarks(fit: &Fit, correlation_warning: f64) -> Vec<String> {
    let mut out = Vec::new();
    for c in &fit.correlations {
        if c.rho.abs() > correlation_warning {
            out.push(format!(
                "{} and {} are correlated (ρ = {:+.3}): this trace hardly separates them; fix one from other data (--fit without it) or log a run that excites them differently",
                c.a, c.b, c.rho
            ));
        }
    }
    for e in &fit.estimates {
        match (&e.status, e.sd) {
            (Status::NotIdentifiable(why), _) => {
                out.push(format!("{} is not identifiable from this trace: {why}", e.key))
            }
            (Status::AtBound, _) => out.push(format!(
                "{} ends on its bound ({}): the trace asks for a value outside the admissible range",
                e.key, e.value
            )),
            (Status::Fitted, Some(sd)) if sd > e.value.abs() => out.push(format!(
                "{} is barely constrained: its standard error {sd:.3e} exceeds its value {:.3e}",
                e.key, e.value
            )),
            _ => {}
        }
    }
    if !fit.converged {
        out.push("the fit stopped at calibrate.max_iterations before converging; raise it".into());
    }
    out
}

fn status_name(s: &Status) -> &'static str {
    match s {
        Status::Fitted => "fitted",
        Status::AtBound => "at_bound",
        Status::NotIdentifiable(_) => "not_identifiable",
    }
}

/// The `--json` object (also out/calibration.json).
pub fn summary_json(config: &Config, out: &CalibrateOutput) -> Value {
    let fit = &out.fit;
    let mut fitted = serde_json::Map::new();
    for e in &fit.estimates {
        let note = match &e.status {
            Status::NotIdentifiable(why) => Value::from(why.as_str()),
            _ => Value::Null,
        };
        fitted.insert(
            e.key.to_string(),
            json!({
                "value": e.value,
                "sd": e.sd,
                "start": e.start,
                "status": status_name(&e.status),
                "note": note,
                "sensitivity_ms_per_pct": e.sensitivity_ms_per_pct,
            }),
        );
    }
    let lat_peak = out
        .telemetry
        .samples
        .iter()
        .filter_map(|s| s.lat_accel_ms2)
        .map(f64::abs)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
    let rms_ms = rms_residual(out);
    let mut v = json!({
        "telemetry": out.telemetry.path.display().to_string(),
        "axis": format!("{:?}", out.telemetry.axis).to_lowercase(),
        "columns": out.telemetry.columns,
        "samples": out.telemetry.samples.len(),
        "stations": out.stations_m.len(),
        "station_step_m": config.calibrate.station_step_m,
        "range_m": [out.stations_m.first(), out.stations_m.last()],
        "fitted": fitted,
        "correlations": fit.correlations.iter().map(|c| json!({"a": c.a, "b": c.b, "rho": c.rho})).collect::<Vec<_>>(),
        "residual_sd_ms": fit.residual_sd_ms,
        "rms_start_ms": fit.rms_start_ms,
        "rms_ms": rms_ms,
        "iterations": fit.iterations,
        "converged": fit.converged,
        "warnings": out.warnings,
    });
    if let Some((area, sd)) = drag_area(config, fit) {
        v["drag_area_m2"] = json!({"value": area, "sd": sd});
    }
    if let Some(peak) = lat_peak {
        v["lateral_accel_peak_ms2"] = peak.into();
    }
    v
}

fn rms_residual(out: &CalibrateOutput) -> f64 {
    let n = out.measured_ms.len().max(1) as f64;
    let ss: f64 = out
        .measured_ms
        .iter()
        .zip(&out.fit.simulated)
        .map(|(m, s)| (m - s).powi(2))
        .sum();
    (ss / n).sqrt()
}

/// C_x A_f and its standard error, when one of the two was fitted.
fn drag_area(config: &Config, fit: &Fit) -> Option<(f64, f64)> {
    let find = |k: &str| {
        fit.estimates
            .iter()
            .find(|e| e.key == k && !matches!(e.status, Status::NotIdentifiable(_)))
    };
    let (cx, af) = (
        config.vehicle.drag_coefficient,
        config.vehicle.frontal_area_m2,
    );
    match (
        find("vehicle.drag_coefficient"),
        find("vehicle.frontal_area_m2"),
    ) {
        (Some(c), None) => Some((c.value * af, c.sd.unwrap_or(f64::NAN) * af)),
        (None, Some(a)) => Some((cx * a.value, cx * a.sd.unwrap_or(f64::NAN))),
        _ => None,
    }
}

/// The human-readable summary lines.
pub fn text(config: &Config, out: &CalibrateOutput) -> Vec<String> {
    let fit = &out.fit;
    let mut lines = vec![format!(
        "calibrate: {} samples ({:?} axis), {} stations over {:.0}–{:.0} m; RMS speed error {:.3} → {:.3} m/s (s = {:.3} m/s) in {} iterations",
        out.telemetry.samples.len(),
        out.telemetry.axis,
        out.stations_m.len(),
        out.stations_m.first().copied().unwrap_or(0.0),
        out.stations_m.last().copied().unwrap_or(0.0),
        fit.rms_start_ms,
        rms_residual(out),
        fit.residual_sd_ms,
        fit.iterations
    )];
    for e in &fit.estimates {
        let line = match (&e.status, e.sd) {
            (Status::NotIdentifiable(_), _) => format!(
                "  {:<32} {:>12}   not identifiable (kept at {})",
                e.key, "-", e.start
            ),
            (status, sd) => format!(
                "  {:<32} {:>12.6} ± {:<10.3e} (was {}){}",
                e.key,
                e.value,
                sd.unwrap_or(f64::NAN),
                e.start,
                if *status == Status::AtBound {
                    "  at its bound"
                } else {
                    ""
                }
            ),
        };
        lines.push(line);
    }
    if let Some((area, sd)) = drag_area(config, fit) {
        lines.push(format!(
            "  {:<32} {area:>12.6} ± {sd:<10.3e}",
            "drag area C_x A_f (m²)"
        ));
    }
    lines
}

/// out/calibrated.toml: the fitted keys by table, each with its standard
/// error, ready to merge into pipeline.toml (or pass as `--set`).
pub fn toml_snippet(out: &CalibrateOutput) -> String {
    let fit = &out.fit;
    let mut text = format!(
        "# evroute calibrate: fitted to {} ({} stations, residual s = {:.3} m/s).\n\
         # Merge these values into pipeline.toml, or pass each as --set table.key=value.\n",
        out.telemetry.path.display(),
        out.stations_m.len(),
        fit.residual_sd_ms
    );
    let mut tables: Vec<&str> = Vec::new();
    for e in &fit.estimates {
        let table = e.key.split('.').next().unwrap_or("");
        if !tables.contains(&table) {
            tables.push(table);
        }
    }
    for table in tables {
        let _ = write!(text, "\n[{table}]\n");
        for e in fit
            .estimates
            .iter()
            .filter(|e| e.key.starts_with(&format!("{table}.")))
        {
            let name = &e.key[table.len() + 1..];
            match (&e.status, e.sd) {
                (Status::NotIdentifiable(_), _) => {
                    let _ = writeln!(
                        text,
                        "# {name} = {}   # not identifiable from this trace: kept",
                        e.start
                    );
                }
                (_, sd) => {
                    let _ = writeln!(
                        text,
                        "{name} = {:?}   # ± {:.3e} (1 sd){}",
                        e.value,
                        sd.unwrap_or(f64::NAN),
                        if e.status == Status::AtBound {
                            ", at its bound"
                        } else {
                            ""
                        }
                    );
                }
            }
        }
    }
    text
}

/// out/calibration.csv: every station with the measured, configured and
/// fitted speeds.
pub fn csv(out: &CalibrateOutput) -> String {
    let mut text = String::from("s_m,v_measured_ms,v_configured_ms,v_fitted_ms,residual_ms\n");
    for (k, s) in out.stations_m.iter().enumerate() {
        let (m, c, f) = (
            out.measured_ms[k],
            out.fit.simulated_start[k],
            out.fit.simulated[k],
        );
        let _ = writeln!(text, "{s:.3},{m:.5},{c:.5},{f:.5},{:.5}", m - f);
    }
    text
}

/// Writes every output file atomically; returns their paths.
pub fn write_all(config: &Config, out: &CalibrateOutput) -> Result<Vec<PathBuf>> {
    let dir = &config.project.out_dir;
    let files = [
        (
            "calibration.json",
            serde_json::to_string_pretty(&summary_json(config, out)).unwrap_or_default() + "\n",
        ),
        ("calibrated.toml", toml_snippet(out)),
        ("calibration.csv", csv(out)),
        (
            "calibration.svg",
            super::plot::svg(
                &out.stations_m,
                &out.measured_ms,
                &out.fit.simulated_start,
                &out.fit.simulated,
            ),
        ),
    ];
    let mut written = Vec::new();
    for (name, text) in files {
        let path = dir.join(name);
        atomic_write(&path, text.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}
