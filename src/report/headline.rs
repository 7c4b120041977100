//! The block the page opens with: the chosen design with units, whether it
//! meets t_ref and by how much, e_c against e_b and the battery's margin,
//! the figures that matter, and every warning as a visible list.

use std::fmt::Write as _;

use super::checks::BatteryCheck;
use super::fmt::{count, fixed, pct, sig, signed_pct, with_unit};
use super::tables::stretch;
use super::{Inputs, escape};
use crate::config::Config;

/// What the headline says, gathered from the outputs.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Headline {
    /// The design variables and their values, e.g. ("battery.mass_kg", 23.26).
    pub design: Vec<(String, f64)>,
    /// t_final of the chosen design (s).
    pub t_final_s: f64,
    /// driving.reference_time_s (s).
    pub t_ref_s: f64,
    /// The chosen design's energy against its battery.
    pub battery: BatteryCheck,
    /// (label, value) rows: the figures that matter.
    pub figures: Vec<(String, String)>,
    /// Everything a reader must not miss.
    pub warnings: Vec<String>,
}

impl Headline {
    /// Meets t_ref to the refinement's feasibility tolerance (1e-6 relative).
    pub fn meets_t_ref(&self) -> bool {
        self.t_final_s <= self.t_ref_s * (1.0 + 1e-6)
    }
}

/// The headline of the run in `inp`, the chosen design reaching the
/// finish at `t_final_s` with `battery`.
pub(super) fn gather(
    config: &Config,
    inp: &Inputs,
    t_final_s: f64,
    battery: BatteryCheck,
) -> Headline {
    let mut design_config = inp.design.clone();
    let design = config
        .optimization
        .variables
        .keys()
        .filter_map(|k| Some((k.clone(), *design_config.design_value_mut(k)?)))
        .collect();
    let mut h = Headline {
        design,
        t_final_s,
        // Over routes the top-level t_final is the first route's: so is
        // the t_ref it is held to.
        t_ref_s: first_route(inp)
            .and_then(|r| r["reference_time_s"].as_f64())
            .unwrap_or(inp.design.driving.reference_time_s),
        battery,
        figures: Vec::new(),
        warnings: Vec::new(),
    };
    figure_rows(inp, &mut h.figures);
    h.warnings = warnings(inp, &h);
    h
}

/// The figures of the stages behind the answer: road, sections, validation,
/// the value of time.
fn figure_rows(inp: &Inputs, rows: &mut Vec<(String, String)>) {
    let sections = &inp.extracted.sections;
    let straights = sections.iter().filter(|s| s.radius_m.is_none()).count();
    let length_m =
        sections.last().map_or(0.0, |s| s.x_final_m) - sections.first().map_or(0.0, |s| s.x_ini_m);
    rows.push((
        "sections".into(),
        format!(
            "{} ({} straights) over {} m",
            count(sections.len() as u64),
            count(straights as u64),
            fixed(length_m, 1)
        ),
    ));
    if let Some(r) = &inp.road {
        rows.push((
            "the road found in the cloud".into(),
            format!(
                "axis σ {} m, width {} m, seen {}, {} fallback stretch(es)",
                fixed(r.axis_sd_median_m, 3),
                fixed(r.width_median_m, 2),
                pct(r.seen_fraction, 1),
                r.fallback_stretches.len()
            ),
        ));
    }
    let v = &inp.validation;
    let validation = if v["skipped"].as_bool() == Some(true) {
        format!(
            "validate skipped: {}",
            v["reason"].as_str().unwrap_or("no reference table")
        )
    } else {
        let f = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
        format!(
            "boundary F1 {}, radius error {}, z RMSE {} m; t_final {}, e_c {}",
            fixed(f("boundary_f1"), 3),
            v["radius_rel_err_median"]
                .as_f64()
                .map_or("n/a".into(), |x| pct(x, 1)),
            fixed(f("z_rmse_m"), 3),
            signed_pct(f("t_final_rel_diff"), 2),
            signed_pct(f("e_c_rel_diff"), 2)
        )
    };
    rows.push(("against the reference table".into(), validation));
    if let Some(o) = &inp.optimize {
        if let Some(x) = o["cost"]["de_c_dt_ref_wh_per_s"].as_f64() {
            rows.push((
                "one more second of t_ref".into(),
                format!("saves {} Wh of e_c", fixed(-x, 1)),
            ));
        }
        rows.push((
            "optimizer".into(),
            format!(
                "{} generations ({}), {} simulations{}",
                o["generations"].as_u64().unwrap_or(0),
                o["stop_reason"].as_str().unwrap_or("?"),
                count(o["evaluations"].as_u64().unwrap_or(0)),
                if o["refined"].as_bool() == Some(true) {
                    "; refined by the local finish"
                } else {
                    ""
                }
            ) + &proxy_notes(o).0,
        ));
    }
}

