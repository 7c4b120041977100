//! A set of routes (`[[routes]]`, issue 18 item 2): one design meets every
//! route's t_ref with the least weighted e_c, its battery covering the
//! longest route (or a day).

mod common;

use std::path::{Path, PathBuf};

use common::{rel, temp_dir};
use evroute::config::Config;
use evroute::opt::stage::{OptimizeSummary, run};

const APPENDIX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/appendix_a.csv");

/// A constrained optimization of the paper's car, small enough for a test.
const BASE: &str = r#"
[optimization]
formulation = "constrained"
population = 30
max_generations = 60
stall_generations = 20
"#;

fn config(dir: &Path, extra: &str) -> Config {
    config_with(dir, extra, &[])
}

fn config_with(dir: &Path, extra: &str, sets: &[&str]) -> Config {
    let text = format!(
        "[project]\nout_dir = {:?}\n[track]\nsections = {APPENDIX:?}\n{BASE}\n{extra}",
        dir.join("out").display().to_string()
    );
    let path = dir.join("pipeline.toml");
    std::fs::write(&path, &text).unwrap();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Config::load(&path, &sets).unwrap()
}

fn optimize(c: &Config) -> OptimizeSummary {
    run(c, None, |_, _| {}).unwrap().summary
}

/// A straight, level road of `length_m` in canonical form (written at
/// test time).
fn flat_table(dir: &Path, length_m: f64) -> PathBuf {
    let mut text =
        String::from("id,x_ini_m,x_final_m,z_ini_m,z_final_m,radius_m,mu_x,mu_y,v_posted_kmh\n");
    let n = 20;
    let l = length_m / n as f64;
    for i in 0..n {
        text += &format!(
            "{},{},{},50,50,,,,\n",
            i + 1,
            i as f64 * l,
            (i + 1) as f64 * l
        );
    }
    let path = dir.join("flat.csv");
    std::fs::write(&path, text).unwrap();
    path
}

fn design(s: &OptimizeSummary) -> [f64; 2] {
    [s.battery_mass_kg, s.gear_ratio]
}

/// Variables within 1e-3 and e_c within 1e-4 (relative): the finish
/// stops when two starts agree on e_c to 1e-5, and the battery mass and
/// the gear ratio move e_c to second order at the optimum.
fn assert_same_design(a: &OptimizeSummary, b: &OptimizeSummary, what: &str) {
    for (x, y) in design(a).iter().zip(design(b)) {
        assert!(
            rel(*x, y) < 1e-3,
            "{what}: {:?} vs {:?}",
            design(a),
            design(b)
        );
    }
    assert!(
        rel(a.e_c_kwh, b.e_c_kwh) < 1e-4,
        "{what}: e_c {} vs {}",
        a.e_c_kwh,
        b.e_c_kwh
    );
    assert!(a.feasible && b.feasible, "{what}: both meet t_ref");
}

#[test]
fn one_route_in_routes_is_the_plain_problem() {
    let dir = temp_dir("routes-one");
    let plain = optimize(&config(&dir, ""));
    assert!(plain.routes.is_none());
    let one = optimize(&config(&dir, "[[routes]]\nname = \"paper\"\n"));
    assert_same_design(&plain, &one, "one route");
    let r = one.routes.as_ref().expect("routes in the summary");
    assert_eq!(r.routes.len(), 1);
    assert!(rel(r.routes[0].t_final_s, one.t_final_s) < 1e-12);
    assert!(r.routes[0].trace.exists());
}

#[test]
fn two_identical_routes_with_weights_are_the_one_route_problem() {
    let dir = temp_dir("routes-twin");
    let plain = optimize(&config(&dir, ""));
    let twin = optimize(&config(
        &dir,
        "[[routes]]\nname = \"a\"\ntrips_per_day = 1\n[[routes]]\nname = \"b\"\ntrips_per_day = 3.5\n",
    ));
    assert_same_design(&plain, &twin, "two identical routes");
    let r = twin.routes.unwrap();
    // The weighted mean of equal e_c is that e_c, a day 4.5 of them.
    assert!(rel(r.weighted_e_c_kwh, plain.e_c_kwh) < 1e-4);
    assert!(rel(r.daily_e_c_kwh, 4.5 * r.weighted_e_c_kwh) < 1e-12);
}

