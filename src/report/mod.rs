//! `evroute report`: out/report.html, self-contained (inline SVG, no
//! scripts, no fonts), and the same plots as .svg files.

pub mod answer;
pub mod checks;
mod figures;
pub mod plots;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::config::Config;
use crate::error::{Error, Result};
use crate::io::atomic_write;
use crate::track::{Finish, SectionTable};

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

/// Writes out/report.html (and the plots as .svg when `report.svg_files`).
pub fn run(config: &Config) -> Result<Vec<PathBuf>> {
    let out = &config.project.out_dir;
    let inp = load(config)?;
    let mut figures = figures::route_figures(config, &inp);
    figures.extend(figures::profile_figures(&inp));
    figures.extend(figures::speed_figures(config, &inp));
    figures.push(figures::pareto_figure(&inp)?);
    let mut written = Vec::new();
    if config.report.svg_files {
        for (name, _, svg) in &figures {
            let p = out.join(format!("{name}.svg"));
            atomic_write(&p, svg.as_bytes())?;
            written.push(p);
        }
    }
    let page = out.join("report.html");
    atomic_write(&page, page_html(config, &inp, &figures).as_bytes())?;
    written.push(page);
    Ok(written)
}

/// What the report reads from out/ (and the reference table).
struct Inputs {
    profile: Vec<Vec<f64>>,
    extracted: SectionTable,
    reference: Option<SectionTable>,
    trace: Vec<Vec<f64>>,
    pareto_path: PathBuf,
    design: Config,
    validation: serde_json::Value,
}

/// A plot: file stem, caption, SVG.
type Figure = (&'static str, &'static str, String);

fn load(config: &Config) -> Result<Inputs> {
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

    Ok(Inputs {
        profile,
        extracted,
        reference,
        trace,
        pareto_path,
        design,
        validation,
    })
}

/// The page: the answer, the design against Table 3, what it costs, the
/// validation, the figures and the configuration.
fn page_html(config: &Config, inp: &Inputs, svgs: &[Figure]) -> String {
    let out = &config.project.out_dir;
    let (design, validation) = (&inp.design, &inp.validation);
    let t_design = inp.trace[1].last().copied().unwrap_or(f64::NAN);
    let e_design = inp.trace[5].last().copied().unwrap_or(f64::NAN) / 3.6e6;
    let battery = checks::BatteryCheck::new(design, e_design);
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
    for (_, caption, svg) in svgs {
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
    h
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
