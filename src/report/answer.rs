//! What the answer costs, from `out/optimize.json`: the active
//! constraints' multipliers, the figures derived from them, and the
//! sensitivity to every fixed parameter, largest elasticities first.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

use super::escape;
use super::fmt::{MISSING, fixed, key_unit, sig, with_unit};

/// The optimize stage's summary, when `out/optimize.json` is readable
/// (older outputs lack it).
pub fn load(out_dir: &Path) -> Option<Value> {
    let text = std::fs::read_to_string(out_dir.join("optimize.json")).ok()?;
    serde_json::from_str(&text).ok()
}

fn num(v: &Value, show: impl Fn(f64) -> String) -> String {
    v.as_f64().map_or_else(|| MISSING.to_string(), show)
}

/// A constraint's value with its unit: t_final in s to 0.01 s, e_c in kWh
/// to 4 digits, a variable's bound in its key's unit.
fn constraint_value(constraint: &str, v: &Value) -> String {
    let first = constraint.split_whitespace().next().unwrap_or("");
    match first {
        "t_final" => num(v, |x| format!("{} s", fixed(x, 2))),
        "e_c" => num(v, |x| format!("{} kWh", sig(x, 4))),
        key => num(v, |x| with_unit(&sig(x, 4), key_unit(key))),
    }
}

/// The cost section: constraints with the value of relaxing each, and the
/// derived figures.
pub fn cost_section(summary: &Value) -> String {
    let mut h = String::new();
    let cost = &summary["cost"];
    let Some(rows) = cost["constraints"].as_array() else {
        h.push_str("<p>No refined design: no multipliers (the sensitivities below are of the design held fixed).</p>");
        return h;
    };
    h.push_str(
        "<table><tr><th>constraint</th><th>binds</th><th>value</th><th>limit</th>\
         <th>relaxing it by</th><th>changes the optimal e_c by</th></tr>",
    );
    for r in rows {
        let name = r["constraint"].as_str().unwrap_or("");
        let _ = write!(
            h,
            "<tr><th>{}</th><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(name),
            if r["active"].as_bool() == Some(true) {
                "yes"
            } else {
                "no"
            },
            constraint_value(name, &r["value"]),
            constraint_value(name, &r["limit"]),
            escape(r["unit"].as_str().unwrap_or("")),
            num(&r["value_of_relaxing_wh"], |x| format!("{} Wh", sig(x, 4)))
        );
    }
    h.push_str("</table>");
    let _ = write!(
        h,
        "<p>One more second of t_ref saves {} Wh of e_c ({} s of t_ref per Wh) and changes the optimal battery by {} kg; \
         0.1 more grip (μ_x and μ_y) changes the optimal e_c by {} Wh and the design's t_final by {} s.</p>",
        num(&cost["de_c_dt_ref_wh_per_s"], |x| fixed(-x, 1)),
        num(&cost["dt_ref_de_c_s_per_wh"], |x| sig(x, 3)),
        num(&cost["dm_b_dt_ref_kg_per_s"], |x| sig(x, 3)),
        num(&cost["de_c_per_0_1_grip_wh"], |x| fixed(x, 1)),
        num(&cost["dt_per_0_1_grip_s"], |x| fixed(x, 2))
    );
    h
}

/// Below this every elasticity of a parameter is "no effect" (% per %).
const NO_EFFECT: f64 = 5e-4;

const ELASTICITIES: [&str; 4] = [
    "e_c_pct_per_pct",
    "t_final_pct_per_pct",
    "optimal_e_c_pct_per_pct",
    "optimal_battery_mass_pct_per_pct",
];

/// The largest |elasticity| of a sensitivity row; `None` when none was
/// evaluated (a value of 0 or a non-finite one has no % change).
fn largest(row: &Value) -> Option<f64> {
    ELASTICITIES
        .iter()
        .filter_map(|k| row[*k].as_f64())
        .map(f64::abs)
        .reduce(f64::max)
}

