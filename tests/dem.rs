//! GeoTIFF DTMs (issue 17 items 5 and 7): the drape on analytic surfaces —
//! a plane exactly, in every layout and sample type; a quadratic within the
//! interpolation bound, which is exact for it — and nodata, tile seams and
//! the two raster types. Every file is written at test time.

use std::path::{Path, PathBuf};

use evroute::config::SurveyConfig;
use evroute::survey::dem::Dem;
use evroute::survey::dem::geotiff::RasterType;
use evroute::survey::dem::write::{GeoTiffSpec, Layout, Samples, write};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("dem")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A north-up grid in EPSG:25830: first sample at (x0, y0), `cell` m.
fn spec(width: u32, height: u32, x0: f64, y0: f64, cell: f64) -> GeoTiffSpec {
    GeoTiffSpec {
        width,
        height,
        x0,
        y0,
        dx: cell,
        dy: -cell,
        raster_type: RasterType::PixelIsArea,
        epsg: Some(25830),
        geographic: false,
        xy_unit: None,
        z_unit: None,
        nodata: None,
        layout: Layout::Strips(1),
        transformation: false,
    }
}

/// The DTM of `paths` with no stated accuracy (z_std is then the bound and
/// the rounding of integer samples alone).
fn open(paths: &[PathBuf]) -> Dem {
    let sv = SurveyConfig {
        dem: paths.iter().map(|p| p.display().to_string()).collect(),
        dem_accuracy_m: 0.0,
        ..SurveyConfig::default()
    };
    Dem::open(&sv).unwrap().expect("a DTM")
}

/// Node values f(column, row) of a grid, as f64.
fn grid(width: u32, height: u32, f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
    (0..height)
        .flat_map(|r| (0..width).map(move |c| (c, r)))
        .map(|(c, r)| f(f64::from(c), f64::from(r)))
        .collect()
}

fn all_kinds(v: &[f64]) -> Vec<(&'static str, Samples)> {
    vec![
        ("f32", Samples::F32(v.iter().map(|&x| x as f32).collect())),
        ("f64", Samples::F64(v.to_vec())),
        ("i16", Samples::I16(v.iter().map(|&x| x as i16).collect())),
        ("i32", Samples::I32(v.iter().map(|&x| x as i32).collect())),
        ("u16", Samples::U16(v.iter().map(|&x| x as u16).collect())),
    ]
}

#[test]
fn a_plane_is_draped_exactly_in_every_layout_sample_type_and_georeference() {
    let dir = scratch("plane");
    let (w, h, cell) = (37u32, 23u32, 2.0);
    let (x0, y0) = (440_001.0, 4_474_999.0);
    // Integer node values, so that every sample type holds them exactly:
    // z = 100 + 2 c + 3 r, a plane of slopes 1 and −1.5 per metre.
    let nodes = grid(w, h, |c, r| 100.0 + 2.0 * c + 3.0 * r);
    let plane = |x: f64, y: f64| 100.0 + 2.0 * (x - x0) / cell + 3.0 * (y0 - y) / cell;
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let points: Vec<(f64, f64)> = (0..200)
        .map(|_| {
            (
                x0 + rng.random::<f64>() * cell * f64::from(w - 1),
                y0 - rng.random::<f64>() * cell * f64::from(h - 1),
            )
        })
        .collect();
    let mut files = 0;
    for layout in [Layout::Strips(1), Layout::Strips(7), Layout::Tiles(16, 16)] {
        for rt in [RasterType::PixelIsArea, RasterType::PixelIsPoint] {
            for transformation in [false, true] {
                for (name, samples) in all_kinds(&nodes) {
                    let s = GeoTiffSpec {
                        layout,
                        raster_type: rt,
                        transformation,
                        ..spec(w, h, x0, y0, cell)
                    };
                    let path = dir.join(format!("{name}-{layout:?}-{rt:?}-{transformation}.tif"));
                    write(&path, &s, &samples).unwrap();
                    let mut dem = open(std::slice::from_ref(&path));
                    let q = if name.starts_with('f') {
                        0.0
                    } else {
                        1.0 / 12f64.sqrt()
                    };
                    for &(x, y) in &points {
                        let (z, sd) = dem.at(x, y).unwrap().expect("inside the grid");
                        assert!(
                            (z - plane(x, y)).abs() < 1e-9,
                            "{path:?} at ({x}, {y}): {z}"
                        );
                        // A plane has no curvature: z_std is the rounding alone.
                        assert!((sd - q).abs() < 1e-12, "{path:?}: z_std {sd}");
                    }
                    files += 1;
                }
            }
        }
    }
    assert_eq!(files, 60);
}

