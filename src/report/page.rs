//! The page: title, table of contents, the answer, then one section per
//! stage with its figures beside its tables, and the configuration.

use std::fmt::Write as _;

use super::checks::BatteryCheck;
use super::{Figure, Inputs, answer, escape, headline, tables};
use crate::config::Config;

const STYLE: &str = "\
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,'DejaVu Sans',sans-serif;max-width:940px;margin:1.5em auto;padding:0 1em;color:#222;line-height:1.45;font-size:16px}\
h1{font-size:1.9em;margin:.2em 0}h2{font-size:1.45em;border-bottom:1px solid #ddd;padding-bottom:.2em;margin-top:1.8em}h3{font-size:1.1em;margin:.4em 0}\
table{border-collapse:collapse;margin:.7em 0}td,th{border:1px solid #ccc;padding:4px 10px;text-align:right;font-variant-numeric:tabular-nums;vertical-align:top}\
th{background:#f4f4f4;font-weight:600}tr>th:first-child{text-align:left}\
.kv th{font-weight:normal;background:#f7f7f7;text-align:left}.kv td{text-align:left}td.key{font-family:monospace;color:#555;text-align:left}\
.headline{border:2px solid #9ab;border-radius:6px;padding:.2em 1.2em 1em;background:#fbfcfd}.headline h2{border:0;margin-top:.5em}\
.design{font-size:1.15em}.verdict{padding-left:1.2em}.verdict li{margin:.3em 0}\
.ok{color:#17652a}.bad{color:#a4001c}\
.warn{background:#fff3cd;border:1px solid #e0b000;border-radius:4px;padding:.4em 1em;margin:.8em 0}.warn ul{margin:.3em 0;padding-left:1.2em}\
nav.toc{background:#f6f8fa;border:1px solid #ddd;border-radius:6px;padding:.5em 1em;margin:1em 0;font-size:15px}nav.toc ol{margin:.2em 0;padding-left:1.4em}\
a{color:#0b5cad}figure{margin:1.2em 0}figure svg{width:100%;height:auto;display:block}figcaption{color:#444;font-size:14px;margin-top:.3em}\
details{margin:.5em 0}summary{cursor:pointer}ul.cols{columns:2;font-size:14px}\
.sens td{white-space:nowrap}pre{background:#f8f8f8;padding:1em;overflow-x:auto;font-size:13px}";

/// A page section: anchor, title, body HTML, the figures it shows.
struct Section {
    id: &'static str,
    title: &'static str,
    body: String,
    figures: &'static [&'static str],
}

/// The whole page.
pub(super) fn html(config: &Config, inp: &Inputs, figures: &[Figure]) -> String {
    let t_final_s = inp.trace[1].last().copied().unwrap_or(f64::NAN);
    let e_c_kwh = inp.trace[5].last().copied().unwrap_or(f64::NAN) / 3.6e6;
    let battery = BatteryCheck::new(&inp.design, e_c_kwh);
    let head = headline::gather(config, inp, t_final_s, battery);
    let sections = sections(config, inp, t_final_s, &battery);
    let name = escape(&config.project.name);
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>evroute report: {name}</title><style>{STYLE}</style></head><body>\
         <h1>evroute report: {name}</h1>"
    );
    h.push_str(&toc(&sections, figures));
    h.push_str(&headline::html(&head));
    for s in &sections {
        let _ = write!(h, "<section id=\"{}\"><h2>{}</h2>{}", s.id, s.title, s.body);
        for name in s.figures {
            if let Some((stem, caption, svg)) = figures.iter().find(|f| f.0 == *name) {
                let _ = write!(
                    h,
                    "<figure id=\"fig-{stem}\">{svg}<figcaption>{}</figcaption></figure>",
                    escape(caption)
                );
            }
        }
        h.push_str("</section>");
    }
    let _ = writeln!(
        h,
        "<section id=\"config\"><h2>Configuration used</h2>\
         <details><summary>pipeline configuration as resolved (every key)</summary><pre>{}</pre></details></section></body></html>",
        escape(&config.to_toml_string())
    );
    h
}

/// The table of contents: every section and, under it, its figures.
fn toc(sections: &[Section], figures: &[Figure]) -> String {
    let mut h = String::from(
        "<nav class=\"toc\"><b>Contents</b><ol><li><a href=\"#answer\">Answer</a></li>",
    );
    for s in sections {
        let _ = write!(h, "<li><a href=\"#{}\">{}</a>", s.id, s.title);
        let shown: Vec<&Figure> = s
            .figures
            .iter()
            .filter_map(|n| figures.iter().find(|f| f.0 == *n))
            .collect();
        if !shown.is_empty() {
            h.push_str(" — figures: ");
            let links: Vec<String> = shown
                .iter()
                .map(|f| format!("<a href=\"#fig-{0}\">{0}</a>", f.0))
                .collect();
            h.push_str(&links.join(", "));
        }
        h.push_str("</li>");
    }
    h.push_str("<li><a href=\"#config\">Configuration used</a></li></ol></nav>");
    h
}

