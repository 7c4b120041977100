//! Bad input never panics: every reader of a file a user brings (LAS/LAZ
//! tiles, GeoTIFF DTMs, centerlines, section tables, profiles, pipeline.toml) is fed
//! seeded corruptions of real files — bytes overwritten, runs garbled, cuts,
//! inserted tokens — and must end in `Ok` or a clear `Err`, never a panic or
//! an abort. A failing case is written to target/fuzz-failures/ to replay.
//!
//! Plus one targeted case per raw-layer check (src/survey/las_raw.rs): each
//! corruption there made the `las`/`laz` crates assert or ask for gigabytes;
//! and one per DTM check (src/survey/dem/geotiff.rs), each message saying
//! what is wrong.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use evroute::survey::las::Tile;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn real_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/real-las")
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Tokens that make parsers take unusual paths.
const TOKENS: &[&[u8]] = &[
    b",",
    b"\n",
    b"\r\n",
    b"-",
    b"\"",
    b"{",
    b"}",
    b"[",
    b"]",
    b"<",
    b">",
    b"=",
    b" ",
    b"0",
    b"-0",
    b"1e309",
    b"1e-320",
    b"nan",
    b"inf",
    b"\xff\xfe",
    b"\xe2\x82",
];

/// One to three random edits of `bytes`. `header` > 0 aims half of the
/// overwrites at the first `header` bytes, where the counts and offsets are.
fn mutate(bytes: &[u8], rng: &mut ChaCha8Rng, header: usize) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for _ in 0..rng.random_range(1..=3) {
        if b.is_empty() {
            b.extend_from_slice(TOKENS[rng.random_range(0..TOKENS.len())]);
            continue;
        }
        match rng.random_range(0..5) {
            0 => {
                let at = rng.random_range(0..b.len());
                b.truncate(at);
            }
            1 => {
                let span = if header > 0 {
                    header.min(b.len())
                } else {
                    b.len()
                };
                for _ in 0..rng.random_range(1..=8) {
                    let at = rng.random_range(0..span);
                    b[at] = rng.random();
                }
            }
            2 => {
                let at = rng.random_range(0..b.len());
                b[at] = rng.random();
            }
            3 => {
                let at = rng.random_range(0..b.len());
                let end = (at + rng.random_range(1..64)).min(b.len());
                for x in &mut b[at..end] {
                    *x = rng.random();
                }
            }
            _ => {
                let at = rng.random_range(0..=b.len());
                let t = TOKENS[rng.random_range(0..TOKENS.len())];
                b.splice(at..at, t.iter().copied());
            }
        }
    }
    b
}

/// Runs `read` on `cases` corruptions of `original`; panics (after saving
/// the case) if any of them panics.
fn fuzz(
    label: &str,
    original: &[u8],
    ext: &str,
    cases: usize,
    seed: u64,
    header: usize,
    read: impl Fn(&Path),
) {
    let dir = scratch("fuzz");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for case in 0..cases {
        let bytes = mutate(original, &mut rng, header);
        let path = dir.join(format!("{label}.{ext}"));
        std::fs::write(&path, &bytes).unwrap();
        if catch_unwind(AssertUnwindSafe(|| read(&path))).is_err() {
            let keep = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("target/fuzz-failures")
                .join(format!("{label}-seed{seed}-case{case}.{ext}"));
            std::fs::create_dir_all(keep.parent().unwrap()).unwrap();
            std::fs::write(&keep, &bytes).unwrap();
            panic!(
                "{label}: case {case} (seed {seed}) panicked; input saved as {}",
                keep.display()
            );
        }
    }
}

/// Opens and streams a tile; an error must name the file.
fn read_tile(path: &Path) {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let named = |e: evroute::Error| {
        let m = e.to_string();
        assert!(m.contains(&name), "error without the file's name: {m}");
    };
    match Tile::open(path) {
        Ok(mut t) => {
            if let Err(e) = t.stream(|x, y, z, c| {
                assert!(x.len() == y.len() && y.len() == z.len() && z.len() == c.len());
            }) {
                named(e);
            }
        }
        Err(e) => named(e),
    }
}

#[test]
fn corrupt_las_and_laz_files_end_in_errors_not_panics() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(real_dir())
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "las" || x == "laz"))
        .collect();
    files.sort();
    assert!(files.len() >= 25, "the real-las files are missing");
    for (k, file) in files.iter().enumerate() {
        let bytes = std::fs::read(file).unwrap();
        let ext = file.extension().unwrap().to_string_lossy().into_owned();
        let label = file.file_stem().unwrap().to_string_lossy().into_owned();
        // Headers, VLRs and the chunk table offset sit in the first ~400 bytes.
        fuzz(&label, &bytes, &ext, 80, 1000 + k as u64, 400, read_tile);
    }
}

