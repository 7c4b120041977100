//! Issue 20, item 7: building the faithful table of a 5 km mountain-like
//! road (hairpins R 12–30 m, clothoids, sine-curvature stretches, vertical
//! curves; the generator is `tests/faithful_table/roads.rs`), and the paper
//! optimization's cost per design evaluation on that table against Table A1.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

#[path = "../tests/faithful_table/roads.rs"]
mod roads;

use evroute::alignment::faithful::faithful_table;
use evroute::config::Config;
use evroute::opt::chassis::ChassisProblem;
use evroute::opt::problem::Problem;
use evroute::sim::stage::load_table;
use evroute::sim::{Options, simulate};
use evroute::track::Track;
use evroute::vehicle::Vehicle;

fn faithful(c: &mut Criterion) {
    let config = Config::default();
    let vehicle = Vehicle::from_config(&config);
    let opts = Options::from_config(&config);
    let road = roads::mountain(5000.0, 20);
    let tol = config.sections.fidelity_tol;
    let built = faithful_table(&road, &config.track, &vehicle, &opts, tol).expect("faithful");
    eprintln!(
        "mountain 5 km: {} sections (reference {} in its finest cut), t {:.2} s ({:+.2e}), e_c {:.3} kWh ({:+.2e}), {} refinements",
        built.pieces,
        built.reference_pieces,
        built.reference_t_final_s,
        built.t_final_rel_error,
        built.reference_e_c_j / 3.6e6,
        built.e_c_rel_error,
        built.refinements
    );
    c.bench_function("faithful_table_mountain_5km", |b| {
        b.iter(|| {
            faithful_table(black_box(&road), &config.track, &vehicle, &opts, tol).expect("faithful")
        })
    });

    let mountain = Track::from_table(&built.table, &config.track);
    let a1 = load_table(&config, Some("data/appendix_a.csv".as_ref())).expect("Table A1");
    let a1 = Track::from_table(&a1.table, &config.track);
    for (name, track) in [("mountain_faithful", mountain), ("appendix_a", a1)] {
        let problem = ChassisProblem::new(&config, track.clone()).expect("the paper's problem");
        let x: Vec<f64> = problem
            .bounds()
            .iter()
            .map(|(lo, hi)| 0.5 * (lo + hi))
            .collect();
        eprintln!("{name}: {} sections", track.sections.len());
        c.bench_function(&format!("evaluate_{name}"), |b| {
            b.iter(|| problem.evaluate(black_box(&x)))
        });
        c.bench_function(&format!("simulate_{name}"), |b| {
            b.iter(|| simulate(black_box(&track), &vehicle, &opts).expect("sim"))
        });
    }
}

criterion_group!(benches, faithful);
criterion_main!(benches);
