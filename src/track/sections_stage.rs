//! The `sections` stage: out/profile.csv → out/sections.csv (+ .geojson).

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::segment::{Piece, ProfilePoint, SegmentSettings, Segmentation, segment_profile};
use super::table::{Section, SectionTable};
use crate::config::{Config, SectionRange};
use crate::error::{Error, Result};
use crate::io::atomic_write;
use crate::survey::crs::{Crs, WGS84};

/// What `evroute sections --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionsSummary {
    /// Sections extracted.
    pub sections: usize,
    /// Of which straights.
    pub straights: usize,
    /// Length (m).
    pub length_m: f64,
    /// Robust standard deviation of the stations about the fitted axis (m):
    /// a reading of the centerline's digitizing noise (see
    /// [`crate::track::segment::Segmentation::station_scatter_m`]).
    pub station_scatter_m: f64,
    /// The digitized vertices' lateral noise about the fitted axis (m),
    /// from out/centerline_vertices.csv ([`crate::track::bound::vertex_noise_m`]);
    /// `None` without that file.
    pub vertex_noise_m: Option<f64>,
    /// Median over the curves of the radius standard deviation at the
    /// Cramér–Rao bound relative to the radius (σ_R / |R|): how precisely
    /// these vertices can fix a radius, whatever the method. `None` without
    /// the vertices file or curves.
    pub radius_rel_sd_median: Option<f64>,
    /// Median over the junctions of the fitted chain of their standard
    /// deviation along the road at the bound (m). `None` without the
    /// vertices file.
    pub boundary_sd_median_m: Option<f64>,
    /// The road as built (out/alignment.*) and how faithfully the table
    /// keeps its time and energy.
    pub alignment: super::alignment_stage::AlignmentSummary,
}

pub use super::road_inputs::read_vertex_sd;

/// Reads the vertices ingest wrote (out/centerline_vertices.csv, `x,y` in
/// the profile's frame); `None` when the file is absent.
pub fn read_vertices(path: &Path) -> Result<Option<Vec<(f64, f64)>>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::io(path, e)),
    };
    let mut out = Vec::new();
    // The relocated axis's file has a third column, its σ (read_vertex_sd).
    let with_sd = text.lines().next().map(str::trim) == Some("x,y,sd_m");
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<Option<f64>> = line
            .split(',')
            .map(|v| v.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        match f.as_slice() {
            [Some(x), Some(y)] if !with_sd => out.push((*x, *y)),
            [Some(x), Some(y), Some(_)] if with_sd => out.push((*x, *y)),
            _ => {
                return Err(Error::Table {
                    path: path.to_path_buf(),
                    location: format!("row {}: ", i + 1),
                    message:
                        "expected two numbers, x,y (three, x,y,sd_m, under that header): rerun `evroute ingest` to rewrite the file"
                            .into(),
                });
            }
        }
    }
    Ok(Some(out))
}

/// How precisely the digitized vertices fix one section, at the
/// Cramér–Rao bound of the chain it was cut from ([`crate::track::bound`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SectionUncertainty {
    /// Radius standard deviation (m); `None` for a straight.
    pub radius_sd_m: Option<f64>,
    /// Standard deviation of the section's start along the road (m), where
    /// it is a junction of the fitted chain; `None` for the first section
    /// and for a cut at a `[sections.ranges]` edge or a grade break.
    pub start_sd_m: Option<f64>,
}

/// Each section's [`SectionUncertainty`] (all `None` when the vertices
/// cannot be used), and the vertex noise it assumed.
pub fn uncertainty(
    table: &SectionTable,
    seg: &Segmentation,
    vertices: &[(f64, f64)],
) -> (Vec<SectionUncertainty>, f64) {
    uncertainty_at(table, seg, vertices, None)
}