/// Byte offsets of a LAZ file's fields, from its own header.
struct Layout {
    bytes: Vec<u8>,
    /// Start of the laszip VLR's data.
    laszip_data: usize,
    /// Start of the chunk table.
    chunk_table: usize,
}

fn layout(name: &str) -> Layout {
    let bytes = std::fs::read(real_dir().join(name)).unwrap();
    let u16_at = |o: usize| u16::from_le_bytes([bytes[o], bytes[o + 1]]) as usize;
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as usize;
    let (mut at, mut laszip_data) = (u16_at(94), 0);
    for _ in 0..u32_at(100) {
        if bytes[at + 2..at + 16].starts_with(b"laszip encoded") {
            laszip_data = at + 54;
        }
        at += 54 + u16_at(at + 20);
    }
    assert!(laszip_data > 0, "{name} has no laszip VLR");
    let points = u32_at(96);
    let chunk_table = u64::from_le_bytes(bytes[points..points + 8].try_into().unwrap()) as usize;
    Layout {
        bytes,
        laszip_data,
        chunk_table,
    }
}

fn open_err(label: &str, bytes: &[u8]) -> String {
    let path = scratch("raw-checks").join(format!("{label}.laz"));
    std::fs::write(&path, bytes).unwrap();
    match Tile::open(&path) {
        Ok(mut t) => match t.stream(|_, _, _, _| {}) {
            Ok(n) => panic!("{label}: read {n} points from a corrupt file"),
            Err(e) => e.to_string(),
        },
        Err(e) => e.to_string(),
    }
}

