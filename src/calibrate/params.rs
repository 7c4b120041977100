//! The keys a speed trace can be fitted to: each a config key with the
//! bounds of its validation range (`src/config/validate.rs`).

use crate::config::Config;

/// One fittable config key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// The dotted config key, e.g. `track.mu_y`.
    pub key: &'static str,
    /// Lowest admissible value (the validation range; open bounds are
    /// kept a small step inside).
    pub lower: f64,
    /// Highest admissible value.
    pub upper: f64,
    /// What the key means to the speed trace, for the report.
    pub role: &'static str,
}

/// Every key `calibrate.fit` accepts.
pub const PARAMS: &[Param] = &[
    Param {
        key: "track.mu_x",
        lower: 0.05,
        upper: f64::INFINITY,
        role: "longitudinal grip (traction at low speed, braking below the driver's cap)",
    },
    Param {
        key: "track.mu_y",
        lower: 0.05,
        upper: f64::INFINITY,
        role: "lateral grip (corner speeds, eq. 48)",
    },
    Param {
        key: "vehicle.drag_coefficient",
        lower: 0.0,
        upper: f64::INFINITY,
        role: "C_x (drag area C_x A_f with the frontal area held)",
    },
    Param {
        key: "vehicle.frontal_area_m2",
        lower: 0.0,
        upper: f64::INFINITY,
        role: "A_f (drag area C_x A_f with the drag coefficient held)",
    },
    Param {
        key: "vehicle.rolling_resistance",
        lower: 0.0,
        upper: f64::INFINITY,
        role: "f_r (a constant resistance)",
    },
    Param {
        key: "vehicle.mass_kg",
        lower: 1.0,
        upper: f64::INFINITY,
        role: "m_v (inertia, grade and rolling load)",
    },
    Param {
        key: "powertrain.max_power_kw",
        lower: 1e-3,
        upper: f64::INFINITY,
        role: "p_max at the wheels (acceleration above v_c)",
    },
    Param {
        key: "powertrain.max_torque_nm",
        lower: 1e-3,
        upper: f64::INFINITY,
        role: "T_max (acceleration below v_c)",
    },
    Param {
        key: "powertrain.motor_efficiency",
        lower: 1e-3,
        upper: 1.0,
        role: "η_m (battery power only: a speed trace does not see it)",
    },
    Param {
        key: "battery.discharge_efficiency",
        lower: 1e-3,
        upper: 1.0,
        role: "η_bat (battery power only: a speed trace does not see it)",
    },
    Param {
        key: "driving.max_braking_decel_ms2",
        lower: 0.1,
        upper: f64::INFINITY,
        role: "the driver's braking: the deceleration he uses (eq. 42 cap)",
    },
    Param {
        key: "driving.max_lat_accel_ms2",
        lower: 0.1,
        upper: f64::INFINITY,
        role: "the driver's use of lateral grip: the cornering acceleration he accepts (eq. 48)",
    },
    Param {
        key: "driving.max_long_accel_ms2",
        lower: 0.1,
        upper: f64::INFINITY,
        role: "the driver's use of longitudinal grip in traction and braking (eq. 16, 42)",
    },
];

impl Param {
    /// The parameter of `key`, or a message listing the accepted keys.
    pub fn by_key(key: &str) -> std::result::Result<&'static Param, String> {
        PARAMS.iter().find(|p| p.key == key.trim()).ok_or_else(|| {
            let known: Vec<&str> = PARAMS.iter().map(|p| p.key).collect();
            format!(
                "\"{key}\" cannot be fitted; expected one of {}",
                known.join(", ")
            )
        })
    }

    /// The key's value in `config`.
    pub fn get(&self, config: &Config) -> f64 {
        let mut c = config.clone();
        *slot(&mut c, self.key)
    }

    /// Sets the key's value in `config`.
    pub fn set(&self, config: &mut Config, value: f64) {
        *slot(config, self.key) = value;
    }

    /// `value` moved inside the bounds.
    pub fn clamp(&self, value: f64) -> f64 {
        value.max(self.lower).min(self.upper)
    }
}

/// The field behind a key of [`PARAMS`].
fn slot<'a>(config: &'a mut Config, key: &str) -> &'a mut f64 {
    match key {
        "track.mu_x" => &mut config.track.mu_x,
        "track.mu_y" => &mut config.track.mu_y,
        "driving.max_braking_decel_ms2" => &mut config.driving.max_braking_decel_ms2,
        "driving.max_lat_accel_ms2" => &mut config.driving.max_lat_accel_ms2,
        "driving.max_long_accel_ms2" => &mut config.driving.max_long_accel_ms2,
        other => match config.design_value_mut(other) {
            Some(v) => v,
            // PARAMS lists only keys handled above or design keys.
            None => unreachable!("calibrate parameter {other} has no config field"),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_reads_and_writes_its_config_field() {
        for p in PARAMS {
            let mut c = Config::default();
            let v = p.get(&c);
            assert!(
                v.is_finite() && v >= p.lower && v <= p.upper,
                "{}: {v}",
                p.key
            );
            p.set(&mut c, v * 0.5 + p.lower * 0.5);
            assert_eq!(p.get(&c), v * 0.5 + p.lower * 0.5, "{}", p.key);
        }
        assert!(
            Param::by_key("vehicle.colour")
                .unwrap_err()
                .contains("track.mu_y")
        );
    }
}
