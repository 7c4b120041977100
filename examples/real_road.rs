//! The real road of tests/data/real_road (CS-340, Coll d'Ordino): a survey
//! synthesized around it, ingest → sections, and the table's t_final and
//! e_c against the road's own (its truth alignment cut into constant pieces
//! of 1 m and 0.5 m, extrapolated linearly to zero length; and the
//! error-controlled reference of `alignment::faithful::reference_figures`).
//!
//! `cargo run --release --example real_road -- [CENTERLINE] [TABLE] [clothoids]`
//! with CENTERLINE `digitized` (default: the synth's vertices every 5–12 m,
//! σ 0.3 m), `exact` (the true axis every 2 m, no noise) or `osm` (the
//! way's own 248 nodes), TABLE `constant` (default) or `faithful`, and
//! `clothoids` to let the fit try transitions (`sections.clothoids`), `smooth`
//! for the smoothed plan (`sections.plan = "smooth"`).

use std::path::Path;

use evroute::alignment::faithful::reference_figures;
use evroute::alignment::{Alignment, csv as alignment_csv};
use evroute::config::{Config, PlanModel, SectionTableKind};
use evroute::sim::{Options, simulate};
use evroute::survey::crs::{Crs, WGS84};
use evroute::synth::polyline::{alignment_through, read_nodes};
use evroute::track::{Section, SectionTable, Track};
use evroute::vehicle::Vehicle;

/// The alignment cut into constant pieces of `piece_m`: each its mean
/// curvature (turn / length) and its chord grade.
fn pieces(a: &Alignment, piece_m: f64) -> SectionTable {
    let n = (a.length_m() / piece_m).ceil() as usize;
    let h = a.length_m() / n as f64;
    let sections = (0..n)
        .map(|k| {
            let (s0, s1) = (k as f64 * h, (k + 1) as f64 * h);
            let turn = a.pose_at(s1).2 - a.pose_at(s0).2;
            let kappa = turn / h;
            Section {
                id: k as u32 + 1,
                x_ini_m: s0,
                x_final_m: s1,
                z_ini_m: a.z_at(s0),
                z_final_m: a.z_at(s1),
                radius_m: (kappa.abs() > 1e-9).then(|| 1.0 / kappa),
                mu_x: None,
                mu_y: None,
                v_posted_kmh: None,
            }
        })
        .collect();
    SectionTable::new(sections, "pieces".as_ref()).expect("pieces")
}

fn run(config: &Config, table: &SectionTable) -> (f64, f64) {
    let track = Track::from_table(table, &config.track);
    let o = simulate(
        &track,
        &Vehicle::from_config(config),
        &Options::from_config(config),
    )
    .expect("simulates");
    (o.t_final_s, o.e_c_j / 3.6e6)
}

/// A WGS 84 GeoJSON LineString through `xy` (in EPSG:25831).
fn write_line(path: &Path, xy: &[(f64, f64)]) -> evroute::Result<()> {
    let mut ll = xy.to_vec();
    let utm = Crs::from_epsg(25831).expect("EPSG:25831");
    let wgs = Crs::from_epsg(WGS84).expect("WGS 84");
    utm.transform(&wgs, &mut ll).expect("projects");
    let coords: Vec<serde_json::Value> = ll.iter().map(|p| serde_json::json!([p.0, p.1])).collect();
    let gj = serde_json::json!({"type": "FeatureCollection", "features": [{"type": "Feature",
        "properties": {}, "geometry": {"type": "LineString", "coordinates": coords}}]});
    std::fs::write(path, gj.to_string()).map_err(|e| evroute::Error::io(path, e))
}

/// RMS over [5 m, end − 5 m] every 0.5 m of `f(s)`.
fn rms_along(length_m: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (mut sum, mut n, mut s) = (0.0, 0.0, 5.0);
    while s < length_m - 5.0 {
        sum += f(s).powi(2);
        n += 1.0;
        s += 0.5;
    }
    (sum / n).sqrt()
}

/// `EVR_DEBUG=1`: the truth's own faithful table, and the fitted
/// alignment's curvature against the truth's.
fn diagnose(config: &Config, a: &Alignment, dir: &Path) -> evroute::Result<()> {
    let f = evroute::alignment::faithful::faithful_table(
        a,
        &config.track,
        &Vehicle::from_config(config),
        &Options::from_config(config),
        config.sections.fidelity_tol,
    )?;
    eprintln!(
        "truth's faithful table: {} pieces, {} refinements, reference {} pieces, errors {:+.2e} {:+.2e}",
        f.pieces, f.refinements, f.reference_pieces, f.t_final_rel_error, f.e_c_rel_error
    );
    let (fitted, _) = alignment_csv::read(&dir.join("alignment.csv"))?;
    let second = |al: &Alignment, s: f64| {
        al.curvature_at(s + 1.0) - 2.0 * al.curvature_at(s) + al.curvature_at(s - 1.0)
    };
    let len = fitted.length_m().min(a.length_m());
    eprintln!(
        "fitted {:.1} m, {} elements: κ RMS error {:.4e} 1/m, κ 2nd-difference RMS {:.4e} (truth {:.4e})",
        fitted.length_m(),
        fitted.plan().len(),
        rms_along(len, |s| fitted.curvature_at(s) - a.curvature_at(s)),
        rms_along(len, |s| second(&fitted, s)),
        rms_along(len, |s| second(a, s)),
    );
    Ok(())
}

