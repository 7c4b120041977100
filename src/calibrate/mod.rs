//! Calibration from telemetry (`evroute calibrate`): a logged run of a
//! known vehicle on the configured road, fitted by least squares on its
//! speed trace.
//!
//! 1. [`telemetry`] reads the log (CSV exports of data loggers, spellings in
//!    [`columns`]; or GPX) into speed against distance, integrating the
//!    speed over time when only time is logged;
//! 2. the measured speed is interpolated to common stations every
//!    `calibrate.station_step_m` along the road ([`stations`]);
//! 3. [`fit`] adjusts the chosen config keys ([`params`]) so the exact
//!    simulator's speed at the stations ([`model`]) matches, by a bounded
//!    Levenberg–Marquardt ([`lm`]); keys the trace does not move, or moves
//!    only in combination, are reported as not identifiable and held;
//!    standard errors are s²(JᵀJ)⁻¹ at the optimum;
//! 4. [`output`] writes out/calibration.json, out/calibrated.toml,
//!    out/calibration.csv and out/calibration.svg ([`plot`]), atomically.
//!
//! The speed trace depends on what limits the car's motion: grip in
//! corners (μ_y, or the driver's lateral limit), grip or the driver's cap in
//! braking, torque, power, drag and rolling resistance in traction. It does
//! not depend on the drivetrain efficiency (it scales battery power only,
//! eq. 27–29), so η_m and η_bat are reported as not identifiable from speed.

pub mod columns;
pub mod driver;
pub mod fit;
pub mod gpx;
pub mod lm;
pub mod model;
pub mod output;
pub mod params;
mod plot;
pub mod stations;
pub mod synthetic;
pub mod telemetry;

use std::path::{Path, PathBuf};

use crate::config::Config;
use crate::error::{Error, Result};
use fit::Fit;
use params::Param;
use telemetry::Telemetry;

/// Everything `evroute calibrate` produced.
#[derive(Debug, Clone)]
pub struct CalibrateOutput {
    /// The log as read.
    pub telemetry: Telemetry,
    /// Road chainage of each station (m).
    pub stations_m: Vec<f64>,
    /// Measured speed at the stations (m/s).
    pub measured_ms: Vec<f64>,
    /// The fit.
    pub fit: Fit,
    /// Remarks (correlations, weak keys, skipped rows).
    pub warnings: Vec<String>,
    /// Files written.
    pub written: Vec<PathBuf>,
}

/// The keys to fit: `fit` if given (`--fit`), else `calibrate.fit`.
pub fn keys(config: &Config, fit: Option<&[String]>) -> Result<Vec<&'static Param>> {
    let list = fit.unwrap_or(&config.calibrate.fit);
    let mut out: Vec<&'static Param> = Vec::new();
    for key in list.iter().filter(|k| !k.trim().is_empty()) {
        let p = Param::by_key(key).map_err(|m| Error::config("calibrate.fit (or --fit)", m))?;
        if !out.contains(&p) {
            out.push(p);
        }
    }
    if out.is_empty() {
        return Err(Error::config(
            "calibrate.fit (or --fit)",
            "no key to fit; name at least one, e.g. --fit track.mu_y",
        ));
    }
    Ok(out)
}

/// Fits `config` to the log at `telemetry` on the table `sections` (or
/// `track.sections`), without writing anything.
pub fn calibrate(
    config: &Config,
    telemetry: &Path,
    sections: Option<&Path>,
    fit_keys: Option<&[String]>,
) -> Result<CalibrateOutput> {
    let keys = keys(config, fit_keys)?;
    let read = crate::sim::stage::load_table(config, sections)?;
    let tel = Telemetry::read(telemetry)?;
    let length_m = read.table.length_m();
    let (stations_m, measured_ms) = stations::compare(&tel, length_m, config)?;
    let fit = fit::fit(config, &read.table, &stations_m, &measured_ms, &keys)?;
    let mut warnings = read.warnings.clone();
    warnings.extend(tel.warnings.iter().cloned());
    warnings.extend(output::remarks(&fit, config.calibrate.correlation_warning));
    Ok(CalibrateOutput {
        telemetry: tel,
        stations_m,
        measured_ms,
        fit,
        warnings,
        written: Vec::new(),
    })
}

/// Runs the stage: [`calibrate`], then write the outputs to `project.out_dir`.
pub fn run(
    config: &Config,
    telemetry: &Path,
    sections: Option<&Path>,
    fit_keys: Option<&[String]>,
) -> Result<CalibrateOutput> {
    let mut out = calibrate(config, telemetry, sections, fit_keys)?;
    out.written = output::write_all(config, &out)?;
    Ok(out)
}