/// A short hilly route with a tight t_ref (Table A1 at 168.5 s) and a long
/// flat one with a loose t_ref and more energy: the first binds the time,
/// the second the battery, and the design meets both.
#[test]
fn a_hilly_route_binds_the_time_and_a_long_flat_one_the_battery() {
    let dir = temp_dir("routes-hilly-flat");
    let flat = flat_table(&dir, 20_000.0);
    let routes = format!(
        "[[routes]]\nname = \"hilly\"\nreference_time_s = 168.5\ntrips_per_day = 4\n\
         [[routes]]\nname = \"flat\"\nsections = {:?}\nreference_time_s = 1000.0\n",
        flat.display().to_string()
    );
    let s = optimize(&config(&dir, &routes));
    assert!(s.feasible, "{}", s.headline);
    let r = s.routes.clone().unwrap();
    let (hilly, flat) = (&r.routes[0], &r.routes[1]);
    assert!(hilly.meets_t_ref && flat.meets_t_ref);
    // The time binds on the hilly route (to 1e-5 of t_ref) and not on the
    // flat one.
    assert!(
        hilly.margin_s.abs() < 1e-5 * 168.5,
        "hilly margin {}",
        hilly.margin_s
    );
    assert!(flat.margin_s > 100.0, "flat margin {}", flat.margin_s);
    assert_eq!(r.binding_route, "hilly");
    // The battery covers the longest route, the flat one, and binds.
    assert!(flat.e_c_kwh > hilly.e_c_kwh);
    assert!(rel(r.battery_e_c_kwh, flat.e_c_kwh) < 1e-12);
    assert!(r.battery_e_c_kwh <= r.usable_kwh * (1.0 + 1e-6));
    assert!(rel(r.battery_e_c_kwh, r.usable_kwh) < 1e-4, "{r:?}");
    // The objective is the trip-weighted mean.
    let mean = (4.0 * hilly.e_c_kwh + flat.e_c_kwh) / 5.0;
    assert!(rel(r.weighted_e_c_kwh, mean) < 1e-12);
    // Both constraints' multipliers are positive at the refined design.
    let cost = s.cost.expect("a refined design");
    assert!(cost.constraints[0].active && cost.constraints[0].multiplier > 0.0);
    assert!(cost.constraints[1].active && cost.constraints[1].multiplier > 0.0);

    // A day's duty cycle between charges (two hilly trips, at a t_ref the
    // heavier battery can meet, and one flat): the battery holds the day's
    // three trips, and binds there.
    let day_routes = routes.replace(
        "reference_time_s = 168.5\ntrips_per_day = 4",
        "reference_time_s = 185.0\ntrips_per_day = 2",
    );
    let day = optimize(&config_with(
        &dir,
        &day_routes,
        &["optimization.battery_covers=\"day\""],
    ));
    assert!(day.feasible, "{}", day.headline);
    let d = day.routes.unwrap();
    assert_eq!(d.battery_covers, "day");
    assert!(rel(d.battery_e_c_kwh, d.daily_e_c_kwh) < 1e-12);
    assert!(rel(d.battery_e_c_kwh, d.usable_kwh) < 1e-4, "{d:?}");
    assert!(d.routes[0].meets_t_ref && d.routes[1].meets_t_ref);
    let three = 2.0 * d.routes[0].e_c_kwh + d.routes[1].e_c_kwh;
    assert!(rel(d.daily_e_c_kwh, three) < 1e-12);
    // Holding one trip at a time, the same routes need a lighter battery.
    let longest = optimize(&config(&dir, &day_routes));
    assert!(longest.feasible, "{}", longest.headline);
    assert!(
        longest.battery_mass_kg < day.battery_mass_kg,
        "{} kg (longest) vs {} kg (day)",
        longest.battery_mass_kg,
        day.battery_mass_kg
    );
}

