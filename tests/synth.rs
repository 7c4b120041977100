//! `evroute synth`: the axis geometry, determinism, and synth → ingest with
//! known truth.

mod common;

use common::{evroute, table, temp_dir};
use evroute::synth::{ORIGIN_E, ORIGIN_N, axis};

#[test]
fn axis_follows_signed_radii() {
    let r = 50.0;
    let circle = table(&[(2.0 * std::f64::consts::PI * r, 0.0, Some(r))]);
    let a = axis(&circle, 0.5);
    let end = a.last().unwrap();
    assert!(
        (end.x - ORIGIN_E).abs() < 1e-9 && (end.y - ORIGIN_N).abs() < 1e-9,
        "{end:?}"
    );
    // A left turn (r > 0) heading east goes north first.
    assert!(a[10].y > ORIGIN_N);
    let right = axis(&table(&[(30.0, 0.0, Some(-40.0))]), 0.5);
    assert!(right.last().unwrap().y < ORIGIN_N);
    // Every point of the circle is r from its centre; z follows the slope.
    let climb = axis(
        &table(&[(100.0, 0.05, None), (50.0, -0.02, Some(30.0))]),
        0.5,
    );
    for p in &climb {
        let expect = if p.s <= 100.0 {
            100.0 + 0.05 * p.s
        } else {
            105.0 - 0.02 * (p.s - 100.0)
        };
        assert!((p.z - expect).abs() < 1e-9);
    }
    for p in &a {
        let (cx, cy) = (ORIGIN_E, ORIGIN_N + r);
        assert!(((p.x - cx).hypot(p.y - cy) - r).abs() < 1e-9);
    }
}