/// What the optimizer row says of a coarse copy (`proxy` of
/// optimize.json: the table optimized through it, docs/MODEL.md), and the
/// warning when its corrections did not converge.
fn proxy_notes(o: &serde_json::Value) -> (String, Option<String>) {
    let p = &o["proxy"];
    if !p.is_object() {
        return (String::new(), None);
    }
    let n = |k: &str| p[k].as_u64().unwrap_or(0);
    let row = format!(
        "; on a coarse copy of {} of the table's {} sections, corrected to the table in {} steps ({} simulations of the table)",
        count(n("proxy_sections")),
        count(n("table_sections")),
        n("mapping_steps"),
        count(n("table_evaluations"))
    );
    let warning = (p["converged"].as_bool() == Some(false)).then(|| {
        format!(
            "the coarse copy's corrections did not converge (mismatch {:.1e} against the table at the answer): the figures are the table's, but the design may be off the table's optimum; optimization.proxy = \"off\" optimizes the table itself",
            p["mismatch"].as_f64().unwrap_or(f64::NAN)
        )
    });
    (row, warning)
}

/// The first of `[[routes]]` in optimize.json, when the design serves routes.
fn first_route(inp: &Inputs) -> Option<&serde_json::Value> {
    super::routes::entries(inp.optimize.as_ref()?).first()
}

/// Whether the design meets t_ref: every route's own over routes.
fn meets_every_t_ref(inp: &Inputs, h: &Headline) -> bool {
    let routes = inp
        .optimize
        .as_ref()
        .map_or(&[][..], super::routes::entries);
    if routes.is_empty() {
        return h.meets_t_ref();
    }
    routes
        .iter()
        .all(|r| r["meets_t_ref"].as_bool() == Some(true))
}

/// Every warning of the run the report can see.
fn warnings(inp: &Inputs, h: &Headline) -> Vec<String> {
    let mut w = Vec::new();
    if let Some(b) = h.battery.warning() {
        w.push(b);
    }
    if !meets_every_t_ref(inp, h) {
        let line = inp
            .optimize
            .as_ref()
            .and_then(|o| o["headline"].as_str())
            .unwrap_or("no design meets t_ref");
        w.push(format!("no design meets t_ref: {line}"));
    }
    if inp.validation["skipped"].as_bool() == Some(true) && inp.table_only.is_none() {
        w.push(format!(
            "validate skipped: {}; the sections are not checked against a table (set sections.reference)",
            inp.validation["reason"].as_str().unwrap_or("no reference table")
        ));
    }
    let d = &inp.drape;
    if d.filled_count() > 0 {
        let reasons: Vec<String> = d
            .by_support
            .iter()
            .filter(|(k, _)| k.as_str() != "fit")
            .map(|(k, n)| format!("{n} {k}"))
            .collect();
        w.push(format!(
            "{} of {} stations have no trustworthy ground plane of their own ({}): interpolated along the road, flagged in profile.csv (filled = 1)",
            count(d.filled_count() as u64),
            count(d.filled.len() as u64),
            reasons.join(", ")
        ));
    }
    if let Some(r) = &inp.road {
        if !r.fallback_stretches.is_empty() {
            let list: Vec<String> = r
                .fallback_stretches
                .iter()
                .map(|s| stretch(s[0], s[1]))
                .collect();
            w.push(format!(
                "the cloud did not show the road on {} stretch(es) ({}): the axis keeps the given centerline there",
                r.fallback_stretches.len(),
                list.join(", ")
            ));
        }
        if !r.plan_used {
            w.push(format!(
                "the relocated axis is not the plan: {}",
                r.plan_note
            ));
        }
    }
    if let Some(v) = inp.summary["boundary_violations"].as_array()
        && !v.is_empty()
    {
        w.push(format!(
            "the configured design enters {} section boundaries faster than it may (summary.json boundary_violations)",
            v.len()
        ));
    }
    if let Some(w_proxy) = inp.optimize.as_ref().and_then(|o| proxy_notes(o).1) {
        w.push(w_proxy);
    }
    if let Some(o) = &inp.optimize
        && o["refine"].as_str().is_some_and(|r| r != "none")
        && o["refined"].as_bool() == Some(false)
    {
        w.push(format!(
            "the local finish did not refine NSGA-II's pick: {}",
            o["refine_note"].as_str().unwrap_or("")
        ));
    }
    w
}