#[test]
fn a_quadratic_stays_within_the_interpolation_bound_which_it_attains() {
    let dir = scratch("quadratic");
    let (w, h, cell) = (60u32, 50u32, 5.0);
    let (x0, y0) = (440_000.0, 4_475_000.0);
    let (xc, yc) = (x0 + 150.0, y0 - 120.0);
    for (k, (a, b, c)) in [(0.004, 0.0025, 0.003), (0.004, -0.002, -0.001)]
        .into_iter()
        .enumerate()
    {
        let f = |x: f64, y: f64| {
            let (u, v) = (x - xc, y - yc);
            300.0 + a * u * u + b * v * v + c * u * v + 0.05 * u
        };
        let nodes = grid(w, h, |cc, r| f(x0 + cc * cell, y0 - r * cell));
        let path = dir.join(format!("q{k}.tif"));
        write(&path, &spec(w, h, x0, y0, cell), &Samples::F64(nodes)).unwrap();
        let mut dem = open(std::slice::from_ref(&path));
        let mut rng = ChaCha8Rng::seed_from_u64(k as u64);
        let mut worst_ratio: f64 = 0.0;
        for _ in 0..500 {
            let x = x0 + cell + rng.random::<f64>() * cell * f64::from(w - 3);
            let y = y0 - cell - rng.random::<f64>() * cell * f64::from(h - 3);
            let (z, bound) = dem.at(x, y).unwrap().unwrap();
            let err = (z - f(x, y)).abs();
            assert!(
                err <= bound + 1e-9,
                "({x}, {y}): error {err} above the bound {bound}"
            );
            // The exact error of bilinear interpolation on this quadratic:
            // a·x(h−x) + b·y(h−y) over the point's cell.
            let (du, dv) = ((x - x0) % cell, (y0 - y) % cell);
            let exact = a * du * (cell - du) + b * dv * (cell - dv);
            assert!((z - f(x, y) - exact).abs() < 1e-9, "{z} {exact}");
            if err > 1e-3 {
                worst_ratio = worst_ratio.max(err / bound);
            }
        }
        // Same-sign curvatures: the bound is the error itself.
        if b > 0.0 {
            assert!(worst_ratio > 1.0 - 1e-9, "{worst_ratio}");
        }
        // At a cell centre the bound is (|a| hx² + |b| hy²) / 4.
        let (_, centre) = dem.at(x0 + 10.5 * cell, y0 - 20.5 * cell).unwrap().unwrap();
        let expect = (a.abs() + b.abs()) * cell * cell / 4.0;
        assert!((centre - expect).abs() < 1e-9, "{centre} {expect}");
    }
}