/// The sensitivity table, largest elasticity first; the parameters with no
/// effect and those not evaluated listed after it by name.
pub fn sensitivity_section(summary: &Value) -> String {
    let Some(rows) = summary["sensitivity"].as_array() else {
        return "<p>No sensitivities (optimize.json has none).</p>".into();
    };
    let mut ranked: Vec<(f64, &Value)> = Vec::new();
    let (mut no_effect, mut not_evaluated) = (Vec::new(), Vec::new());
    for r in rows {
        let key = r["key"].as_str().unwrap_or("");
        match largest(r) {
            Some(x) if x >= NO_EFFECT => ranked.push((x, r)),
            Some(_) => no_effect.push(key.to_string()),
            None => not_evaluated.push(format!(
                "{key} ({})",
                r["difference"].as_str().unwrap_or("not evaluated")
            )),
        }
    }
    // Largest first; ties by key, so the order is the same every run.
    ranked.sort_by(|a, b| {
        b.0.total_cmp(&a.0)
            .then_with(|| a.1["key"].as_str().cmp(&b.1["key"].as_str()))
    });
    let mut h = String::from(
        "<p>The % change of each figure per 1 % change of a fixed parameter, at the chosen design (±1 % central differences); \
         the optimum's by the envelope theorem from the refined design's multipliers, not re-optimized (out/sensitivity.csv). Largest first.</p>\
         <table class=\"sens\"><tr><th>parameter</th><th>value</th><th>e_c</th><th>t_final</th><th>optimal e_c</th><th>optimal m_b</th>\
         <th>optimal e_c per unit</th></tr>",
    );
    for (_, r) in &ranked {
        let key = r["key"].as_str().unwrap_or("");
        let unit = key_unit(key);
        let per = if unit.is_empty() {
            "Wh".to_string()
        } else {
            format!("Wh per {unit}")
        };
        let _ = write!(
            h,
            "<tr><th>{}</th><td>{}</td>",
            escape(key),
            escape(&with_unit(&num(&r["value"], super::fmt::short), unit))
        );
        for k in ELASTICITIES {
            let _ = write!(h, "<td>{}</td>", num(&r[k], |x| fixed(x, 3)));
        }
        let _ = write!(
            h,
            "<td>{}</td></tr>",
            escape(&num(&r["optimal_de_c_dp_kwh"], |x| format!(
                "{} {per}",
                sig(1000.0 * x, 3)
            )))
        );
    }
    h.push_str("</table>");
    for (what, list) in [
        (
            "No effect at this design (every elasticity below 0.0005)",
            no_effect,
        ),
        ("Not evaluated", not_evaluated),
    ] {
        if !list.is_empty() {
            let _ = write!(h, "<p><b>{what}</b>: {}.</p>", escape(&list.join(", ")));
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cost_section_lists_constraints_with_units() {
        let s: Value = serde_json::json!({
            "cost": {"constraints": [
                        {"constraint": "t_final <= t_ref", "active": true, "value": 168.50000233638679,
                         "limit": 168.5, "unit": "1 s of t_ref", "value_of_relaxing_wh": -102.1},
                        {"constraint": "e_c = e_b", "active": true, "value": 2.9774318690131145,
                         "limit": 2.9774318688411654, "unit": "1 Wh of e_b", "value_of_relaxing_wh": -0.05162126763220686}],
                     "de_c_dt_ref_wh_per_s": -102.1, "dt_ref_de_c_s_per_wh": -0.009794319294809}
        });
        let h = cost_section(&s);
        assert!(
            h.contains(
                "<th>t_final &lt;= t_ref</th><td>yes</td><td>168.50 s</td><td>168.50 s</td>"
            ),
            "{h}"
        );
        assert!(h.contains("<td>2.977 kWh</td><td>2.977 kWh</td>"), "{h}");
        assert!(
            h.contains("<td>-102.1 Wh</td>") && h.contains("<td>-0.05162 Wh</td>"),
            "{h}"
        );
        assert!(h.contains("saves 102.1 Wh of e_c (-0.00979 s"), "{h}");
        let none = cost_section(&serde_json::json!({}));
        assert!(none.contains("No refined design"), "{none}");
    }

    #[test]
    fn sensitivities_largest_first_the_rest_by_name() {
        let row = |key: &str, e: Option<f64>, opt: Option<f64>, difference: &str| {
            serde_json::json!({"key": key, "value": 1.891, "difference": difference,
                "e_c_pct_per_pct": e, "t_final_pct_per_pct": e, "optimal_e_c_pct_per_pct": opt,
                "optimal_battery_mass_pct_per_pct": opt, "optimal_de_c_dp_kwh": -4.665458})
        };
        let s = serde_json::json!({"sensitivity": [
            row("vehicle.mass_kg", Some(0.5046875864550766), Some(1.04), "central"),
            row("track.mu_x", Some(0.0), Some(0.0001), "central"),
            row("track.mu_y", Some(-0.14), Some(-2.963084), "central"),
            row("battery.regen_efficiency", None, None, "value 0"),
        ]});
        let h = sensitivity_section(&s);
        let mu_y = h.find("<th>track.mu_y</th>").expect("mu_y row");
        let mass = h.find("<th>vehicle.mass_kg</th>").expect("mass row");
        assert!(mu_y < mass, "largest first: {h}");
        assert!(
            h.contains("<th>track.mu_y</th><td>1.891</td><td>-0.140</td>"),
            "{h}"
        );
        assert!(h.contains("<td>-4665 Wh</td>"), "{h}");
        assert!(h.contains("<td>1.891 kg</td>"), "the key's unit: {h}");
        assert!(
            h.contains("(every elasticity below 0.0005)</b>: track.mu_x."),
            "{h}"
        );
        assert!(
            h.contains("<b>Not evaluated</b>: battery.regen_efficiency (value 0)."),
            "{h}"
        );
        assert!(!h.contains("<th>track.mu_x</th>"));
    }
}
