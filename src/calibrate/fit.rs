//! The calibration fit: least squares of simulated against measured speed
//! at common stations, over the chosen config keys; which of them the trace
//! identifies; standard errors s²(JᵀJ)⁻¹ and correlations at the optimum.

use nalgebra::DMatrix;

use super::lm::{self, Residuals};
use super::model::speeds_at;
use super::params::Param;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::track::SectionTable;

/// RMS speed change (m/s) of a 1 % change below which the trace is taken
/// not to depend on a key at all.
const NO_EFFECT_MS: f64 = 1e-5;
/// Smallest singular value of the column-normalized Jacobian, relative to
/// the largest, below which keys are not separately identifiable.
const RANK_TOLERANCE: f64 = 1e-5;

/// What became of a key of the fit.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Fitted, with a standard error.
    Fitted,
    /// Fitted, but the optimum lies on the key's bound: its standard error
    /// describes the curvature there, not a two-sided interval.
    AtBound,
    /// Not identifiable from this trace (why); held at its configured value.
    NotIdentifiable(String),
}

/// One key's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The config key.
    pub key: &'static str,
    /// What it does to the speed trace.
    pub role: &'static str,
    /// Its configured value (the start of the fit).
    pub start: f64,
    /// The fitted value (the configured one when not identifiable).
    pub value: f64,
    /// Standard error; `None` when not identifiable.
    pub sd: Option<f64>,
    /// Fitted, at a bound, or not identifiable.
    pub status: Status,
    /// RMS speed change of a 1 % change of the key, at the optimum (m/s).
    pub sensitivity_ms_per_pct: f64,
}

/// The correlation of two fitted keys' estimates.
#[derive(Debug, Clone, PartialEq)]
pub struct Correlation {
    /// First key.
    pub a: &'static str,
    /// Second key.
    pub b: &'static str,
    /// ρ.
    pub rho: f64,
}

/// The whole fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// Every requested key.
    pub estimates: Vec<Estimate>,
    /// Correlations of every pair of fitted keys.
    pub correlations: Vec<Correlation>,
    /// Simulated speed at the stations with the fitted values (m/s).
    pub simulated: Vec<f64>,
    /// Simulated speed with the configured values (m/s).
    pub simulated_start: Vec<f64>,
    /// s, the residual standard deviation (m/s): √(RSS / (n − p)).
    pub residual_sd_ms: f64,
    /// RMS of measured − simulated before the fit (m/s).
    pub rms_start_ms: f64,
    /// Levenberg–Marquardt iterations (all rounds).
    pub iterations: usize,
    /// Whether the last round converged within `calibrate.max_iterations`.
    pub converged: bool,
}

/// The least-squares problem over the active keys.
struct Problem<'a> {
    base: &'a Config,
    table: &'a SectionTable,
    stations: &'a [f64],
    measured: &'a [f64],
    params: Vec<&'static Param>,
    scales: Vec<f64>,
}

impl Problem<'_> {
    fn config_at(&self, x: &[f64]) -> Config {
        let mut c = self.base.clone();
        for ((p, s), v) in self.params.iter().zip(&self.scales).zip(x) {
            p.set(&mut c, v * s);
        }
        c
    }
}

impl Residuals for Problem<'_> {
    fn residuals(&self, x: &[f64]) -> Result<Vec<f64>> {
        let config = self.config_at(x);
        config.validate()?;
        let v = speeds_at(&config, self.table, self.stations)?;
        Ok(v.iter().zip(self.measured).map(|(s, m)| s - m).collect())
    }

    fn bounds(&self) -> Vec<(f64, f64)> {
        self.params
            .iter()
            .zip(&self.scales)
            .map(|(p, s)| (p.lower / s, p.upper / s))
            .collect()
    }
}

