//! `evroute run`: every stage end to end, cached reruns, and a failure that
//! leaves the previous outputs untouched.

mod common;

use common::{evroute, temp_dir};

fn sets(dir: &std::path::Path) -> Vec<String> {
    let table = dir.join("t.csv");
    std::fs::write(
        &table,
        "id,x_ini_m,x_final_m,z_ini_m,z_final_m,radius_m,mu_x,mu_y,v_posted_kmh\n\
         1,0,300,100,115,,,,\n2,300,420,115,121,60,,,\n3,420,700,121,130,,,,\n4,700,760,130,132,-25,,,\n5,760,1000,132,140,,,,\n",
    )
    .unwrap();
    vec![
        format!("synth.sections=\"{}\"", table.display()),
        format!("synth.out_dir=\"{}/survey\"", dir.display()),
        format!("survey.point_clouds=[\"{}/survey/*.laz\"]", dir.display()),
        format!(
            "centerline.path=\"{}/survey/centerline.geojson\"",
            dir.display()
        ),
        format!("sections.reference=\"{}\"", table.display()),
        "optimization.max_generations=4".into(),
        "driving.reference_time_s=60.0".into(),
    ]
}

fn run(dir: &std::path::Path, extra: &[String]) -> std::process::Output {
    let mut all = sets(dir);
    all.extend_from_slice(extra);
    let mut args: Vec<&str> = vec!["run", "--json"];
    for s in &all {
        args.extend(["--set", s]);
    }
    evroute(dir, &args, None)
}

fn stages(out: &std::process::Output) -> Vec<(String, bool)> {
    stage_summaries(out)
        .into_iter()
        .map(|(stage, cached, _)| (stage, cached))
        .collect()
}

#[test]
fn run_end_to_end_then_cached_then_partial() {
    let dir = temp_dir("pipe");
    let first = stages(&run(&dir, &[]));
    let names: Vec<&str> = first.iter().map(|s| s.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "synth", "ingest", "road", "sections", "validate", "simulate", "optimize", "report"
        ]
    );
    assert!(first.iter().all(|s| !s.1));
    for f in [
        "profile.csv",
        "profile.geojson",
        "sections.csv",
        "sections.geojson",
        "alignment.csv",
        "alignment.geojson",
        "alignment.xml",
        "road.xodr",
        "road.csv",
        "road.geojson",
        "road.json",
        "validation.json",
        "validation_boundaries.csv",
        "trace.csv",
        "summary.json",
        "pareto.csv",
        "design.toml",
        "design_trace.csv",
        "stages.json",
    ] {
        let p = dir.join(f);
        assert!(p.exists(), "{f} missing");
        let text = std::fs::read_to_string(&p).unwrap();
        if f.ends_with(".json") || f.ends_with(".geojson") {
            serde_json::from_str::<serde_json::Value>(&text).unwrap_or_else(|e| panic!("{f}: {e}"));
        }
        if f.ends_with(".csv") {
            assert!(text.lines().count() > 1, "{f} empty");
        }
    }
    // The report is self-contained: inline SVG, no scripts, no external resources.
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.matches("<svg").count() >= 7, "plots missing");
    assert!(
        !html.contains("<script")
            && !html.contains("http://www.w3.org/1999/xlink\" href=\"http")
            && !html.contains("src=\"http")
    );
    assert!(html.contains("Table 3") && html.contains("boundary_f1") && html.contains("[vehicle]"));
    for f in [
        "route.svg",
        "elevation.svg",
        "curvature.svg",
        "speed.svg",
        "regimes_accel.svg",
        "regimes_speed.svg",
        "pareto.svg",
    ] {
        assert!(
            std::fs::read_to_string(dir.join(f))
                .unwrap()
                .starts_with("<svg"),
            "{f}"
        );
    }
    // Unchanged: everything reused, the synthetic survey too.
    let second = stages(&run(&dir, &[]));
    assert!(second.iter().all(|s| s.1), "{second:?}");
    // A vehicle change redoes only what depends on it: the sections too,
    // which simulate their table against the alignment (its fidelity).
    let third = stages(&run(&dir, &["battery.mass_kg=30.0".into()]));
    let redone: Vec<&str> = third
        .iter()
        .filter(|s| !s.1)
        .map(|s| s.0.as_str())
        .collect();
    assert_eq!(
        redone,
        ["sections", "validate", "simulate", "optimize", "report"]
    );
    // Grip is not the survey's: synth is kept; a synth key redoes the
    // survey and ingest (the tiles would be stale otherwise).
    let cached =
        |lines: &[(String, bool)], stage: &str| lines.iter().find(|s| s.0 == stage).map(|s| s.1);
    let grip = stages(&run(&dir, &["track.mu_y=1.7".into()]));
    assert_eq!(cached(&grip, "synth"), Some(true), "{grip:?}");
    let noise = stages(&run(&dir, &["synth.z_noise_m=0.15".into()]));
    assert_eq!(cached(&noise, "synth"), Some(false), "{noise:?}");
    assert_eq!(cached(&noise, "ingest"), Some(false), "{noise:?}");
    // --force redoes all.
    let mut all = sets(&dir);
    all.push("battery.mass_kg=30.0".into());
    let mut args: Vec<&str> = vec!["run", "--json", "--force"];
    for s in &all {
        args.extend(["--set", s]);
    }
    let forced = stages(&evroute(&dir, &args, None));
    assert!(forced.iter().all(|s| !s.1));
}

