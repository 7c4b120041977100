//! The real road of tests/data/real_road (CS-340, Coll d'Ordino): a survey
//! synthesized around it, ingest → sections, and the table's t_final and
//! e_c against the road's own (its truth alignment cut into constant pieces
//! of 1 m and 0.5 m, extrapolated linearly to zero length).
//!
//! `cargo run --profile fast --example real_road`

use evroute::alignment::{Alignment, csv as alignment_csv};
use evroute::config::Config;
use evroute::sim::{Options, simulate};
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

fn main() -> evroute::Result<()> {
    let fixture = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/real_road/coll_d_ordino.csv"
    );
    let a = alignment_through(&read_nodes(fixture.as_ref(), 25831, "z_road_m")?, 1.0)?;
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
    evroute::synth::run(&config, None)?;
    evroute::survey::stage::run(&config, |_| {})?;
    evroute::track::sections_stage::run(&config)?;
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
    let (t, e) = run(&config, &read.table);
    println!(
        "road: {:.1} m, reference t_final {t_ref:.2} s, e_c {e_ref:.4} kWh (1 m: {t1:.2} s {e1:.4} kWh; 0.5 m: {t05:.2} s {e05:.4} kWh)",
        a.length_m()
    );
    println!(
        "evroute table: {} sections, t_final {t:.2} s ({:+.2} %), e_c {e:.4} kWh ({:+.2} %)",
        read.table.sections.len(),
        100.0 * (t / t_ref - 1.0),
        100.0 * (e / e_ref - 1.0)
    );
    Ok(())
}
