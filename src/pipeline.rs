//! `evroute run`: every stage in order, each reused when its inputs and
//! config are unchanged.
//!
//! synth (when the configured point clouds are the synthetic survey's:
//! redone when its keys changed or its tiles are gone) → ingest →
//! sections → validate (against `sections.reference`) → simulate (on the
//! extracted sections) → optimize (on them). A stage's key is a 64-bit
//! FNV-1a hash of its name, its config sections (as TOML) and the contents of
//! its input files. Each stage's key and a hash of the outputs it wrote are
//! recorded in `out/stages.json`; a stage whose key is unchanged is skipped
//! when its outputs are still the bytes it wrote. An output changed since
//! (edited by hand, as the stage files are meant to be) is kept and the
//! stage line says so; the stage commands run on their own (`evroute
//! sections`, …) drop their stage's record, so the next `run` redoes that
//! stage with pipeline.toml's settings rather than reuse a result made with
//! others. A failing stage stops the run and leaves every earlier output as
//! it was (each file is written atomically).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::config::Config;
use crate::error::{Error, Result};
use crate::io::atomic_write;

/// What a stage did.
#[derive(Debug, Clone, PartialEq)]
pub struct StageLine {
    /// Stage name.
    pub stage: &'static str,
    /// Reused from an earlier run (its key had not changed).
    pub cached: bool,
    /// Not run: it had nothing to work on (validate without a reference
    /// table); `summary` says why.
    pub skipped: bool,
    /// One line of what it did.
    pub summary: String,
    /// Wall time of the stage (s).
    pub seconds: f64,
}

/// Progress of the long stages, for a terminal's bars.
pub trait Progress {
    /// Ingest is about to read tile `i` of `n`.
    fn tile(&mut self, _i: usize, _n: usize) {}
    /// The drape has done `done` of `count` stations.
    fn drape(&mut self, _done: usize, _count: usize) {}
    /// The optimizer finished generation `g` of at most `max`.
    fn generation(&mut self, _g: usize, _max: usize) {}
    /// A stage ended.
    fn stage(&mut self, _line: &StageLine) {}
    /// A stage has something to say (shown at once: it may explain a
    /// failure that follows).
    fn warning(&mut self, _message: &str) {}
}

/// No progress display.
pub struct Quiet;
impl Progress for Quiet {}

/// FNV-1a 64.
#[derive(Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn file(&mut self, path: &Path) -> Result<()> {
        let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        self.bytes(path.to_string_lossy().as_bytes());
        self.bytes(&(data.len() as u64).to_le_bytes());
        self.bytes(&data);
        Ok(())
    }
}

fn toml_of<T: serde::Serialize>(v: &T) -> String {
    toml::to_string(v).unwrap_or_default()
}

fn key(stage: &str, parts: &[String], files: &[PathBuf]) -> Result<String> {
    let mut h = Fnv::new();
    h.bytes(stage.as_bytes());
    for p in parts {
        h.bytes(p.as_bytes());
    }
    for f in files {
        h.file(f)?;
    }
    Ok(format!("{:016x}", h.0))
}

/// What `out/stages.json` records of one stage.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Record {
    /// The stage's key (config and inputs).
    key: String,
    /// Each output's path and the hash of its bytes as the stage wrote them.
    outputs: BTreeMap<String, String>,
}

/// Each file's path and the hash of its contents; `None` if one is missing.
fn outputs_hash(files: &[PathBuf]) -> Option<BTreeMap<String, String>> {
    files
        .iter()
        .map(|f| {
            let mut h = Fnv::new();
            h.file(f).ok()?;
            Some((f.display().to_string(), format!("{:016x}", h.0)))
        })
        .collect()
}

