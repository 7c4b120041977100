//! `evroute report`: out/report.html, self-contained (inline SVG, no
//! scripts, no fonts), and the same plots as .svg files.

pub mod answer;
pub mod checks;
pub mod plots;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::style::RGBColor;

use crate::config::Config;
use crate::error::{Error, Result};
use crate::io::atomic_write;
use crate::track::{Finish, SectionTable};
use plots::{Line, classed, lines, lines_marked, scatter};

/// Columns of a CSV file by header name (missing columns are an error).
fn columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let mut r = csv::Reader::from_path(path).map_err(|e| Error::Table {
        path: path.to_path_buf(),
        location: String::new(),
        message: e.to_string(),
    })?;
    let headers = r.headers().map_err(|e| Error::Table {
        path: path.to_path_buf(),
        location: "row 1: ".into(),
        message: e.to_string(),
    })?;
    let idx: Vec<usize> = names
        .iter()
        .map(|n| {
            headers
                .iter()
                .position(|h| h == *n)
                .ok_or_else(|| Error::Table {
                    path: path.to_path_buf(),
                    location: "row 1: ".into(),
                    message: format!("column `{n}` missing"),
                })
        })
        .collect::<Result<_>>()?;
    let mut out = vec![Vec::new(); names.len()];
    for rec in r.records().flatten() {
        for (k, &i) in idx.iter().enumerate() {
            out[k].push(rec.get(i).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN));
        }
    }
    Ok(out)
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const RED: RGBColor = RGBColor(214, 39, 40);
const GREY: RGBColor = RGBColor(150, 150, 150);

/// Step function of a section table: (s, value) at both ends of each section.
fn steps(t: &SectionTable, f: impl Fn(&crate::track::Section) -> f64) -> Vec<(f64, f64)> {
    let s0 = t.sections[0].x_ini_m;
    t.sections
        .iter()
        .flat_map(|s| [(s.x_ini_m - s0, f(s)), (s.x_final_m - s0, f(s))])
        .collect()
}