/// Each mistake names its key, `routes[k].key`.
#[test]
fn bad_routes_name_their_key() {
    let dir = temp_dir("routes-bad");
    let err = |extra: &str, sets: &[&str]| -> String {
        let text = format!("{BASE}\n{extra}");
        let path = dir.join("bad.toml");
        std::fs::write(&path, text).unwrap();
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Config::load(&path, &sets)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let r = "[[routes]]\nname = \"a\"\n";
    let cases: [(String, &[&str], &str); 7] = [
        (
            format!("{r}[[routes]]\nname = \"a\"\n"),
            &[],
            "routes[1].name",
        ),
        ("[[routes]]\nname = \"a/b\"\n".into(), &[], "routes[0].name"),
        (
            format!("{r}trips_per_day = 0\n"),
            &[],
            "routes[0].trips_per_day",
        ),
        (
            format!("{r}reference_time_s = -5\n"),
            &[],
            "routes[0].reference_time_s",
        ),
        (
            format!("{r}stops = [{{ at_m = 900.0 }}, {{ at_m = 300.0 }}]\n"),
            &[],
            "routes[0].stops[1].at_m",
        ),
        (format!("{r}t_ref = 100\n"), &[], "routes[0]"),
        (
            r.to_string(),
            &["optimization.formulation=paper"],
            "optimization.formulation",
        ),
    ];
    for (extra, sets, key) in cases {
        let e = err(&extra, sets);
        assert!(e.contains(key), "{extra:?}: {e}");
    }
    // A stop off the route's road names the route's stop.
    let c = config(
        &dir,
        "[[routes]]\nname = \"a\"\n[[routes]]\nname = \"far\"\nstops = [{ at_m = 9000.0 }]\n",
    );
    let e = run(&c, None, |_, _| {}).unwrap_err().to_string();
    assert!(
        e.contains("routes[1].stops[0].at_m") && e.contains("9000"),
        "{e}"
    );
    // A route's table that is not there names the route and the file.
    let c = config(
        &dir,
        "[[routes]]\nname = \"gone\"\nsections = \"nowhere.csv\"\n",
    );
    let e = run(&c, None, |_, _| {}).unwrap_err().to_string();
    assert!(
        e.contains("routes[0].sections") && e.contains("nowhere.csv"),
        "{e}"
    );
}

/// The routes of one design run in parallel; the answer is the same bytes
/// whatever the thread count.
#[test]
fn routes_are_deterministic_across_thread_counts() {
    let dir = temp_dir("routes-threads");
    let flat = flat_table(&dir, 12_000.0);
    let text = format!(
        "[track]\nsections = {APPENDIX:?}\n{BASE}\n[[routes]]\nname = \"hilly\"\n\
         [[routes]]\nname = \"flat\"\nsections = {:?}\nreference_time_s = 600.0\n",
        flat.display().to_string()
    );
    let cfg = dir.join("threads.toml");
    std::fs::write(&cfg, text).unwrap();
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.join(format!("t{threads}"));
        let o = common::evroute(
            &out,
            &["optimize", "--config", cfg.to_str().unwrap(), "--json"],
            Some(threads),
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let json = std::fs::read_to_string(out.join("optimize.json")).unwrap();
        let trace = std::fs::read(out.join("routes/flat/design_trace.csv")).unwrap();
        outs.push((json.replace(&out.display().to_string(), "OUT"), trace));
    }
    assert_eq!(outs[0], outs[1]);
    // design.toml keeps the routes (paths absolute) and reloads.
    let design = Config::load(&dir.join("t1/design.toml"), &[]).unwrap();
    assert_eq!(design.routes.len(), 2);
    assert_eq!(design.routes[1].sections.as_deref(), Some(flat.as_path()));
}

/// One route in `[[routes]]` evaluates every design as the plain problem,
/// nominal and robust (4 scenarios): the same objectives, violation and
/// feasibility to 1e-12, τ = t_final / t_ref.
#[test]
fn one_route_evaluates_as_the_plain_problem_nominal_and_robust() {
    use evroute::opt::chassis::{ChassisProblem, aux};
    use evroute::opt::problem::Problem;
    use evroute::opt::routes::Routes;
    use evroute::sim::stage::load_table;
    use evroute::track::Track;
    let dir = temp_dir("routes-eval");
    let robust = "[uncertainty]\nenabled = true\nscenarios = 4\nseed = 3\n\
                  wind = { normal = { mean = 0.0, sd = 2.0 } }\n";
    for extra in ["", robust] {
        let plain = config(&dir, extra);
        let routed = config(&dir, &format!("{extra}\n[[routes]]\nname = \"only\"\n"));
        let table = load_table(&plain, None).unwrap();
        let track = Track::from_table(&table.table, &plain.track);
        let a = match plain.uncertainty.enabled {
            true => ChassisProblem::robust(&plain, track).unwrap(),
            false => ChassisProblem::new(&plain, track).unwrap(),
        };
        let routes = Routes::load(&routed, None, routed.uncertainty.enabled).unwrap();
        let b = ChassisProblem::over_routes(&routed, routes).unwrap();
        for x in [[20.0, 5.0], [35.0, 4.0], [60.0, 8.5], [8.0, 3.0]] {
            let (ea, eb) = (a.evaluate(&x), b.evaluate(&x));
            for (p, q) in ea.objectives.iter().zip(&eb.objectives) {
                assert!(rel(*p, *q) < 1e-12, "{extra:?} {x:?}: {ea:?} vs {eb:?}");
            }
            assert!((ea.violation - eb.violation).abs() < 1e-12, "{x:?}");
            let t_ref = plain.driving.reference_time_s;
            let tau = ea.aux[aux::T_FINAL_S] / t_ref;
            assert!((eb.aux[aux::T_FINAL_S] - tau).abs() < 1e-12);
            assert_eq!(ea.aux[aux::E_C_KWH], eb.aux[aux::E_C_KWH]);
        }
    }
}

/// No `[[routes]]`: nothing of them in the outputs — no `routes` in
/// optimize.json, no out/routes/, no new key in design.toml (which
/// serializes every key), so a single-route run writes what it wrote
/// before. (Byte-identity against the parent commit's binary was measured
/// by hand: docs/MODEL.md, "A set of routes".)
#[test]
fn no_routes_leaves_no_trace_of_them() {
    let dir = temp_dir("routes-none");
    let c = config(&dir, "");
    let s = optimize(&c);
    assert!(s.routes.is_none());
    let out = dir.join("out");
    let json = std::fs::read_to_string(out.join("optimize.json")).unwrap();
    assert!(!json.contains("\"routes\""), "{json}");
    assert!(!out.join("routes").exists());
    let design = std::fs::read_to_string(out.join("design.toml")).unwrap();
    assert!(!design.contains("[[routes]]") && !design.contains("battery_covers"));
    // …while a day's duty cycle is written back when chosen.
    let day = config_with(
        &dir,
        "[[routes]]\nname = \"a\"\n",
        &["optimization.battery_covers=day"],
    );
    optimize(&day);
    let design = std::fs::read_to_string(out.join("design.toml")).unwrap();
    assert!(design.contains("battery_covers = \"day\"") && design.contains("[[routes]]"));
}

/// `--set routes.NAME.key=value` sets one route's key (by name or 0-based
/// index), checked like the file's; a route's `sections` given that way is
/// a command-line path (the working directory's), the file's the file's.
#[test]
fn one_routes_key_is_set_on_the_command_line() {
    let dir = temp_dir("routes-set");
    let two = "[[routes]]\nname = \"a\"\nreference_time_s = 200.0\nsections = \"flat.csv\"\n\
               [[routes]]\nname = \"b\"\nreference_time_s = 300.0\n";
    let c = config_with(
        &dir,
        two,
        &[
            "routes.b.reference_time_s=250",
            "routes.0.trips_per_day=2.5",
            "routes.b.sections=rel/table.csv",
        ],
    );
    assert_eq!(c.routes[0].reference_time_s, Some(200.0));
    assert_eq!(c.routes[1].reference_time_s, Some(250.0));
    assert_eq!(c.routes[0].trips_per_day, 2.5);
    assert_eq!(c.routes[0].sections, Some(dir.join("flat.csv")));
    let cwd = std::env::current_dir().unwrap();
    assert_eq!(c.routes[1].sections, Some(cwd.join("rel/table.csv")));
    let path = dir.join("pipeline.toml");
    let load = |set: &str| Config::load(&path, &[set.to_string()]).map(|_| ());
    let e = load("routes.c.reference_time_s=1").unwrap_err().to_string();
    assert!(e.contains("a, b"), "{e}");
    let e = load("routes.b.reference_time=1").unwrap_err().to_string();
    assert!(e.contains("reference_time"), "{e}");
    let e = load("routes.a.reference_time_s=\"soon\"")
        .unwrap_err()
        .to_string();
    assert!(e.contains("routes"), "{e}");
}