#[test]
fn nodata_and_nan_leave_the_four_cells_around_them_uncovered() {
    let dir = scratch("nodata");
    let (w, h, cell) = (20u32, 20u32, 1.0);
    let (x0, y0) = (440_000.5, 4_474_999.5);
    let mut nodes: Vec<f32> = grid(w, h, |c, r| 50.0 + 0.1 * c - 0.2 * r)
        .into_iter()
        .map(|v| v as f32)
        .collect();
    nodes[(5 * w + 5) as usize] = -9999.0;
    nodes[(12 * w + 14) as usize] = f32::NAN;
    for (k, layout) in [Layout::Strips(3), Layout::Tiles(16, 16)]
        .into_iter()
        .enumerate()
    {
        let path = dir.join(format!("nd{k}.tif"));
        let s = GeoTiffSpec {
            nodata: Some("-9999".into()),
            layout,
            ..spec(w, h, x0, y0, cell)
        };
        write(&path, &s, &Samples::F32(nodes.clone())).unwrap();
        let mut dem = open(std::slice::from_ref(&path));
        for (nc, nr) in [(5.0, 5.0), (14.0, 12.0)] {
            for (dc, dr) in [
                (-0.5, -0.5),
                (0.5, -0.5),
                (-0.5, 0.5),
                (0.5, 0.5),
                (0.0, 0.0),
            ] {
                let (x, y) = (x0 + (nc + dc) * cell, y0 - (nr + dr) * cell);
                assert_eq!(
                    dem.at(x, y).unwrap(),
                    None,
                    "({x}, {y}) next to a nodata node"
                );
            }
            // One cell farther the nodes are all valid.
            let (x, y) = (x0 + (nc + 1.5) * cell, y0 - (nr + 1.5) * cell);
            assert!(dem.at(x, y).unwrap().is_some());
        }
        // Outside the footprint, and in the outer half cell (no node beyond).
        assert_eq!(dem.at(x0 - 3.0, y0).unwrap(), None);
        assert_eq!(dem.at(x0 - 0.25 * cell, y0 - 3.0).unwrap(), None);
        assert!(dem.at(x0, y0 - 3.0).unwrap().is_some(), "on the first node");
        let last = (x0 + f64::from(w - 1) * cell, y0 - f64::from(h - 1) * cell);
        assert!(
            dem.at(last.0, last.1).unwrap().is_some(),
            "on the last node"
        );
    }
}