fn sections(config: &Config, inp: &Inputs, t_final_s: f64, battery: &BatteryCheck) -> Vec<Section> {
    let mut design = tables::design_table(inp, t_final_s, battery);
    if let Some(w) = battery.warning() {
        let _ = write!(
            design,
            "<p class=\"warn\"><strong>Warning:</strong> {}</p>",
            escape(&w)
        );
    }
    if let Some(line) = inp.optimize.as_ref().and_then(|o| o["headline"].as_str()) {
        let _ = write!(
            design,
            "<p>The optimizer's line: <code>{}</code></p>",
            escape(line)
        );
    }
    let (cost, sensitivity) = match &inp.optimize {
        Some(o) => (answer::cost_section(o), answer::sensitivity_section(o)),
        None => {
            let none = "<p>No optimize.json: run `evroute run`.</p>".to_string();
            (none.clone(), none)
        }
    };
    let mut sections = vec![
        Section {
            id: "design",
            title: "The design (Table 3 style)",
            body: design,
            figures: &["pareto"],
        },
        Section {
            id: "drive",
            title: "The chosen design on the road",
            body: stops_note(config),
            figures: &["speed", "regimes_accel", "regimes_speed"],
        },
        Section {
            id: "cost",
            title: "What the answer costs",
            body: cost,
            figures: &[],
        },
        Section {
            id: "sensitivity",
            title: "Sensitivity to the fixed parameters",
            body: sensitivity,
            figures: &[],
        },
        Section {
            id: "survey",
            title: "The survey and the drape",
            body: match &inp.table_only {
                Some(t) => format!(
                    "<p>No survey: the design was optimized on the section table <code>{}</code> \
                     (`evroute optimize` on a table); the elevation below is its sections' ends.</p>",
                    escape(&t.display().to_string())
                ),
                None => tables::survey_table(inp),
            },
            figures: &["route", "elevation"],
        },
        Section {
            id: "road",
            title: "The road found in the cloud",
            body: match (&inp.road, &inp.table_only) {
                (_, Some(_)) => "<p>No survey, no road to find in a cloud.</p>".into(),
                (Some(r), None) => tables::road_table(r),
                (None, None) => "<p>Not relocated: road.plan_source = \"vertices\" (the sections follow the centerline's vertices).</p>".into(),
            },
            figures: &["road_offset", "road_width"],
        },
        Section {
            id: "validation",
            title: "Sections against the reference table",
            body: validation_body(inp),
            figures: &["curvature"],
        },
    ];
    if let Some(body) = inp
        .optimize
        .as_ref()
        .and_then(super::robust::robust_section)
    {
        let at = sections
            .iter()
            .position(|s| s.id == "sensitivity")
            .unwrap_or(0);
        sections.insert(
            at,
            Section {
                id: "robust",
                title: "Design under uncertainty",
                body,
                figures: &[],
            },
        );
    }
    if let Some(body) = inp
        .optimize
        .as_ref()
        .and_then(super::routes::routes_section)
    {
        let at = sections.iter().position(|s| s.id == "drive").unwrap_or(0);
        sections.insert(
            at,
            Section {
                id: "routes",
                title: "The routes",
                body,
                figures: &["routes_speed", "routes_energy"],
            },
        );
    }
    sections
}

/// The stops the speed plot marks, when there are any.
fn stops_note(config: &Config) -> String {
    let stops = &config.track.stops;
    if stops.is_empty() {
        return String::new();
    }
    let list: Vec<String> = stops
        .iter()
        .map(|s| {
            format!(
                "{} m ({} s)",
                super::fmt::fixed(s.at_m, 1),
                super::fmt::sig(s.dwell_s, 3)
            )
        })
        .collect();
    format!(
        "<p>Stops (track.stops, circled on the speed plot): {}.</p>",
        escape(&list.join(", "))
    )
}

fn validation_body(inp: &Inputs) -> String {
    if inp.table_only.is_some() {
        return "<p>No survey, so no extracted sections to check: the section table is the road.</p>".into();
    }
    let v = &inp.validation;
    if v["skipped"].as_bool() == Some(true) {
        return format!(
            "<p class=\"warn\">validate skipped: {}. Set sections.reference to a section table to compare the extracted sections with it.</p>",
            escape(v["reason"].as_str().unwrap_or("no reference table"))
        );
    }
    let mut h = tables::validation_table(v);
    if let Some(text) = &inp.boundaries {
        h.push_str(&tables::boundary_lists(text));
    }
    h
}
