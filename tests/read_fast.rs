//! The fast reader (`Tile::select`, src/survey/read/) against the `las`
//! crate's own reader: on every real file in tests/data/real-las and on a
//! generated file of every point format 0–10, as LAS and as LAZ, the same
//! points (x, y, z bit for bit after scaling, class, flags through the
//! counts and the withheld/overlap rules, intensity, point source id), in
//! the same order; and on broken bytes, errors or warnings, never a panic.

use std::path::{Path, PathBuf};

use evroute::road::RoadPoint;
use evroute::survey::las::{PointFlags, Tile};
use evroute::survey::read::{Part, Select};
use las::{Builder, Point, Transform, Vector, Version, Writer};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn real_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/real-las")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("evroute-read-fast-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The fast path with the identity frame and a corridor given by `keep`.
fn fast(
    tile: &mut Tile,
    drop_overlap: bool,
    keep: &(dyn Fn(f64, f64) -> bool + Sync),
) -> evroute::Result<Part> {
    tile.select(&Select {
        to_work: |_: &mut [(f64, f64)]| Ok(()),
        keep,
        z_m_per_unit: 1.0,
        drop_overlap,
    })
}

/// The same selection from the `las` crate's reader: its columns (x, y, z,
/// class, intensity, point source) and its points' withheld and overlap
/// flags (formats 6–10; 0–5 mark overlap by class 12, as the rules do).
fn reference(path: &Path, drop_overlap: bool, keep: &dyn Fn(f64, f64) -> bool) -> Part {
    let mut reader = las::Reader::from_path(path).unwrap();
    let header = reader.header().clone();
    let extended = header.point_format().is_extended;
    let mut data = las::PointDataBuilder::new().for_header(&header).build();
    // Whole records only, as a truncated file holds (the las crate would
    // fail the whole request that reaches past the end).
    let mut limit = header.number_of_points();
    if !header.point_format().is_compressed {
        let bytes = std::fs::read(path).unwrap();
        let offset = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as u64;
        let len = u64::from(u16::from_le_bytes([bytes[105], bytes[106]]));
        limit = limit.min((bytes.len() as u64 - offset) / len);
    }
    let mut part = Part::default();
    while part.read < limit {
        let n = match reader.fill_points(4096.min(limit - part.read), &mut data) {
            Ok(0) | Err(_) => break,
            Ok(n) => n,
        };
        let cols: Vec<(f64, f64, f64, u8, u16, u16)> = data
            .x()
            .zip(data.y())
            .zip(data.z())
            .zip(data.classification())
            .zip(data.intensity())
            .zip(data.point_source_id())
            .map(|(((((x, y), z), c), i), s)| (x, y, z, c, i, s))
            .collect();
        let decoded: Vec<Point> = data.points().map(|p| p.unwrap()).collect();
        for (&(x, y, z, class, intensity, source_id), p) in cols.iter().zip(&decoded) {
            assert_eq!(
                (p.x.to_bits(), p.y.to_bits(), p.z.to_bits()),
                (x.to_bits(), y.to_bits(), z.to_bits())
            );
            let mut flags = 0;
            if p.is_withheld {
                flags |= PointFlags::WITHHELD;
            }
            if extended && p.is_overlap {
                flags |= PointFlags::OVERLAP;
            }
            if part.counts.admit(class, flags, extended, drop_overlap) && keep(x, y) {
                part.points.push(RoadPoint {
                    x,
                    y,
                    z,
                    intensity,
                    source_id,
                    class,
                });
            }
        }
        part.read += n;
    }
    part
}

fn same(label: &str, got: &Part, want: &Part) {
    assert_eq!(got.read, want.read, "{label}: points read");
    assert_eq!(got.counts, want.counts, "{label}: flag and class counts");
    assert_eq!(got.points.len(), want.points.len(), "{label}: points kept");
    for (k, (g, w)) in got.points.iter().zip(&want.points).enumerate() {
        let bits = |p: &RoadPoint| {
            (
                p.x.to_bits(),
                p.y.to_bits(),
                p.z.to_bits(),
                p.class,
                p.intensity,
                p.source_id,
            )
        };
        assert_eq!(bits(g), bits(w), "{label}: point {k}");
    }
}

