//! A real mountain road (OSM way CS-340 with SRTM heights, tests/data/real_road/)
//! with a survey synthesized around it: synth → ingest → sections.

mod common;

use common::{evroute, temp_dir};
use evroute::alignment::csv as alignment_csv;
use evroute::synth::polyline::{alignment_through, read_nodes};

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/real_road/coll_d_ordino.csv"
);
/// ETRS89 / UTM 31N: Andorra.
const EPSG: u16 = 25831;

fn nodes() -> Vec<[f64; 3]> {
    read_nodes(FIXTURE.as_ref(), EPSG, "z_road_m").expect("fixture reads")
}

/// A fresh directory `name` with the road's truth alignment written to
/// truth.csv there, and the settings of the survey synthesized around it
/// (±25 m, tiles under survey/; a centerline is the caller's):
/// (directory, alignment, settings).
fn survey_of(
    name: &str,
) -> (
    std::path::PathBuf,
    evroute::alignment::Alignment,
    Vec<String>,
) {
    let dir = temp_dir(name);
    let a = alignment_through(&nodes(), 1.0).unwrap();
    let path = dir.join("truth.csv");
    alignment_csv::write(&path, &a, &Default::default()).unwrap();
    let survey = dir.join("survey");
    let sets = vec![
        format!("synth.alignment=\"{}\"", path.display()),
        format!("synth.epsg={EPSG}"),
        format!("synth.out_dir=\"{}\"", survey.display()),
        "synth.corridor_half_width_m=25.0".to_string(),
        format!("survey.point_clouds=[\"{}/*.laz\"]", survey.display()),
    ];
    (dir, a, sets)
}

