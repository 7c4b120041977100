//! COPC reading (src/survey/read/copc.rs) on files of the test writer
//! (src/survey/copc_write.rs): a corridor read of the octree's nodes keeps
//! exactly the points a full read of the same points (as LAS, and the COPC
//! file's every chunk) keeps through the same corridor; a corridor off the
//! file reads no node; the writer's octree holds each point in its node's
//! cube and its bytes do not depend on the thread count; a broken hierarchy
//! is a named error, and random damage to it never a panic.

use std::path::{Path, PathBuf};

use evroute::road::RoadPoint;
use evroute::survey::copc_write::{CopcHeader, CopcLayout, raw_record, write_copc};
use evroute::survey::drape::Corridor;
use evroute::survey::las::Tile;
use evroute::survey::read::{NearCells, Part, Select};
use las::{Builder, Point, Transform, Vector, Version, Writer};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("evroute-copc-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn transforms() -> Vector<Transform> {
    Vector {
        x: Transform {
            scale: 0.01,
            offset: 440_000.0,
        },
        y: Transform {
            scale: 0.01,
            offset: 4_474_000.0,
        },
        z: Transform {
            scale: 0.001,
            offset: 0.0,
        },
    }
}

/// `n` random points over a 2 km × 1 km block: classes, withheld and
/// overlap flags, intensity, source ids, returns all drawn from `seed`.
fn points(n: usize, seed: u64) -> Vec<Point> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let x = 440_000.0 + rng.random_range(0.0..2000.0);
            let y = 4_474_000.0 + rng.random_range(0.0..1000.0);
            let returns = rng.random_range(1..=3u8);
            Point {
                x,
                y,
                z: 100.0 + 0.02 * (x - 440_000.0) + rng.random_range(0.0..20.0),
                intensity: rng.random(),
                return_number: rng.random_range(1..=returns),
                number_of_returns: returns,
                classification: las::point::Classification::new(
                    [1u8, 2, 2, 2, 3, 5, 7, 17, 18][rng.random_range(0..9)],
                )
                .unwrap(),
                is_withheld: rng.random::<f64>() < 0.03,
                is_overlap: rng.random::<f64>() < 0.1,
                point_source_id: rng.random_range(1..5),
                gps_time: Some(rng.random_range(0.0..1e5)),
                ..Default::default()
            }
        })
        .collect()
}

/// The points as a LAS file (the `las` crate's writer) and as COPC.
fn write_both(dir: &Path, pts: &[Point], layout: CopcLayout) -> (PathBuf, PathBuf) {
    let mut b = Builder::from(Version::new(1, 4));
    b.point_format = las::point::Format::new(6).unwrap();
    b.transforms = transforms();
    let las_path = dir.join("block.las");
    let mut w = Writer::from_path(&las_path, b.into_header().unwrap()).unwrap();
    let mut records = Vec::new();
    for p in pts {
        w.write_point(p.clone()).unwrap();
        raw_record(p, 6, &transforms(), &mut records).unwrap();
    }
    w.close().unwrap();
    let copc_path = dir.join("block.copc.laz");
    let header = CopcHeader {
        format: 6,
        transforms: transforms(),
        wkt: None,
    };
    write_copc(&copc_path, &header, &records, layout).unwrap();
    (las_path, copc_path)
}

/// A road across the block (file coordinates), ±`half_m`.
fn corridor(line: &[(f64, f64)], half_m: f64) -> (Corridor, NearCells) {
    let cl =
        evroute::survey::centerline::Centerline::new(line.to_vec(), Path::new("road.csv")).unwrap();
    (Corridor::new(&cl, half_m), NearCells::new(line, half_m))
}

/// `tile` through the corridor, nodes chosen by their squares when
/// `by_nodes`, else every point.
fn read(tile: &mut Tile, c: &(Corridor, NearCells), by_nodes: bool) -> Part {
    let (corridor, near) = c;
    let s = Select {
        to_work: |_: &mut [(f64, f64)]| Ok(()),
        keep: |x: f64, y: f64| near.may_contain(x, y) && corridor.contains(x, y),
        z_m_per_unit: 1.0,
        drop_overlap: true,
    };
    if by_nodes {
        tile.select_within(&s, |b| corridor.meets_box(b) && near.meets_box(b))
            .unwrap()
    } else {
        tile.select(&s).unwrap()
    }
}

