//! One full Appendix A evaluation at the default resolution (issue target ≤ 25 µs),
//! in still air and under a 2 m/s head wind (closed forms and quadrature).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use evroute::config::Config;
use evroute::sim::stage::load_table;
use evroute::sim::{Options, simulate};
use evroute::track::Track;
use evroute::vehicle::Vehicle;

fn appendix_a(c: &mut Criterion) {
    let config = Config::default();
    let table = load_table(&config, Some("data/appendix_a.csv".as_ref())).expect("table");
    let track = Track::from_table(&table.table, &config.track);
    let vehicle = Vehicle::from_config(&config);
    let opts = Options::from_config(&config);
    c.bench_function("simulate_appendix_a", |b| {
        b.iter(|| simulate(black_box(&track), black_box(&vehicle), &opts).expect("sim"))
    });
    // A robust scenario's head wind (issue 18 item 5): the wind's closed forms.
    let mut windy = config.clone();
    windy.track.head_wind_ms = 2.0;
    let windy_vehicle = Vehicle::from_config(&windy);
    let windy_track = Track::from_table(&table.table, &windy.track);
    let windy_opts = Options::from_config(&windy);
    c.bench_function("simulate_appendix_a_head_wind_2", |b| {
        b.iter(|| {
            simulate(
                black_box(&windy_track),
                black_box(&windy_vehicle),
                &windy_opts,
            )
            .expect("sim")
        })
    });
    // The same by quadrature: what every windy law took before the wind's
    // closed forms (Law::new sent each to Closed::None).
    let mut windy_quad = windy.clone();
    windy_quad.simulation.integrator = evroute::config::Integrator::Quadrature;
    let windy_quad_opts = Options::from_config(&windy_quad);
    c.bench_function("simulate_appendix_a_head_wind_2_quadrature", |b| {
        b.iter(|| {
            simulate(
                black_box(&windy_track),
                black_box(&windy_vehicle),
                &windy_quad_opts,
            )
            .expect("sim")
        })
    });
    let mut paper = config.clone();
    paper.simulation.braking_rule = evroute::config::BrakingRule::Paper;
    let opts_paper = Options::from_config(&paper);
    c.bench_function("simulate_appendix_a_paper_rule", |b| {
        b.iter(|| simulate(black_box(&track), black_box(&vehicle), &opts_paper).expect("sim"))
    });
}

criterion_group!(benches, appendix_a);
criterion_main!(benches);
