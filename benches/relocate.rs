//! Relocation of a road at 0.5 pts/m² (±20 m of ground points, a digitized
//! centerline at σ 0.3 m), 1.25, 2.5 and 5 km: the time should grow linearly.

use criterion::{Criterion, criterion_group, criterion_main};
use evroute::road::cross_section::{CloudSpec, SynthRoad, axis_from_pieces, generate};
use evroute::road::{Settings, relocate};

fn road_of(length_m: f64) -> (Vec<evroute::road::RoadPoint>, Vec<(f64, f64)>) {
    // Straights and R = 150 m arcs alternating, 250 m each.
    let n = (length_m / 250.0) as usize;
    let pieces: Vec<(f64, f64)> = (0..n)
        .map(|i| (250.0, [0.0, 1.0 / 150.0, 0.0, -1.0 / 150.0][i % 4]))
        .collect();
    let ax = axis_from_pieces((0.0, 0.0, 100.0, 0.0), &pieces, 0.03, 0.5);
    let road = SynthRoad {
        axis: &ax,
        width_m: 6.5,
        width_wave_m: 0.4,
    };
    let pts = generate(&[road], &CloudSpec::default());
    // Vertices every 8 m (no noise needed for timing).
    let line = ax.iter().step_by(16).map(|a| (a.x, a.y)).collect();
    (pts, line)
}

fn bench(c: &mut Criterion) {
    for km in [1.25, 2.5, 5.0] {
        let (pts, line) = road_of(km * 1000.0);
        c.bench_function(&format!("relocate {km} km ({} points)", pts.len()), |b| {
            b.iter(|| relocate(&pts, &line, 0.3, &Settings::default()).unwrap())
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
