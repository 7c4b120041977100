//! Design under uncertainty (issue 18 item 3): the constrained problem over
//! a seeded sample of scenarios — grip, head wind, payload and the driver's
//! margin — with common random numbers.
//!
//! The sample is drawn once from `[uncertainty].seed` (one ChaCha8 stream
//! per parameter, so changing one distribution leaves the others' draws as
//! they were) and is the same for every design, so a design's figures are a
//! deterministic, continuous function of the design.
//!
//! For N scenarios and probability p the constraint holds the k-th smallest
//! t_final, k = ⌈p N⌉, to t_ref (and the k-th smallest e_c to the usable
//! energy): the empirical p-quantile as an order statistic, not a smoothed
//! one. It says exactly what the sample meets — at least k of the N
//! scenarios finish in t_ref — and with common random numbers it is
//! continuous in the design, smooth except where two scenarios swap order
//! (a kink the refinement's line search tolerates); a smoothed quantile
//! would blur that guarantee for a smoothness the simulator's own kinks
//! (speed caps) do not have either. The objectives are the sample mean of
//! e_c and m_b.
//!
//! A design that stalls in any scenario is undrivable there; its expected
//! e_c is undefined, so it is infeasible, whatever p is.

use std::sync::Arc;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use crate::config::{Config, Drive, ScenarioValues, UncertaintyConfig};
use crate::error::{Error, Result};
use crate::sim::stage::J_PER_KWH;
use crate::sim::{Options, simulate};
use crate::track::Track;
use crate::vehicle::Vehicle;

/// The sample of scenarios and the tracks they drive.
#[derive(Debug, Clone)]
pub struct Scenarios {
    /// The scenarios, in sample order.
    pub values: Vec<ScenarioValues>,
    tracks: Vec<Track>,
    /// p.
    pub probability: f64,
    /// k = ⌈p N⌉ (1-based).
    pub order: usize,
    /// Whether the scenarios were listed (`[[uncertainty.scenario]]`)
    /// rather than drawn.
    pub listed: bool,
}

/// k = ⌈p N⌉, at least 1 (p N within 1e-9 of an integer counts as it).
pub fn order_statistic(probability: f64, n: usize) -> usize {
    let pn = probability * n as f64;
    ((pn - 1e-9).ceil() as usize).clamp(1, n.max(1))
}

/// The scenarios of `[uncertainty]`: the list, or N draws from the seed.
pub fn draw(u: &UncertaintyConfig) -> Vec<ScenarioValues> {
    if !u.scenario.is_empty() {
        return u.scenario.clone();
    }
    let n = u.scenarios;
    let column = |stream: u64, d: &crate::config::Distribution| -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(u.seed);
        rng.set_stream(stream);
        (0..n)
            .map(|_| {
                let u1 = rng.random::<f64>();
                let u2 = rng.random::<f64>();
                d.draw(u1, u2)
            })
            .collect()
    };
    let grip = column(0, &u.grip);
    let wind = column(1, &u.wind);
    let payload = column(2, &u.payload);
    let driver = column(3, &u.driver);
    (0..n)
        .map(|k| ScenarioValues {
            grip_rel: grip[k],
            wind_ms: wind[k],
            payload_kg: payload[k],
            driver_rel: driver[k],
        })
        .collect()
}

impl Scenarios {
    /// The sample of `config.uncertainty` on `track`; every scenario is
    /// checked (grip > 0, no wheelie, positive mass, |wind| ≤ 100 m/s).
    pub fn new(config: &Config, track: &Track) -> Result<Self> {
        let u = &config.uncertainty;
        Self::from_values(
            config,
            track,
            draw(u),
            u.probability,
            !u.scenario.is_empty(),
        )
    }

    /// A sample of given scenarios (e.g. a fresh one for an out-of-sample
    /// check).
    pub fn from_values(
        config: &Config,
        track: &Track,
        values: Vec<ScenarioValues>,
        probability: f64,
        listed: bool,
    ) -> Result<Self> {
        let v = &config.vehicle;
        let mut tracks = Vec::with_capacity(values.len());
        for (k, s) in values.iter().enumerate() {
            // A listed scenario's own field, or the distribution drawn from.
            let key = |f: &str| {
                if listed {
                    let field = match f {
                        "grip" => "grip_rel",
                        "wind" => "wind_ms",
                        _ => "payload_kg",
                    };
                    format!("uncertainty.scenario[{k}].{field}")
                } else {
                    format!("uncertainty.{f}")
                }
            };
            let scale = s.grip_rel * s.driver_rel;
            if !(scale.is_finite() && scale > 0.0) {
                return Err(Error::config(
                    key("grip"),
                    format!(
                        "scenario {k} has grip × driver multiplier {scale}: expected > 0; narrow the grip or driver distribution"
                    ),
                ));
            }
            if !(s.wind_ms.is_finite() && s.wind_ms.abs() <= 100.0) {
                return Err(Error::config(
                    key("wind"),
                    format!(
                        "scenario {k} has a head wind of {} m/s: expected within [-100, 100]",
                        s.wind_ms
                    ),
                ));
            }
            if !(v.mass_kg + s.payload_kg > 0.0) {
                return Err(Error::config(
                    key("payload"),
                    format!(
                        "scenario {k} has a payload of {} kg, leaving no mass of the vehicle ({} kg): expected payload > −vehicle.mass_kg",
                        s.payload_kg, v.mass_kg
                    ),
                ));
            }
            let mut t = track.clone();
            for sec in &mut t.sections {
                sec.mu_x *= scale;
                sec.mu_y *= scale;
                if v.drive == Drive::Rear && sec.mu_x * v.cg_height_m / v.wheelbase_m >= 0.95 {
                    return Err(Error::config(
                        key("grip"),
                        format!(
                            "scenario {k} gives section {} mu_x = {:.3}, at which the rear-driven car would wheelie (mu_x h / L ≥ 0.95): narrow the grip distribution",
                            sec.id, sec.mu_x
                        ),
                    ));
                }
            }
            tracks.push(t);
        }
        if values.is_empty() {
            return Err(Error::config(
                "uncertainty.scenarios",
                "no scenarios: give a count ≥ 1 or list [[uncertainty.scenario]]",
            ));
        }
        let order = order_statistic(probability, values.len());
        Ok(Scenarios {
            values,
            tracks,
            probability,
            order,
            listed,
        })
    }

