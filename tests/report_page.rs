//! The report as a reader meets it, on a pipeline run of a small synthetic
//! road: numbers to stated digits, a headline that flags a design short of
//! its battery, a page with no external reference, the same bytes from the
//! same outputs, and a cache key that covers everything the page shows.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use evroute::config::Config;
use evroute::pipeline::{Quiet, StageLine};

/// A config on a 1 km road of five sections in `dir` (as tests/pipeline.rs).
fn config(dir: &Path, extra: &[String]) -> Config {
    let table = dir.join("t.csv");
    std::fs::write(
        &table,
        "id,x_ini_m,x_final_m,z_ini_m,z_final_m,radius_m,mu_x,mu_y,v_posted_kmh\n\
         1,0,300,100,115,,,,\n2,300,420,115,121,60,,,\n3,420,700,121,130,,,,\n4,700,760,130,132,-25,,,\n5,760,1000,132,140,,,,\n",
    )
    .unwrap();
    let d = dir.display();
    let mut sets = vec![
        format!("project.out_dir=\"{d}/out\""),
        format!("synth.sections=\"{}\"", table.display()),
        format!("synth.out_dir=\"{d}/survey\""),
        format!("survey.point_clouds=[\"{d}/survey/*.laz\"]"),
        format!("centerline.path=\"{d}/survey/centerline.geojson\""),
        format!("sections.reference=\"{}\"", table.display()),
        "optimization.max_generations=4".into(),
        "driving.reference_time_s=60.0".into(),
    ];
    sets.extend_from_slice(extra);
    let toml = Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml");
    Config::load(&toml, &sets).expect("the test config loads")
}

fn run(config: &Config) -> Vec<StageLine> {
    evroute::pipeline::run(config, false, &mut Quiet).expect("the pipeline runs")
}

fn report_cached(lines: &[StageLine]) -> bool {
    lines
        .iter()
        .find(|l| l.stage == "report")
        .expect("a report line")
        .cached
}

/// One run shared by the tests that only read its outputs (or copy them).
fn base() -> &'static (PathBuf, Config) {
    static BASE: OnceLock<(PathBuf, Config)> = OnceLock::new();
    BASE.get_or_init(|| {
        let dir = common::temp_dir("report-base");
        let c = config(&dir, &[]);
        run(&c);
        (dir, c)
    })
}

/// The page's text as a reader sees it: no style sheet, no tags (the
/// SVGs' text labels stay).
fn visible_text(html: &str) -> String {
    let html = match (html.find("<style>"), html.find("</style>")) {
        (Some(a), Some(b)) => format!("{}{}", &html[..a], &html[b..]),
        _ => html.to_string(),
    };
    let mut text = String::new();
    let mut in_tag = false;
    for c in html.chars() {
        match c {
            '<' => in_tag = true,
            '>' if in_tag => {
                in_tag = false;
                text.push(' ');
            }
            _ if !in_tag => text.push(c),
            _ => {}
        }
    }
    text
}

/// Every decimal number in `text` (digits, a point, digits) with its
/// significant digits: leading zeros do not count, trailing ones do.
fn decimals(text: &str) -> Vec<(String, usize)> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric()) {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
                i += 1;
            }
            let number = &text[start..i].trim_end_matches('.');
            if number.contains('.') {
                let digits: String = number.chars().filter(char::is_ascii_digit).collect();
                let significant = digits.trim_start_matches('0').len();
                out.push((number.to_string(), significant));
            }
        } else {
            i += 1;
        }
    }
    out
}

