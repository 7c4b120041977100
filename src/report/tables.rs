//! The report's tables: the design against the paper's Table 3, the
//! survey and its drape, the road found in the cloud, and the validation
//! with its missed and extra boundaries. Every figure with its unit and
//! stated digits (see [`super::fmt`]).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

use super::checks::BatteryCheck;
use super::fmt::{self, MISSING, count, fixed, pct, sig, signed_pct};
use super::{Inputs, escape};
use crate::road::stage::RoadSummary;

/// What profile.csv says of the drape, beyond the stations' positions.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct DrapeStats {
    /// Per station: interpolated along the road (`filled = 1`).
    pub filled: Vec<bool>,
    /// Stations by `drape` (how each z was found: fit, one_sided, …).
    pub by_support: BTreeMap<String, usize>,
    /// Median z_std_m over the stations that have one (m).
    pub z_std_median_m: f64,
    /// Median ground points per station.
    pub points_median: f64,
}

impl DrapeStats {
    /// From profile.csv; columns an older file lacks stay empty.
    pub fn read(path: &Path) -> Self {
        let Ok(mut r) = csv::Reader::from_path(path) else {
            return Self::default();
        };
        let Ok(h) = r.headers().cloned() else {
            return Self::default();
        };
        let col = |name: &str| h.iter().position(|c| c == name);
        let (filled, drape, z_std, n) =
            (col("filled"), col("drape"), col("z_std_m"), col("n_points"));
        let mut stats = Self::default();
        let (mut stds, mut counts) = (Vec::new(), Vec::new());
        for rec in r.records().flatten() {
            let cell = |i: Option<usize>| i.and_then(|i| rec.get(i)).unwrap_or("");
            stats.filled.push(cell(filled) == "1");
            if !cell(drape).is_empty() {
                *stats.by_support.entry(cell(drape).to_string()).or_default() += 1;
            }
            stds.extend(cell(z_std).parse::<f64>().ok().filter(|x| x.is_finite()));
            counts.extend(cell(n).parse::<f64>().ok());
        }
        let median = |v: Vec<f64>| {
            if v.is_empty() {
                f64::NAN
            } else {
                crate::stats::median(v)
            }
        };
        stats.z_std_median_m = median(stds);
        stats.points_median = median(counts);
        stats
    }

    /// Stations interpolated along the road.
    pub fn filled_count(&self) -> usize {
        self.filled.iter().filter(|&&f| f).count()
    }
}

/// A two-column table of (label, value) rows.
pub(super) fn key_values(rows: &[(String, String)]) -> String {
    let mut h = String::from("<table class=\"kv\">");
    for (k, v) in rows {
        let _ = write!(h, "<tr><th>{}</th><td>{}</td></tr>", escape(k), escape(v));
    }
    h.push_str("</table>");
    h
}

/// The chosen design beside the paper's Table 3 (its t_final is
/// 168.4999999999947 s, printed as the others to 0.01 s).
pub(super) fn design_table(inp: &Inputs, t_final_s: f64, battery: &BatteryCheck) -> String {
    let d = &inp.design;
    let rows = [
        ("t_final (s)", "168.50".to_string(), fixed(t_final_s, 2)),
        ("m_b (kg)", "35.12".into(), fixed(d.battery.mass_kg, 2)),
        ("i_t", "4.011".into(), fixed(d.powertrain.gear_ratio, 3)),
        (
            "e_c, consumed, eq. 59 (kWh)",
            "2.73".into(),
            sig(battery.e_c_kwh, 4),
        ),
        (
            "e_b = m_b β, stored, eq. 2 (kWh)",
            "4.495".into(),
            sig(battery.e_b_kwh, 4),
        ),
        (
            "usable: e_b × battery.usable_fraction (kWh)",
            String::new(),
            format!(
                "{} (× {})",
                sig(battery.usable_kwh, 4),
                sig(battery.usable_fraction, 3)
            ),
        ),
    ];
    let mut h = String::from("<table><tr><th></th><th>paper, Table 3</th><th>evroute</th></tr>");
    for (label, paper, ours) in rows {
        let _ = write!(
            h,
            "<tr><th>{}</th><td>{}</td><td>{}</td></tr>",
            escape(label),
            paper,
            escape(&ours)
        );
    }
    h.push_str("</table>");
    h
}

