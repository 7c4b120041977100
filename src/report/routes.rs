//! The routes of a design over `[[routes]]`, from `routes` of
//! `out/optimize.json`: one row per route (t_final against its t_ref, e_c,
//! trips a day) and what the battery covers, and every route's speed and
//! energy along it from its `out/routes/<name>/design_trace.csv`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::style::RGBColor;
use serde_json::Value;

use super::Figure;
use super::escape;
use super::figures::{BLUE, GREEN, ORANGE, RED, WIDTH_PX};
use super::fmt::{MISSING, fixed};
use super::plots::{Axes, Line, lines};

/// One colour per route, in the order of `[[routes]]` (the report's
/// palette, then two more; repeating past six).
const COLOURS: [RGBColor; 6] = [
    BLUE,
    ORANGE,
    GREEN,
    RED,
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The trace the optimize stage wrote for route `name`.
pub(super) fn trace_path(out: &Path, name: &str) -> PathBuf {
    out.join("routes").join(name).join("design_trace.csv")
}

/// The routes' entries of `out/optimize.json` (`routes.routes`), in
/// `[[routes]]` order; empty without routes.
pub(super) fn entries(summary: &Value) -> &[Value] {
    summary["routes"]["routes"]
        .as_array()
        .map_or(&[], Vec::as_slice)
}

/// The routes' names, in order.
fn names(summary: &Value) -> Vec<String> {
    entries(summary)
        .iter()
        .filter_map(|r| r["name"].as_str().map(str::to_string))
        .collect()
}

/// Speed and cumulative energy along every route, one line per route (a
/// route whose trace cannot be read is left out of both).
pub(super) fn route_figures(out: &Path, summary: &Value) -> Vec<Figure> {
    let traces: Vec<(String, Vec<Vec<f64>>)> = names(summary)
        .into_iter()
        .filter_map(|n| {
            let cols = super::columns(&trace_path(out, &n), &["s_m", "v_ms", "energy_j"]).ok()?;
            Some((n, cols))
        })
        .collect();
    if traces.is_empty() {
        return Vec::new();
    }
    let series = |f: &dyn Fn(f64) -> f64, col: usize| -> Vec<Line<'_>> {
        traces
            .iter()
            .enumerate()
            .map(|(k, (name, c))| Line {
                label: name.as_str(),
                points: c[0].iter().zip(&c[col]).map(|(&s, &y)| (s, f(y))).collect(),
                color: COLOURS[k % COLOURS.len()],
            })
            .collect()
    };
    let axes = |title, y_desc| Axes {
        title,
        x_desc: "distance (m)",
        y_desc,
        size: (WIDTH_PX, 360),
    };
    vec![
        (
            "routes_speed",
            "Speed of the chosen design along each route".into(),
            lines(
                &axes("Speed on every route", "v (km/h)"),
                &series(&|v| 3.6 * v, 1),
                None,
                false,
            ),
        ),
        (
            "routes_energy",
            "Energy the chosen design has drawn from its battery along each route (e_c so far)"
                .into(),
            lines(
                &axes("Energy on every route", "e_c (kWh)"),
                &series(&|e| e / 3.6e6, 2),
                None,
                false,
            ),
        ),
    ]
}

fn num(v: &Value, digits: usize) -> String {
    v.as_f64()
        .map_or_else(|| MISSING.to_string(), |x| fixed(x, digits))
}

/// The section, when the design serves several routes (`None` otherwise).
pub fn routes_section(summary: &Value) -> Option<String> {
    let r = summary.get("routes").filter(|r| r.is_object())?;
    let mut h = String::from(
        "<p>One design serves every route: each route's t_final is held to its own t_ref, \
         the objective is the e_c weighted by trips a day, and the battery covers ",
    );
    h.push_str(if r["battery_covers"].as_str() == Some("day") {
        "a day's duty cycle (Σ trips × e_c) between charges.</p>"
    } else {
        "the largest single route's e_c.</p>"
    });
    h.push_str(
        "<table><tr><th>route</th><th>trips a day</th><th>t_ref (s)</th><th>t_final (s)</th>\
         <th>margin (s)</th><th>meets t_ref</th><th>e_c (kWh)</th><th>trace</th></tr>",
    );
    for x in entries(summary) {
        let _ = write!(
            h,
            "<tr><th>{}</th><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td><code>{}</code></td></tr>",
            escape(x["name"].as_str().unwrap_or("")),
            num(&x["trips_per_day"], 2),
            num(&x["reference_time_s"], 2),
            num(&x["t_final_s"], 3),
            num(&x["margin_s"], 3),
            if x["meets_t_ref"].as_bool() == Some(true) {
                "yes"
            } else {
                "NO"
            },
            num(&x["e_c_kwh"], 4),
            escape(x["trace"].as_str().unwrap_or("")),
        );
    }
    h.push_str("</table>");
    let _ = write!(
        h,
        "<p>Weighted e_c {} kWh per trip, {} kWh a day; the battery covers {} kWh of {} kWh usable. \
         Worst t_final / t_ref: {} ({}). The section below shows the first route in detail; \
         the figures here every route's speed and energy, from its <code>design_trace.csv</code>.</p>",
        num(&r["weighted_e_c_kwh"], 4),
        num(&r["daily_e_c_kwh"], 4),
        num(&r["battery_e_c_kwh"], 4),
        num(&r["usable_kwh"], 4),
        num(&r["worst_time_ratio"], 5),
        escape(r["binding_route"].as_str().unwrap_or("")),
    );
    Some(h)
}