/// The headline block as HTML.
pub(super) fn html(h: &Headline) -> String {
    let b = &h.battery;
    let mut out = String::from("<section id=\"answer\" class=\"headline\"><h2>Answer</h2>");
    let design: Vec<String> = h
        .design
        .iter()
        .map(|(k, v)| format!("{k} = {}", with_unit(&sig(*v, 4), super::fmt::key_unit(k))))
        .collect();
    let _ = write!(
        out,
        "<p class=\"design\">The chosen design: <strong>{}</strong></p><ul class=\"verdict\">",
        escape(&design.join(", "))
    );
    let margin_s = h.t_ref_s - h.t_final_s;
    let time = if h.meets_t_ref() {
        format!(
            "<li class=\"ok\"><strong>meets t_ref</strong> = {} s: t_final {} s, {} s to spare</li>",
            fixed(h.t_ref_s, 2),
            fixed(h.t_final_s, 2),
            fixed(margin_s.max(0.0), 2)
        )
    } else {
        format!(
            "<li class=\"bad\"><strong>misses t_ref</strong> = {} s by {} s: t_final {} s</li>",
            fixed(h.t_ref_s, 2),
            fixed(-margin_s, 2),
            fixed(h.t_final_s, 2)
        )
    };
    out.push_str(&time);
    let margin_kwh = b.usable_kwh - b.e_c_kwh;
    let energy = if b.short() {
        format!(
            "<li class=\"bad\"><strong>does not finish on its battery</strong>: e_c {} kWh exceeds the usable {} kWh (e_b {} kWh), short by {} kWh</li>",
            sig(b.e_c_kwh, 4),
            sig(b.usable_kwh, 4),
            sig(b.e_b_kwh, 4),
            fixed(-margin_kwh, 3)
        )
    } else {
        format!(
            "<li class=\"ok\"><strong>finishes on its battery</strong>: e_c {} kWh of the usable {} kWh (e_b {} kWh), margin {} kWh ({} of usable)</li>",
            sig(b.e_c_kwh, 4),
            sig(b.usable_kwh, 4),
            sig(b.e_b_kwh, 4),
            fixed(margin_kwh.max(0.0), 3),
            pct((margin_kwh / b.usable_kwh).max(0.0), 1)
        )
    };
    out.push_str(&energy);
    out.push_str("</ul>");
    out.push_str(&super::tables::key_values(&h.figures));
    if h.warnings.is_empty() {
        out.push_str("<p class=\"ok\">No warnings.</p>");
    } else {
        let _ = write!(
            out,
            "<div class=\"warn\"><h3>Warnings ({})</h3><ul>",
            h.warnings.len()
        );
        for w in &h.warnings {
            let _ = write!(out, "<li>{}</li>", escape(w));
        }
        out.push_str("</ul></div>");
    }
    out.push_str("</section>");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headline(e_c_kwh: f64, t_final_s: f64) -> Headline {
        let mut c = Config::default();
        c.battery.mass_kg = 15.34;
        c.battery.energy_density_wh_per_kg = 128.0;
        c.battery.usable_fraction = 1.0;
        Headline {
            design: vec![
                ("battery.mass_kg".into(), 15.34),
                ("powertrain.gear_ratio".into(), 7.22128),
            ],
            t_final_s,
            t_ref_s: 168.5,
            battery: BatteryCheck::new(&c, e_c_kwh),
            figures: vec![("road".into(), "1 section".into())],
            warnings: Vec::new(),
        }
    }

    /// e_b = 15.34 kg × 0.128 kWh/kg = 1.964 kWh (eq. 2): 2.114 kWh of
    /// e_c does not finish on it, 1.9 kWh does, with 0.064 kWh to spare.
    #[test]
    fn a_design_beyond_its_battery_is_said_first() {
        let short = html(&headline(2.114, 168.5000001));
        assert!(short.contains("<strong>does not finish on its battery</strong>: e_c 2.114 kWh exceeds the usable 1.964 kWh"), "{short}");
        assert!(short.contains("short by 0.150 kWh"), "{short}");
        assert!(
            short.contains(
                "<strong>meets t_ref</strong> = 168.50 s: t_final 168.50 s, 0.00 s to spare"
            ),
            "{short}"
        );
        assert!(short.contains("battery.mass_kg = 15.34 kg, powertrain.gear_ratio = 7.221"));
        let fine = html(&headline(1.9, 170.25));
        assert!(
            fine.contains("<strong>finishes on its battery</strong>: e_c 1.900 kWh"),
            "{fine}"
        );
        assert!(
            fine.contains("margin 0.064 kWh (3.2 % of usable)"),
            "{fine}"
        );
        assert!(
            fine.contains("<strong>misses t_ref</strong> = 168.50 s by 1.75 s"),
            "{fine}"
        );
        assert!(fine.contains("No warnings."));
    }

    #[test]
    fn a_coarse_copy_is_said_and_its_failure_warned() {
        assert_eq!(
            proxy_notes(&serde_json::json!({ "refined": true })),
            (String::new(), None)
        );
        let p = |converged: bool| {
            serde_json::json!({ "proxy": {
                "table_sections": 12603, "proxy_sections": 300, "mapping_steps": 3,
                "table_evaluations": 18, "converged": converged, "mismatch": 2.5e-5 } })
        };
        let (row, warning) = proxy_notes(&p(true));
        assert_eq!(
            row,
            "; on a coarse copy of 300 of the table's 12,603 sections, corrected to the table in 3 steps (18 simulations of the table)"
        );
        assert!(warning.is_none());
        let (_, warning) = proxy_notes(&p(false));
        let w = warning.expect("a warning");
        assert!(w.contains("did not converge (mismatch 2.5e-5"), "{w}");
        assert!(w.contains("optimization.proxy = \"off\""), "{w}");
    }

    #[test]
    fn warnings_are_a_visible_list() {
        let mut h = headline(1.9, 168.0);
        h.warnings = vec!["a <b>".into(), "c".into()];
        let s = html(&h);
        assert!(
            s.contains("<h3>Warnings (2)</h3><ul><li>a &lt;b&gt;</li><li>c</li></ul>"),
            "{s}"
        );
    }
}