fn bits(p: &RoadPoint) -> (u64, u64, u64, u8, u16, u16) {
    (
        p.x.to_bits(),
        p.y.to_bits(),
        p.z.to_bits(),
        p.class,
        p.intensity,
        p.source_id,
    )
}

fn sorted(part: &Part) -> Vec<(u64, u64, u64, u8, u16, u16)> {
    let mut v: Vec<_> = part.points.iter().map(bits).collect();
    v.sort_unstable();
    v
}

fn road() -> Vec<(f64, f64)> {
    vec![
        (440_050.0, 4_474_100.0),
        (440_700.0, 4_474_400.0),
        (441_300.0, 4_474_350.0),
        (441_950.0, 4_474_900.0),
    ]
}

#[test]
fn a_corridor_read_of_the_nodes_keeps_exactly_the_full_reads_points() {
    let dir = scratch("same");
    let pts = points(300_000, 11);
    let layout = CopcLayout {
        grid_cells: 16,
        max_level: 5,
    };
    let (las_path, copc_path) = write_both(&dir, &pts, layout);
    for half_m in [3.0, 15.0, 40.0] {
        let c = corridor(&road(), half_m);
        let full_las = read(&mut Tile::open(&las_path).unwrap(), &c, false);
        let mut tile = Tile::open(&copc_path).unwrap();
        assert!(tile.copc().is_some(), "the writer's file is COPC");
        let by_nodes = read(&mut tile, &c, true);
        let stats = tile.copc_read.unwrap();
        let mut whole = Tile::open(&copc_path).unwrap();
        let all_nodes = read(&mut whole, &c, false);
        let label = format!("±{half_m} m");
        assert!(
            !full_las.points.is_empty(),
            "{label}: the corridor holds points"
        );
        assert_eq!(full_las.read, 300_000, "{label}");
        assert_eq!(
            all_nodes.read, 300_000,
            "{label}: every node of the COPC file"
        );
        // The same kept points as the LAS file's (the order is the octree's).
        assert_eq!(sorted(&by_nodes), sorted(&full_las), "{label}: vs LAS");
        // And in the same order as the COPC file's full read.
        let a: Vec<_> = by_nodes.points.iter().map(bits).collect();
        let b: Vec<_> = all_nodes.points.iter().map(bits).collect();
        assert_eq!(a, b, "{label}: vs every node");
        // Fewer nodes and points decoded, as counted.
        assert_eq!(stats.points_read, by_nodes.read, "{label}");
        assert_eq!(stats.points_total, 300_000, "{label}");
        assert_eq!(stats.nodes_total, tile.copc().unwrap().nodes.len() as u64);
        assert!(stats.nodes_read < stats.nodes_total, "{label}: {stats:?}");
        assert!(by_nodes.read < 300_000 / 2, "{label}: {stats:?}");
        let chosen: u64 = tile
            .copc()
            .unwrap()
            .chunks(|b| c.0.meets_box(b) && c.1.meets_box(b))
            .chunks
            .iter()
            .map(|k| k.points)
            .sum();
        assert_eq!(chosen, by_nodes.read, "{label}: the chosen nodes' points");
        eprintln!("{label}: {stats:?}");
    }
}

#[test]
fn a_corridor_off_the_file_reads_no_node() {
    let dir = scratch("off");
    let (_, copc_path) = write_both(&dir, &points(20_000, 3), CopcLayout::default());
    let far = [(450_000.0, 4_480_000.0), (451_000.0, 4_480_500.0)];
    let c = corridor(&far, 15.0);
    let mut tile = Tile::open(&copc_path).unwrap();
    let part = read(&mut tile, &c, true);
    let stats = tile.copc_read.unwrap();
    assert_eq!((stats.nodes_read, stats.points_read, part.read), (0, 0, 0));
    assert!(stats.nodes_total > 1);
    assert!(part.points.is_empty());
}