#[test]
fn each_raw_laz_check_names_its_byte() {
    // The laszip VLR's items say 34 bytes a point; the header is made to say
    // 40 (30 is now caught earlier, as shorter than format 3 allows).
    let l = layout("PDAL__simple.laz");
    let mut b = l.bytes.clone();
    b[105..107].copy_from_slice(&40u16.to_le_bytes());
    let e = open_err("record-length", &b);
    assert!(
        e.contains("describes points of 34 bytes") && e.contains("byte 105"),
        "{e}"
    );

    // A chunk of 2³¹ points: 68 GiB to decompress.
    let mut b = l.bytes.clone();
    let at = l.laszip_data + 12;
    b[at..at + 4].copy_from_slice(&0x8000_0000u32.to_le_bytes());
    let e = open_err("chunk-size", &b);
    assert!(
        e.contains(&format!("byte {at}")) && e.contains("chunk size"),
        "{e}"
    );

    // 4 billion chunks in a file of 18 kB: a 64 GiB table.
    let mut b = l.bytes.clone();
    let at = l.chunk_table + 4;
    b[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    let e = open_err("chunk-count", &b);
    assert!(
        e.contains(&format!("byte {at}")) && e.contains("count is corrupt"),
        "{e}"
    );

    // The chunk table offset past the end.
    let mut b = l.bytes.clone();
    let points = u32::from_le_bytes(b[96..100].try_into().unwrap()) as usize;
    b[points..points + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
    let e = open_err("chunk-offset", &b);
    assert!(
        e.contains(&format!("byte {points}")) && e.contains("beyond the end"),
        "{e}"
    );

    // LAS 1.4: the first EVLR's u64 length made 2⁶⁰.
    let l = layout("laspy__1_4_w_evlr.laz");
    let mut b = l.bytes.clone();
    let start = u64::from_le_bytes(b[235..243].try_into().unwrap()) as usize;
    b[start + 20..start + 28].copy_from_slice(&(1u64 << 60).to_le_bytes());
    let e = open_err("evlr-length", &b);
    assert!(
        e.contains(&format!("byte {}", start + 20)) && e.contains("EVLR claims"),
        "{e}"
    );

    // The same files unchanged still read.
    for name in ["PDAL__simple.laz", "laspy__1_4_w_evlr.laz"] {
        let mut t = Tile::open(&real_dir().join(name)).unwrap();
        assert!(t.stream(|_, _, _, _| {}).unwrap() > 0, "{name}");
    }
}

#[test]
fn each_header_field_check_names_its_byte() {
    // LAS 1.4 (laspy__simple1_4.las) and LAZ 1.4 (laspy__1_4_w_evlr.laz):
    // every header field the reader uses, made wrong in one way.
    let put_f64 =
        |b: &mut Vec<u8>, at: usize, v: f64| b[at..at + 8].copy_from_slice(&v.to_le_bytes());
    for name in ["laspy__simple1_4.las", "laspy__1_4_w_evlr.laz"] {
        let orig = std::fs::read(real_dir().join(name)).unwrap();
        let case = |label: &str, edit: &dyn Fn(&mut Vec<u8>), expect: &[&str]| {
            let mut b = orig.clone();
            edit(&mut b);
            let e = open_err(&format!("{name}-{label}"), &b);
            for want in expect {
                assert!(e.contains(want), "{name} {label}: {e}");
            }
        };
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            for (i, v) in [0.0, -0.01, f64::NAN, f64::INFINITY, 1e300, 1e-300]
                .into_iter()
                .enumerate()
            {
                case(
                    &format!("scale-{axis}-{i}"),
                    &|b| put_f64(b, 131 + 8 * k, v),
                    &[
                        &format!("byte {}", 131 + 8 * k),
                        &format!("{axis} scale factor"),
                    ],
                );
            }
            for (i, v) in [f64::NAN, 1e200].into_iter().enumerate() {
                case(
                    &format!("offset-{axis}-{i}"),
                    &|b| put_f64(b, 155 + 8 * k, v),
                    &[&format!("byte {}", 155 + 8 * k), &format!("{axis} offset")],
                );
            }
        }
        case(
            "bound",
            &|b| put_f64(b, 187, f64::NAN),
            &["byte 187", "min x bound"],
        );
        case(
            "header-size",
            &|b| b[94..96].copy_from_slice(&200u16.to_le_bytes()),
            &["byte 94"],
        );
        case(
            "format",
            &|b| b[104] = (b[104] & 0xc0) | 11,
            &["byte 104", "format 11"],
        );
        case(
            "record",
            &|b| b[105..107].copy_from_slice(&12u16.to_le_bytes()),
            &["byte 105"],
        );
        case("version", &|b| b[25] = 9, &["bytes 24-25"]);
        case(
            "evlr-count",
            &|b| b[243..247].copy_from_slice(&u32::MAX.to_le_bytes()),
            &["byte 243", "EVLR count"],
        );
        case(
            "evlr-start",
            &|b| b[235..243].copy_from_slice(&300u64.to_le_bytes()),
            &["byte 235"],
        );
        // A VLR whose length runs past the end of the file (a u16 reaches
        // it only in the small LAZ).
        let first_vlr = u16::from_le_bytes([orig[94], orig[95]]) as usize;
        if orig.len() > 60_000 {
            continue;
        }
        case(
            "vlr-length",
            &|b| {
                let nv = u32::from_le_bytes(b[100..104].try_into().unwrap()) as usize;
                let mut at = first_vlr;
                for _ in 1..nv {
                    at += 54 + u16::from_le_bytes([b[at + 20], b[at + 21]]) as usize;
                }
                let len = (b.len() - at) as u16;
                b[at + 20..at + 22].copy_from_slice(&len.to_le_bytes());
            },
            &["VLR", "past the end"],
        );
    }
    // A LAZ header claiming 2^62 points: named, not "Invalid argument".
    let orig = std::fs::read(real_dir().join("laspy__1_4_w_evlr.laz")).unwrap();
    let mut b = orig.clone();
    b[247..255].copy_from_slice(&(1u64 << 62).to_le_bytes());
    let e = open_err("laz-2e62", &b);
    assert!(
        e.contains("byte 247") && e.contains("point count is corrupt"),
        "{e}"
    );
    let l = layout("PDAL__simple.laz");
    let mut b = l.bytes.clone();
    b[107..111].copy_from_slice(&u32::MAX.to_le_bytes());
    let e = open_err("laz-legacy-count", &b);
    assert!(e.contains("byte 107") && e.contains("chunk table"), "{e}");
}

/// A small centerline near Madrid: (lon, lat) of a 300 m curve.
fn lon_lat() -> Vec<(f64, f64)> {
    (0..40)
        .map(|i| {
            let a = i as f64 * 0.02;
            (-3.7 + 0.003 * a.sin(), 40.4 + 0.003 * (1.0 - a.cos()))
        })
        .collect()
}

fn read_centerline(path: &Path) {
    use evroute::config::Interpolation;
    use evroute::survey::centerline::{self, Centerline};
    use evroute::survey::crs::Crs;
    let Ok(raw) = centerline::read(path) else {
        return;
    };
    let mut v = raw.vertices.clone();
    if raw.format_crs.is_some()
        && let Some(&(lon, lat)) = v.first()
        && let Ok(utm) = Crs::utm_for(lon, lat)
        && Crs::from_epsg(4326)
            .unwrap()
            .transform(&utm, &mut v)
            .is_err()
    {
        return;
    }
    if let Ok(c) = Centerline::new(v, path)
        && c.station_count(2.0) <= centerline::MAX_STATIONS as f64
    {
        for how in [Interpolation::Linear, Interpolation::Spline] {
            assert_eq!(c.stations(2.0, how).len(), c.chord_sag_m2(2.0, how).len());
        }
    }
}

#[test]
fn corrupt_centerlines_end_in_errors_not_panics() {
    let pts = lon_lat();
    let coords: Vec<String> = pts.iter().map(|(x, y)| format!("[{x},{y}]")).collect();
    let geojson = format!(
        r#"{{"type":"FeatureCollection","features":[{{"type":"Feature","properties":{{}},"geometry":{{"type":"LineString","coordinates":[{}]}}}}]}}"#,
        coords.join(",")
    );
    let gpx = format!(
        "<?xml version=\"1.0\"?>\n<gpx version=\"1.1\" creator=\"t\" xmlns=\"http://www.topografix.com/GPX/1/1\"><trk><trkseg>\n{}</trkseg></trk></gpx>\n",
        pts.iter()
            .map(|(x, y)| format!("<trkpt lat=\"{y}\" lon=\"{x}\"/>\n"))
            .collect::<String>()
    );
    let csv = format!(
        "x,y\n{}",
        (0..40)
            .map(|i| format!(
                "{:.3},{:.3}\n",
                440000.0 + 8.3 * i as f64,
                4474000.0 + 0.1 * (i * i) as f64
            ))
            .collect::<String>()
    );
    fuzz(
        "centerline",
        geojson.as_bytes(),
        "geojson",
        300,
        1,
        0,
        read_centerline,
    );
    fuzz(
        "centerline",
        gpx.as_bytes(),
        "gpx",
        300,
        2,
        0,
        read_centerline,
    );
    fuzz(
        "centerline",
        csv.as_bytes(),
        "csv",
        300,
        3,
        0,
        read_centerline,
    );
}

#[test]
fn corrupt_tables_profiles_and_configs_end_in_errors_not_panics() {
    use evroute::config::Config;
    use evroute::track::sections_stage::{read_profile, segment};
    use evroute::track::{Finish, SectionTable};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let appendix = std::fs::read_to_string(root.join("data/appendix_a.csv")).unwrap();
    let table: String = appendix
        .lines()
        .take(25)
        .map(|l| format!("{l}\n"))
        .collect();
    let finish = Finish {
        x_m: 5275.0,
        z_m: 359.0,
    };
    fuzz("table", table.as_bytes(), "csv", 300, 4, 0, |p| {
        let _ = SectionTable::read(p, finish);
    });
    // A 120 m straight into an R = 50 m arc, as ingest writes it.
    let mut profile = String::from("s_m,x,y,z_m,z_std_m,n_points,filled,chord_sag_m2\n");
    for k in 0..80 {
        let s = 2.0 * k as f64;
        let (x, y) = if s <= 120.0 {
            (s, 0.0)
        } else {
            let a = (s - 120.0) / 50.0;
            (120.0 + 50.0 * a.sin(), 50.0 * (1.0 - a.cos()))
        };
        profile.push_str(&format!(
            "{s:.3},{x:.3},{y:.3},{:.4},0.05,9,0,0.000\n",
            100.0 + 0.03 * s
        ));
    }
    let config = Config::default();
    fuzz("profile", profile.as_bytes(), "csv", 200, 5, 0, |p| {
        if let Ok(points) = read_profile(p) {
            let _ = segment(&points, &config);
        }
    });
    let toml = std::fs::read(root.join("pipeline.toml")).unwrap();
    fuzz("pipeline", &toml, "toml", 300, 6, 0, |p| {
        let text = String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
        let _ = Config::from_toml_str(&text, p, &[]);
    });
}

/// Opens a DTM and samples it on a grid over its footprint; an error must
/// name the file.
fn read_dem(path: &Path) {
    use evroute::config::SurveyConfig;
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let named = |e: evroute::Error| {
        let m = e.to_string();
        assert!(m.contains(&name), "error without the file's name: {m}");
    };
    let sv = SurveyConfig {
        dem: vec![path.display().to_string()],
        ..SurveyConfig::default()
    };
    let mut dem = match evroute::survey::dem::Dem::open(&sv) {
        Ok(d) => d.expect("survey.dem is set"),
        Err(e) => {
            // A CRS the corrupt keys name is refused by key, not file.
            if !e.to_string().contains("survey.crs") {
                named(e);
            }
            return;
        }
    };
    let f = &dem.files[0];
    let (g, w, h) = (f.georef, f64::from(f.width), f64::from(f.height));
    for i in 0..=12 {
        for j in 0..=12 {
            let (x, y) = g.at(w * f64::from(i) / 12.0 - 0.5, h * f64::from(j) / 12.0 - 0.5);
            match dem.at(x, y) {
                Ok(Some((z, sd))) => assert!(z.is_finite() && sd.is_finite() && sd >= 0.0),
                Ok(None) => {}
                Err(e) => {
                    named(e);
                    return;
                }
            }
        }
    }
}

/// Two small DTMs as synth and national programmes write them: Float32
/// strips with nodata, Int16 tiles as PixelIsPoint.
fn dem_originals() -> Vec<(&'static str, Vec<u8>)> {
    use evroute::survey::dem::geotiff::RasterType;
    use evroute::survey::dem::write::{GeoTiffSpec, Layout, Samples, encode};
    let (w, h) = (24u32, 20u32);
    let z: Vec<f64> = (0..w * h)
        .map(|k| 300.0 + 0.5 * f64::from(k % w) - 0.25 * f64::from(k / w))
        .collect();
    let spec = GeoTiffSpec {
        width: w,
        height: h,
        x0: 440_000.5,
        y0: 4_474_999.5,
        dx: 1.0,
        dy: -1.0,
        raster_type: RasterType::PixelIsArea,
        epsg: Some(25830),
        geographic: false,
        xy_unit: Some(9001),
        z_unit: Some(9001),
        nodata: Some("-9999".into()),
        layout: Layout::Strips(3),
        transformation: false,
    };
    let strips = encode(&spec, &Samples::F32(z.iter().map(|&v| v as f32).collect())).unwrap();
    let tiles = GeoTiffSpec {
        raster_type: RasterType::PixelIsPoint,
        layout: Layout::Tiles(16, 16),
        transformation: true,
        ..spec
    };
    let tiled = encode(&tiles, &Samples::I16(z.iter().map(|&v| v as i16).collect())).unwrap();
    vec![("dtm-f32-strips", strips), ("dtm-i16-tiles", tiled)]
}

#[test]
fn corrupt_dtms_end_in_errors_not_panics() {
    for (k, (label, bytes)) in dem_originals().into_iter().enumerate() {
        // The originals read.
        let ok = scratch("dem").join(format!("{label}.tif"));
        std::fs::write(&ok, &bytes).unwrap();
        read_dem(&ok);
        // The encoder writes the samples first and the directory last:
        // aim half of the overwrites at the directory and its values.
        fuzz(label, &bytes, "tif", 400, 2000 + k as u64, 0, read_dem);
        let mut rng = ChaCha8Rng::seed_from_u64(3000 + k as u64);
        let dir_at = u32::from_le_bytes(bytes[4..8].try_into().unwrap()) as usize;
        for case in 0..300 {
            let mut b = bytes.clone();
            for _ in 0..rng.random_range(1..=4) {
                let at = rng.random_range(dir_at.min(b.len() - 1)..b.len());
                b[at] ^= 1 << rng.random_range(0..8);
            }
            let p = scratch("dem").join(format!("{label}-flip.tif"));
            std::fs::write(&p, &b).unwrap();
            if catch_unwind(AssertUnwindSafe(|| read_dem(&p))).is_err() {
                panic!("{label}: bit-flip case {case} panicked");
            }
        }
    }
}

/// The entry (type, count, value-or-offset field position) of `tag` in the
/// first IFD of a little-endian TIFF.
fn ifd_entry(b: &[u8], tag: u16) -> (u16, u32, usize) {
    let ifd = u32::from_le_bytes(b[4..8].try_into().unwrap()) as usize;
    let n = u16::from_le_bytes([b[ifd], b[ifd + 1]]) as usize;
    for e in 0..n {
        let at = ifd + 2 + 12 * e;
        if u16::from_le_bytes([b[at], b[at + 1]]) == tag {
            let ty = u16::from_le_bytes([b[at + 2], b[at + 3]]);
            let count = u32::from_le_bytes(b[at + 4..at + 8].try_into().unwrap());
            return (ty, count, at + 8);
        }
    }
    panic!("no tag {tag}");
}

fn dem_err(label: &str, bytes: &[u8]) -> String {
    use evroute::config::SurveyConfig;
    let path = scratch("dem-checks").join(format!("{label}.tif"));
    std::fs::write(&path, bytes).unwrap();
    let sv = SurveyConfig {
        dem: vec![path.display().to_string()],
        ..SurveyConfig::default()
    };
    let e = match evroute::survey::dem::Dem::open(&sv) {
        Ok(_) => panic!("{label}: a corrupt DTM opened"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains(&format!("{label}.tif")), "{label}: {e}");
    e
}

#[test]
fn each_dtm_check_says_what_is_wrong() {
    let originals = dem_originals();
    let strips = &originals[0].1;
    let tiled = &originals[1].1;
    let u32_at =
        |b: &[u8], at: usize| u32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as usize;

    // A plain TIFF: no georeferencing at all.
    let mut plain = std::io::Cursor::new(Vec::new());
    tiff::encoder::TiffEncoder::new(&mut plain)
        .unwrap()
        .write_image::<tiff::encoder::colortype::Gray32Float>(4, 4, &[1.0; 16])
        .unwrap();
    let e = dem_err("plain", &plain.into_inner());
    assert!(e.contains("missing georeferencing"), "{e}");

    // A rotated ModelTransformation (m[1] ≠ 0).
    let mut b = tiled.clone();
    let (_, _, field) = ifd_entry(&b, 34264);
    let at = u32_at(&b, field) + 8;
    b[at..at + 8].copy_from_slice(&0.25f64.to_le_bytes());
    let e = dem_err("rotated", &b);
    assert!(e.contains("rotates") && e.contains("unsupported"), "{e}");

    // Complex floating point samples (SampleFormat 6).
    let mut b = strips.clone();
    let (_, _, field) = ifd_entry(&b, 339);
    b[field..field + 2].copy_from_slice(&6u16.to_le_bytes());
    let e = dem_err("complex", &b);
    assert!(e.to_lowercase().contains("sample"), "{e}");

    // A strip whose byte count runs past the end of the file.
    let mut b = strips.clone();
    let (_, count, field) = ifd_entry(&b, 279);
    assert!(count > 1);
    let at = u32_at(&b, field) + 4 * (count as usize - 1);
    b[at..at + 4].copy_from_slice(&1_000_000u32.to_le_bytes());
    let e = dem_err("truncated-strip", &b);
    assert!(
        e.contains("truncated") && e.contains(&format!("strip {}", count - 1)),
        "{e}"
    );

    // The file cut inside its samples: the directory is gone with it.
    let e = dem_err("cut", &strips[..strips.len() / 3]);
    assert!(e.contains("truncated") && e.contains("byte 4"), "{e}");

    // An absurd width.
    let mut b = strips.clone();
    let (_, _, field) = ifd_entry(&b, 256);
    b[field..field + 4].copy_from_slice(&(1u32 << 30).to_le_bytes());
    let e = dem_err("absurd", &b);
    assert!(e.contains("absurd"), "{e}");

    // Georeferencing with a zero pixel size.
    let mut b = strips.clone();
    let (_, _, field) = ifd_entry(&b, 33550);
    let at = u32_at(&b, field);
    b[at..at + 8].copy_from_slice(&0.0f64.to_le_bytes());
    let e = dem_err("zero-pixel", &b);
    assert!(e.contains("pixel size"), "{e}");

    // A GeoKeyDirectory announcing more keys than it holds.
    let mut b = strips.clone();
    let (_, _, field) = ifd_entry(&b, 34735);
    let at = u32_at(&b, field) + 6;
    b[at..at + 2].copy_from_slice(&40u16.to_le_bytes());
    let e = dem_err("geokeys", &b);
    assert!(
        e.contains("GeoKeyDirectory") && e.contains("40 keys"),
        "{e}"
    );

    // A nodata that is not a number.
    let mut b = strips.clone();
    let (_, count, field) = ifd_entry(&b, 42113);
    let at = if count > 4 { u32_at(&b, field) } else { field };
    b[at..at + 5].copy_from_slice(b"-99x9");
    let e = dem_err("nodata", &b);
    assert!(e.contains("GDAL_NODATA") && e.contains("-99x9"), "{e}");
}