/// The survey: the working CRS, the drape's stations by how each z was
/// found, and the DTM's share when `survey.dem` is set (ingest.json).
pub(super) fn survey_table(inp: &Inputs) -> String {
    let d = &inp.drape;
    let mut rows = vec![(
        "working CRS".to_string(),
        inp.ingest["epsg"]
            .as_u64()
            .map_or("not known (ingest.json has no EPSG)".into(), |e| {
                format!("EPSG:{e}")
            }),
    )];
    let stations = d.filled.len();
    rows.push((
        "stations".into(),
        format!(
            "{} over {} m",
            count(stations as u64),
            fixed(inp.profile[0].last().copied().unwrap_or(f64::NAN), 1)
        ),
    ));
    for (support, n) in &d.by_support {
        rows.push((
            format!("drape: {support}"),
            format!(
                "{} ({})",
                count(*n as u64),
                pct(*n as f64 / stations.max(1) as f64, 1)
            ),
        ));
    }
    rows.push((
        "interpolated (filled = 1)".into(),
        count(d.filled_count() as u64),
    ));
    rows.push((
        "ground points per station (median)".into(),
        fmt::short(d.points_median),
    ));
    rows.push((
        "z σ per station (median)".into(),
        fmt::with_unit(&fixed(d.z_std_median_m, 3), "m"),
    ));
    let dem = &inp.ingest["dem"];
    if dem.is_object() {
        let n = |k: &str| dem[k].as_u64().map_or(MISSING.into(), count);
        rows.push((
            "DTM (survey.dem)".into(),
            format!(
                "{} stations on the point cloud, {} on the DTM ({} file(s))",
                n("stations_cloud"),
                n("stations_dem"),
                n("files")
            ),
        ));
    } else {
        rows.push(("DTM (survey.dem)".into(), "none configured".into()));
    }
    key_values(&rows)
}