/// `x` to `n` significant digits, written here independently of the report.
fn to_sig(x: f64, n: i32) -> String {
    let decimals = (n - 1 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

#[test]
fn numbers_are_rounded_and_the_page_stands_alone() {
    let (dir, _) = base();
    let out = dir.join("out");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let text = visible_text(&html);
    // No float with more than 6 significant digits anywhere in the text.
    let long: Vec<_> = decimals(&text).into_iter().filter(|d| d.1 > 6).collect();
    assert!(long.is_empty(), "over-long numbers: {long:?}");
    // Known figures at their stated digits.
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("validation.json")).unwrap())
            .unwrap();
    let f1 = format!("{:.3}", v["boundary_f1"].as_f64().unwrap());
    assert!(html.contains(&format!("<td>{f1}</td>")), "boundary F1 {f1}");
    if let Some(r) = v["radius_rel_err_median"].as_f64() {
        let pct = format!("<td>{:.1} %</td>", 100.0 * r);
        assert!(html.contains(&pct), "radius error {pct}");
    }
    let o: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("optimize.json")).unwrap()).unwrap();
    let e_c = to_sig(o["e_c_kwh"].as_f64().unwrap(), 4);
    assert!(
        html.contains(&format!("e_c {e_c} kWh")),
        "e_c {e_c} in the headline"
    );
    let t = format!("t_final {:.2} s", o["t_final_s"].as_f64().unwrap());
    assert!(html.contains(&t), "{t} in the headline");
    // The headline leads; every anchor of the contents exists.
    let answer = html.find("id=\"answer\"").expect("a headline block");
    assert!(answer < html.find("id=\"design\"").unwrap());
    for link in html.split("href=\"#").skip(1) {
        let id = link.split('"').next().unwrap();
        assert!(html.contains(&format!("id=\"{id}\"")), "anchor #{id}");
    }
    // Self-contained: nothing fetched from anywhere.
    let lower = html.to_lowercase();
    for attr in ["src=", "href="] {
        for hit in lower.split(attr).skip(1) {
            let value = hit.trim_start_matches(['"', '\'']);
            assert!(
                !value.starts_with("http:")
                    && !value.starts_with("https:")
                    && !value.starts_with("//"),
                "external reference {attr}{}",
                &value[..value.len().min(60)]
            );
        }
    }
    for never in ["<script", "<link", "@import", "url(http"] {
        assert!(!lower.contains(never), "{never}");
    }
}

/// Copies the shared run's outputs into a directory of their own, with a
/// config that points there.
fn copy_of_base(name: &str) -> Config {
    let (dir, c) = base();
    let own = common::temp_dir(name);
    let out = own.join("out");
    std::fs::create_dir_all(&out).unwrap();
    for entry in std::fs::read_dir(dir.join("out")).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, out.join(p.file_name().unwrap())).unwrap();
    }
    let mut c = c.clone();
    c.project.out_dir = out;
    c
}

#[test]
fn the_same_outputs_give_the_same_bytes() {
    let c = copy_of_base("report-bytes");
    evroute::report::run(&c).unwrap();
    let first = std::fs::read(c.project.out_dir.join("report.html")).unwrap();
    evroute::report::run(&c).unwrap();
    let second = std::fs::read(c.project.out_dir.join("report.html")).unwrap();
    assert!(first == second, "report.html differs between two runs");
}

/// A design whose battery holds less than it consumes: the chosen design
/// with its battery cut to store half its e_c (e_b = m_b × 128 Wh/kg).
#[test]
fn a_design_short_of_its_battery_is_flagged_in_the_headline() {
    let c = copy_of_base("report-short");
    let out = c.project.out_dir.clone();
    let design_path = out.join("design.toml");
    let trace = std::fs::read_to_string(out.join("design_trace.csv")).unwrap();
    let header: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "energy_j").unwrap();
    let last_row = trace.lines().last().unwrap();
    let e_c_kwh = last_row
        .split(',')
        .nth(col)
        .unwrap()
        .parse::<f64>()
        .unwrap()
        / 3.6e6;
    let e_b_kwh = 0.5 * e_c_kwh;
    let mut design = Config::load_unresolved(&design_path, &[]).unwrap();
    design.battery.mass_kg = e_b_kwh / 0.128;
    design.battery.energy_density_wh_per_kg = 128.0;
    design.battery.usable_fraction = 1.0;
    std::fs::write(&design_path, design.to_toml_string()).unwrap();

    evroute::report::run(&c).unwrap();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let answer = &html[html.find("id=\"answer\"").unwrap()..html.find("id=\"design\"").unwrap()];
    assert!(
        answer.contains("does not finish on its battery"),
        "{answer}"
    );
    let e_b = format!("(e_b {} kWh)", to_sig(e_b_kwh, 4));
    assert!(answer.contains(&e_b), "{e_b} beside e_c: {answer}");
    assert!(
        answer.contains("cannot finish on its own battery"),
        "in the warnings: {answer}"
    );
    assert!(!answer.contains("finishes on its battery"));
}