/// [`uncertainty`] at a given noise σ (the relocated axis's own), or
/// estimated from the vertices' scatter when `None`.
pub fn uncertainty_at(
    table: &SectionTable,
    seg: &Segmentation,
    vertices: &[(f64, f64)],
    sigma_m: Option<f64>,
) -> (Vec<SectionUncertainty>, f64) {
    let unknown = vec![SectionUncertainty::default(); table.sections.len()];
    let sigma =
        sigma_m.unwrap_or_else(|| crate::track::bound::vertex_noise_m(&seg.chain, vertices));
    if !(sigma > 0.0) || seg.pieces.len() != table.sections.len() {
        return (unknown, sigma);
    }
    // The uncertainty is a by-product: vertices the bound cannot use (a
    // stale or hand-made file) leave it unknown rather than fail the stage.
    let Ok(bounds) = crate::track::bound::element_bounds(&seg.chain, vertices, sigma, 2) else {
        return (unknown, sigma);
    };
    let out = table
        .sections
        .iter()
        .zip(&seg.pieces)
        .enumerate()
        .map(|(i, (sec, piece))| {
            let b = bounds.get(piece.element).copied().unwrap_or_default();
            // A section starts on a junction when the one before lies on
            // another element.
            let junction = i > 0 && seg.pieces[i - 1].element != piece.element;
            SectionUncertainty {
                // dR = dκ / κ² for R = 1/κ.
                radius_sd_m: sec
                    .radius_m
                    .and_then(|r| b.curvature_sd_per_m.map(|s| s * r * r)),
                start_sd_m: if junction { b.start_sd_m } else { None },
            }
        })
        .collect();
    (out, sigma)
}

/// Reads out/profile.csv.
pub fn read_profile(path: &Path) -> Result<Vec<ProfilePoint>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    // The chord sag column is optional (profiles from before it, or from
    // elsewhere, have none: no correction).
    let sag_column = text
        .lines()
        .next()
        .and_then(|h| h.split(',').position(|c| c.trim() == "chord_sag_m2"));
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| -> Result<f64> {
            f.get(k)
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| Error::Table {
                    path: path.to_path_buf(),
                    location: format!("row {}: ", i + 1),
                    message: format!(
                        "expected a number in column {} ({})",
                        k + 1,
                        if Some(k) == sag_column {
                            "chord_sag_m2"
                        } else {
                            ["s_m", "x", "y", "z_m"].get(k).copied().unwrap_or("?")
                        }
                    ),
                })
        };
        out.push(ProfilePoint {
            s: num(0)?,
            x: num(1)?,
            y: num(2)?,
            z: num(3)?,
            chord_sag_m2: match sag_column {
                Some(k) => num(k)?.max(0.0),
                None => 0.0,
            },
        });
    }
    if out.len() < 2 {
        return Err(Error::Table {
            path: path.to_path_buf(),
            location: String::new(),
            message: "a profile needs at least two stations: run `evroute ingest` first".into(),
        });
    }
    Ok(out)
}

/// Segments a profile into a section table.
pub fn segment(profile: &[ProfilePoint], config: &Config) -> Result<SectionTable> {
    segment_with_stations(profile, config).map(|(table, _)| table)
}

/// [`segment`], also giving every station's chainage on the table's scale
/// and its foot on the fitted road, the fitted chain, and the pieces one per
/// section (see [`Segmentation`]).
pub fn segment_with_stations(
    profile: &[ProfilePoint],
    config: &Config,
) -> Result<(SectionTable, Segmentation)> {
    let se = &config.sections;
    let settings = SegmentSettings::from_config(se);
    let mut seg = segment_profile(profile, &settings);
    let pieces = cut_at_ranges(std::mem::take(&mut seg.pieces), &se.ranges);
    let mut sections: Vec<Section> = pieces
        .iter()
        .enumerate()
        .map(|(k, c)| Section {
            id: k as u32 + 1,
            x_ini_m: c.start_m,
            x_final_m: c.end_m,
            z_ini_m: c.z_start_m,
            z_final_m: c.z_end_m,
            radius_m: (c.curvature_per_m != 0.0).then(|| 1.0 / c.curvature_per_m),
            mu_x: None,
            mu_y: None,
            v_posted_kmh: None,
        })
        .collect();
    for sec in &mut sections {
        let mid = 0.5 * (sec.x_ini_m + sec.x_final_m);
        for r in se.ranges.iter().filter(|r| mid >= r.from_m && mid < r.to_m) {
            sec.mu_x = r.mu_x.or(sec.mu_x);
            sec.mu_y = r.mu_y.or(sec.mu_y);
            sec.v_posted_kmh = r.v_posted_kmh.or(sec.v_posted_kmh);
        }
    }
    // The pieces as cut, one per section (their chain elements).
    seg.pieces = pieces;
    Ok((SectionTable::new(sections, "sections".as_ref())?, seg))
}

