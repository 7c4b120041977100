//! The stages of `evroute run`, each with its key (the config parts and
//! input files it reads) and the line it prints, in the order they run.

use std::collections::BTreeMap;
use std::path::Path;

use super::{Record, Runner, StageLine, key, require_file, save_keys, toml_of};
use crate::error::{Error, Result};
use crate::io::atomic_write;

/// synth, when the configured clouds are the synthetic survey's (under
/// synth.out_dir); a user's missing tiles are an error that names
/// survey.point_clouds (from expand, in [`ingest`]). It is redone when its
/// keys changed (its tiles would be stale) or its tiles are gone; of
/// [track] it reads only the Appendix A table's finish, so a change of
/// grip or stops keeps it.
pub(super) fn synth(r: &mut Runner) -> Result<()> {
    let config = r.config;
    let clouds_exist = crate::survey::las::expand(&config.survey.point_clouds).is_ok();
    let synthetic = config
        .survey
        .point_clouds
        .iter()
        .all(|p| Path::new(p).starts_with(&config.synth.out_dir));
    if !synthetic {
        return Ok(());
    }
    if !clouds_exist {
        r.keys.remove("synth");
    }
    // The synthetic survey is built from a section table: without it there
    // is no survey to run on (a config on section tables alone, as
    // examples/bus_line.toml, is run by `optimize` and `report`).
    require_file(
        "synth.sections",
        &config.synth.sections,
        "the section table the synthetic survey is built from; `evroute run` needs a survey: \
         give survey.point_clouds and centerline.path, or, for a design on section tables alone \
         (track.sections, [[routes]]), run `evroute optimize --config FILE` then `evroute report --config FILE`",
    )?;
    let finish = format!(
        "finish_m = {:?}\nfinish_z_m = {:?}\n",
        config.track.finish_m, config.track.finish_z_m
    );
    let k = key(
        "synth",
        &[toml_of(&config.synth), finish],
        std::slice::from_ref(&config.synth.sections),
    )?;
    r.step("synth", k, &[], |_| {
        let s = crate::synth::run(config, None)?.summary;
        Ok(format!(
            "{} points in {} tiles along {:.1} m -> {}",
            s.points, s.tiles, s.length_m, s.out_dir
        ))
    })?;
    Ok(())
}

/// ingest, with the road's relocation inside it (it needs the points in
/// memory: crate::road::stage), so [road] is part of its key; the road's
/// line follows. Returns whether the road is relocated.
pub(super) fn ingest(r: &mut Runner) -> Result<bool> {
    let (config, out) = (r.config, r.out.clone());
    let tiles = crate::survey::las::expand(&config.survey.point_clouds)?;
    require_file(
        "centerline.path",
        &config.centerline.path,
        "the road's centerline (GeoJSON, GPX or CSV)",
    )?;
    let mut inputs = tiles;
    inputs.extend(crate::survey::dem::expand(&config.survey.dem)?);
    inputs.push(config.centerline.path.clone());
    let relocating = config.road.plan_source != crate::config::PlanSource::Vertices;
    let mut parts = vec![toml_of(&config.survey), toml_of(&config.centerline)];
    let mut outputs = vec![
        out.join("profile.csv"),
        out.join("profile.geojson"),
        out.join(crate::survey::stage::VERTICES_FILE),
        out.join("ingest.json"),
    ];
    if relocating {
        parts.push(toml_of(&config.road));
        outputs.extend(crate::road::stage::outputs(&out));
    }
    let k = key("ingest", &parts, &inputs)?;
    let l = r.step("ingest", k, &outputs, |progress| {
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
        let copc = s.copc.map_or(String::new(), |c| {
            format!(
                " (COPC: {} of {} nodes, {} of {} points decoded)",
                c.nodes_read, c.nodes_total, c.points_read, c.points_total
            )
        });
        Ok(format!(
            "{} tiles, {} points{copc}, {} ground in the corridor; {} stations over {:.1} m ({} filled){dem}",
            s.tiles_read, s.points_read, s.ground_points, s.stations, s.length_m, s.filled_stations
        ))
    })?;
    if relocating {
        let road = crate::road::stage::stage_line(&out, l.cached);
        r.push(road);
    }
    Ok(relocating)
}

/// The config parts the vehicle model reads (simulate's key; part of the
/// others').
fn model_parts(config: &crate::config::Config) -> Vec<String> {
    vec![
        toml_of(&config.track),
        toml_of(&config.vehicle),
        toml_of(&config.powertrain),
        toml_of(&config.battery),
        toml_of(&config.driving),
        toml_of(&config.simulation),
    ]
}

