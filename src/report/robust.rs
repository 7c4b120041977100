//! The design under uncertainty, from `robust` of `out/optimize.json`: the
//! robust and the nominal design over the same scenarios, and the price of
//! robustness.

use std::fmt::Write as _;

use serde_json::Value;

use super::escape;
use super::fmt::{MISSING, fixed, sig, signed};

fn num(v: &Value, show: impl Fn(f64) -> String) -> String {
    v.as_f64().map_or_else(|| MISSING.to_string(), show)
}

fn pct(v: &Value) -> String {
    num(v, |x| format!("{} %", fixed(100.0 * x, 1)))
}

/// "mean ± sd (p5 / p50 / p95)" of a spread.
fn spread(s: &Value, digits: usize) -> String {
    if !s.is_object() {
        return "stalls in a scenario".into();
    }
    let f = |k: &str| num(&s[k], |x| fixed(x, digits));
    format!(
        "{} ± {} ({} / {} / {})",
        f("mean"),
        f("sd"),
        f("p5"),
        f("p50"),
        f("p95")
    )
}

/// The section, when the run was robust (`None` otherwise).
pub fn robust_section(summary: &Value) -> Option<String> {
    let r = summary.get("robust").filter(|r| r.is_object())?;
    let mut h = String::new();
    let _ = write!(
        h,
        "<p>{} scenarios ({}), probability {}: t_final ≤ t_ref and e_c ≤ the usable energy for the {}-th smallest of them; \
         the robust design minimizes the mean e_c. Both designs are simulated on the same scenarios.</p>",
        num(&r["scenarios"], |x| format!("{x:.0}")),
        if r["listed"].as_bool() == Some(true) {
            "listed"
        } else {
            "drawn from uncertainty.seed"
        },
        num(&r["probability"], |x| sig(x, 3)),
        num(&r["order_statistic"], |x| format!("{x:.0}")),
    );
    h.push_str(
        "<table><tr><th>design</th><th>variables</th><th>m_b (kg)</th><th>t_final (s): mean ± sd (5 / 50 / 95 %)</th>\
         <th>e_c (kWh): mean ± sd (5 / 50 / 95 %)</th><th>k-th t_final (s)</th><th>scenarios meeting t_ref</th><th>… and the energy budget</th></tr>",
    );
    for name in ["robust", "nominal"] {
        let d = &r[name];
        let vars: Vec<String> = d["design"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|p| {
                        format!(
                            "{} = {}",
                            p[0].as_str().unwrap_or(""),
                            num(&p[1], |x| sig(x, 5))
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        let _ = write!(
            h,
            "<tr><th>{name}</th><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&vars.join(", ")),
            num(&d["battery_mass_kg"], |x| fixed(x, 2)),
            spread(&d["t_final_s"], 2),
            spread(&d["e_c_kwh"], 4),
            num(&d["quantile_t_final_s"], |x| fixed(x, 2)),
            pct(&d["share_meeting_t_ref"]),
            pct(&d["share_meeting_target"]),
        );
    }
    h.push_str("</table>");
    let _ = write!(
        h,
        "<p>The price of robustness: {} kg of battery, {} kWh of mean e_c, {} kWh of e_c in the nominal scenario.</p>",
        num(&r["price_battery_kg"], |x| signed(x, 2)),
        num(&r["price_mean_e_c_kwh"], |x| signed(x, 4)),
        num(&r["price_nominal_e_c_kwh"], |x| signed(x, 4)),
    );
    Some(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_section_shows_both_designs_and_the_price() {
        let spread =
            serde_json::json!({"mean": 170.0, "sd": 1.5, "p5": 168.0, "p50": 170.0, "p95": 172.5});
        let d = serde_json::json!({
            "design": [["battery.mass_kg", 25.0]], "battery_mass_kg": 25.0,
            "t_final_s": spread, "e_c_kwh": null, "quantile_t_final_s": 172.0,
            "share_meeting_t_ref": 0.953125, "share_meeting_target": 0.90625
        });
        let s = serde_json::json!({"robust": {
            "scenarios": 64, "listed": false, "probability": 0.95, "order_statistic": 61,
            "robust": d, "nominal": d, "price_battery_kg": 1.9, "price_mean_e_c_kwh": 0.1,
            "price_nominal_e_c_kwh": 0.105
        }});
        let h = robust_section(&s).unwrap();
        assert!(h.contains("61-th smallest"), "{h}");
        assert!(
            h.contains("170.00 ± 1.50 (168.00 / 170.00 / 172.50)"),
            "{h}"
        );
        assert!(h.contains("95.3 %") && h.contains("90.6 %"), "{h}");
        assert!(h.contains("stalls in a scenario"), "{h}");
        assert!(robust_section(&serde_json::json!({"headline": "x"})).is_none());
    }
}
