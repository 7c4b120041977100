//! `[calibrate]`: fitting the vehicle and driver keys to a logged run
//! (`evroute calibrate`, [`crate::calibrate`]).

use serde::{Deserialize, Serialize};

/// `[calibrate]`: which keys to fit and how the speed trace is compared.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrateConfig {
    /// The config keys to fit (`--fit` replaces the list). Those the trace
    /// turns out not to depend on are reported as not identifiable and kept
    /// at their configured values.
    pub fit: Vec<String>,
    /// Spacing of the common stations the measured and simulated speeds are
    /// compared at (m).
    pub station_step_m: f64,
    /// Chainage of the road (from the table's start) at the log's first
    /// distance; with a time-only log, where its first sample is.
    pub start_m: f64,
    /// Stations closer than this to the road's start or end, or to a stop,
    /// are left out (m): the log's zero and the launch are the least certain.
    pub trim_m: f64,
    /// |correlation| above which two fitted keys are reported as not
    /// separately identifiable.
    pub correlation_warning: f64,
    /// Levenberg–Marquardt iterations at most.
    pub max_iterations: usize,
}

impl Default for CalibrateConfig {
    fn default() -> Self {
        Self {
            fit: vec![
                "track.mu_x".into(),
                "track.mu_y".into(),
                "vehicle.drag_coefficient".into(),
                "vehicle.rolling_resistance".into(),
                "driving.max_braking_decel_ms2".into(),
            ],
            station_step_m: 5.0,
            start_m: 0.0,
            trim_m: 0.0,
            correlation_warning: 0.95,
            max_iterations: 60,
        }
    }
}
