//! `[uncertainty]`: design under uncertainty (issue 18 item 3). Grip, wind,
//! payload and the driver's margin as distributions or a list of scenarios;
//! the robust constrained problem (`opt::robust`) meets t_ref with
//! probability `probability` on the seeded sample and minimizes the expected
//! e_c.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A parameter's distribution: `{ normal = { mean, sd } }` or
/// `{ uniform = { lo, hi } }`. For the relative parameters (grip, driver)
/// the values are multipliers and may be spelled `mean_rel` / `sd_rel`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum Distribution {
    /// Normal with mean `mean` and standard deviation `sd` (sd = 0: fixed).
    Normal {
        /// Mean.
        #[serde(alias = "mean_rel")]
        mean: f64,
        /// Standard deviation (≥ 0).
        #[serde(alias = "sd_rel")]
        sd: f64,
    },
    /// Uniform on [lo, hi] (lo = hi: fixed).
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end (≥ lo).
        hi: f64,
    },
}

impl Distribution {
    /// A distribution that always gives `value`.
    pub fn fixed(value: f64) -> Self {
        Distribution::Normal {
            mean: value,
            sd: 0.0,
        }
    }

    /// The value for two independent uniforms in [0, 1) (Box–Muller for the
    /// normal; the uniform uses `u1` only), so every distribution consumes
    /// the same two numbers per scenario.
    pub fn draw(&self, u1: f64, u2: f64) -> f64 {
        match *self {
            Distribution::Normal { mean, sd } => {
                if sd == 0.0 {
                    return mean;
                }
                let r = (-2.0 * (1.0 - u1).ln()).sqrt();
                mean + sd * r * (2.0 * std::f64::consts::PI * u2).cos()
            }
            Distribution::Uniform { lo, hi } => lo + (hi - lo) * u1,
        }
    }

    fn check(&self, key: &str) -> Result<()> {
        let ok = match *self {
            Distribution::Normal { mean, sd } => mean.is_finite() && sd.is_finite() && sd >= 0.0,
            Distribution::Uniform { lo, hi } => lo.is_finite() && hi.is_finite() && lo <= hi,
        };
        if ok {
            Ok(())
        } else {
            Err(Error::config(
                format!("uncertainty.{key}"),
                format!(
                    "got {self:?}: expected finite values with sd ≥ 0 ({{ normal = {{ mean = …, sd = … }} }}) or lo ≤ hi ({{ uniform = {{ lo = …, hi = … }} }})"
                ),
            ))
        }
    }
}

/// One explicit scenario of `[[uncertainty.scenario]]`; absent fields are
/// nominal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioValues {
    /// Grip multiplier on every section's μ_x and μ_y.
    pub grip_rel: f64,
    /// Head wind along the route (m/s; negative: tail wind).
    pub wind_ms: f64,
    /// Extra mass carried (kg).
    pub payload_kg: f64,
    /// The driver's margin: the multiplier on the share of the grip the
    /// driver uses (applies to μ_x and μ_y with the grip's).
    pub driver_rel: f64,
}

impl Default for ScenarioValues {
    fn default() -> Self {
        ScenarioValues {
            grip_rel: 1.0,
            wind_ms: 0.0,
            payload_kg: 0.0,
            driver_rel: 1.0,
        }
    }
}

/// `[uncertainty]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UncertaintyConfig {
    /// Optimize the robust problem (and the nominal one, for the price of
    /// robustness). Default false: the optimization as without this table.
    pub enabled: bool,
    /// Scenarios drawn from the distributions (ignored when `scenario`
    /// lists them).
    pub scenarios: usize,
    /// Seed of the draws (common random numbers: the same scenarios for
    /// every design).
    pub seed: u64,
    /// Probability p with which t_final ≤ t_ref (and e_c ≤ the usable
    /// energy) must hold: the ⌈p N⌉-th smallest of the N scenarios' values
    /// is held to the limit.
    pub probability: f64,
    /// Grip multiplier (relative to each section's μ).
    pub grip: Distribution,
    /// Head wind along the route (m/s).
    pub wind: Distribution,
    /// Payload (kg).
    pub payload: Distribution,
    /// Driver's margin: multiplier on the grip the driver uses.
    pub driver: Distribution,
    /// Explicit scenarios; when given, they are the sample (no draws).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub scenario: Vec<ScenarioValues>,
}

impl Default for UncertaintyConfig {
    fn default() -> Self {
        UncertaintyConfig {
            enabled: false,
            scenarios: 64,
            seed: 7,
            probability: 0.95,
            grip: Distribution::fixed(1.0),
            wind: Distribution::fixed(0.0),
            payload: Distribution::fixed(0.0),
            driver: Distribution::fixed(1.0),
            scenario: Vec::new(),
        }
    }
}

impl UncertaintyConfig {
    /// Whether this is the default table (then it is left out of the
    /// serialized config, so that runs without it write the same bytes).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The distributions' keys.
    pub const DISTRIBUTION_KEYS: [&'static str; 4] = ["grip", "wind", "payload", "driver"];

    /// Checks ranges (only when enabled: a disabled table is never used).
    pub fn validate(&self) -> Result<()> {
        if !self.enabled {
            return Ok(());
        }
        if !(self.probability > 0.0 && self.probability <= 1.0) {
            return Err(Error::config(
                "uncertainty.probability",
                format!(
                    "got {}: expected a probability in (0, 1], e.g. 0.95",
                    self.probability
                ),
            ));
        }
        if self.scenario.is_empty() && !(1..=100_000).contains(&self.scenarios) {
            return Err(Error::config(
                "uncertainty.scenarios",
                format!(
                    "got {}: expected a count of scenarios in 1..=100000, e.g. 64",
                    self.scenarios
                ),
            ));
        }
        for (key, d) in Self::DISTRIBUTION_KEYS.iter().zip([
            &self.grip,
            &self.wind,
            &self.payload,
            &self.driver,
        ]) {
            d.check(key)?;
        }
        for (k, s) in self.scenario.iter().enumerate() {
            let bad = |f: &str, what: &str, v: f64| {
                Err(Error::config(
                    format!("uncertainty.scenario[{k}].{f}"),
                    format!("got {v}: expected {what}"),
                ))
            };
            if !(s.grip_rel.is_finite() && s.grip_rel > 0.0) {
                return bad("grip_rel", "a grip multiplier > 0, e.g. 0.8", s.grip_rel);
            }
            if !(s.driver_rel.is_finite() && s.driver_rel > 0.0) {
                return bad("driver_rel", "a multiplier > 0, e.g. 0.9", s.driver_rel);
            }
            if !(s.wind_ms.is_finite() && s.wind_ms.abs() <= 100.0) {
                return bad(
                    "wind_ms",
                    "a head wind in m/s within [-100, 100]",
                    s.wind_ms,
                );
            }
            if !s.payload_kg.is_finite() {
                return bad("payload_kg", "a finite mass in kg", s.payload_kg);
            }
        }
        Ok(())
    }

    /// A table with every key present (for the key check of files and
    /// `--set` overrides, which the default tree omits).
    pub fn key_template() -> Self {
        UncertaintyConfig {
            scenario: vec![ScenarioValues::default()],
            ..Self::default()
        }
    }
}