#[test]
fn tiles_of_one_grid_meet_without_a_seam_and_a_missing_tile_is_uncovered() {
    let dir = scratch("mosaic");
    let (w, h, cell) = (40u32, 30u32, 2.0);
    let (x0, y0) = (440_001.0, 4_474_999.0);
    let f = |c: f64, r: f64| 200.0 + 0.3 * c - 0.1 * r + 0.02 * c * c + 0.05 * (c * r).sin();
    let nodes = grid(w, h, f);
    let whole = dir.join("whole.tif");
    write(
        &whole,
        &spec(w, h, x0, y0, cell),
        &Samples::F64(nodes.clone()),
    )
    .unwrap();
    // Four files split at column 17 and row 11.
    let mut parts = Vec::new();
    for (c0, c1) in [(0u32, 17u32), (17, w)] {
        for (r0, r1) in [(0u32, 11u32), (11, h)] {
            let sub: Vec<f64> = (r0..r1)
                .flat_map(|r| (c0..c1).map(move |c| (c, r)))
                .map(|(c, r)| nodes[(r * w + c) as usize])
                .collect();
            let p = dir.join(format!("part_{c0}_{r0}.tif"));
            let s = spec(
                c1 - c0,
                r1 - r0,
                x0 + f64::from(c0) * cell,
                y0 - f64::from(r0) * cell,
                cell,
            );
            write(&p, &s, &Samples::F64(sub)).unwrap();
            parts.push(p);
        }
    }
    let mut one = open(&[whole]);
    let mut four = open(&parts);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut seam_points = 0;
    for _ in 0..2000 {
        let (x, y) = (
            x0 + rng.random::<f64>() * cell * f64::from(w - 1),
            y0 - rng.random::<f64>() * cell * f64::from(h - 1),
        );
        let a = one.at(x, y).unwrap().unwrap();
        let b = four.at(x, y).unwrap().expect("the mosaic covers it");
        assert!(
            (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12,
            "({x}, {y}): {a:?} {b:?}"
        );
        let c = (x - x0) / cell;
        if (16.0..17.0).contains(&c) {
            seam_points += 1;
        }
    }
    assert!(
        seam_points > 20,
        "the seam cells were sampled ({seam_points})"
    );
    // Without the north-east part, its cells and the seam cells touching
    // it are uncovered; the rest is unchanged.
    let ne = parts.remove(2);
    assert!(ne.ends_with("part_17_0.tif"));
    let mut three = open(&parts);
    for _ in 0..2000 {
        let (c, r) = (
            rng.random::<f64>() * f64::from(w - 1),
            rng.random::<f64>() * f64::from(h - 1),
        );
        let (x, y) = (x0 + c * cell, y0 - r * cell);
        let touches_ne = c.ceil() >= 17.0 && r.floor() < 11.0;
        match three.at(x, y).unwrap() {
            Some(v) => {
                assert!(!touches_ne, "({c}, {r}) draped without its nodes");
                assert!((v.0 - one.at(x, y).unwrap().unwrap().0).abs() < 1e-12);
            }
            None => assert!(touches_ne, "({c}, {r}) lost"),
        }
    }
}

/// The tiepoint the writer stored, read back with the tiff crate.
fn tiepoint(path: &Path) -> Vec<f64> {
    let mut d = tiff::decoder::Decoder::new(std::fs::File::open(path).unwrap()).unwrap();
    d.get_tag_f64_vec(tiff::tags::Tag::ModelTiepointTag)
        .unwrap()
}

#[test]
fn pixel_is_area_puts_a_sample_half_a_cell_inside_its_tiepoint_and_pixel_is_point_on_it() {
    // GeoTIFF 1.1 §2.5.2.2: both files have the tiepoint raster (0, 0) →
    // model (1000, 2000) and 10 m pixels; z = column index. As PixelIsArea,
    // the first sample lies at (1005, 1995), the centre of the first pixel;
    // as PixelIsPoint, at (1000, 2000) itself (GDAL reads them so).
    let dir = scratch("raster-type");
    let z = grid(4, 4, |c, _| c);
    let area = dir.join("area.tif");
    let point = dir.join("point.tif");
    let base = GeoTiffSpec {
        epsg: Some(25830),
        ..spec(4, 4, 1005.0, 1995.0, 10.0)
    };
    write(&area, &base, &Samples::F64(z.clone())).unwrap();
    let s = GeoTiffSpec {
        raster_type: RasterType::PixelIsPoint,
        x0: 1000.0,
        y0: 2000.0,
        ..base
    };
    write(&point, &s, &Samples::F64(z)).unwrap();
    assert_eq!(tiepoint(&area), vec![0.0, 0.0, 0.0, 1000.0, 2000.0, 0.0]);
    assert_eq!(tiepoint(&point), vec![0.0, 0.0, 0.0, 1000.0, 2000.0, 0.0]);
    let mut a = open(&[area]);
    let mut p = open(&[point]);
    assert_eq!(a.at(1005.0, 1985.0).unwrap().unwrap().0, 0.0);
    assert_eq!(a.at(1020.0, 1985.0).unwrap().unwrap().0, 1.5);
    assert_eq!(p.at(1000.0, 1985.0).unwrap().unwrap().0, 0.0);
    assert_eq!(p.at(1005.0, 1985.0).unwrap().unwrap().0, 0.5);
    assert_eq!(p.at(1030.0, 1970.0).unwrap().unwrap().0, 3.0);
    // Before the first sample: nothing to interpolate from.
    assert_eq!(a.at(1002.0, 1985.0).unwrap(), None);
    assert_eq!(p.at(998.0, 1985.0).unwrap(), None);
}

#[test]
fn compressed_dtms_read_as_the_uncompressed_one() {
    // LZW with the horizontal predictor (Int16), deflate and PackBits
    // (Float32), as GDAL commonly writes DTMs, through the tiff crate's own
    // image encoder with the GeoTIFF tags added by hand.
    use tiff::encoder::colortype::{Gray32Float, GrayI16};
    use tiff::encoder::{Compression, DeflateLevel, TiffEncoder};
    use tiff::tags::{Predictor, Tag};
    let dir = scratch("compressed");
    let (w, h, cell) = (50u32, 40u32, 2.0);
    let (x0, y0) = (440_001.0, 4_474_999.0);
    let nodes = grid(w, h, |c, r| 700.0 + 3.0 * c - 2.0 * r + ((c * r) % 7.0));
    let plain = dir.join("plain.tif");
    write(
        &plain,
        &spec(w, h, x0, y0, cell),
        &Samples::F64(nodes.clone()),
    )
    .unwrap();
    let geo_tags = |e: &mut tiff::encoder::DirectoryEncoder<'_, std::fs::File, _>| {
        e.write_tag(Tag::ModelPixelScaleTag, &[cell, cell, 0.0][..])
            .unwrap();
        e.write_tag(
            Tag::ModelTiepointTag,
            &[0.0, 0.0, 0.0, x0 - 1.0, y0 + 1.0, 0.0][..],
        )
        .unwrap();
        e.write_tag(
            Tag::GeoKeyDirectoryTag,
            &[1u16, 1, 0, 2, 1024, 0, 1, 1, 3072, 0, 1, 25830][..],
        )
        .unwrap();
    };
    let mut paths = Vec::new();
    for (k, comp) in [
        Compression::Lzw,
        Compression::Deflate(DeflateLevel::default()),
        Compression::Packbits,
    ]
    .into_iter()
    .enumerate()
    {
        let p = dir.join(format!("c{k}.tif"));
        let f = std::fs::File::create(&p).unwrap();
        let mut enc = TiffEncoder::new(f).unwrap().with_compression(comp);
        if k == 0 {
            enc = enc.with_predictor(Predictor::Horizontal);
            let data: Vec<i16> = nodes.iter().map(|&v| v as i16).collect();
            let mut img = enc.new_image::<GrayI16>(w, h).unwrap();
            img.rows_per_strip(7).unwrap();
            geo_tags(img.encoder());
            img.write_data(&data).unwrap();
        } else {
            let data: Vec<f32> = nodes.iter().map(|&v| v as f32).collect();
            let mut img = enc.new_image::<Gray32Float>(w, h).unwrap();
            img.rows_per_strip(5).unwrap();
            geo_tags(img.encoder());
            img.write_data(&data).unwrap();
        }
        paths.push(p);
    }
    let mut reference = open(&[plain]);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for p in &paths {
        let mut d = open(std::slice::from_ref(p));
        for _ in 0..300 {
            let (x, y) = (
                x0 + rng.random::<f64>() * cell * f64::from(w - 1),
                y0 - rng.random::<f64>() * cell * f64::from(h - 1),
            );
            let a = reference.at(x, y).unwrap().unwrap().0;
            let b = d.at(x, y).unwrap().expect("covered").0;
            assert!((a - b).abs() < 1e-9, "{p:?} at ({x}, {y}): {b} against {a}");
        }
    }
}