#[test]
fn every_point_lies_in_its_nodes_cube_and_the_bytes_do_not_depend_on_threads() {
    let dir = scratch("cube");
    let pts = points(50_000, 5);
    let layout = CopcLayout {
        grid_cells: 8,
        max_level: 4,
    };
    let (_, copc_path) = write_both(&dir, &pts, layout);
    let tile = Tile::open(&copc_path).unwrap();
    let index = tile.copc().unwrap().clone();
    assert!(
        index.nodes.iter().any(|n| n.key[0] == 4),
        "four levels used"
    );
    let mut squares: Vec<([f64; 4], [i32; 4])> = Vec::new();
    for n in &index.nodes {
        let sq = index.info.node_square(n.key);
        if !squares.iter().any(|(s, _)| *s == sq) {
            squares.push((sq, n.key));
        }
    }
    let mut seen = 0;
    for (square, key) in squares {
        let mut tile = Tile::open(&copc_path).unwrap();
        let part = tile
            .select_within(
                &Select {
                    to_work: |_: &mut [(f64, f64)]| Ok(()),
                    keep: |_, _| true,
                    z_m_per_unit: 1.0,
                    drop_overlap: false,
                },
                |b| b == square,
            )
            .unwrap();
        // Nodes stacked in z share the square: all of them are read.
        let want: u64 = index
            .nodes
            .iter()
            .filter(|n| index.info.node_square(n.key) == square)
            .map(|n| n.points)
            .sum();
        assert_eq!(part.read, want, "square of node {key:?}");
        for p in &part.points {
            assert!(
                p.x >= square[0] && p.x <= square[2] && p.y >= square[1] && p.y <= square[3],
                "({}, {}) outside the square of node {key:?}, {square:?}",
                p.x,
                p.y,
            );
        }
        seen += part.read;
    }
    assert_eq!(seen, 50_000);
    // The same file from one thread and from three.
    let mut records = Vec::new();
    for p in &pts {
        raw_record(p, 6, &transforms(), &mut records).unwrap();
    }
    let header = CopcHeader {
        format: 6,
        transforms: transforms(),
        wkt: None,
    };
    let mut files = Vec::new();
    for threads in [1, 3] {
        let path = dir.join(format!("t{threads}.copc.laz"));
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| write_copc(&path, &header, &records, layout))
            .unwrap();
        files.push(std::fs::read(&path).unwrap());
    }
    assert!(files[0] == files[1], "bytes differ between 1 and 3 threads");
    assert!(files[0] == std::fs::read(&copc_path).unwrap());
}

#[test]
fn the_las_crate_reads_the_writers_file_as_the_points_written() {
    let dir = scratch("las-crate");
    let pts = points(30_000, 8);
    let (las_path, copc_path) = write_both(&dir, &pts, CopcLayout::default());
    let key = |p: &Point| {
        (
            p.x.to_bits(),
            p.y.to_bits(),
            p.z.to_bits(),
            p.intensity,
            u8::from(p.classification),
            p.point_source_id,
            p.return_number,
            p.number_of_returns,
            p.is_withheld,
            p.is_overlap,
            p.gps_time.map(f64::to_bits),
        )
    };
    let all = |path: &Path| {
        let mut v: Vec<_> = las::Reader::from_path(path)
            .unwrap()
            .read_all()
            .unwrap()
            .points()
            .map(|p| key(&p.unwrap()))
            .collect();
        v.sort_unstable();
        v
    };
    assert_eq!(all(&copc_path), all(&las_path));
}

/// The byte offset of the hierarchy's first entry (the info VLR's root page).
fn root_page(bytes: &[u8]) -> (usize, usize) {
    // The info VLR is the first VLR: its data starts at 375 + 54.
    let info = 375 + 54;
    let at = u64::from_le_bytes(bytes[info + 40..info + 48].try_into().unwrap()) as usize;
    let len = u64::from_le_bytes(bytes[info + 48..info + 56].try_into().unwrap()) as usize;
    (at, len)
}