/// sections. The vertices ingest wrote feed the sections' uncertainty when
/// present (with a relocated road they are its axis, and road.csv gives
/// the width); ingest.json's CRS places sections.geojson. It simulates the
/// table against the alignment (its fidelity; the faithful table), so the
/// vehicle is among its inputs.
pub(super) fn sections(r: &mut Runner, relocating: bool) -> Result<()> {
    let (config, out) = (r.config, r.out.clone());
    let road_csv = out.join("road.csv");
    let vertices = out.join(crate::survey::stage::VERTICES_FILE);
    let ingest_meta = out.join("ingest.json");
    let mut inputs = vec![out.join("profile.csv")];
    if vertices.exists() {
        inputs.push(vertices);
    }
    if relocating && road_csv.exists() {
        inputs.push(road_csv);
    }
    if ingest_meta.exists() {
        inputs.push(ingest_meta);
    }
    let mut parts = vec![toml_of(&config.sections), toml_of(&config.project)];
    parts.extend(model_parts(config));
    let k = key("sections", &parts, &inputs)?;
    r.step("sections", k, &[out.join("sections.csv")], |_| {
        let (s, _) = crate::track::sections_stage::run(config)?;
        Ok(sections_line(&s))
    })?;
    Ok(())
}

fn sections_line(s: &crate::track::sections_stage::SectionsSummary) -> String {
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
    format!(
        "{} sections ({} straights) over {:.1} m{precision}; alignment {} elements ({} clothoids), {} vertical curves{fidelity}",
        s.sections, s.straights, s.length_m, a.plan_elements, a.clothoids, a.vertical_curves
    )
}

/// validate against `sections.reference`, or its skipped line.
pub(super) fn validate(r: &mut Runner) -> Result<()> {
    let (config, out) = (r.config, r.out.clone());
    if let Some(why) = crate::validate::skip_reason(config) {
        let line = skip_validate(&out, &why, &mut r.keys)?;
        r.push(line);
        return Ok(());
    }
    let mut parts = model_parts(config);
    parts.push(toml_of(&config.sections));
    let k = key(
        "validate",
        &parts,
        &[out.join("sections.csv"), config.sections.reference.clone()],
    )?;
    let outputs = [
        out.join("validation.json"),
        out.join(crate::validate::BOUNDARIES_FILE),
    ];
    r.step("validate", k, &outputs, |_| {
        let (v, _) = crate::validate::run(config, None)?;
        let text = serde_json::to_string_pretty(&v).unwrap_or_default() + "\n";
        atomic_write(&out.join("validation.json"), text.as_bytes())?;
        Ok(format!(
            "boundary F1 {:.3}, radius error {}, z RMSE {:.3} m; t_final {:+.2} %, e_c {:+.2} % against the reference",
            v.boundary_f1,
            v.radius_error_text(true),
            v.z_rmse_m,
            100.0 * v.t_final_rel_diff,
            100.0 * v.e_c_rel_diff
        ))
    })?;
    Ok(())
}

/// simulate, on the extracted sections.
pub(super) fn simulate(r: &mut Runner) -> Result<()> {
    let (config, out) = (r.config, r.out.clone());
    let extracted = out.join("sections.csv");
    let k = key(
        "simulate",
        &model_parts(config),
        std::slice::from_ref(&extracted),
    )?;
    let outputs = [out.join("trace.csv"), out.join("summary.json")];
    r.step("simulate", k, &outputs, |progress| {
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
    })?;
    Ok(())
}

/// optimize, on the extracted sections; cached or not, a design that
/// cannot finish on its battery is said.
pub(super) fn optimize(r: &mut Runner) -> Result<()> {
    let (config, out) = (r.config, r.out.clone());
    let extracted = out.join("sections.csv");
    let mut parts = model_parts(config);
    parts.push(toml_of(&config.optimization));
    // [[routes]]: their keys and own section tables (absent: the key as
    // before, so a single-route run stays cached).
    let mut inputs = vec![extracted.clone()];
    if !config.routes.is_empty() {
        parts.push(serde_json::to_string(&config.routes).unwrap_or_default());
        inputs.extend(config.routes.iter().filter_map(|r| r.sections.clone()));
    }
    let k = key("optimize", &parts, &inputs)?;
    let outputs = [
        out.join("pareto.csv"),
        out.join("design.toml"),
        out.join("design_trace.csv"),
        out.join("optimize.json"),
        out.join("sensitivity.csv"),
    ];
    r.step("optimize", k, &outputs, |progress| {
        let o = crate::opt::stage::run(config, Some(&extracted), |g, _| {
            progress.generation(g.generation, config.optimization.max_generations)
        })?;
        let s = o.summary;
        Ok(format!(
            "{} ({} generations, {})",
            s.headline, s.generations, s.stop_reason
        ))
    })?;
    if let Some(w) = crate::report::checks::design_battery(&out).and_then(|c| c.warning()) {
        r.progress.warning(&w);
    }
    Ok(())
}

/// report. Its key is everything the page shows: the whole config
/// (project.name in its title, the listing), the tiles' footprints on the
/// route, and every file it reads (`crate::report::key_inputs`).
pub(super) fn report(r: &mut Runner) -> Result<()> {
    let (config, out) = (r.config, r.out.clone());
    let k = key(
        "report",
        &[crate::report::key_text(config)],
        &crate::report::key_inputs(config),
    )?;
    let html = out.join("report.html");
    r.step("report", k, std::slice::from_ref(&html), |_| {
        let written = crate::report::run(config)?;
        Ok(format!("{} files, {}", written.len(), html.display()))
    })?;
    Ok(())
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