/// Both readers, all points and a corridor-like half of them, with and
/// without `drop_overlap`; returns the points read.
fn compare(path: &Path) -> u64 {
    let label = path.file_name().unwrap().to_string_lossy().into_owned();
    let all = |_: f64, _: f64| true;
    let mut tile = Tile::open(path).unwrap();
    let got = fast(&mut tile, false, &all).unwrap();
    same(&label, &got, &reference(path, false, &all));
    // A cut through the middle of the cloud, as a corridor would.
    let b = tile.bounds;
    let mid = 0.5 * (b[0] + b[2]);
    let west = move |x: f64, _: f64| x < mid;
    for drop in [false, true] {
        let mut tile = Tile::open(path).unwrap();
        let got = fast(&mut tile, drop, &west).unwrap();
        same(
            &format!("{label} (west, drop {drop})"),
            &got,
            &reference(path, drop, &west),
        );
    }
    got.read
}

#[test]
fn every_real_file_reads_as_the_las_crate_reads_it() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(real_dir())
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "las" || x == "laz"))
        .collect();
    files.sort();
    assert!(files.len() >= 25, "the real-las files are missing");
    let (mut compared, mut parallel) = (0, 0);
    for file in &files {
        // Files the raw checks or the las crate refuse have no points to compare.
        let Ok(mut tile) = Tile::open(file) else {
            continue;
        };
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        match tile.stream(|_, _, _, _| {}) {
            Ok(_) => {
                compare(file);
                compared += 1;
                parallel += usize::from(tile.reads_in_parallel());
            }
            // Unreadable points: the fast path must fail too, with the file's name.
            Err(_) => {
                let mut tile = Tile::open(file).unwrap();
                let e = fast(&mut tile, false, &|_, _| true)
                    .unwrap_err()
                    .to_string();
                assert!(e.contains(&name), "{e}");
            }
        }
    }
    // 25 of the 28 open (three are refused by the raw checks or the decoder).
    assert!(compared >= 20, "only {compared} files compared");
    assert_eq!(
        parallel, compared,
        "every readable real file takes the parallel path"
    );
}

/// Writes `n` points of `format` with random fields (withheld, overlap,
/// class 12 and noise among them) and `extra` bytes a record.
fn synthetic(dir: &Path, format: u8, compressed: bool, n: usize, extra: u16, seed: u64) -> PathBuf {
    let mut b = Builder::from(Version::new(1, 4));
    b.point_format = las::point::Format::new(format).unwrap();
    b.point_format.extra_bytes = extra;
    b.point_format.is_compressed = compressed;
    b.transforms = Vector {
        x: Transform {
            scale: 0.01,
            offset: 440_000.0,
        },
        y: Transform {
            scale: 0.001,
            offset: 4_474_000.0,
        },
        z: Transform {
            scale: 0.0025,
            offset: -12.5,
        },
    };
    let header = b.into_header().unwrap();
    let path = dir.join(format!(
        "pf{format}-{extra}.{}",
        if compressed { "laz" } else { "las" }
    ));
    let mut w = Writer::from_path(&path, header).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let extended = format >= 6;
    for _ in 0..n {
        let class = [1u8, 2, 2, 2, 3, 7, 9, 17, 18][rng.random_range(0..9)];
        // Formats 0–5 hold classes 0–31 only; 18 stays a 1.4 class.
        let class = if !extended && class > 17 { 7 } else { class };
        // Formats 0–5 write an overlap point as class 12.
        let overlap = rng.random::<f64>() < 0.1;
        let p = Point {
            x: 440_000.0 + rng.random_range(0.0..1000.0),
            y: 4_474_000.0 + rng.random_range(0.0..1000.0),
            z: rng.random_range(-10.0..900.0),
            intensity: rng.random(),
            return_number: 1,
            number_of_returns: 1,
            classification: las::point::Classification::new(class).unwrap(),
            is_withheld: rng.random::<f64>() < 0.05,
            is_overlap: overlap,
            point_source_id: rng.random(),
            user_data: rng.random(),
            gps_time: w
                .header()
                .point_format()
                .has_gps_time
                .then(|| rng.random_range(0.0..1e6)),
            color: w
                .header()
                .point_format()
                .has_color
                .then(|| las::Color::new(rng.random(), rng.random(), rng.random())),
            nir: w.header().point_format().has_nir.then(|| rng.random()),
            waveform: w
                .header()
                .point_format()
                .has_waveform
                .then(Default::default),
            extra_bytes: (0..extra).map(|_| rng.random()).collect(),
            ..Default::default()
        };
        w.write_point(p).unwrap();
    }
    w.close().unwrap();
    path
}