/// The recorded stages (none when the file is missing, unreadable or of an
/// older layout: every stage is then redone).
fn load_keys(out: &Path) -> BTreeMap<String, Record> {
    std::fs::read_to_string(out.join("stages.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default()
}

fn save_keys(out: &Path, keys: &BTreeMap<String, Record>) -> Result<()> {
    let text = serde_json::to_string_pretty(keys).unwrap_or_default() + "\n";
    atomic_write(&out.join("stages.json"), text.as_bytes())
}

/// Drops the records of `stages` from `out_dir/stages.json`, so that the
/// next `evroute run` redoes them: for the stage commands run on their own,
/// whose settings or inputs may differ from the pipeline's. A missing
/// record file is not an error.
pub fn forget(out_dir: &Path, stages: &[&str]) -> Result<()> {
    let mut keys = load_keys(out_dir);
    let before = keys.len();
    keys.retain(|k, _| !stages.contains(&k.as_str()));
    if keys.len() == before {
        return Ok(());
    }
    save_keys(out_dir, &keys)
}

/// An error naming `key` unless `path` is a file.
fn require_file(key: &str, path: &Path, what: &str) -> Result<()> {
    if path.is_file() {
        return Ok(());
    }
    Err(Error::config(
        key,
        format!(
            "{}: no such file; expected {what}. A relative path in a config file is relative to that file's directory",
            path.display()
        ),
    ))
}

/// Validate without a reference table: nothing to compare, so the stage
/// writes `validation.json` saying why (the report shows it), drops the
/// per-boundary file of an earlier run and its record.
fn skip_validate(out: &Path, why: &str, keys: &mut BTreeMap<String, Record>) -> Result<StageLine> {
    let started = std::time::Instant::now();
    let text = serde_json::to_string_pretty(&serde_json::json!({
        "skipped": true,
        "reason": why,
    }))
    .unwrap_or_default()
        + "\n";
    atomic_write(&out.join("validation.json"), text.as_bytes())?;
    let stale = out.join(crate::validate::BOUNDARIES_FILE);
    if let Err(e) = std::fs::remove_file(&stale)
        && e.kind() != std::io::ErrorKind::NotFound
    {
        return Err(Error::io(&stale, e));
    }
    if keys.remove("validate").is_some() {
        save_keys(out, keys)?;
    }
    Ok(StageLine {
        stage: "validate",
        cached: false,
        skipped: true,
        summary: format!(
            "skipped: {why}; set sections.reference to compare the sections against a table"
        ),
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Runs every stage. `force` redoes all of them.
pub fn run(config: &Config, force: bool, progress: &mut dyn Progress) -> Result<Vec<StageLine>> {
    let out = config.project.out_dir.clone();
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
    let mut keys = if force {
        BTreeMap::new()
    } else {
        load_keys(&out)
    };
    let mut lines = Vec::new();
    let mut road_lines: Vec<StageLine> = Vec::new();
    let mut step = |stage: &'static str,
                    k: String,
                    outputs: &[PathBuf],
                    keys: &mut BTreeMap<String, Record>,
                    work: &mut dyn FnMut() -> Result<String>|
     -> Result<StageLine> {
        let started = std::time::Instant::now();
        let recorded = keys.get(stage).filter(|r| r.key == k);
        let now = recorded.and_then(|_| outputs_hash(outputs));
        let line = if let (Some(r), Some(now)) = (recorded, now) {
            let edited: Vec<&str> = now
                .iter()
                .filter(|(path, hash)| r.outputs.get(*path) != Some(*hash))
                .map(|(path, _)| path.as_str())
                .collect();
            let summary = if edited.is_empty() {
                "unchanged, reused".to_string()
            } else {
                format!(
                    "kept as edited: {} changed since this stage wrote it (`evroute run --force` redoes it)",
                    edited.join(", ")
                )
            };
            StageLine {
                stage,
                cached: true,
                skipped: false,
                summary,
                seconds: started.elapsed().as_secs_f64(),
            }
        } else {
            keys.remove(stage);
            let mut summary = work()?;
            if let Some(first) = outputs.first() {
                let names: Vec<String> = outputs
                    .iter()
                    .map(|p| {
                        p.file_name()
                            .map_or(String::new(), |n| n.to_string_lossy().into_owned())
                    })
                    .collect();
                summary = format!(
                    "{summary} -> {}/{{{}}}",
                    first
                        .parent()
                        .map_or(String::new(), |d| d.display().to_string()),
                    names.join(",")
                );
            }
            let written = outputs_hash(outputs).unwrap_or_default();
            keys.insert(
                stage.to_string(),
                Record {
                    key: k,
                    outputs: written,
                },
            );
            save_keys(&out, keys)?;
            StageLine {
                stage,
                cached: false,
                skipped: false,
                summary,
                seconds: started.elapsed().as_secs_f64(),
            }
        };
        lines.push(line.clone());
        Ok(line)
    };

    // synth, when the configured clouds are absent and are the synthetic
    // survey's (under synth.out_dir); a user's missing tiles are an error
    // that names survey.point_clouds (from expand, below).
    let clouds_exist = crate::survey::las::expand(&config.survey.point_clouds).is_ok();
    let synthetic = config
        .survey
        .point_clouds
        .iter()
        .all(|p| Path::new(p).starts_with(&config.synth.out_dir));
    // The synthetic survey is redone when its keys changed (its tiles would
    // be stale) or its tiles are gone; of [track] it reads only the
    // Appendix A table's finish, so a change of grip or stops keeps it.
    if synthetic {
        if !clouds_exist {
            keys.remove("synth");
        }
        let finish = format!(
            "finish_m = {:?}\nfinish_z_m = {:?}\n",
            config.track.finish_m, config.track.finish_z_m
        );
        let k = key(
            "synth",
            &[toml_of(&config.synth), finish],
            std::slice::from_ref(&config.synth.sections),
        )?;
        let l = step("synth", k, &[], &mut keys, &mut || {
            let s = crate::synth::run(config, None)?.summary;
            Ok(format!(
                "{} points in {} tiles along {:.1} m -> {}",
                s.points, s.tiles, s.length_m, s.out_dir
            ))
        })?;
        progress.stage(&l);
    }
    let tiles = crate::survey::las::expand(&config.survey.point_clouds)?;
    require_file(
        "centerline.path",
        &config.centerline.path,
        "the road's centerline (GeoJSON, GPX or CSV)",
    )?;
    let mut inputs = tiles.clone();
    inputs.extend(crate::survey::dem::expand(&config.survey.dem)?);
    inputs.push(config.centerline.path.clone());
    // The road's relocation runs inside ingest (it needs the points in
    // memory: crate::road::stage), so [road] is part of ingest's key.
    let relocating = config.road.plan_source != crate::config::PlanSource::Vertices;
    let mut ingest_parts = vec![toml_of(&config.survey), toml_of(&config.centerline)];
    let mut ingest_outputs = vec![
        out.join("profile.csv"),
        out.join("profile.geojson"),
        out.join(crate::survey::stage::VERTICES_FILE),
        out.join("ingest.json"),
    ];
    if relocating {
        ingest_parts.push(toml_of(&config.road));
        ingest_outputs.extend(crate::road::stage::outputs(&out));
    }
    let k = key("ingest", &ingest_parts, &inputs)?;
    let l = step("ingest", k, &ingest_outputs, &mut keys, &mut || {
        let s = crate::survey::stage::run(config, |step| match step {
            crate::survey::stage::IngestStep::Tile { index, count } => progress.tile(index, count),
            crate::survey::stage::IngestStep::Drape { done, count } => progress.drape(done, count),
            crate::survey::stage::IngestStep::Warning(w) => progress.warning(&w),
        })?
        .summary;
        let dem = s.dem.map_or(String::new(), |d| {
            format!(
                "; {} on the point cloud, {} on the DTM ({} file(s))",
                d.stations_cloud, d.stations_dem, d.files
            )
        });
        Ok(format!(
            "{} tiles, {} points, {} ground in the corridor; {} stations over {:.1} m ({} filled){dem}",
            s.tiles_read, s.points_read, s.ground_points, s.stations, s.length_m, s.filled_stations
        ))
    })?;
    progress.stage(&l);
    if relocating {
        let road = crate::road::stage::stage_line(&out, l.cached);
        progress.stage(&road);
        road_lines.push(road);
    }
    // The vertices ingest wrote feed the sections' uncertainty when present.
    // With a relocated road they are its axis (and road.csv gives the width).
    let road_csv = out.join("road.csv");
    let vertices = out.join(crate::survey::stage::VERTICES_FILE);
    let mut inputs = vec![out.join("profile.csv")];
    if vertices.exists() {
        inputs.push(vertices);
    }
    if relocating && road_csv.exists() {
        inputs.push(road_csv);
    }
    // Its CRS (epsg) places sections.geojson.
    let ingest_meta = out.join("ingest.json");
    if ingest_meta.exists() {
        inputs.push(ingest_meta);
    }
    // The sections stage simulates the table against the alignment (its
    // fidelity; the faithful table), so the vehicle is among its inputs.
    let k = key(
        "sections",
        &[
            toml_of(&config.sections),
            toml_of(&config.project),
            toml_of(&config.track),
            toml_of(&config.vehicle),
            toml_of(&config.powertrain),
            toml_of(&config.battery),
            toml_of(&config.driving),
            toml_of(&config.simulation),
        ],
        &inputs,
    )?;
    let l = step(
        "sections",
        k,
        &[out.join("sections.csv")],
        &mut keys,
        &mut || {
            let (s, _) = crate::track::sections_stage::run(config)?;
            let precision = match (s.vertex_noise_m, s.radius_rel_sd_median) {
                (Some(sigma), Some(rel)) => format!(
                    "; vertices {sigma:.2} m off the fitted axis, radii to ±{:.0} % (median, Cramér–Rao)",
                    100.0 * rel
                ),
                _ => format!(
                    "; stations scatter {:.2} m about the fitted axis",
                    s.station_scatter_m
                ),
            };
            let a = &s.alignment;
            let fidelity = match (a.table_t_final_rel_error, a.table_e_c_rel_error) {
                (Some(t), Some(e)) => format!(
                    "; {} table vs the alignment: t_final {:+.2} %, e_c {:+.2} %",
                    a.table.name(),
                    100.0 * t,
                    100.0 * e
                ),
                _ => String::new(),
            };
            Ok(format!(
                "{} sections ({} straights) over {:.1} m{precision}; alignment {} elements ({} clothoids), {} vertical curves{fidelity}",
                s.sections,
                s.straights,
                s.length_m,
                a.plan_elements,
                a.clothoids,
                a.vertical_curves
            ))
        },
    )?;
    progress.stage(&l);
    let extracted = out.join("sections.csv");
    let model = [
        toml_of(&config.track),
        toml_of(&config.vehicle),
        toml_of(&config.powertrain),
        toml_of(&config.battery),
        toml_of(&config.driving),
        toml_of(&config.simulation),
    ];
    let mut vparts = model.to_vec();
    vparts.push(toml_of(&config.sections));
    let l = if let Some(why) = crate::validate::skip_reason(config) {
        skip_validate(&out, &why, &mut keys)?
    } else {
        let k = key(
            "validate",
            &vparts,
            &[extracted.clone(), config.sections.reference.clone()],
        )?;
        step(
            "validate",
            k,
            &[
                out.join("validation.json"),
                out.join(crate::validate::BOUNDARIES_FILE),
            ],
            &mut keys,
            &mut || {
                let (r, _) = crate::validate::run(config, None)?;
                let text = serde_json::to_string_pretty(&r).unwrap_or_default() + "\n";
                atomic_write(&out.join("validation.json"), text.as_bytes())?;
                Ok(format!(
                    "boundary F1 {:.3}, radius error {}, z RMSE {:.3} m; t_final {:+.2} %, e_c {:+.2} % against the reference",
                    r.boundary_f1,
                    r.radius_error_text(true),
                    r.z_rmse_m,
                    100.0 * r.t_final_rel_diff,
                    100.0 * r.e_c_rel_diff
                ))
            },
        )?
    };
    // Listed after sections at the end (`step` holds `lines` until then).
    let skipped_validate = l.skipped.then(|| l.clone());
    progress.stage(&l);
    let k = key("simulate", &model, std::slice::from_ref(&extracted))?;
    let l = step(
        "simulate",
        k,
        &[out.join("trace.csv"), out.join("summary.json")],
        &mut keys,
        &mut || {
            let run = crate::sim::stage::run(config, Some(&extracted))?;
            for w in &run.warnings {
                progress.warning(w);
            }
            for v in &run.violations {
                progress.warning(&v.to_string());
            }
            let s = run.summary;
            Ok(format!(
                "t_final {:.3} s, e_c {:.4} kWh on the extracted sections",
                s.t_final_s, s.e_c_kwh
            ))
        },
    )?;
    progress.stage(&l);
    let mut oparts = model.to_vec();
    oparts.push(toml_of(&config.optimization));
    let k = key("optimize", &oparts, std::slice::from_ref(&extracted))?;
    let l = step(
        "optimize",
        k,
        &[
            out.join("pareto.csv"),
            out.join("design.toml"),
            out.join("design_trace.csv"),
            out.join("optimize.json"),
            out.join("sensitivity.csv"),
        ],
        &mut keys,
        &mut || {
            let o = crate::opt::stage::run(config, Some(&extracted), |g, _| {
                progress.generation(g.generation, config.optimization.max_generations)
            })?;
            let s = o.summary;
            Ok(format!(
                "{} ({} generations, {})",
                s.headline, s.generations, s.stop_reason
            ))
        },
    )?;
    progress.stage(&l);
    // Cached or not, a design that cannot finish on its battery is said.
    if let Some(w) = crate::report::checks::design_battery(&out).and_then(|c| c.warning()) {
        progress.warning(&w);
    }
    // The report shows the whole config (project.name in its title, the
    // config listing) and every file below: all of it is its key.
    let rparts = [config.to_toml_string()];
    let mut report_inputs = vec![
        out.join("profile.csv"),
        extracted.clone(),
        out.join("design_trace.csv"),
        out.join("design.toml"),
        out.join("pareto.csv"),
        out.join("validation.json"),
        out.join("optimize.json"),
        out.join("sensitivity.csv"),
    ];
    for optional in [
        out.join(crate::validate::BOUNDARIES_FILE),
        config.sections.reference.clone(),
    ] {
        if optional.is_file() {
            report_inputs.push(optional);
        }
    }
    let k = key("report", &rparts, &report_inputs)?;
    let l = step(
        "report",
        k,
        &[out.join("report.html")],
        &mut keys,
        &mut || {
            let written = crate::report::run(config)?;
            Ok(format!(
                "{} files, {}",
                written.len(),
                out.join("report.html").display()
            ))
        },
    )?;
    progress.stage(&l);
    if let Some(v) = skipped_validate {
        let at = lines
            .iter()
            .position(|x| x.stage == "sections")
            .map_or(0, |i| i + 1);
        lines.insert(at, v);
    }
    // The road's line after ingest's (`step` holds `lines` until here).
    for road in road_lines {
        let at = lines
            .iter()
            .position(|x| x.stage == "ingest")
            .map_or(0, |i| i + 1);
        lines.insert(at, road);
    }
    Ok(lines)
}