/// Cuts pieces where a `[[sections.ranges]]` starts or ends inside them
/// (z interpolated along the piece), so that grip and posted speed are
/// constant per section.
fn cut_at_ranges(pieces: Vec<Piece>, ranges: &[SectionRange]) -> Vec<Piece> {
    let mut edges: Vec<f64> = ranges.iter().flat_map(|r| [r.from_m, r.to_m]).collect();
    edges.sort_by(f64::total_cmp);
    let mut out = Vec::with_capacity(pieces.len() + edges.len());
    for c in pieces {
        let mut rest = c;
        for &e in edges
            .iter()
            .filter(|&&e| e > c.start_m + 1e-3 && e < c.end_m - 1e-3)
        {
            let t = (e - rest.start_m) / (rest.end_m - rest.start_m);
            let z = rest.z_start_m + t * (rest.z_end_m - rest.z_start_m);
            out.push(Piece {
                end_m: e,
                z_end_m: z,
                ..rest
            });
            rest.start_m = e;
            rest.z_start_m = z;
        }
        out.push(rest);
    }
    out
}

/// Runs the stage: out/profile.csv → out/sections.csv, out/sections.geojson.
pub fn run(config: &Config) -> Result<(SectionsSummary, Vec<PathBuf>)> {
    let out_dir = &config.project.out_dir;
    let profile = read_profile(&out_dir.join("profile.csv"))?;
    let (mut table, seg) = segment_with_stations(&profile, config)?;
    let vertices_path = out_dir.join(crate::survey::stage::VERTICES_FILE);
    let vertices = read_vertices(&vertices_path)?;
    let axis_sd = read_vertex_sd(&vertices_path)?;
    let frame = working_crs(out_dir);
    let (alignment, mut written) = super::alignment_stage::run(
        config,
        &profile,
        &seg,
        vertices.as_deref(),
        frame.as_ref(),
        &mut table,
    )?;
    // The bound's uncertainties belong to the fitted pieces, one per section
    // of the constant table; a faithful table's pieces have none.
    let constant = alignment.table == crate::config::SectionTableKind::Constant;
    let (sd, sigma) = match vertices.as_ref().filter(|_| constant) {
        Some(v) => {
            let (sd, sigma) = uncertainty_at(&table, &seg, v, axis_sd);
            (sd, Some(sigma).filter(|s| s.is_finite()))
        }
        None => (
            vec![SectionUncertainty::default(); table.sections.len()],
            None,
        ),
    };
    let csv_path = out_dir.join("sections.csv");
    table.write_canonical(&csv_path)?;
    written.insert(0, csv_path);
    // GeoJSON in WGS 84 when the ingest CRS is known (out/ingest.json).
    let widths = super::road_inputs::road_widths(&out_dir.join("road.csv"))?;
    if let Some(crs) = frame {
        let wgs = Crs::from_epsg(WGS84).map_err(|e| Error::config("survey.crs", e.0))?;
        let scale = crs.to_meter();
        let mut features = Vec::new();
        for (k, sec) in table.sections.iter().enumerate() {
            // The fitted road under the section's stations, not the
            // digitized zig-zag (station chainages never decrease).
            let ch = &seg.station_chainage_m;
            let lo = ch.partition_point(|s| *s < sec.x_ini_m);
            let hi = ch.partition_point(|s| *s <= sec.x_final_m);
            let mut pts: Vec<(f64, f64)> = seg.station_on_axis[lo..hi.max(lo)]
                .iter()
                .map(|p| (p.0 / scale, p.1 / scale))
                .collect();
            crs.transform(&wgs, &mut pts)
                .map_err(|e| Error::config("survey.crs", e.0))?;
            let mut feature = serde_json::json!({
                "type": "Feature",
                "properties": {
                    "id": sec.id, "x_ini_m": sec.x_ini_m, "x_final_m": sec.x_final_m,
                    "radius_m": sec.radius_m, "slope": sec.slope(),
                    "radius_sd_m": sd.get(k).and_then(|u| u.radius_sd_m),
                    "start_sd_m": sd.get(k).and_then(|u| u.start_sd_m),
                    "kind": if sec.radius_m.is_some() { "curve" } else { "straight" },
                },
                "geometry": {"type": "LineString", "coordinates": pts.iter().map(|p| [p.0, p.1]).collect::<Vec<_>>()},
            });
            // With a relocated road: its width under the section (absent
            // otherwise, so that "vertices" writes today's bytes).
            if let Some(w) = widths
                .as_ref()
                .and_then(|w| w.median_along(&seg.station_on_axis[lo..hi.max(lo)]))
            {
                feature["properties"]["width_m"] = serde_json::json!(w);
            }
            features.push(feature);
        }
        let gj = serde_json::json!({"type": "FeatureCollection", "features": features});
        let path = out_dir.join("sections.geojson");
        atomic_write(&path, (gj.to_string() + "\n").as_bytes())?;
        written.push(path);
    }
    let summary = SectionsSummary {
        sections: table.sections.len(),
        straights: table
            .sections
            .iter()
            .filter(|s| s.radius_m.is_none())
            .count(),
        length_m: table.length_m(),
        station_scatter_m: seg.station_scatter_m,
        vertex_noise_m: sigma,
        radius_rel_sd_median: {
            let rel: Vec<f64> = table
                .sections
                .iter()
                .zip(&sd)
                .filter_map(|(sec, u)| Some(u.radius_sd_m? / sec.radius_m?.abs()))
                .collect();
            (!rel.is_empty()).then(|| crate::stats::median(rel))
        },
        boundary_sd_median_m: {
            let b: Vec<f64> = sd.iter().filter_map(|u| u.start_sd_m).collect();
            (!b.is_empty()).then(|| crate::stats::median(b))
        },
        alignment,
    };
    Ok((summary, written))
}