#[test]
fn every_point_format_as_las_and_laz_reads_as_the_las_crate_reads_it() {
    let dir = scratch("formats");
    for format in 0..=10u8 {
        for compressed in [false, true] {
            // Several LAZ chunks (50,000 points each) and a short last one
            // for some formats; extra bytes after the record for others.
            let (n, extra) = if format % 3 == 0 {
                (120_000, 0)
            } else {
                (3_001, 3 * u16::from(format % 2))
            };
            let path = synthetic(&dir, format, compressed, n, extra, 40 + u64::from(format));
            assert!(Tile::open(&path).unwrap().reads_in_parallel());
            assert_eq!(compare(&path), n as u64, "{}", path.display());
        }
    }
}

#[test]
fn a_truncated_las_keeps_its_whole_records_and_says_so() {
    let dir = scratch("truncated");
    let path = synthetic(&dir, 1, false, 10_000, 0, 5);
    let bytes = std::fs::read(&path).unwrap();
    // Cut in the middle of record 7,000 (records of 28 bytes).
    let offset = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
    let cut = dir.join("cut.las");
    std::fs::write(&cut, &bytes[..offset + 7_000 * 28 + 11]).unwrap();
    let mut tile = Tile::open(&cut).unwrap();
    assert!(
        tile.warnings.iter().any(|w| w.contains("truncated")),
        "{:?}",
        tile.warnings
    );
    let got = fast(&mut tile, false, &|_, _| true).unwrap();
    assert_eq!(got.read, 7_000);
    same("cut.las", &got, &reference(&cut, false, &|_, _| true));
}

#[test]
fn a_corrupt_laz_chunk_keeps_the_chunks_before_it_and_warns() {
    let dir = scratch("chunk");
    let path = synthetic(&dir, 6, true, 120_000, 0, 9);
    let mut bytes = std::fs::read(&path).unwrap();
    // Chunks of 50,000 points: the third and last holds 20,000.
    let offset = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
    let table_at = u64::from_le_bytes(bytes[offset..offset + 8].try_into().unwrap()) as usize;
    // Scramble the bytes just before the chunk table: inside the last chunk.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for b in &mut bytes[table_at - 4000..table_at - 100] {
        *b = rng.random();
    }
    let bad = dir.join("bad-chunk.laz");
    std::fs::write(&bad, &bytes).unwrap();
    let mut tile = Tile::open(&bad).unwrap();
    match fast(&mut tile, false, &|_, _| true) {
        Ok(part) => {
            // Either the decoder noticed (a warning; the first two chunks kept)
            // or it decoded garbage coordinates for the scrambled points.
            assert!(part.read >= 100_000, "{}", part.read);
            if part.read < 120_000 {
                assert!(
                    tile.warnings
                        .iter()
                        .any(|w| w.contains("reading stopped after 100000")),
                    "{:?}",
                    tile.warnings
                );
            }
        }
        Err(e) => panic!("the first chunks are readable: {e}"),
    }
}

#[test]
fn corrupt_bytes_anywhere_give_errors_naming_the_file_never_panics() {
    let dir = scratch("fuzz");
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let sources = [
        synthetic(&dir, 3, true, 60_000, 0, 1),
        synthetic(&dir, 7, true, 60_000, 2, 2),
        real_dir().join("las-rs__32-1-472-150-76.laz"),
        real_dir().join("laspy__simple1_4.las"),
    ];
    for src in &sources {
        let orig = std::fs::read(src).unwrap();
        for case in 0..40 {
            let mut b = orig.clone();
            for _ in 0..rng.random_range(1..20) {
                let at = rng.random_range(0..b.len());
                b[at] = rng.random();
            }
            if case % 4 == 0 {
                b.truncate(rng.random_range(b.len() / 2..b.len()));
            }
            let path = dir.join(format!(
                "case{case}.{}",
                src.extension().unwrap().to_string_lossy()
            ));
            std::fs::write(&path, &b).unwrap();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let outcome = std::panic::catch_unwind(|| match Tile::open(&path) {
                Ok(mut t) => fast(&mut t, false, &|_, _| true).map(|_| ()),
                Err(e) => Err(e),
            });
            match outcome {
                Ok(Err(e)) => assert!(e.to_string().contains(&name), "{e}"),
                Ok(Ok(())) => {}
                Err(_) => panic!("{} case {case} panicked", src.display()),
            }
        }
    }
}

#[test]
fn a_failing_frame_transform_is_an_error_of_the_read() {
    let path = real_dir().join("PDAL__simple.laz");
    let mut tile = Tile::open(&path).unwrap();
    let e = tile
        .select(&Select {
            to_work: |_: &mut [(f64, f64)]| {
                Err(evroute::Error::config("survey.crs", "no transform"))
            },
            keep: |_, _| true,
            z_m_per_unit: 1.0,
            drop_overlap: false,
        })
        .unwrap_err();
    assert!(e.to_string().contains("no transform"), "{e}");
}