#[test]
fn a_broken_hierarchy_is_an_error_that_names_the_file_and_the_byte() {
    let dir = scratch("broken");
    let (_, copc_path) = write_both(&dir, &points(20_000, 4), CopcLayout::default());
    let good = std::fs::read(&copc_path).unwrap();
    let (root, root_len) = root_page(&good);
    let entry = root + 32; // the second entry
    let put = |b: &mut Vec<u8>, at: usize, v: &[u8]| b[at..at + v.len()].copy_from_slice(v);
    type Damage = Box<dyn Fn(&mut Vec<u8>)>;
    let cases: Vec<(&str, Damage, String)> = vec![
        (
            "offset past the end",
            Box::new(move |b| put(b, entry + 16, &(1u64 << 40).to_le_bytes())),
            format!("byte {entry}"),
        ),
        (
            "count mismatch",
            Box::new(move |b| {
                let n = i32::from_le_bytes(b[entry + 28..entry + 32].try_into().unwrap());
                put(b, entry + 28, &(n + 1).to_le_bytes())
            }),
            "the header (byte 247)".into(),
        ),
        (
            "a cycle",
            Box::new(move |b| {
                put(b, entry + 16, &(root as u64).to_le_bytes());
                put(b, entry + 24, &(root_len as i32).to_le_bytes());
                put(b, entry + 28, &(-1i32).to_le_bytes());
            }),
            "cycle".into(),
        ),
        (
            "root page outside the file",
            Box::new(move |b| put(b, 375 + 54 + 40, &(u64::MAX - 8).to_le_bytes())),
            "root hierarchy page".into(),
        ),
        (
            "key outside its level",
            Box::new(move |b| put(b, entry + 4, &(1i32 << 20).to_le_bytes())),
            "outside the octree".into(),
        ),
    ];
    for (label, damage, expect) in cases {
        let mut b = good.clone();
        damage(&mut b);
        let path = dir.join(format!("{}.copc.laz", label.replace(' ', "-")));
        std::fs::write(&path, &b).unwrap();
        let e = Tile::open(&path)
            .err()
            .unwrap_or_else(|| panic!("{label}: opened"))
            .to_string();
        assert!(e.contains(&*path.to_string_lossy()), "{label}: {e}");
        assert!(e.contains("byte"), "{label}: {e}");
        assert!(e.contains(&expect), "{label}: {e}");
    }
}

#[test]
fn random_damage_to_the_hierarchy_and_the_nodes_never_panics() {
    let dir = scratch("fuzz");
    let (_, copc_path) = write_both(&dir, &points(5_000, 9), CopcLayout::default());
    let good = std::fs::read(&copc_path).unwrap();
    let (root, root_len) = root_page(&good);
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let c = corridor(&road(), 15.0);
    let path = dir.join("damaged.copc.laz");
    let (mut refused, mut read) = (0, 0);
    for round in 0..300 {
        let mut b = good.clone();
        for _ in 0..rng.random_range(1..4) {
            // Half the damage in the hierarchy, half anywhere after the header.
            let at = if round % 2 == 0 {
                root + rng.random_range(0..root_len)
            } else {
                rng.random_range(375..b.len())
            };
            b[at] = rng.random();
        }
        std::fs::write(&path, &b).unwrap();
        match Tile::open(&path) {
            Err(_) => refused += 1,
            Ok(mut tile) => {
                let (corridor, near) = &c;
                let _ = tile.select_within(
                    &Select {
                        to_work: |_: &mut [(f64, f64)]| Ok(()),
                        keep: |x: f64, y: f64| near.may_contain(x, y) && corridor.contains(x, y),
                        z_m_per_unit: 1.0,
                        drop_overlap: false,
                    },
                    |bx| corridor.meets_box(bx) && near.meets_box(bx),
                );
                read += 1;
            }
        }
    }
    assert!(refused > 0 && read > 0, "{refused} refused, {read} read");
}