/// The working CRS ingest wrote to out/ingest.json, if known.
fn working_crs(out_dir: &Path) -> Option<Crs> {
    std::fs::read_to_string(out_dir.join("ingest.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["epsg"].as_u64())
        .and_then(|c| Crs::from_epsg(c as u16).ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_with_and_without_the_chord_sag_column() {
        let dir = std::env::temp_dir().join(format!("evroute-profile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let old = dir.join("old.csv");
        std::fs::write(
            &old,
            "s_m,x,y,z_m,z_std_m,n_points,filled\n0,0,0,1,,3,0\n2,2,0,1,,3,0\n",
        )
        .unwrap();
        let p = read_profile(&old).unwrap();
        assert!(p.iter().all(|q| q.chord_sag_m2 == 0.0));
        let new = dir.join("new.csv");
        std::fs::write(
            &new,
            "s_m,x,y,z_m,z_std_m,n_points,filled,chord_sag_m2\n0,0,0,1,,3,0,0\n2,2,0,1,,3,0,4.5\n",
        )
        .unwrap();
        assert_eq!(read_profile(&new).unwrap()[1].chord_sag_m2, 4.5);
        let bad = dir.join("bad.csv");
        std::fs::write(
            &bad,
            "s_m,x,y,z_m,z_std_m,n_points,filled,chord_sag_m2\n0,0,0,1,,3,0,0\n2,2,0,1,,3,0,x\n",
        )
        .unwrap();
        let e = read_profile(&bad).unwrap_err().to_string();
        assert!(e.contains("row 3") && e.contains("chord_sag_m2"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn vertices_file_absent_read_or_named_in_an_error() {
        let dir = std::env::temp_dir().join(format!("evroute-vertices-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(read_vertices(&dir.join("none.csv")).unwrap(), None);
        let good = dir.join("good.csv");
        std::fs::write(&good, "x,y\n1.5,2\n3,4.25\n").unwrap();
        assert_eq!(
            read_vertices(&good).unwrap(),
            Some(vec![(1.5, 2.0), (3.0, 4.25)])
        );
        for body in ["x,y\n1,2\n3\n", "x,y\n1,2\n3,nan\n", "x,y\n1,2,3\n"] {
            let bad = dir.join("bad.csv");
            std::fs::write(&bad, body).unwrap();
            let e = read_vertices(&bad).unwrap_err().to_string();
            assert!(e.contains("bad.csv") && e.contains("row"), "{e}");
        }
        // The relocated axis: x,y,sd_m; its σ is (mean 1/σ²)^(−1/2).
        let axis = dir.join("axis.csv");
        std::fs::write(&axis, "x,y,sd_m\n1,2,0.1\n3,4,0.2\n").unwrap();
        assert_eq!(
            read_vertices(&axis).unwrap(),
            Some(vec![(1.0, 2.0), (3.0, 4.0)])
        );
        let sd = read_vertex_sd(&axis).unwrap().unwrap();
        assert!(
            (sd - (2.0f64 / (100.0 + 25.0)).sqrt()).abs() < 1e-12,
            "{sd}"
        );
        assert_eq!(read_vertex_sd(&good).unwrap(), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn radius_uncertainty_from_vertices_or_unknown() {
        // Straight 100 m, R = 100 m left for 80 m, straight 100 m; a range cut
        // inside the curve, so two sections share its element.
        let r = 100.0_f64;
        let at = |s: f64| -> (f64, f64) {
            if s <= 100.0 {
                (s, 0.0)
            } else if s <= 180.0 {
                let a = (s - 100.0) / r;
                (100.0 + r * a.sin(), r * (1.0 - a.cos()))
            } else {
                let a = 0.8_f64;
                let (x0, y0) = (100.0 + r * a.sin(), r * (1.0 - a.cos()));
                (x0 + (s - 180.0) * a.cos(), y0 + (s - 180.0) * a.sin())
            }
        };
        let p: Vec<ProfilePoint> = (0..=140)
            .map(|k| {
                let s = 2.0 * k as f64;
                let (x, y) = at(s);
                ProfilePoint {
                    s,
                    x,
                    y,
                    z: 0.0,
                    chord_sag_m2: 0.0,
                }
            })
            .collect();
        let mut config = Config::default();
        config.sections.ranges = vec![SectionRange {
            from_m: 140.0,
            to_m: 300.0,
            mu_x: Some(1.0),
            mu_y: None,
            v_posted_kmh: None,
        }];
        let (table, seg) = segment_with_stations(&p, &config).unwrap();
        assert_eq!(table.sections.len(), 4, "{table:?}");
        // Vertices every 8 m with an alternating 0.3 m error.
        let vertices: Vec<(f64, f64)> = (0..=35)
            .map(|k| {
                let (x, y) = at(8.0 * k as f64);
                (x, y + if k % 2 == 0 { 0.3 } else { -0.3 })
            })
            .collect();
        let (u, sigma) = uncertainty(&table, &seg, &vertices);
        assert!(sigma > 0.1 && sigma < 0.6, "{sigma}");
        let radius: Vec<Option<f64>> = u.iter().map(|u| u.radius_sd_m).collect();
        let start: Vec<Option<f64>> = u.iter().map(|u| u.start_sd_m).collect();
        assert_eq!((radius[0], radius[3]), (None, None), "{u:?}");
        // Both halves of the curve carry the curve's one uncertainty.
        let (a, b) = (radius[1].unwrap(), radius[2].unwrap());
        assert!(a > 0.0 && a < 20.0 && a == b, "{u:?}");
        // The two junctions have a start uncertainty; the first section and
        // the cut at the range edge (140 m) do not.
        assert_eq!((start[0], start[2]), (None, None), "{u:?}");
        let (j1, j2) = (start[1].unwrap(), start[3].unwrap());
        assert!(j1 > 0.0 && j1 < 10.0 && j2 > 0.0 && j2 < 10.0, "{u:?}");
        // Vertices that cannot be used leave it unknown; nothing fails.
        let far = vec![(1e300, 1e300); 40];
        let (u, _) = uncertainty(&table, &seg, &far);
        assert!(
            u.iter().all(|u| *u == SectionUncertainty::default()),
            "{u:?}"
        );
    }

    #[test]
    fn ranges_cut_sections_and_set_their_attributes() {
        let p: Vec<ProfilePoint> = (0..=100)
            .map(|k| ProfilePoint {
                s: 2.0 * k as f64,
                x: 2.0 * k as f64,
                y: 0.0,
                z: 0.01 * 2.0 * k as f64,
                chord_sag_m2: 0.0,
            })
            .collect();
        let mut config = Config::default();
        config.sections.ranges = vec![SectionRange {
            from_m: 50.0,
            to_m: 120.0,
            mu_x: Some(0.9),
            mu_y: None,
            v_posted_kmh: Some(40.0),
        }];
        let t = segment(&p, &config).unwrap();
        let starts: Vec<f64> = t.sections.iter().map(|s| s.x_ini_m).collect();
        assert_eq!(starts, vec![0.0, 50.0, 120.0], "{t:?}");
        let mid = &t.sections[1];
        assert_eq!(
            (mid.mu_x, mid.mu_y, mid.v_posted_kmh),
            (Some(0.9), None, Some(40.0))
        );
        assert_eq!(t.sections[0].mu_x, None);
        assert!((mid.z_ini_m - 0.5).abs() < 1e-6 && (mid.z_final_m - 1.2).abs() < 1e-6);
    }
}