/// `bytes` of `file` changed as a person might and every reader still
/// takes: a comment in TOML, a blank line in JSON, the last digit of a CSV
/// one up (a blank line would end a CSV table).
fn edit(file: &Path, bytes: &[u8]) -> Vec<u8> {
    let mut edited = bytes.to_vec();
    match file.extension().and_then(|e| e.to_str()) {
        Some("toml") => edited.extend_from_slice(b"\n# edited\n"),
        Some("json") => edited.extend_from_slice(b"\n"),
        _ => {
            let last = edited
                .iter()
                .rposition(u8::is_ascii_digit)
                .expect("a digit");
            edited[last] = b'0' + (edited[last] - b'0' + 1) % 10;
        }
    }
    edited
}

/// The files of out/ the report does not read: changing them leaves the
/// page as it was (so the key needs them not).
fn unread(out: &Path, read: &[PathBuf]) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            !read.contains(p)
                && name != "report.html"
                && !name.ends_with(".svg")
                && !name.starts_with('.')
        })
        .collect();
    files.sort();
    files
}

#[test]
fn the_report_key_covers_everything_the_page_shows() {
    let dir = common::temp_dir("report-key");
    let c = config(&dir, &[]);
    let out = c.project.out_dir.clone();
    assert!(!report_cached(&run(&c)));
    assert!(report_cached(&run(&c)), "unchanged: the report is reused");

    // project.name titles the page.
    let renamed = config(&dir, &["project.name=\"renamed\"".into()]);
    assert!(!report_cached(&run(&renamed)));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<title>evroute report: renamed</title>"));
    // Any other key shown in the listing, e.g. report.detail_length_m.
    let detail = config(&dir, &["report.detail_length_m=500.0".into()]);
    assert!(!report_cached(&run(&detail)));
    assert!(!report_cached(&run(&c)));

    // The tiles' footprints are in the key's text.
    let tiles = evroute::survey::las::expand(&c.survey.point_clouds).unwrap();
    let text = evroute::report::key_text(&c);
    assert_eq!(text.matches("\ntile [").count(), tiles.len(), "{text}");

    // Every file it reads is in its key: an edit redoes the report.
    let read = evroute::report::key_inputs(&c);
    for name in [
        "design.toml",
        "optimize.json",
        "validation.json",
        "road.json",
        "ingest.json",
        "summary.json",
    ] {
        assert!(
            read.contains(&out.join(name)),
            "{name} among the report's inputs"
        );
    }
    for file in &read {
        let before = std::fs::read(file).unwrap();
        let edited = edit(file, &before);
        std::fs::write(file, &edited).unwrap();
        assert!(
            !report_cached(&run(&c)),
            "{} edited, the report reused",
            file.display()
        );
        std::fs::write(file, &before).unwrap();
        run(&c);
    }

    // And it reads nothing else of out/: junk in any other file leaves the page as it was.
    let page = std::fs::read(out.join("report.html")).unwrap();
    for file in unread(&out, &read) {
        let before = std::fs::read(&file).unwrap();
        std::fs::write(&file, b"junk, not what the report reads\n").unwrap();
        evroute::report::run(&c).unwrap();
        let after = std::fs::read(out.join("report.html")).unwrap();
        std::fs::write(&file, &before).unwrap();
        assert!(
            page == after,
            "{} changes the page but is not in its key",
            file.display()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Over `[[routes]]` the page shows every route's speed and energy, one
/// line per route, and the routes' traces are in the report's key.
#[test]
fn every_route_has_its_speed_and_energy_on_the_page() {
    let dir = common::temp_dir("report-routes");
    let c = config(
        &dir,
        &[
            "optimization.formulation=\"constrained\"".into(),
            "routes=[{ name = \"uphill\", reference_time_s = 62.0 }, \
             { name = \"uphill-stop\", reference_time_s = 75.0, stops = [{ at_m = 500.0, dwell_s = 5.0 }] }]"
                .into(),
        ],
    );
    run(&c);
    let out = c.project.out_dir.clone();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for fig in ["routes_speed", "routes_energy"] {
        let at = html
            .find(&format!("id=\"fig-{fig}\""))
            .unwrap_or_else(|| panic!("figure {fig} on the page"));
        let svg = &html[at..at + html[at..].find("</svg>").expect("its svg")];
        for name in ["uphill", "uphill-stop"] {
            // plotters writes each text on its own line: `>\nNAME\n<`.
            assert!(svg.contains(&format!("\n{name}\n")), "{fig}: legend {name}");
        }
    }
    // The headline holds the top-level t_final (the first route's) to the
    // first route's t_ref, not driving.reference_time_s (60 s).
    assert!(
        html.contains("t_ref</strong> = 62.00 s"),
        "the first route's t_ref"
    );
    let read = evroute::report::key_inputs(&c);
    for name in ["uphill", "uphill-stop"] {
        let trace = out.join("routes").join(name).join("design_trace.csv");
        assert!(
            trace.is_file() && read.contains(&trace),
            "{name}'s trace in the key"
        );
    }
    // The stop shows in its route's speed: the trace comes to rest there.
    let stop = std::fs::read_to_string(out.join("routes/uphill-stop/design_trace.csv")).unwrap();
    assert!(
        stop.lines()
            .skip(1)
            .any(|l| l.split(',').nth(2) == Some("0.00000"))
    );
}

/// `evroute optimize` on a section table alone (no survey: a bus line, a
/// delivery round) and then `evroute report`: the page draws the road from
/// that table and says there was no survey; the table is in the key.
#[test]
fn a_design_optimized_on_a_table_alone_has_a_report() {
    let dir = common::temp_dir("report-table");
    let table = dir.join("t.csv");
    std::fs::write(
        &table,
        "id,x_ini_m,x_final_m,z_ini_m,z_final_m,radius_m,mu_x,mu_y,v_posted_kmh\n\
         1,0,300,100,115,,,,\n2,300,420,115,121,60,,,\n3,420,1000,121,140,,,,\n",
    )
    .unwrap();
    let toml = Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml");
    let d = dir.display();
    let sets = vec![
        format!("project.out_dir=\"{d}/out\""),
        format!("track.sections=\"{}\"", table.display()),
        "optimization.max_generations=4".to_string(),
        "driving.reference_time_s=60.0".to_string(),
    ];
    let c = Config::load(&toml, &sets).unwrap();
    evroute::opt::stage::run(&c, None, |_, _| {}).unwrap();
    let out = c.project.out_dir.clone();
    assert!(!out.join("profile.csv").exists());
    evroute::report::run(&c).expect("a report without a survey");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let text = visible_text(&html);
    assert!(text.contains("No survey"), "{text}");
    assert!(text.contains(&table.display().to_string()));
    assert!(html.contains("id=\"fig-speed\"") && html.contains("id=\"fig-elevation\""));
    assert!(!html.contains("id=\"fig-route\""), "no plan to draw");
    let read = evroute::report::key_inputs(&c);
    assert!(read.contains(&table), "the table in the report's key");
    assert!(!read.iter().any(|p| p.ends_with("profile.csv")));
}
