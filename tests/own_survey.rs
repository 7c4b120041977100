//! A user's own survey end to end (issue 17 item 1): a directory of their own
//! with a copied pipeline.toml, a real LAZ tile and a three-vertex CSV
//! centerline; `evroute run --config <dir>/my.toml` from another working
//! directory reaches report.html, with validate skipped (no reference table)
//! and said so on the run line, in `--json` and in the report.

mod common;

use std::path::Path;

/// The real Norway strip: ETRS89 / UTM 32N. Its header spans 800 m along x
/// and 27.5 m across, but read with the las crate its 1461 ground points
/// (class 2) fill only a triangle at the west end, x 326400-326452, from
/// y 6724176 (west) to 6724200; the rest is unclassified returns in the
/// west 50 m and water (class 9) at the east end. A road to drape must lie
/// in that triangle: 40 m near its north edge.
const STRIP: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/real-las/las-rs__32-1-472-150-76.laz"
);

/// The three centerline vertices (ETRS89 / UTM 32N, m).
const VERTICES: [(f64, f64); 3] = [
    (326_402.0, 6_724_196.5),
    (326_422.0, 6_724_197.5),
    (326_442.0, 6_724_197.0),
];

/// Ground points of the strip within `r` m of (x, y), read with the las crate.
fn ground_near(x: f64, y: f64, r: f64) -> usize {
    let mut reader = las::Reader::from_path(STRIP).expect("the strip reads");
    let points = reader.read_all().expect("its points read");
    points
        .points()
        .filter_map(|p| p.ok())
        .filter(|p| u8::from(p.classification) == 2)
        .filter(|p| (p.x - x).hypot(p.y - y) <= r)
        .count()
}

/// Writes my.toml (the repository's pipeline.toml as a user would edit it:
/// relative paths, no reference, a t_ref and a quick optimizer for an 800 m
/// road), the tile and the centerline into `dir`.
fn user_directory(dir: &Path, reference: Option<&str>) {
    std::fs::copy(STRIP, dir.join("strip.laz")).expect("copy the tile");
    let mut csv = String::from("x,y\n");
    for (x, y) in VERTICES {
        csv.push_str(&format!("{x:.2},{y:.2}\n"));
    }
    std::fs::write(dir.join("centerline.csv"), csv).expect("write the centerline");

    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml"))
        .expect("pipeline.toml");
    let mut t: toml::Table = toml::from_str(&text).expect("pipeline.toml parses");
    let mut set = |table: &str, key: &str, v: toml::Value| {
        t.get_mut(table)
            .and_then(toml::Value::as_table_mut)
            .expect("table")
            .insert(key.into(), v);
    };
    set("project", "name", "norway-strip".into());
    set("project", "out_dir", "results".into());
    set(
        "survey",
        "point_clouds",
        toml::Value::Array(vec!["*.laz".into()]),
    );
    set("centerline", "path", "centerline.csv".into());
    set("centerline", "crs", "EPSG:25832".into());
    if let Some(r) = reference {
        set("sections", "reference", r.into());
    }
    // 40 m from a standing start at up to ~9 m/s²: about 3 s; the paper's
    // t_ref (168.5 s, for 5.3 km) would make every design "fast enough".
    // A short search: this test is about the pipeline, not NSGA-II.
    set("driving", "reference_time_s", 4.0.into());
    set("optimization", "population", 12.into());
    set("optimization", "max_generations", 5.into());
    std::fs::write(dir.join("my.toml"), toml::to_string(&t).unwrap()).expect("write my.toml");
}

/// `evroute ARGS` run from `cwd`.
fn evroute_in(cwd: &Path, args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_evroute"))
        .current_dir(cwd)
        .env("RAYON_NUM_THREADS", "1")
        .args(args)
        .output()
        .expect("binary runs")
}