    /// Number of scenarios.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether the sample is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Simulates the design `design` (a full config) in every scenario, in
    /// parallel; the result is in sample order whatever the thread count.
    pub fn run(&self, design: &Config, opts: &Options) -> Sample {
        let runs: Vec<Option<(f64, f64)>> = (0..self.len())
            .into_par_iter()
            .map(|k| {
                let s = &self.values[k];
                let mut c = design.clone();
                c.vehicle.mass_kg += s.payload_kg;
                c.track.head_wind_ms = s.wind_ms;
                let out = simulate(&self.tracks[k], &Vehicle::from_config(&c), opts).ok()?;
                Some((out.t_final_s, out.e_c_j / J_PER_KWH))
            })
            .collect();
        Sample {
            runs,
            order: self.order,
        }
    }
}

/// What the scenarios gave one design.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// (t_final s, e_c kWh) per scenario; `None` where the car stalls.
    pub runs: Vec<Option<(f64, f64)>>,
    order: usize,
}

impl Sample {
    /// Whether every scenario could be driven.
    pub fn drivable(&self) -> bool {
        self.runs.iter().all(Option::is_some)
    }

    /// Scenarios the car cannot drive.
    pub fn failed(&self) -> usize {
        self.runs.iter().filter(|r| r.is_none()).count()
    }

    fn column(&self, i: usize) -> Vec<f64> {
        self.runs
            .iter()
            .map(|r| r.map_or(f64::INFINITY, |v| if i == 0 { v.0 } else { v.1 }))
            .collect()
    }

    /// The t_final of every scenario (s; +inf where it stalls).
    pub fn t_final_s(&self) -> Vec<f64> {
        self.column(0)
    }

    /// The e_c of every scenario (kWh; +inf where it stalls).
    pub fn e_c_kwh(&self) -> Vec<f64> {
        self.column(1)
    }

    /// The k-th smallest t_final (s).
    pub fn quantile_t_final_s(&self) -> f64 {
        kth(&self.t_final_s(), self.order)
    }

    /// The k-th smallest e_c (kWh).
    pub fn quantile_e_c_kwh(&self) -> f64 {
        kth(&self.e_c_kwh(), self.order)
    }

    /// The sample mean of e_c (kWh), summed in sample order.
    pub fn mean_e_c_kwh(&self) -> f64 {
        let e = self.e_c_kwh();
        e.iter().sum::<f64>() / e.len() as f64
    }

    /// Share of the scenarios that finish within `t_ref_s` on at most
    /// `usable_kwh` (both to the refinement's feasibility tolerance, 1e-6
    /// relative); `usable_kwh = +inf` counts the time alone.
    pub fn share_meeting(&self, t_ref_s: f64, usable_kwh: f64) -> f64 {
        let met = self
            .runs
            .iter()
            .filter(|r| {
                r.is_some_and(|(t, e)| {
                    t <= t_ref_s * (1.0 + FEASIBILITY) && e <= usable_kwh * (1.0 + FEASIBILITY)
                })
            })
            .count();
        met as f64 / self.runs.len() as f64
    }
}

/// Relative tolerance of a met limit: the refinement's (finish.rs
/// `figures_meet`).
pub const FEASIBILITY: f64 = 1e-6;

/// The k-th smallest (1-based) of `values`.
pub fn kth(values: &[f64], k: usize) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v[k.clamp(1, v.len()) - 1]
}

/// Mean, standard deviation and 5/50/95 % points of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Sample mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1 in the denominator; 0 for n = 1).
    pub sd: f64,
    /// 5 % point (linear between order statistics, Hyndman–Fan type 7).
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95 % point.
    pub p95: f64,
}

impl Spread {
    /// The spread of `values` (all finite).
    pub fn of(values: &[f64]) -> Spread {
        let n = values.len();
        let mean = values.iter().sum::<f64>() / n as f64;
        let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
        let sd = if n > 1 {
            (ss / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let at = |q: f64| {
            let h = (n - 1) as f64 * q;
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            v[lo] + (h - lo as f64) * (v[hi] - v[lo])
        };
        Spread {
            mean,
            sd,
            p5: at(0.05),
            p50: at(0.5),
            p95: at(0.95),
        }
    }
}

/// A shared sample (the problem is cloned per refinement start).
pub type SharedScenarios = Arc<Scenarios>;