/// The road relocated in the cloud (road.json).
pub(super) fn road_table(road: &RoadSummary) -> String {
    let stretches = if road.fallback_stretches.is_empty() {
        "none".to_string()
    } else {
        road.fallback_stretches
            .iter()
            .map(|r| stretch(r[0], r[1]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let plan = if road.plan_used {
        "the relocated axis".to_string()
    } else {
        format!("the centerline's vertices: {}", road.plan_note)
    };
    key_values(&[
        ("road.plan_source".into(), road.plan_source.clone()),
        ("plan the profile and sections follow".into(), plan),
        (
            "axis σ (median over the seen stations)".into(),
            format!("{} m", fixed(road.axis_sd_median_m, 3)),
        ),
        (
            "centerline σ assumed (road.centerline_sd_m)".into(),
            format!("{} m", fixed(road.centerline_sd_m, 2)),
        ),
        (
            "carriageway width (median)".into(),
            format!("{} m", fixed(road.width_median_m, 2)),
        ),
        (
            "seen by the cloud".into(),
            format!(
                "{} of {} stations",
                pct(road.seen_fraction, 1),
                count(road.stations as u64)
            ),
        ),
        (
            format!("fallback stretches ({})", road.fallback_stretches.len()),
            stretches,
        ),
        (
            "intensity".into(),
            if road.intensity { "yes" } else { "no" }.into(),
        ),
        ("ground points used".into(), count(road.points_used as u64)),
    ])
}

/// A chainage range to 0.1 m (one value when it is a point).
pub(super) fn stretch(a: f64, b: f64) -> String {
    if (b - a).abs() < 0.05 {
        format!("{} m", fixed(a, 1))
    } else {
        format!("{}–{} m", fixed(a, 1), fixed(b, 1))
    }
}

/// The figures of validation.json, named, with units; its own key beside
/// each (to find it in the file). Keys it does not know are shown too.
pub(super) fn validation_table(v: &Value) -> String {
    type Show = fn(f64) -> String;
    let known: [(&str, &str, Show); 11] = [
        ("boundary_f1", "boundary F1 (±5 m)", |x| fixed(x, 3)),
        ("boundary_precision", "boundary precision", |x| fixed(x, 3)),
        ("boundary_recall", "boundary recall", |x| fixed(x, 3)),
        ("boundary_offset_median_m", "median boundary offset", |x| {
            format!("{} m", fixed(x, 2))
        }),
        ("radius_rel_err_median", "median radius error", |x| {
            pct(x, 1)
        }),
        ("slope_err_median", "median grade error", |x| {
            format!("{} % of grade", sig(100.0 * x, 2))
        }),
        ("z_rmse_m", "z RMSE at the reference boundaries", |x| {
            format!("{} m", fixed(x, 3))
        }),
        ("t_final_rel_diff", "t_final against the reference's", |x| {
            signed_pct(x, 2)
        }),
        ("e_c_rel_diff", "e_c against the reference's", |x| {
            signed_pct(x, 2)
        }),
        ("n_extracted", "sections extracted", |x| fixed(x, 0)),
        ("n_reference", "sections in the reference", |x| fixed(x, 0)),
    ];
    let mut h =
        String::from("<table><tr><th>figure</th><th>value</th><th>validation.json key</th></tr>");
    let row = |h: &mut String, label: &str, value: &str, key: &str| {
        let _ = write!(
            h,
            "<tr><th>{}</th><td>{}</td><td class=\"key\">{}</td></tr>",
            escape(label),
            escape(value),
            escape(key)
        );
    };
    for (key, label, show) in known {
        let value = match &v[key] {
            Value::Null if key == "radius_rel_err_median" => {
                "n/a (the reference has no curves)".to_string()
            }
            x => x.as_f64().map_or(MISSING.into(), show),
        };
        row(&mut h, label, &value, key);
    }
    if let Some(obj) = v.as_object() {
        for (key, x) in obj.iter().filter(|(k, _)| known.iter().all(|n| n.0 != *k)) {
            let value = x.as_f64().map_or_else(|| x.to_string(), |f| sig(f, 4));
            row(&mut h, key, &value, key);
        }
    }
    h.push_str("</table>");
    h
}

/// The missed and extra boundaries of `validation_boundaries.csv` as two
/// collapsible lists (empty when there are none or the file does not
/// parse): chainage to 0.1 m, offsets to 0.01 m, radii (signed, + = left)
/// to 4 digits.
pub(super) fn boundary_lists(csv_text: &str) -> String {
    let radius = |r: &str| match r.parse::<f64>() {
        _ if r.is_empty() => "straight".to_string(),
        Ok(x) => format!("R {} m", fmt::sig_trim(x, 4)),
        Err(_) => r.to_string(),
    };
    let at = |c: &str| c.parse::<f64>().map_or(c.to_string(), |x| fixed(x, 1));
    let (mut missed, mut extra) = (Vec::new(), Vec::new());
    for line in csv_text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        if c.len() != 6 {
            continue;
        }
        let sides = format!("{} → {}", radius(c[4]), radius(c[5]));
        match c[0] {
            "missed" => {
                let off = c[3]
                    .parse::<f64>()
                    .map_or(c[3].to_string(), |x| fmt::signed(x, 2));
                missed.push(format!(
                    "{} m ({sides}; nearest extracted {off} m)",
                    at(c[1])
                ));
            }
            "extra" => extra.push(format!("{} m ({sides})", at(c[2]))),
            _ => {}
        }
    }
    let mut h = String::new();
    for (what, list) in [
        (
            "Reference boundaries with no extracted one within ±5 m",
            missed,
        ),
        ("Extracted boundaries matching none", extra),
    ] {
        if !list.is_empty() {
            let _ = write!(
                h,
                "<details><summary><b>{what}</b> ({})</summary><ul class=\"cols\">",
                list.len()
            );
            for item in &list {
                let _ = write!(h, "<li>{}</li>", escape(item));
            }
            h.push_str("</ul></details>");
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_lists_name_the_missed_and_the_extra() {
        let csv = "kind,reference_m,extracted_m,offset_m,radius_before_m,radius_after_m\n\
                   matched,100.000,103.000,3.000,,50.000\n\
                   extra,,130.000,,55.500,100\n\
                   missed,160.000,170.000,10.000,50.000,\n\
                   extra,,210.000,,338.735,-1449.63\n";
        let h = boundary_lists(csv);
        assert!(
            h.contains("(1)</summary>")
                && h.contains("<li>160.0 m (R 50 m → straight; nearest extracted +10.00 m)</li>"),
            "{h}"
        );
        assert!(h.contains("(2)</summary>"), "{h}");
        assert!(h.contains("<li>130.0 m (R 55.5 m → R 100 m)</li>"), "{h}");
        assert!(
            h.contains("<li>210.0 m (R 338.7 m → R -1450 m)</li>"),
            "{h}"
        );
        assert!(!h.contains("103.0"));
        let none = "kind,reference_m,extracted_m,offset_m,radius_before_m,radius_after_m\n";
        assert_eq!(boundary_lists(none), "");
        assert_eq!(boundary_lists("not,a,table"), "");
    }

    #[test]
    fn validation_figures_are_named_with_units_and_digits() {
        let v = serde_json::json!({
            "boundary_f1": 0.8431372549019608, "radius_rel_err_median": 0.06296,
            "boundary_offset_median_m": 1.3244815392603186, "t_final_rel_diff": -0.0036471422265922926,
            "e_c_rel_diff": 0.0006588503932717623, "slope_err_median": 0.0008652901345567177,
            "n_extracted": 121, "future_figure": 0.123456789
        });
        let h = validation_table(&v);
        for want in [
            "<th>boundary F1 (±5 m)</th><td>0.843</td><td class=\"key\">boundary_f1</td>",
            "<td>6.3 %</td>",
            "<td>1.32 m</td>",
            "<td>-0.36 %</td>",
            "<td>+0.07 %</td>",
            "<td>0.087 % of grade</td>",
            "<td>121</td>",
            "<th>future_figure</th><td>0.1235</td>",
        ] {
            assert!(h.contains(want), "{want} in {h}");
        }
        let no_curves = validation_table(&serde_json::json!({"radius_rel_err_median": null}));
        assert!(no_curves.contains("n/a (the reference has no curves)"));
    }
}
