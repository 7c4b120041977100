//! The ingest reader alone (`Tile::open` + `Tile::select`) on a generated
//! strip of 500,000 point-format-6 records, as LAS and as LAZ, every point
//! through a ±15 m corridor around a line across it.

use criterion::{Criterion, criterion_group, criterion_main};
use evroute::survey::las::Tile;
use evroute::survey::read::{NearCells, Select};
use las::{Builder, Point, Transform, Vector, Version, Writer};
use rand::{RngExt, SeedableRng};

fn strip(dir: &std::path::Path, compressed: bool) -> std::path::PathBuf {
    let mut b = Builder::from(Version::new(1, 4));
    b.point_format = las::point::Format::new(6).unwrap();
    b.point_format.is_compressed = compressed;
    let t = |offset| Transform {
        scale: 0.01,
        offset,
    };
    b.transforms = Vector {
        x: t(0.0),
        y: t(0.0),
        z: t(0.0),
    };
    let path = dir.join(if compressed { "strip.laz" } else { "strip.las" });
    let mut w = Writer::from_path(&path, b.into_header().unwrap()).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for _ in 0..500_000 {
        w.write_point(Point {
            x: rng.random_range(0.0..1000.0),
            y: rng.random_range(0.0..1000.0),
            z: rng.random_range(0.0..50.0),
            intensity: rng.random(),
            classification: las::point::Classification::Ground,
            gps_time: Some(0.0),
            ..Default::default()
        })
        .unwrap();
    }
    w.close().unwrap();
    path
}

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("evroute-bench-read-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let line = [(0.0, 500.0), (1000.0, 520.0)];
    let near = NearCells::new(&line, 15.0);
    // The exact test of a straight line, after the bitmap's.
    let keep =
        |x: f64, y: f64| near.may_contain(x, y) && (y - 500.0 - 0.02 * x).abs() <= 15.0 * 1.0002;
    for compressed in [false, true] {
        let path = strip(&dir, compressed);
        let name = format!(
            "read 500k points ({})",
            if compressed { "LAZ" } else { "LAS" }
        );
        c.bench_function(&name, |b| {
            b.iter(|| {
                let mut tile = Tile::open(&path).unwrap();
                let part = tile
                    .select(&Select {
                        to_work: |_: &mut [(f64, f64)]| Ok(()),
                        keep,
                        z_m_per_unit: 1.0,
                        drop_overlap: false,
                    })
                    .unwrap();
                assert_eq!(part.read, 500_000);
                part.points.len()
            })
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