#[test]
fn the_dtm_keys_are_range_checked_by_name() {
    use evroute::config::Config;
    let mut c = Config::default();
    c.synth.dem_cell_m = 0.01;
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("synth.dem_cell_m"), "{e}");
    let mut c = Config::default();
    c.survey.dem_accuracy_m = -0.1;
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("survey.dem_accuracy_m"), "{e}");
    // A pattern that matches nothing names survey.dem.
    let sv = SurveyConfig {
        dem: vec!["/nonexistent/dtm/*.tif".into()],
        ..SurveyConfig::default()
    };
    let e = Dem::open(&sv).err().expect("no file").to_string();
    assert!(
        e.contains("survey.dem") && !e.contains("point_clouds"),
        "{e}"
    );
}

#[test]
fn a_dtm_without_crs_keys_needs_survey_crs() {
    let dir = scratch("no-crs");
    let p = dir.join("bare.tif");
    let s = GeoTiffSpec {
        epsg: None,
        ..spec(4, 4, 440_000.5, 4_474_999.5, 1.0)
    };
    write(&p, &s, &Samples::F32(vec![10.0; 16])).unwrap();
    let mut sv = SurveyConfig {
        dem: vec![p.display().to_string()],
        ..SurveyConfig::default()
    };
    let e = Dem::open(&sv).err().expect("no CRS").to_string();
    assert!(
        e.contains("survey.crs") && e.contains("bare.tif") && e.contains("declares no CRS"),
        "{e}"
    );
    sv.crs = "EPSG:25830".into();
    let mut dem = Dem::open(&sv).unwrap().unwrap();
    assert_eq!(dem.crs.epsg, 25830);
    assert_eq!(
        dem.at(440_001.0, 4_474_998.0).unwrap().map(|v| v.0),
        Some(10.0)
    );
}