fn synth_and_ingest(dir: &std::path::Path, seed: u64) -> (serde_json::Value, serde_json::Value) {
    let table_path = dir.join("t.csv");
    std::fs::write(
        &table_path,
        "id,x_ini_m,x_final_m,z_ini_m,z_final_m,radius_m,mu_x,mu_y,v_posted_kmh\n\
         1,0,300,100,115,,,,\n2,300,420,115,121,60,,,\n3,420,700,121,130,,,,\n4,700,760,130,132,-25,,,\n5,760,1000,132,140,,,,\n",
    )
    .unwrap();
    let sets = [
        format!("synth.sections=\"{}\"", table_path.display()),
        format!("synth.out_dir=\"{}\"", dir.join("survey").display()),
        format!("synth.seed={seed}"),
        format!("survey.point_clouds=[\"{}/survey/*.laz\"]", dir.display()),
        format!(
            "centerline.path=\"{}/survey/centerline.geojson\"",
            dir.display()
        ),
        // These tests are about the digitized vertices and their bound;
        // the relocated road has its own (tests/road_stage.rs).
        "road.plan_source=\"vertices\"".to_string(),
    ];
    let mut args: Vec<&str> = vec!["synth", "--json"];
    for s in &sets {
        args.extend(["--set", s]);
    }
    let out = evroute(dir, &args, None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let synth: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    args[0] = "ingest";
    let out = evroute(dir, &args, None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (synth, serde_json::from_slice(&out.stdout).unwrap())
}

/// synth → ingest → sections → validate on a 1 km road of five sections.
#[test]
fn end_to_end_sections_match_the_truth() {
    let dir = temp_dir("synth-sections");
    synth_and_ingest(&dir, 5);
    let out = evroute(&dir, &["sections", "--json"], None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Stations interpolated at a uniform fraction t between vertices with
    // independent lateral noise σ = 0.3 m carry σ²((1 − t)² + t²), 2σ²/3 on
    // average: the scatter about the fitted axis reads about 0.245 m.
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let scatter = s["station_scatter_m"].as_f64().unwrap();
    assert!((0.19..=0.30).contains(&scatter), "{s}");
    // The vertices themselves (out/centerline_vertices.csv) read σ = 0.3 m
    // back, and give every curve a finite radius uncertainty.
    let sigma = s["vertex_noise_m"].as_f64().unwrap();
    assert!((0.22..=0.38).contains(&sigma), "{s}");
    let rel = s["radius_rel_sd_median"].as_f64().unwrap();
    assert!(rel > 0.001 && rel < 0.05, "{s}");
    let gj: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sections.geojson")).unwrap())
            .unwrap();
    for f in gj["features"].as_array().unwrap() {
        let p = &f["properties"];
        assert_eq!(p["radius_m"].is_null(), p["radius_sd_m"].is_null(), "{p}");
    }
    // Every junction but the first section's start carries its own.
    let starts = gj["features"].as_array().unwrap();
    assert!(starts[0]["properties"]["start_sd_m"].is_null());
    assert!(starts[1..].iter().all(|f| {
        f["properties"]["start_sd_m"]
            .as_f64()
            .is_some_and(|v| v > 0.0 && v < 10.0)
    }));
    let b = s["boundary_sd_median_m"].as_f64().unwrap();
    assert!(b > 0.0 && b < 10.0, "{s}");
    let reference = dir.join("t.csv");
    let out = evroute(
        &dir,
        &[
            "validate",
            "--json",
            "--reference",
            reference.to_str().unwrap(),
        ],
        None,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = |k: &str| v[k].as_f64().unwrap();
    // Four boundaries, each found within ±5 m; the two curves (R 60 and
    // −25 m) within 10 %; z within the survey's noise; time and energy
    // within 2 % of the true table's.
    assert_eq!(v["n_extracted"], 5, "{v}");
    assert_eq!(f("boundary_f1"), 1.0, "{v}");
    assert!(f("radius_rel_err_median") <= 0.10, "{v}");
    assert!(f("z_rmse_m") <= 0.15, "{v}");
    assert!(f("t_final_rel_diff").abs() <= 0.02, "{v}");
    assert!(f("e_c_rel_diff").abs() <= 0.02, "{v}");
}

#[test]
fn synth_then_ingest_recovers_the_true_profile() {
    let dir = temp_dir("synth-e2e");
    let (s, i) = synth_and_ingest(&dir, 11);
    assert_eq!(s["length_m"].as_f64().unwrap(), 1000.0);
    assert!(s["points"].as_u64().unwrap() > 50_000);
    // Only the two ends may be filled: the survey stops at the road's ends,
    // so their ground lies to one side (one_sided in profile.csv).
    assert!(i["filled_stations"].as_u64().unwrap() <= 2, "{i}");
    // The digitized centerline is noisy: its length is within 1 % of the axis.
    assert!(
        (i["length_m"].as_f64().unwrap() - 1000.0).abs() < 10.0,
        "{i}"
    );
    // Profile z against the truth axis at the nearest axis point.
    let axis: Vec<(f64, f64, f64)> = std::fs::read_to_string(dir.join("survey/truth_axis.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[1], v[2], v[3])
        })
        .collect();
    let prof = std::fs::read_to_string(dir.join("profile.csv")).unwrap();
    let rows: Vec<&str> = prof.lines().skip(1).collect();
    for (k, row) in rows.iter().enumerate() {
        let filled = row.split(',').nth(6) == Some("1");
        assert!(!filled || k == 0 || k + 1 == rows.len(), "{row}");
    }
    let mut se = 0.0;
    let mut n = 0.0;
    for line in prof.lines().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .take(4)
            .map(|x| x.parse().unwrap())
            .collect();
        let near = axis
            .iter()
            .min_by(|a, b| {
                ((a.0 - v[1]).hypot(a.1 - v[2])).total_cmp(&(b.0 - v[1]).hypot(b.1 - v[2]))
            })
            .unwrap();
        se += (v[3] - near.2).powi(2);
        n += 1.0;
    }
    let rmse = (se / n).sqrt();
    assert!(rmse <= 0.15, "z RMSE {rmse} m");
}

#[test]
fn same_seed_same_bytes() {
    let (a, b) = (temp_dir("synth-a"), temp_dir("synth-b"));
    synth_and_ingest(&a, 3);
    synth_and_ingest(&b, 3);
    for f in [
        "survey/centerline.geojson",
        "survey/truth_axis.csv",
        "profile.csv",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    let c = temp_dir("synth-c");
    synth_and_ingest(&c, 4);
    assert_ne!(
        std::fs::read(a.join("profile.csv")).unwrap(),
        std::fs::read(c.join("profile.csv")).unwrap()
    );
}

fn synth_config(transitions: &str) -> evroute::config::Config {
    let mut c = evroute::config::Config::default();
    c.synth.transitions = match transitions {
        "norm" => evroute::config::Transitions::Norm,
        "jerk" => evroute::config::Transitions::Jerk,
        _ => evroute::config::Transitions::Off,
    };
    c
}

/// A road laid out for 60 km/h: long lines and arcs, so every transition fits.
fn designed_table() -> evroute::track::SectionTable {
    table(&[
        (400.0, 0.03, None),
        (500.0, 0.03, Some(300.0)),
        (400.0, -0.02, None),
        (500.0, -0.02, Some(-250.0)),
        (450.0, 0.01, Some(400.0)),
        (400.0, 0.01, None),
    ])
}

#[test]
fn transitions_follow_the_rule_and_keep_the_course() {
    use evroute::alignment::PlanKind;
    use evroute::synth::{TABLE_START, road};
    let t = designed_table();
    let plain = evroute::alignment::Alignment::from_table(&t, TABLE_START).unwrap();
    for rule in ["norm", "jerk"] {
        let mut c = synth_config(rule);
        c.synth.vertical_curve_k_m = 2000.0;
        let (a, facts) = road::truth_alignment(&c.synth, &t, TABLE_START).unwrap();
        assert_eq!((facts.transitions, facts.transitions_shortened), (5, 0));
        // v = 60 km/h, J = 0.5 m/s³: A² = v³/J = 18 519 m² (A = 136.1 m);
        // the norm's A ≥ R/3 is weaker here (R ≤ 400 m → 133 m).
        let a_jerk = ((60.0f64 / 3.6).powi(3) / 0.5).sqrt();
        for e in a.plan().iter().filter(|e| e.kind() == PlanKind::Clothoid) {
            let got = e.clothoid_parameter_m().unwrap();
            let k = e
                .curvature_ini_per_m
                .abs()
                .max(e.curvature_final_per_m.abs());
            let want = if rule == "norm" {
                a_jerk.max(1.0 / (3.0 * k))
            } else {
                a_jerk
            };
            assert!((got / want - 1.0).abs() < 1e-9, "{rule}: A {got} vs {want}");
        }
        // Same length; heading past every transition as the table's; the
        // end within twice the largest shift L²/(24R) (≈ 1.6 m here).
        assert!((a.length_m() - plain.length_m()).abs() < 1e-9);
        let (p, q) = (a.pose_at(a.length_m()), plain.pose_at(plain.length_m()));
        assert!((p.2 - q.2).abs() < 1e-9, "{p:?} {q:?}");
        assert!((p.0 - q.0).hypot(p.1 - q.1) < 2.0 * 1.6, "{p:?} {q:?}");
        // Vertical curves: K·|Δg| long, the profile past them unchanged.
        assert_eq!(facts.vertical_curves, 2);
        let vc: Vec<_> = a
            .profile()
            .iter()
            .filter(|v| v.is_vertical_curve())
            .collect();
        assert!((vc[0].length_m - 2000.0 * 0.05).abs() < 1e-9);
        assert!((vc[1].length_m - 2000.0 * 0.03).abs() < 1e-9);
        assert!((a.z_at(1200.0) - plain.z_at(1200.0)).abs() < 1e-9);
    }
}

#[test]
fn generated_axis_follows_the_alignment() {
    use evroute::synth::{TABLE_START, road, sample_axis};
    let t = designed_table();
    let mut c = synth_config("norm");
    c.synth.vertical_curve_k_m = 1500.0;
    let (a, _) = road::truth_alignment(&c.synth, &t, TABLE_START).unwrap();
    for p in sample_axis(&a, 0.5) {
        let (x, y, h) = a.pose_at(p.s);
        assert!((p.x - x).hypot(p.y - y) < 1e-6 && (p.heading - h).abs() < 1e-9);
        assert!((p.z - a.z_at(p.s)).abs() < 1e-9);
    }
    // The plain table road: its closed-form axis is from_table's pose_at.
    let plain = evroute::alignment::Alignment::from_table(&t, TABLE_START).unwrap();
    for p in axis(&t, 0.5) {
        let (x, y, _) = plain.pose_at(p.s);
        assert!((p.x - x).hypot(p.y - y) < 1e-6, "{p:?}");
    }
    // The smooth road: no line, no arc, curvature continuous, length kept.
    c.synth.road = evroute::config::SynthRoad::Smooth;
    let (s, _) = road::truth_alignment(&c.synth, &t, TABLE_START).unwrap();
    assert!(
        s.plan()
            .iter()
            .all(|e| e.kind() == evroute::alignment::PlanKind::Clothoid)
    );
    for w in s.plan().windows(2) {
        assert_eq!(w[0].curvature_final_per_m, w[1].curvature_ini_per_m);
    }
    let k_max = s
        .plan()
        .iter()
        .map(|e| e.curvature_ini_per_m.abs())
        .fold(0.0, f64::max);
    assert!(k_max <= 1.0 / 12.0 + 1e-12 && k_max > 1.0 / 400.0);
    assert!((s.length_m() - a.length_m()).abs() < 1e-6);
}
