//! `evroute report`: out/report.html, self-contained (inline SVG, no
//! scripts, no fonts, no external references), and the same plots as .svg
//! files. The page leads with the answer (the design, t_ref met or not
//! and by how much, e_c against e_b, the figures that matter, warnings),
//! then the design, its cost and sensitivities, the survey, the road, the
//! validation, the figures and the configuration, each with an anchor in
//! the table of contents. Every number is printed to stated digits
//! ([`fmt`]); the same outputs give the same bytes.

pub mod answer;
pub mod checks;
mod figures;
pub mod fmt;
mod headline;
mod page;
pub mod plots;
mod robust;
mod routes;
mod tables;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::config::Config;
use crate::error::{Error, Result};
use crate::io::atomic_write;
use crate::road::stage::RoadSummary;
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
    figures.extend(figures::road_figures(&inp));
    figures.extend(figures::speed_figures(config, &inp));
    figures.push(figures::pareto_figure(&inp)?);
    if let Some(o) = &inp.optimize {
        figures.extend(routes::route_figures(out, o));
    }
    let mut written = Vec::new();
    if config.report.svg_files {
        for (name, _, svg) in &figures {
            let p = out.join(format!("{name}.svg"));
            atomic_write(&p, svg.as_bytes())?;
            written.push(p);
        }
    }
    let path = out.join("report.html");
    atomic_write(&path, page::html(config, &inp, &figures).as_bytes())?;
    written.push(path);
    Ok(written)
}

/// The files in out/ the report must find.
const REQUIRED: &[&str] = &[
    "profile.csv",
    "sections.csv",
    "design_trace.csv",
    "design.toml",
    "pareto.csv",
    "validation.json",
];

/// The files of [`REQUIRED`] that only a survey's run writes.
const SURVEY_OUTPUTS: &[&str] = &["profile.csv", "sections.csv", "validation.json"];

/// The section table the design was optimized on, when out/ holds no
/// survey's profile (`evroute optimize` on a table, e.g. a bus line or a
/// delivery round): the report then draws the road from it.
fn table_only(out: &Path) -> Option<PathBuf> {
    if out.join("profile.csv").exists() {
        return None;
    }
    let table = json_file(&out.join("optimize.json"))["sections"]
        .as_str()
        .map(PathBuf::from)?;
    table.is_file().then_some(table)
}

/// A section table as the profile's columns (s, x, y, z): every section's
/// start and the last one's end, with no plan position.
fn table_profile(table: &SectionTable) -> Vec<Vec<f64>> {
    let s0 = table.sections.first().map_or(0.0, |s| s.x_ini_m);
    let ends: Vec<(f64, f64)> = table
        .sections
        .iter()
        .map(|s| (s.x_ini_m, s.z_ini_m))
        .chain(table.sections.last().map(|s| (s.x_final_m, s.z_final_m)))
        .collect();
    vec![
        ends.iter().map(|e| e.0 - s0).collect(),
        vec![f64::NAN; ends.len()],
        vec![f64::NAN; ends.len()],
        ends.iter().map(|e| e.1).collect(),
    ]
}

/// The files in out/ the report shows when they are there (older outputs,
/// or a road not relocated, lack some).
const OPTIONAL: &[&str] = &[
    "optimize.json",
    "summary.json",
    "ingest.json",
    crate::validate::BOUNDARIES_FILE,
];

/// Every file the report reads (whatever exists of them): with
/// [`key_text`], all the report's stage key must cover for a cached
/// report to show what a fresh one would.
pub fn key_inputs(config: &Config) -> Vec<PathBuf> {
    let out = &config.project.out_dir;
    let table = table_only(out);
    let mut files: Vec<PathBuf> = match &table {
        // No survey: the table the optimizer drove stands for the survey's
        // outputs.
        Some(table) => REQUIRED
            .iter()
            .filter(|f| !SURVEY_OUTPUTS.contains(f))
            .map(|f| out.join(f))
            .chain(std::iter::once(table.clone()))
            .collect(),
        None => REQUIRED.iter().map(|f| out.join(f)).collect(),
    };
    let mut optional: Vec<PathBuf> = OPTIONAL.iter().map(|f| out.join(f)).collect();
    optional.extend(
        config
            .routes
            .iter()
            .map(|r| routes::trace_path(out, &r.name)),
    );
    if table.is_none() {
        optional.extend(road_files(config));
        if crate::validate::skip_reason(config).is_none() {
            optional.push(config.sections.reference.clone());
        }
    }
    files.extend(optional.into_iter().filter(|p| p.is_file()));
    files
}