/// Writes out/report.html (and the plots as .svg when `report.svg_files`).
pub fn run(config: &Config) -> Result<Vec<PathBuf>> {
    let out = &config.project.out_dir;
    let finish = Finish {
        x_m: config.track.finish_m,
        z_m: config.track.finish_z_m,
    };
    let need = |name: &str| {
        let p = out.join(name);
        if p.exists() {
            Ok(p)
        } else {
            Err(Error::Table {
                path: p,
                location: String::new(),
                message: "missing: run `evroute run` first".into(),
            })
        }
    };
    let profile = columns(&need("profile.csv")?, &["s_m", "x", "y", "z_m"])?;
    let extracted = SectionTable::read(&need("sections.csv")?, finish)?.table;
    // No reference table: validate was skipped and the plots show none.
    let reference = match crate::validate::skip_reason(config) {
        Some(_) => None,
        None => Some(SectionTable::read(&config.sections.reference, finish)?.table),
    };
    let trace = columns(
        &need("design_trace.csv")?,
        &["s_m", "t_s", "v_ms", "a_ms2", "regime", "energy_j"],
    )?;
    let pareto_path = need("pareto.csv")?;
    let design = Config::load_unresolved(&need("design.toml")?, &[])?;
    let validation: serde_json::Value = std::fs::read_to_string(need("validation.json")?)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();

    let ref_steps = |f: &dyn Fn(&crate::track::Section) -> f64| {
        reference.as_ref().map_or(Vec::new(), |r| steps(r, f))
    };
    let mut svgs: Vec<(&str, &str, String)> = Vec::new();
    // 1. The route, coloured by section type.
    let mut kinds: Vec<plots::Class> = vec![
        ("straight", GREY, Vec::new()),
        ("left curve", BLUE, Vec::new()),
        ("right curve", RED, Vec::new()),
    ];
    for (i, &s) in profile[0].iter().enumerate() {
        let k = extracted
            .sections
            .iter()
            .find(|x| s >= x.x_ini_m && s <= x.x_final_m)
            .map_or(0, |x| match x.radius_m {
                None => 0,
                Some(r) if r > 0.0 => 1,
                _ => 2,
            });
        kinds[k].2.push((profile[1][i], profile[2][i]));
    }
    // The point-cloud footprint: tile bounds, when the tiles are in metres
    // (their CRS is then the working frame of the profile).
    let mut footprint = Vec::new();
    if let Ok(paths) = crate::survey::las::expand(&config.survey.point_clouds) {
        for p in paths {
            if let Ok(t) = crate::survey::las::Tile::open(&p)
                && t.crs
                    .as_ref()
                    .is_some_and(|c| !c.is_geographic() && c.to_meter() == 1.0)
                // A metre EPSG code whose file declares feet (mvk-thin.las)
                // is not in metres either.
                && t.declared.xy_unit.as_ref().is_none_or(|u| u.m_per_unit == 1.0)
            {
                let b = t.bounds;
                // Dense outline points so the class plot draws the rectangle.
                for k in 0..=40 {
                    let f = f64::from(k) / 40.0;
                    footprint.push((b[0] + f * (b[2] - b[0]), b[1]));
                    footprint.push((b[0] + f * (b[2] - b[0]), b[3]));
                    footprint.push((b[0], b[1] + f * (b[3] - b[1])));
                    footprint.push((b[2], b[1] + f * (b[3] - b[1])));
                }
            }
        }
    }
    if !footprint.is_empty() {
        kinds.insert(0, ("point-cloud tiles", RGBColor(200, 200, 200), footprint));
    }
    svgs.push((
        "route",
        "The route (working CRS, m) by extracted section type, over the point-cloud tile footprints",
        classed("Route", "easting (m)", "northing (m)", &kinds, (760, 560)),
    ));
    // 2. Elevation and curvature against chainage.
    let z_ext: Vec<(f64, f64)> = profile[0]
        .iter()
        .zip(&profile[3])
        .map(|(&s, &z)| (s, z))
        .collect();
    svgs.push((
        "elevation",
        "Elevation: draped profile against the reference table",
        lines(
            "Elevation",
            "chainage (m)",
            "z (m)",
            &[
                Line {
                    label: "draped profile",
                    points: z_ext,
                    color: BLUE,
                },
                Line {
                    label: "reference sections",
                    points: ref_steps(&|s| s.z_ini_m).into_iter().step_by(2).collect(),
                    color: ORANGE,
                },
            ],
            (760, 320),
            false,
        ),
    ));
    let curv = |t: &SectionTable| steps(t, |s| s.radius_m.map_or(0.0, |r| 1.0 / r));
    svgs.push((
        "curvature",
        "Curvature 1/R: extracted against reference (+ = left)",
        lines(
            "Curvature",
            "chainage (m)",
            "1/R (1/m)",
            &[
                Line {
                    label: "extracted",
                    points: curv(&extracted),
                    color: BLUE,
                },
                Line {
                    label: "reference",
                    points: ref_steps(&|s| s.radius_m.map_or(0.0, |r| 1.0 / r)),
                    color: ORANGE,
                },
            ],
            (760, 320),
            false,
        ),
    ));
    // 3. Speed against distance for the chosen design (Fig. 8).
    let v: Vec<(f64, f64)> = trace[0]
        .iter()
        .zip(&trace[2])
        .map(|(&s, &v)| (s, v * 3.6))
        .collect();
    // The stops (`track.stops`): the trace's rows at rest (regime 0), one
    // mark per stop.
    let mut stops: Vec<(f64, f64)> = trace[0]
        .iter()
        .zip(&trace[4])
        .filter(|&(_, &r)| r == 0.0)
        .map(|(&s, _)| (s, 0.0))
        .collect();
    stops.dedup();
    svgs.push((
        "speed",
        "Speed of the chosen design (the paper's Fig. 8)",
        lines_marked(
            "Speed",
            "distance (m)",
            "v (km/h)",
            &[Line {
                label: "v",
                points: v,
                color: BLUE,
            }],
            (!stops.is_empty()).then_some(("stops", stops.as_slice())),
            (760, 320),
            false,
        ),
    ));
    // 4. The first kilometre with regimes (Fig. 9).
    let detail = config.report.detail_length_m;
    let names = [
        "1 force-limited",
        "2 power-limited",
        "3 constant speed",
        "4 braking",
    ];
    let colors = [BLUE, GREEN, GREY, RED];
    let mut acc: Vec<plots::Class> = names
        .iter()
        .zip(colors)
        .map(|(n, c)| (*n, c, Vec::new()))
        .collect();
    let mut spd = acc.clone();
    for (i, &s) in trace[0].iter().enumerate() {
        let r = trace[4][i] as usize;
        if s <= detail && (1..=4).contains(&r) {
            acc[r - 1].2.push((s, trace[3][i]));
            spd[r - 1].2.push((s, trace[2][i] * 3.6));
        }
    }
    svgs.push((
        "regimes_accel",
        "Acceleration over the first kilometre by regime (Fig. 9)",
        classed("Acceleration", "distance (m)", "a (m/s²)", &acc, (760, 300)),
    ));
    svgs.push((
        "regimes_speed",
        "Speed over the first kilometre by regime (Fig. 9)",
        classed("Speed", "distance (m)", "v (km/h)", &spd, (760, 300)),
    ));
    // 5. The Pareto front.
    let pareto_text =
        std::fs::read_to_string(&pareto_path).map_err(|e| Error::io(&pareto_path, e))?;
    let header: Vec<String> = pareto_text
        .lines()
        .next()
        .unwrap_or("")
        .split(',')
        .map(String::from)
        .collect();
    let col = |name: &str| header.iter().position(|h| h == name);
    let (cx, cy) = (col("e_c_kwh").unwrap_or(0), col("t_final_s").unwrap_or(1));
    let pts: Vec<(f64, f64)> = pareto_text
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect();
            Some((*f.get(cx)?, *f.get(cy)?))
        })
        .collect();
    let t_design = trace[1].last().copied().unwrap_or(f64::NAN);
    let e_design = trace[5].last().copied().unwrap_or(f64::NAN) / 3.6e6;
    let battery = checks::BatteryCheck::new(&design, e_design);
    svgs.push((
        "pareto",
        "Final front: e_c against t_final; the chosen design circled",
        scatter(
            "Pareto front",
            "e_c (kWh)",
            "t_final (s)",
            &pts,
            Some((e_design, t_design)),
            (760, 400),
        ),
    ));

    let mut written = Vec::new();
    if config.report.svg_files {
        for (name, _, svg) in &svgs {
            let p = out.join(format!("{name}.svg"));
            atomic_write(&p, svg.as_bytes())?;
            written.push(p);
        }
    }
    // The page.
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>evroute report: {}</title>\
         <style>body{{font-family:sans-serif;max-width:820px;margin:2em auto;color:#222}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #ccc;padding:4px 8px;text-align:right}}th{{background:#f4f4f4}}pre{{background:#f8f8f8;padding:1em;overflow-x:auto;font-size:12px}}\
         figure{{margin:1.5em 0}}figcaption{{color:#555;font-size:14px}}.warn{{background:#fff3cd;border:1px solid #e0b000;padding:.6em}}</style></head><body>",
        escape(&config.project.name)
    );
    let _ = write!(
        h,
        "<h1>evroute report: {}</h1>",
        escape(&config.project.name)
    );
    // The answer leads: the design and that it meets t_ref, or that none does.
    let summary = answer::load(out);
    if let Some(s) = &summary {
        h.push_str(&answer::headline(s));
    }
    let _ = write!(
        h,
        "<h2>Design (Table 3 style)</h2><table><tr><th></th><th>paper, Table 3</th><th>evroute</th></tr>\
         <tr><td>t_final (s)</td><td>168.4999999999947</td><td>{:.3}</td></tr>\
         <tr><td>m_b (kg)</td><td>35.12</td><td>{:.2}</td></tr>\
         <tr><td>i_t</td><td>4.011</td><td>{:.3}</td></tr>\
         <tr><td>e_c (kWh)</td><td>2.73</td><td>{:.3}</td></tr>\
         <tr><td>e_b = m_b β (kWh)</td><td>4.495</td><td>{:.3}</td></tr>\
         <tr><td>usable e_b · {} (kWh)</td><td></td><td>{:.3}</td></tr></table>",
        t_design,
        design.battery.mass_kg,
        design.powertrain.gear_ratio,
        e_design,
        battery.e_b_kwh,
        battery.usable_fraction,
        battery.usable_kwh
    );
    if let Some(w) = battery.warning() {
        let _ = write!(
            h,
            "<p class=\"warn\"><strong>Warning:</strong> {}</p>",
            escape(&w)
        );
    }
    if let Some(s) = &summary {
        h.push_str(&answer::cost_section(s));
    }
    h.push_str("<h2>Validation against the reference table</h2><table>");
    if validation["skipped"].as_bool() == Some(true) {
        let _ = write!(
            h,
            "<tr><td>skipped</td><td>{}</td></tr>",
            escape(
                validation["reason"]
                    .as_str()
                    .unwrap_or("no reference table")
            )
        );
    } else if let Some(obj) = validation.as_object() {
        for (k, v) in obj {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td></tr>",
                escape(k),
                escape(&v.to_string())
            );
        }
    }
    h.push_str("</table>");
    // Which boundaries failed, when validate wrote them (optional: older outputs lack the file).
    if let Ok(text) = std::fs::read_to_string(out.join(crate::validate::BOUNDARIES_FILE)) {
        h.push_str(&boundary_lists(&text));
    }
    for (_, caption, svg) in &svgs {
        let _ = write!(
            h,
            "<figure>{svg}<figcaption>{}</figcaption></figure>",
            escape(caption)
        );
    }
    let _ = writeln!(
        h,
        "<h2>Configuration used</h2><pre>{}</pre></body></html>",
        escape(&config.to_toml_string())
    );
    let page = out.join("report.html");
    atomic_write(&page, h.as_bytes())?;
    written.push(page);
    Ok(written)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The missed and extra boundaries of `validation_boundaries.csv` as two
/// HTML paragraphs (empty when there are none or the file does not parse).
fn boundary_lists(csv_text: &str) -> String {
    // Shortest form of the number (150.000 → 150); anything else as written.
    let radius = |r: &str| match r.parse::<f64>() {
        _ if r.is_empty() => "S".to_string(),
        Ok(x) => x.to_string(),
        Err(_) => r.to_string(),
    };
    let (mut missed, mut extra) = (Vec::new(), Vec::new());
    for line in csv_text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        if c.len() != 6 {
            continue;
        }
        let sides = format!("{} | {}", radius(c[4]), radius(c[5]));
        match c[0] {
            "missed" => missed.push(format!(
                "{} m ({sides}; nearest extracted {} m off)",
                c[1], c[3]
            )),
            "extra" => extra.push(format!("{} m ({sides})", c[2])),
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
                "<p><b>{what}</b> ({}): {}</p>",
                list.len(),
                escape(&list.join("; "))
            );
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::boundary_lists;

    #[test]
    fn boundary_lists_name_the_missed_and_the_extra() {
        let csv = "kind,reference_m,extracted_m,offset_m,radius_before_m,radius_after_m\n\
                   matched,100.000,103.000,3.000,,50.000\n\
                   extra,,130.000,,55.500,100\n\
                   missed,160.000,170.000,10.000,50.000,\n";
        let h = boundary_lists(csv);
        assert!(
            h.contains("(1): 160.000 m (50 | S; nearest extracted 10.000 m off)"),
            "{h}"
        );
        // A hand-written radius without decimals is kept as it is.
        assert!(h.contains("(1): 130.000 m (55.5 | 100)"), "{h}");
        assert!(!h.contains("103.000"));
        let none = "kind,reference_m,extracted_m,offset_m,radius_before_m,radius_after_m\n";
        assert_eq!(boundary_lists(none), "");
        assert_eq!(boundary_lists("not,a,table"), "");
    }
}
