//! What the `optimize` stage reports of a robust run: the robust and the
//! nominal design over the same scenarios, and the price of robustness.

use serde::Serialize;

use super::chassis::ChassisProblem;
use super::robust::{Scenarios, Spread};
use crate::sim::simulate;
use crate::sim::stage::J_PER_KWH;
use crate::vehicle::Vehicle;

/// One design over the scenarios.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignSpread {
    /// The design variables, in `optimization.variables` order.
    pub design: Vec<(String, f64)>,
    /// m_b (kg).
    pub battery_mass_kg: f64,
    /// t_final in the nominal scenario (s; NaN if it stalls there).
    pub nominal_t_final_s: f64,
    /// e_c in the nominal scenario (kWh).
    pub nominal_e_c_kwh: f64,
    /// t_final over the scenarios (s); absent when a scenario stalls.
    pub t_final_s: Option<Spread>,
    /// e_c over the scenarios (kWh).
    pub e_c_kwh: Option<Spread>,
    /// The ⌈p N⌉-th smallest t_final (s; +inf when it stalls there).
    pub quantile_t_final_s: f64,
    /// The ⌈p N⌉-th smallest e_c (kWh).
    pub quantile_e_c_kwh: f64,
    /// Share of the scenarios finishing within t_ref (the time chance
    /// constraint's share).
    pub share_meeting_t_ref: f64,
    /// Share of the scenarios finishing within t_ref *and* on the usable
    /// energy (jointly; the two chance constraints are separate, so this
    /// can be below p).
    pub share_meeting_target: f64,
    /// Scenarios in which the car stalls.
    pub failed_scenarios: usize,
}

/// `robust` of `out/optimize.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustSummary {
    /// N.
    pub scenarios: usize,
    /// Whether they were listed (`[[uncertainty.scenario]]`) or drawn.
    pub listed: bool,
    /// p.
    pub probability: f64,
    /// k = ⌈p N⌉: the order statistic held to t_ref.
    pub order_statistic: usize,
    /// The robust design.
    pub robust: DesignSpread,
    /// The nominal optimum (the constrained problem without uncertainty).
    pub nominal: DesignSpread,
    /// m_b(robust) − m_b(nominal) (kg).
    pub price_battery_kg: f64,
    /// Mean e_c over the scenarios, robust − nominal (kWh; absent when
    /// the nominal design stalls in a scenario).
    pub price_mean_e_c_kwh: Option<f64>,
    /// e_c in the nominal scenario, robust − nominal (kWh).
    pub price_nominal_e_c_kwh: f64,
}

/// `x` of `problem` over the sample `sc`.
pub fn spread(problem: &ChassisProblem, sc: &Scenarios, x: &[f64]) -> DesignSpread {
    let config = problem.config_for(x);
    let vehicle = Vehicle::from_config(&config);
    let usable = vehicle.usable_energy_j / J_PER_KWH;
    let nominal = simulate(problem.track(), &vehicle, problem.options()).ok();
    let sample = sc.run(&config, problem.options());
    let t_ref = problem.reference_time_s();
    let (t, e) = if sample.drivable() {
        (
            Some(Spread::of(&sample.t_final_s())),
            Some(Spread::of(&sample.e_c_kwh())),
        )
    } else {
        (None, None)
    };
    DesignSpread {
        design: problem
            .keys()
            .iter()
            .cloned()
            .zip(x.iter().copied())
            .collect(),
        battery_mass_kg: config.battery.mass_kg,
        nominal_t_final_s: nominal.as_ref().map_or(f64::NAN, |o| o.t_final_s),
        nominal_e_c_kwh: nominal.as_ref().map_or(f64::NAN, |o| o.e_c_j / J_PER_KWH),
        t_final_s: t,
        e_c_kwh: e,
        quantile_t_final_s: sample.quantile_t_final_s(),
        quantile_e_c_kwh: sample.quantile_e_c_kwh(),
        share_meeting_t_ref: sample.share_meeting(t_ref, f64::INFINITY),
        share_meeting_target: sample.share_meeting(t_ref, usable),
        failed_scenarios: sample.failed(),
    }
}

/// The robust design `x` of `robust` against the nominal optimum `x_nominal`
/// of `nominal`, both over the robust problem's scenarios.
pub fn summary(
    robust: &ChassisProblem,
    x: &[f64],
    nominal: &ChassisProblem,
    x_nominal: &[f64],
) -> RobustSummary {
    let sc = robust
        .scenarios()
        .expect("the robust problem has scenarios");
    let r = spread(robust, sc, x);
    let n = spread(nominal, sc, x_nominal);
    let price_mean_e_c_kwh = match (&r.e_c_kwh, &n.e_c_kwh) {
        (Some(a), Some(b)) => Some(a.mean - b.mean),
        _ => None,
    };
    RobustSummary {
        scenarios: sc.len(),
        listed: sc.listed,
        probability: sc.probability,
        order_statistic: sc.order,
        price_battery_kg: r.battery_mass_kg - n.battery_mass_kg,
        price_mean_e_c_kwh,
        price_nominal_e_c_kwh: r.nominal_e_c_kwh - n.nominal_e_c_kwh,
        robust: r,
        nominal: n,
    }
}