fn main() -> evroute::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let has = |w: &str| args.iter().any(|a| a == w);
    let centerline = ["exact", "osm"]
        .into_iter()
        .find(|w| has(w))
        .unwrap_or("digitized");
    let fixture = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/real_road/coll_d_ordino.csv"
    );
    let nodes = read_nodes(fixture.as_ref(), 25831, "z_road_m")?;
    let a = alignment_through(&nodes, 1.0)?;
    let dir = std::env::temp_dir().join("evroute-real-road");
    std::fs::create_dir_all(&dir).map_err(|e| evroute::Error::io(&dir, e))?;
    let truth = dir.join("truth.csv");
    alignment_csv::write(&truth, &a, &Default::default())?;
    let mut config = Config::default();
    config.project.out_dir = dir.clone();
    config.synth.alignment = truth;
    config.synth.epsg = 25831;
    config.synth.out_dir = dir.join("survey");
    config.survey.point_clouds = vec![format!("{}/survey/*.laz", dir.display())];
    config.centerline.path = dir.join("survey/centerline.geojson");
    config.sections.clothoids = has("clothoids");
    if has("smooth") {
        config.sections.plan = PlanModel::Smooth;
    }
    if has("faithful") {
        config.sections.table = SectionTableKind::Faithful;
    }
    evroute::synth::run(&config, None)?;
    match centerline {
        "exact" => {
            let n = (a.length_m() / 2.0).ceil() as usize;
            let h = a.length_m() / n as f64;
            let xy: Vec<(f64, f64)> = (0..=n)
                .map(|k| {
                    let p = a.pose_at(k as f64 * h);
                    (p.0, p.1)
                })
                .collect();
            config.centerline.path = dir.join("exact.geojson");
            write_line(&config.centerline.path, &xy)?;
            // The line is the truth to the millimetre, and says so: `"auto"`
            // keeps it rather than the cloud's axis (σ ~0.06 m).
            config.road.centerline_sd_m = 0.005;
        }
        "osm" => {
            let xy: Vec<(f64, f64)> = nodes.iter().map(|n| (n[0], n[1])).collect();
            config.centerline.path = dir.join("osm.geojson");
            write_line(&config.centerline.path, &xy)?;
        }
        _ => {}
    }
    evroute::survey::stage::run(&config, |_| {})?;
    let started = std::time::Instant::now();
    evroute::track::sections_stage::run(&config)?;
    let sections_s = started.elapsed().as_secs_f64();
    let read = SectionTable::read(
        &dir.join("sections.csv"),
        evroute::track::Finish {
            x_m: config.track.finish_m,
            z_m: config.track.finish_z_m,
        },
    )?;
    let (t1, e1) = run(&config, &pieces(&a, 1.0));
    let (t05, e05) = run(&config, &pieces(&a, 0.5));
    // Error linear in the piece length: f(0) = 2 f(0.5) − f(1).
    let (t_ref, e_ref) = (2.0 * t05 - t1, 2.0 * e05 - e1);
    let (t_c, e_c) = reference_figures(
        &a,
        &config.track,
        &Vehicle::from_config(&config),
        &Options::from_config(&config),
        config.sections.fidelity_tol,
    )?;
    let e_c = e_c / 3.6e6;
    let (t, e) = run(&config, &read.table);
    if std::env::var("EVR_DEBUG").is_ok() {
        diagnose(&config, &a, &dir)?;
    }
    println!(
        "road: {:.1} m, reference t_final {t_ref:.2} s, e_c {e_ref:.4} kWh (1 m: {t1:.2} s {e1:.4} kWh; 0.5 m: {t05:.2} s {e05:.4} kWh; error-controlled: {t_c:.2} s {e_c:.4} kWh)",
        a.length_m()
    );
    println!(
        "centerline {centerline}, plan {:?}, table {:?}, clothoids {}: {} sections ({sections_s:.1} s), t_final {t:.2} s ({:+.2} %), e_c {e:.4} kWh ({:+.2} %)",
        config.sections.plan,
        config.sections.table,
        config.sections.clothoids,
        read.table.sections.len(),
        100.0 * (t / t_ref - 1.0),
        100.0 * (e / e_ref - 1.0)
    );
    Ok(())
}