/// What the report shows besides its files: the whole configuration (its
/// title, the listing) and the point-cloud tiles' footprints on the route.
pub fn key_text(config: &Config) -> String {
    let mut text = config.to_toml_string();
    for b in figures::tile_footprints(config) {
        let _ = writeln!(text, "tile {:?}", b);
    }
    text
}

/// road.json and road.csv when ingest relocates the road (else stale
/// files of an earlier run, not shown).
fn road_files(config: &Config) -> Vec<PathBuf> {
    if config.road.plan_source == crate::config::PlanSource::Vertices {
        return Vec::new();
    }
    let out = &config.project.out_dir;
    vec![
        out.join(crate::road::stage::SUMMARY_FILE),
        out.join("road.csv"),
    ]
}

/// What the report reads from out/ (and the reference table).
struct Inputs {
    profile: Vec<Vec<f64>>,
    drape: tables::DrapeStats,
    extracted: SectionTable,
    reference: Option<SectionTable>,
    trace: Vec<Vec<f64>>,
    pareto_path: PathBuf,
    design: Config,
    validation: Value,
    boundaries: Option<String>,
    optimize: Option<Value>,
    summary: Value,
    ingest: Value,
    road: Option<RoadSummary>,
    road_csv: Option<Vec<Vec<f64>>>,
    /// No survey: the section table the design was optimized on.
    table_only: Option<PathBuf>,
}

/// A plot: file stem, caption, SVG.
type Figure = (&'static str, String, String);

/// A JSON file as a value; `Null` when absent or unreadable.
fn json_file(path: &Path) -> Value {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default()
}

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
    let table_only = table_only(out);
    let (profile, drape, extracted, reference, validation) = match &table_only {
        Some(path) => {
            // The first route's finish over routes (its table's, when an
            // Appendix A form table needs one).
            let track = if config.routes.is_empty() {
                config.track.clone()
            } else {
                config.route_config(0).track
            };
            let finish = Finish {
                x_m: track.finish_m,
                z_m: track.finish_z_m,
            };
            let table = SectionTable::read(path, finish)?.table;
            let skipped = serde_json::json!({
                "skipped": true,
                "reason": format!("no survey: the design was optimized on the section table {}", path.display()),
            });
            (
                table_profile(&table),
                tables::DrapeStats::default(),
                table,
                None,
                skipped,
            )
        }
        None => {
            let profile_path = need("profile.csv")?;
            let profile = columns(&profile_path, &["s_m", "x", "y", "z_m"])?;
            let drape = tables::DrapeStats::read(&profile_path);
            let extracted = SectionTable::read(&need("sections.csv")?, finish)?.table;
            // No reference table: validate was skipped and the plots show none.
            let reference = match crate::validate::skip_reason(config) {
                Some(_) => None,
                None => Some(SectionTable::read(&config.sections.reference, finish)?.table),
            };
            let validation = json_file(&need("validation.json")?);
            (profile, drape, extracted, reference, validation)
        }
    };
    let trace = columns(
        &need("design_trace.csv")?,
        &["s_m", "t_s", "v_ms", "a_ms2", "regime", "energy_j"],
    )?;
    let pareto_path = need("pareto.csv")?;
    let design = Config::load_unresolved(&need("design.toml")?, &[])?;
    let [road_json, road_csv] = match road_files(config).as_slice() {
        [j, c] if table_only.is_none() => [Some(j.clone()), Some(c.clone())],
        _ => [None, None],
    };
    // A survey's summaries (none without a survey: stale ones are not shown).
    let survey_json = |name: &str| match table_only {
        None => json_file(&out.join(name)),
        Some(_) => Value::Null,
    };
    Ok(Inputs {
        profile,
        drape,
        extracted,
        reference,
        trace,
        pareto_path,
        design,
        validation,
        boundaries: std::fs::read_to_string(out.join(crate::validate::BOUNDARIES_FILE)).ok(),
        optimize: answer::load(out),
        summary: survey_json("summary.json"),
        ingest: survey_json("ingest.json"),
        road: road_json.and_then(|p| serde_json::from_value(json_file(&p)).ok()),
        road_csv: road_csv.and_then(|p| {
            columns(&p, &["s_m", "offset_m", "width_m", "lateral_sd_m", "seen"]).ok()
        }),
        table_only,
    })
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