fn run(dir: &std::path::Path, stage: &str, sets: &[String]) -> serde_json::Value {
    let mut args: Vec<&str> = vec![stage, "--json"];
    for s in sets {
        args.extend(["--set", s]);
    }
    let out = evroute(dir, &args, None);
    assert!(
        out.status.success(),
        "{stage}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn the_alignment_follows_the_fixture() {
    let n = nodes();
    let a = alignment_through(&n, 1.0).unwrap();
    let poly: f64 = n
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    // The spline passes through the nodes and bows outside the chords in
    // curves: a little longer than the polyline, by less than 1 %.
    let len = a.length_m();
    assert!(len > poly && len < 1.01 * poly, "{len} vs {poly}");
    // The clothoid chain keeps to the nodes (no heading drift over the
    // 5.5 km): half of them within 0.3 m of the axis (sampled every 0.25 m),
    // every one within 1 m.
    let axis: Vec<(f64, f64, f64)> = (0..=(4.0 * len) as usize)
        .map(|k| {
            let s = k as f64 / 4.0;
            let (x, y, _) = a.pose_at(s);
            (x, y, s)
        })
        .collect();
    let mut offsets = Vec::new();
    for p in &n {
        let near = axis
            .iter()
            .min_by(|u, v| {
                (u.0 - p[0])
                    .hypot(u.1 - p[1])
                    .total_cmp(&(v.0 - p[0]).hypot(v.1 - p[1]))
            })
            .unwrap();
        let d = (near.0 - p[0]).hypot(near.1 - p[1]);
        assert!(d < 1.0, "node {p:?} is {d} m off the axis");
        // z at the nearest axis point: the node's own height, give or take
        // the grade (≤ 12.2 %) times the offset.
        let dz = (a.z_at(near.2) - p[2]).abs();
        assert!(dz < 0.05 + 0.13 * d, "{p:?}: z off by {dz} m");
        offsets.push(d);
    }
    offsets.sort_by(f64::total_cmp);
    let median = offsets[offsets.len() / 2];
    eprintln!(
        "node offsets: median {median:.3} m, max {:.3} m",
        offsets.last().unwrap()
    );
    assert!(median < 0.3, "median node offset {median} m");
    // Hairpins: the tightest curvature of the real road (three-node circles
    // down to 6.6–12 m; the spline peaks sharper at such a node corner) is
    // between 1/25 and 1/2.5 per metre.
    let k_max = a
        .plan()
        .iter()
        .map(|e| e.curvature_ini_per_m.abs())
        .fold(0.0, f64::max);
    eprintln!("tightest radius {:.2} m", 1.0 / k_max);
    assert!((1.0 / 25.0..1.0 / 2.5).contains(&k_max), "{k_max}");
}

#[test]
fn survey_around_the_real_road_gives_its_profile() {
    let (dir, a, mut sets) = survey_of("real-road");
    sets.push(format!(
        "centerline.path=\"{}\"",
        dir.join("survey/centerline.geojson").display()
    ));
    let s = run(&dir, "synth", &sets);
    assert!((s["length_m"].as_f64().unwrap() - a.length_m()).abs() < 1e-6);
    let i = run(&dir, "ingest", &sets);
    // The digitized centerline (σ 0.3 m, vertices 5–12 m) cuts the
    // hairpins a little: its length within 1.5 % of the road's.
    let li = i["length_m"].as_f64().unwrap();
    assert!((li / a.length_m() - 1.0).abs() < 0.015, "{i}");
    // Profile z against the truth at the nearest axis metre: the survey's
    // 0.2 m noise averaged by each station's plane fit, plus the along-road
    // offset of a station (≤ 1 m) times the grade (≤ 12.2 %).
    let prof = std::fs::read_to_string(dir.join("profile.csv")).unwrap();
    let axis: Vec<(f64, f64, f64)> = (0..=(a.length_m() as usize))
        .map(|s| {
            let (x, y, _) = a.pose_at(s as f64);
            (x, y, a.z_at(s as f64))
        })
        .collect();
    let (mut se, mut n) = (0.0, 0.0);
    for line in prof.lines().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .take(4)
            .map(|x| x.parse().unwrap())
            .collect();
        let near = axis
            .iter()
            .min_by(|p, q| {
                (p.0 - v[1])
                    .hypot(p.1 - v[2])
                    .total_cmp(&(q.0 - v[1]).hypot(q.1 - v[2]))
            })
            .unwrap();
        se += (v[3] - near.2).powi(2);
        n += 1.0;
    }
    let rmse = (se / n).sqrt();
    assert!(
        rmse < 0.25,
        "profile z RMSE {rmse} m against the fixture's heights"
    );
    // The sections: the road's ends and climb, and its hairpins as tight arcs.
    let sec = run(&dir, "sections", &sets);
    let table = std::fs::read_to_string(dir.join("sections.csv")).unwrap();
    let rows: Vec<Vec<String>> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    let z_first: f64 = rows[0][3].parse().unwrap();
    let z_last: f64 = rows.last().unwrap()[4].parse().unwrap();
    let (z0, z1) = (a.z_at(0.0), a.z_at(a.length_m()));
    assert!(
        (z_first - z0).abs() < 1.0 && (z_last - z1).abs() < 1.0,
        "{sec}"
    );
    let r_min = rows
        .iter()
        .filter_map(|r| r[5].parse::<f64>().ok())
        .map(f64::abs)
        .fold(f64::INFINITY, f64::min);
    // Constant arcs average the varying curvature of a hairpin: the
    // tightest one between 0.8 and 6 times the road's tightest radius (its
    // 3.5 m peak is a few metres long).
    let k_max = a
        .plan()
        .iter()
        .map(|e| e.curvature_ini_per_m.abs())
        .fold(0.0, f64::max);
    assert!(
        (0.8 / k_max..6.0 / k_max).contains(&r_min),
        "tightest arc {r_min} m, road's {} m",
        1.0 / k_max
    );
    smooth_plan_keeps_more_of_the_energy(&dir, &sets, &a, &sec);
}

