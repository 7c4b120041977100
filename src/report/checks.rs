//! Checks of the chosen design that the report and the terminal both show.

use std::path::Path;

use crate::config::Config;
use crate::sim::stage::J_PER_KWH;
use crate::vehicle::Vehicle;

/// The chosen design's energy against its battery.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryCheck {
    /// e_c of the design on the road (kWh), eq. 59.
    pub e_c_kwh: f64,
    /// e_b = m_b β, stored (kWh), eq. 2.
    pub e_b_kwh: f64,
    /// e_b · battery.usable_fraction (kWh): the constrained formulation's
    /// bound on e_c.
    pub usable_kwh: f64,
    /// battery.usable_fraction of the design.
    pub usable_fraction: f64,
}

impl BatteryCheck {
    /// For `design` consuming `e_c_kwh`.
    pub fn new(design: &Config, e_c_kwh: f64) -> Self {
        let v = Vehicle::from_config(design);
        BatteryCheck {
            e_c_kwh,
            e_b_kwh: v.stored_energy_j / J_PER_KWH,
            usable_kwh: v.usable_energy_j / J_PER_KWH,
            usable_fraction: design.battery.usable_fraction,
        }
    }

    /// The design uses more than its usable battery energy.
    pub fn short(&self) -> bool {
        // The refinement lands on e_c = usable energy to its feasibility
        // tolerance (1e-6 relative): that design finishes.
        self.e_c_kwh > self.usable_kwh * (1.0 + 1e-6)
    }

    /// The warning line when [`Self::short`].
    pub fn warning(&self) -> Option<String> {
        self.short().then(|| {
            format!(
                "the chosen design cannot finish on its own battery: e_c {:.3} kWh exceeds its usable energy {:.3} kWh (e_b {:.3} kWh x battery.usable_fraction {}); pick a design with a heavier battery from pareto.csv, or set optimization.formulation = \"constrained\" (e_c within the usable energy)",
                self.e_c_kwh, self.usable_kwh, self.e_b_kwh, self.usable_fraction
            )
        })
    }
}

/// The check of the design in `out_dir` (design.toml, and e_c as the last
/// energy of design_trace.csv); `None` when either is missing or unreadable.
pub fn design_battery(out_dir: &Path) -> Option<BatteryCheck> {
    let design = Config::load_unresolved(&out_dir.join("design.toml"), &[]).ok()?;
    let trace = super::columns(&out_dir.join("design_trace.csv"), &["energy_j"]).ok()?;
    let e_c_j = *trace.first()?.last()?;
    Some(BatteryCheck::new(&design, e_c_j / J_PER_KWH))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// e_b = m_b β (eq. 2), usable = e_b · usable_fraction; flagged only
    /// above the usable energy.
    #[test]
    fn flags_a_design_beyond_its_usable_energy() {
        let mut c = Config::default();
        c.battery.mass_kg = 15.34;
        c.battery.energy_density_wh_per_kg = 128.0;
        c.battery.usable_fraction = 0.9;
        let e_b = 15.34 * 0.128;
        let ok = BatteryCheck::new(&c, 0.9 * e_b * (1.0 - 1e-9));
        assert!((ok.e_b_kwh - e_b).abs() < 1e-12);
        assert!((ok.usable_kwh - 0.9 * e_b).abs() < 1e-12);
        assert!(!ok.short() && ok.warning().is_none());
        let short = BatteryCheck::new(&c, 2.114);
        let w = short.warning().expect("2.114 kWh > 1.767 kWh usable");
        assert!(
            w.contains("2.114") && w.contains("1.767") && w.contains("1.964"),
            "{w}"
        );
    }
}