#[test]
fn a_broken_input_fails_clearly_and_keeps_previous_outputs() {
    let dir = temp_dir("pipe-broken");
    stages(&run(&dir, &[]));
    let before = std::fs::read(dir.join("profile.csv")).unwrap();
    let design = std::fs::read(dir.join("design.toml")).unwrap();
    // Corrupt the centerline: ingest must fail and say where.
    std::fs::write(
        dir.join("survey/centerline.geojson"),
        "{\"type\":\"LineString\",\"coordinates\":[[1,\"x\"]]}",
    )
    .unwrap();
    let out = run(&dir, &[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("centerline.geojson") && err.contains("vertex 0"),
        "{err}"
    );
    assert_eq!(std::fs::read(dir.join("profile.csv")).unwrap(), before);
    assert_eq!(std::fs::read(dir.join("design.toml")).unwrap(), design);
}

/// The stage lines of a `run --json` as (stage, cached, summary).
fn stage_summaries(out: &std::process::Output) -> Vec<(String, bool, String)> {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v.as_array()
        .unwrap()
        .iter()
        .map(|s| {
            (
                s["stage"].as_str().unwrap().to_string(),
                s["cached"].as_bool().unwrap(),
                s["summary"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

#[test]
fn hand_edits_are_kept_and_said_and_stage_commands_are_not_mistaken_for_the_pipeline() {
    let dir = temp_dir("pipe-edits");
    stages(&run(&dir, &[]));
    // A person edits the section table (grip of the first section) and reruns.
    let path = dir.join("sections.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[1].split(',').map(String::from).collect();
    cells[6] = "1.2".into();
    lines[1] = cells.join(",");
    let edited = lines.join("\n") + "\n";
    std::fs::write(&path, &edited).unwrap();
    let after_edit = stage_summaries(&run(&dir, &[]));
    let sections = after_edit.iter().find(|s| s.0 == "sections").unwrap();
    assert!(
        sections.1 && sections.2.contains("kept as edited") && sections.2.contains("sections.csv"),
        "{sections:?}"
    );
    assert_eq!(std::fs::read_to_string(&path).unwrap(), edited);
    let simulate = after_edit.iter().find(|s| s.0 == "simulate").unwrap();
    assert!(
        !simulate.1,
        "the edit must reach the simulation: {simulate:?}"
    );
    // `evroute sections` with other settings overwrites the table; the next
    // run must redo the stage with the pipeline's settings, not reuse that.
    let mut args: Vec<String> = Vec::new();
    for s in sets(&dir) {
        args.extend(["--set".into(), s]);
    }
    args.extend([
        "--set".into(),
        "sections.ranges=[{ from_m = 0.0, to_m = 100.0, mu_x = 1.1, mu_y = 1.1 }]".into(),
    ]);
    let mut cmd: Vec<&str> = vec!["sections", "-q"];
    cmd.extend(args.iter().map(String::as_str));
    let out = evroute(&dir, &cmd, None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let with_range = std::fs::read_to_string(&path).unwrap();
    let rerun = stage_summaries(&run(&dir, &[]));
    let sections = rerun.iter().find(|s| s.0 == "sections").unwrap();
    assert!(!sections.1, "{sections:?}");
    let redone = std::fs::read_to_string(&path).unwrap();
    assert_ne!(
        redone, with_range,
        "the table with the grip range was reused"
    );
    // And with nothing changed since, everything is reused again.
    assert!(
        stage_summaries(&run(&dir, &[]))
            .iter()
            .all(|s| s.1 && s.2 == "unchanged, reused")
    );
}