/// The same survey with `sections.plan = "smooth"` and the faithful table:
/// its t_final and e_c against the road's own (the truth alignment's
/// error-controlled reference). Measured 2026-12-18 from this digitized
/// centerline at the default grip, on the relocated axis: −3.0 % and −2.8 %
/// (the elements' constant table: −2.8 % and −19.0 %; −5.4 % / −4.9 % before
/// the relocation's reference was twiced); asserted: within 4 % and 6 %,
/// and e_c at least 3× closer than the constant table's.
fn smooth_plan_keeps_more_of_the_energy(
    dir: &std::path::Path,
    sets: &[String],
    truth: &evroute::alignment::Alignment,
    constant: &serde_json::Value,
) {
    use evroute::config::Config;
    use evroute::sim::Options;
    use evroute::vehicle::Vehicle;
    let config = Config::default();
    let (t_road, e_road) = evroute::alignment::faithful::reference_figures(
        truth,
        &config.track,
        &Vehicle::from_config(&config),
        &Options::from_config(&config),
        config.sections.fidelity_tol,
    )
    .unwrap();
    let table_figures = |v: &serde_json::Value| {
        let al = &v["alignment"];
        let t = al["reference_t_final_s"].as_f64().unwrap()
            * (1.0 + al["table_t_final_rel_error"].as_f64().unwrap());
        let e = al["reference_e_c_kwh"].as_f64().unwrap()
            * 3.6e6
            * (1.0 + al["table_e_c_rel_error"].as_f64().unwrap());
        (t / t_road - 1.0, e / e_road - 1.0)
    };
    let mut smooth_sets = sets.to_vec();
    smooth_sets.push("sections.plan=\"smooth\"".into());
    smooth_sets.push("sections.table=\"faithful\"".into());
    let smooth = run(dir, "sections", &smooth_sets);
    assert_eq!(smooth["alignment"]["table"], "faithful", "{smooth}");
    let (dt_c, de_c) = table_figures(constant);
    let (dt, de) = table_figures(&smooth);
    eprintln!("constant: t {dt_c:+.4} e_c {de_c:+.4}; smooth faithful: t {dt:+.4} e_c {de:+.4}");
    assert!(
        dt.abs() < 0.04 && de.abs() < 0.06,
        "t {dt:+.4}, e_c {de:+.4}"
    );
    assert!(
        de.abs() * 3.0 < de_c.abs(),
        "e_c {de:+.4} against the constant table's {de_c:+.4}"
    );
}

/// Issue 20 item 5 from the exact axis: the true axis every 2 m (no noise,
/// `road.centerline_sd_m = 0.005` so that `"auto"` keeps it), the survey
/// synthesized around it, `sections.plan = "smooth"` and the faithful
/// table: t_final within 0.3 % and e_c within 0.5 % of the road's own
/// (the truth alignment's error-controlled reference). Measured
/// 2026-12-18 with the example's ±60 m survey: −0.26 % and −0.25 %
/// (−0.96 % / −0.74 % with the smooth plan's former 1 m grid).
#[test]
fn the_exact_axis_gives_the_roads_time_and_energy() {
    use evroute::config::Config;
    use evroute::sim::Options;
    use evroute::survey::crs::{Crs, WGS84};
    use evroute::vehicle::Vehicle;
    let (dir, a, mut sets) = survey_of("real-road-exact");
    let n = (a.length_m() / 2.0).ceil() as usize;
    let h = a.length_m() / n as f64;
    let mut xy: Vec<(f64, f64)> = (0..=n)
        .map(|k| {
            let p = a.pose_at(k as f64 * h);
            (p.0, p.1)
        })
        .collect();
    let utm = Crs::from_epsg(EPSG).unwrap();
    utm.transform(&Crs::from_epsg(WGS84).unwrap(), &mut xy)
        .unwrap();
    let coords: Vec<serde_json::Value> = xy.iter().map(|p| serde_json::json!([p.0, p.1])).collect();
    let line = dir.join("exact.geojson");
    let gj = serde_json::json!({"type": "Feature", "properties": {},
        "geometry": {"type": "LineString", "coordinates": coords}});
    std::fs::write(&line, gj.to_string()).unwrap();
    sets.extend([
        format!("centerline.path=\"{}\"", line.display()),
        "road.centerline_sd_m=0.005".to_string(),
        "sections.plan=\"smooth\"".to_string(),
        "sections.table=\"faithful\"".to_string(),
    ]);
    run(&dir, "synth", &sets);
    run(&dir, "ingest", &sets);
    let sec = run(&dir, "sections", &sets);
    let config = Config::default();
    let (t_road, e_road) = evroute::alignment::faithful::reference_figures(
        &a,
        &config.track,
        &Vehicle::from_config(&config),
        &Options::from_config(&config),
        config.sections.fidelity_tol,
    )
    .unwrap();
    let al = &sec["alignment"];
    let t = al["reference_t_final_s"].as_f64().unwrap()
        * (1.0 + al["table_t_final_rel_error"].as_f64().unwrap());
    let e = al["reference_e_c_kwh"].as_f64().unwrap()
        * 3.6e6
        * (1.0 + al["table_e_c_rel_error"].as_f64().unwrap());
    let (dt, de) = (t / t_road - 1.0, e / e_road - 1.0);
    eprintln!("exact axis, smooth faithful: t {dt:+.4} e_c {de:+.4}");
    assert!(
        dt.abs() < 0.003 && de.abs() < 0.005,
        "t {dt:+.4}, e_c {de:+.4}"
    );
}