#[test]
fn own_survey_runs_end_to_end_from_another_directory() {
    // The road lies on ground: each vertex has the drape's 6 points within 3 m.
    for (x, y) in VERTICES {
        assert!(ground_near(x, y, 3.0) >= 6, "ground at ({x}, {y})");
    }
    let user = common::temp_dir("own-survey");
    let elsewhere = common::temp_dir("own-survey-cwd");
    // The default reference (data/appendix_a.csv) is left as copied: it is
    // absent from the user's directory, so validate is skipped.
    user_directory(&user, None);
    let config = user.join("my.toml");
    let config = config.to_str().unwrap();

    let out = evroute_in(&elsewhere, &["run", "--config", config]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "run failed:\n{stderr}\n{stdout}");
    assert!(
        !stderr.contains("No such file"),
        "no missing-file error: {stderr}"
    );
    assert!(
        stdout.contains("validate  skipped: no reference table"),
        "the validate line says it was skipped: {stdout}"
    );
    // Outputs went to the config's directory, none to the working directory.
    let results = user.join("results");
    for f in ["profile.csv", "sections.csv", "pareto.csv", "report.html"] {
        assert!(results.join(f).is_file(), "{f} in {}", results.display());
    }
    assert!(std::fs::read_dir(&elsewhere).unwrap().next().is_none());
    let report = std::fs::read_to_string(results.join("report.html")).unwrap();
    assert!(report.contains("evroute report: norway-strip"));
    assert!(report.contains("skipped") && report.contains("no reference table"));
    assert!(report.contains("e_b = m_b"));
    // The profile is the 40 m road, on the strip's ground (166-183 m).
    let profile = std::fs::read_to_string(results.join("profile.csv")).unwrap();
    let rows: Vec<Vec<f64>> = profile
        .lines()
        .skip(1)
        .map(|l| l.split(',').take(4).map(|v| v.parse().unwrap()).collect())
        .collect();
    let s_end = rows.last().unwrap()[0];
    assert!((s_end - 40.0).abs() < 0.5, "profile length {s_end}");
    assert!(rows.iter().all(|r| (166.0..=183.0).contains(&r[3])));

    // --json: the same run, cached, says validate was skipped.
    let out = evroute_in(&elsewhere, &["run", "--json", "--config", config]);
    assert!(out.status.success());
    let lines: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let validate = lines
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["stage"] == "validate")
        .expect("a validate line");
    assert_eq!(validate["skipped"], true);
    assert!(
        validate["summary"]
            .as_str()
            .unwrap()
            .contains("no reference table")
    );
    let report_line = lines
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["stage"] == "report")
        .unwrap();
    assert_eq!(report_line["cached"], true, "nothing changed: {lines}");

    // Renaming the project retitles the report (project.name is in its key).
    let out = evroute_in(
        &elsewhere,
        &[
            "run",
            "--config",
            config,
            "--set",
            "project.name=\"renamed\"",
        ],
    );
    assert!(out.status.success());
    let report = std::fs::read_to_string(results.join("report.html")).unwrap();
    assert!(report.contains("evroute report: renamed"));
    let _ = std::fs::remove_dir_all(&user);
    let _ = std::fs::remove_dir_all(&elsewhere);
}

#[test]
fn an_empty_reference_and_a_missing_centerline_are_said_by_key() {
    let user = common::temp_dir("own-survey-keys");
    let elsewhere = common::temp_dir("own-survey-keys-cwd");
    user_directory(&user, Some(""));
    std::fs::remove_file(user.join("centerline.csv")).unwrap();
    let config = user.join("my.toml");
    let out = evroute_in(&elsewhere, &["run", "--config", config.to_str().unwrap()]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("centerline.path") && stderr.contains("centerline.csv"),
        "{stderr}"
    );
    // `evroute validate` on its own with sections.reference = "" names the key.
    let out = evroute_in(
        &elsewhere,
        &["validate", "--config", config.to_str().unwrap()],
    );
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("sections.reference"), "{stderr}");
    let _ = std::fs::remove_dir_all(&user);
    let _ = std::fs::remove_dir_all(&elsewhere);
}