/// Fits `keys` of `base` to the `measured` speeds at `stations_m`.
pub fn fit(
    base: &Config,
    table: &SectionTable,
    stations_m: &[f64],
    measured_ms: &[f64],
    keys: &[&'static Param],
) -> Result<Fit> {
    let n = stations_m.len();
    let simulated_start = speeds_at(base, table, stations_m)?;
    let rms_start_ms = rms(&simulated_start, measured_ms);
    let mut estimates: Vec<Estimate> = keys
        .iter()
        .map(|p| {
            let start = p.get(base);
            Estimate {
                key: p.key,
                role: p.role,
                start,
                value: start,
                sd: None,
                status: Status::Fitted,
                sensitivity_ms_per_pct: 0.0,
            }
        })
        .collect();
    for e in estimates.iter_mut().filter(|e| !e.start.is_finite()) {
        e.status = Status::NotIdentifiable(format!(
            "configured as {}: give {} a finite starting value to fit it",
            e.start, e.key
        ));
    }
    let mut iterations = 0;
    // Each round fits the keys still active; a key the trace does not move,
    // or one only a combination with others is identified, is held and the
    // rest refitted.
    for _round in 0..=keys.len() {
        let active: Vec<usize> = (0..keys.len())
            .filter(|&i| estimates[i].status == Status::Fitted)
            .collect();
        if active.is_empty() {
            // Nothing the trace identifies: the configured run is the answer.
            let rss: f64 = simulated_start
                .iter()
                .zip(measured_ms)
                .map(|(a, b)| (a - b).powi(2))
                .sum();
            return Ok(Fit {
                estimates,
                correlations: Vec::new(),
                simulated: simulated_start.clone(),
                simulated_start,
                residual_sd_ms: (rss / n as f64).sqrt(),
                rms_start_ms,
                iterations,
                converged: true,
            });
        }
        if n <= active.len() {
            return Err(Error::Argument {
                what: "calibrate stations",
                message: format!(
                    "{n} stations for {} keys: a fit needs more stations than keys; lower calibrate.station_step_m or log a longer run",
                    active.len()
                ),
            });
        }
        let problem = Problem {
            base,
            table,
            stations: stations_m,
            measured: measured_ms,
            params: active.iter().map(|&i| keys[i]).collect(),
            scales: active
                .iter()
                .map(|&i| {
                    let v = estimates[i].start.abs();
                    if v > 0.0 { v } else { 1.0 }
                })
                .collect(),
        };
        let x0: Vec<f64> = active
            .iter()
            .zip(&problem.scales)
            .map(|(&i, s)| estimates[i].start / s)
            .collect();
        // Keys with no effect at the start are held before any iteration.
        let r0 = problem.residuals(&x0)?;
        let j0 = lm::jacobian(&problem, &x0, &r0)?;
        let norms0: Vec<f64> = (0..active.len()).map(|c| j0.column(c).norm()).collect();
        for (k, &i) in active.iter().enumerate() {
            estimates[i].sensitivity_ms_per_pct = 0.01 * norms0[k] / (n as f64).sqrt();
        }
        if hold_no_effect(&mut estimates, &active) {
            continue;
        }
        let sol = lm::solve(&problem, &x0, base.calibrate.max_iterations)?;
        iterations += sol.iterations;
        let j = &sol.jacobian;
        let norms: Vec<f64> = (0..active.len()).map(|c| j.column(c).norm()).collect();
        for (k, &i) in active.iter().enumerate() {
            estimates[i].value = sol.x[k] * problem.scales[k];
            estimates[i].sensitivity_ms_per_pct = 0.01 * norms[k] / (n as f64).sqrt();
        }
        if hold_unidentifiable(&mut estimates, &active, j, &norms) {
            continue;
        }
        let p = active.len();
        let dof = (n - p) as f64;
        let residual_sd_ms = (sol.residuals.iter().map(|r| r * r).sum::<f64>() / dof).sqrt();
        let jtj = j.transpose() * j;
        let Some(inv) = jtj.try_inverse() else {
            return Err(Error::Numerical {
                what: "calibrate",
                message: "JᵀJ is singular after the identifiability checks".into(),
            });
        };
        let cov = inv * (residual_sd_ms * residual_sd_ms);
        let mut correlations = Vec::new();
        for (a, &ia) in active.iter().enumerate() {
            estimates[ia].sd = Some(problem.scales[a] * cov[(a, a)].max(0.0).sqrt());
            let (lo, hi) = problem.bounds()[a];
            if (sol.x[a] - lo).abs() < 1e-9 || (hi - sol.x[a]).abs() < 1e-9 {
                estimates[ia].status = Status::AtBound;
            }
            for (b, &ib) in active.iter().enumerate().skip(a + 1) {
                let rho = cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt();
                correlations.push(Correlation {
                    a: keys[ia].key,
                    b: keys[ib].key,
                    rho,
                });
            }
        }
        let simulated: Vec<f64> = sol
            .residuals
            .iter()
            .zip(measured_ms)
            .map(|(r, m)| r + m)
            .collect();
        return Ok(Fit {
            estimates,
            correlations,
            simulated,
            simulated_start,
            residual_sd_ms,
            rms_start_ms,
            iterations,
            converged: sol.converged,
        });
    }
    Err(Error::Numerical {
        what: "calibrate",
        message: "the identifiability rounds did not settle".into(),
    })
}

/// Marks keys the Jacobian shows the trace cannot identify: those with no
/// effect, then all but one of a group only identified together. Returns
/// whether any was held (the fit must be redone without them).
fn hold_unidentifiable(
    estimates: &mut [Estimate],
    active: &[usize],
    j: &DMatrix<f64>,
    norms: &[f64],
) -> bool {
    if hold_no_effect(estimates, active) {
        return true;
    }
    // Column-normalized, so the singular values compare directions only.
    let mut jn = j.clone();
    for (c, &norm) in norms.iter().enumerate() {
        jn.column_mut(c).unscale_mut(norm);
    }
    let svd = jn.svd(false, true);
    let Some(v_t) = svd.v_t else {
        return false;
    };
    let sv = &svd.singular_values;
    let (mut kmin, mut smax) = (0, 0.0f64);
    for (k, &s) in sv.iter().enumerate() {
        smax = smax.max(s);
        if s < sv[kmin] {
            kmin = k;
        }
    }
    if sv[kmin] >= RANK_TOLERANCE * smax {
        return false;
    }
    // The keys that move together along the null direction.
    let null = v_t.row(kmin);
    let group: Vec<usize> = (0..active.len()).filter(|&c| null[c].abs() > 0.2).collect();
    let Some(&keep) = group
        .iter()
        .max_by(|&&a, &&b| norms[a].total_cmp(&norms[b]))
    else {
        return false;
    };
    for &c in group.iter().filter(|&&c| c != keep) {
        let i = active[c];
        estimates[i].status = Status::NotIdentifiable(format!(
            "not separately identifiable from {}: the trace fixes only their combination; held at the configured value",
            estimates[active[keep]].key
        ));
        estimates[i].value = estimates[i].start;
    }
    true
}

/// Holds the active keys whose sensitivity shows no effect on the trace.
fn hold_no_effect(estimates: &mut [Estimate], active: &[usize]) -> bool {
    let mut held = false;
    for &i in active {
        if estimates[i].sensitivity_ms_per_pct < NO_EFFECT_MS {
            estimates[i].status = Status::NotIdentifiable(format!(
                "the trace does not depend on it (a 1 % change moves the speeds by {:.1e} m/s RMS): {}",
                estimates[i].sensitivity_ms_per_pct, estimates[i].role
            ));
            estimates[i].value = estimates[i].start;
            held = true;
        }
    }
    held
}

fn rms(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().max(1) as f64;
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n).sqrt()
}
