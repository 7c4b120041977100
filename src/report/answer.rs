//! The report's answer: its headline (the design and that it meets t_ref,
//! or that no design does, the fastest one and what would reach t_ref),
//! and what the answer costs — the active constraints' multipliers and the
//! sensitivity to every fixed parameter — from `out/optimize.json`.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

use super::escape;

/// The optimize stage's summary, when `out/optimize.json` is readable
/// (older outputs lack it).
pub fn load(out_dir: &Path) -> Option<Value> {
    let text = std::fs::read_to_string(out_dir.join("optimize.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// The headline paragraph: plain when the design meets t_ref, a warning
/// box when none does.
pub fn headline(summary: &Value) -> String {
    let Some(h) = summary["headline"].as_str() else {
        return String::new();
    };
    if summary["feasible"].as_bool() == Some(true) {
        format!("<p><strong>Answer:</strong> {}</p>", escape(h))
    } else {
        format!(
            "<p class=\"warn\"><strong>Infeasible target.</strong> {}</p>",
            escape(h)
        )
    }
}

fn num(v: &Value, digits: usize) -> String {
    v.as_f64()
        .map_or_else(String::new, |x| format!("{x:.digits$}"))
}

/// The cost section: constraints with the value of relaxing each, the
/// derived figures, and the sensitivity table.
pub fn cost_section(summary: &Value) -> String {
    let mut h = String::from("<h2>What the answer costs</h2>");
    let cost = &summary["cost"];
    if let Some(rows) = cost["constraints"].as_array() {
        h.push_str(
            "<table><tr><th>constraint</th><th>active</th><th>value</th><th>limit</th>\
             <th>relaxing it by</th><th>changes the optimal e_c by (Wh)</th></tr>",
        );
        for r in rows {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                escape(r["constraint"].as_str().unwrap_or("")),
                r["active"].as_bool().unwrap_or(false),
                num(&r["value"], 4),
                num(&r["limit"], 4),
                escape(r["unit"].as_str().unwrap_or("")),
                num(&r["value_of_relaxing_wh"], 2)
            );
        }
        h.push_str("</table>");
        let _ = write!(
            h,
            "<p>One more second of t_ref saves {} Wh ({} s of t_ref per Wh) and changes the optimal battery by {} kg; \
             0.1 more grip (μ_x and μ_y) changes the optimal e_c by {} Wh and the design's t_final by {} s.</p>",
            num(
                &(-cost["de_c_dt_ref_wh_per_s"].as_f64().unwrap_or(f64::NAN)).into(),
                1
            ),
            num(&cost["dt_ref_de_c_s_per_wh"], 5),
            num(&cost["dm_b_dt_ref_kg_per_s"], 3),
            num(&cost["de_c_per_0_1_grip_wh"], 1),
            num(&cost["dt_per_0_1_grip_s"], 3)
        );
    } else {
        h.push_str("<p>No refined design: no multipliers (the sensitivities below are of the design held fixed).</p>");
    }
    if let Some(rows) = summary["sensitivity"].as_array() {
        h.push_str(
            "<p>Sensitivity to each fixed parameter (±1 % central differences, % per %; the optimum's by the envelope theorem, not re-optimized; out/sensitivity.csv):</p>\
             <table><tr><th>key</th><th>value</th><th>e_c</th><th>t_final</th><th>optimal e_c</th><th>optimal m_b</th></tr>",
        );
        for r in rows {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                escape(r["key"].as_str().unwrap_or("")),
                r["value"].as_f64().map_or("inf".into(), |v| v.to_string()),
                num(&r["e_c_pct_per_pct"], 3),
                num(&r["t_final_pct_per_pct"], 3),
                num(&r["optimal_e_c_pct_per_pct"], 3),
                num(&r["optimal_battery_mass_pct_per_pct"], 3)
            );
        }
        h.push_str("</table>");
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_headline_leads_and_an_infeasible_one_is_a_warning() {
        let ok: Value =
            serde_json::json!({"feasible": true, "headline": "meets t_ref = 168.5 s: x -> y"});
        assert_eq!(
            headline(&ok),
            "<p><strong>Answer:</strong> meets t_ref = 168.5 s: x -&gt; y</p>"
        );
        let no: Value = serde_json::json!({"feasible": false, "headline": "NO DESIGN MEETS t_ref"});
        let h = headline(&no);
        assert!(
            h.starts_with("<p class=\"warn\"><strong>Infeasible target.</strong> NO DESIGN"),
            "{h}"
        );
        assert_eq!(headline(&serde_json::json!({})), "");
    }

    #[test]
    fn the_cost_section_lists_constraints_and_sensitivities() {
        let s: Value = serde_json::json!({
            "cost": {"constraints": [{"constraint": "t_final <= t_ref", "active": true, "value": 168.5,
                     "limit": 168.5, "unit": "1 s of t_ref", "value_of_relaxing_wh": -102.1}],
                     "de_c_dt_ref_wh_per_s": -102.1, "dt_ref_de_c_s_per_wh": -0.0098},
            "sensitivity": [{"key": "track.mu_y", "value": 1.891, "e_c_pct_per_pct": -0.087,
                             "t_final_pct_per_pct": -0.331, "optimal_e_c_pct_per_pct": -2.0,
                             "optimal_battery_mass_pct_per_pct": null}]
        });
        let h = cost_section(&s);
        assert!(
            h.contains("<td>t_final &lt;= t_ref</td><td>true</td><td>168.5000</td>"),
            "{h}"
        );
        assert!(h.contains("<td>-102.10</td>"), "{h}");
        assert!(h.contains("saves 102.1 Wh"), "{h}");
        assert!(h.contains("<td>track.mu_y</td><td>1.891</td><td>-0.087</td><td>-0.331</td><td>-2.000</td><td></td>"), "{h}");
        let none = cost_section(&serde_json::json!({"sensitivity": []}));
        assert!(none.contains("No refined design"), "{none}");
    }
}
