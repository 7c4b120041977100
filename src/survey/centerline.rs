//! Road centerlines from GeoJSON, GPX or CSV: pieces joined in order,
//! duplicate vertices dropped, resampled into stations along the arc length.

use std::path::Path;

use crate::config::Interpolation;
use crate::error::{Error, Result};
use crate::survey::crs::{Crs, WGS84};

/// A centerline as read: vertices in the file's CRS, and that CRS if the
/// format fixes it (GeoJSON and GPX are WGS 84 by specification).
#[derive(Debug, Clone)]
pub struct RawCenterline {
    /// (x, y) or (lon, lat) vertices in order.
    pub vertices: Vec<(f64, f64)>,
    /// The CRS the format implies, if any.
    pub format_crs: Option<u16>,
}

fn err(path: &Path, location: impl Into<String>, message: impl Into<String>) -> Error {
    let location = location.into();
    Error::Table {
        path: path.to_path_buf(),
        location: if location.is_empty() {
            String::new()
        } else {
            format!("{location}: ")
        },
        message: message.into(),
    }
}

/// Reads a centerline file; the format is chosen by extension
/// (.geojson/.json, .gpx, .csv).
pub fn read(path: &Path) -> Result<RawCenterline> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let raw = match ext.as_str() {
        "geojson" | "json" => read_geojson(&bytes, path)?,
        "gpx" => read_gpx(&bytes, path)?,
        "csv" | "txt" => read_csv(&bytes, path)?,
        _ => {
            return Err(err(
                path,
                "",
                "unknown centerline format: use .geojson, .gpx or .csv (x,y with a header)",
            ));
        }
    };
    if raw.vertices.is_empty() {
        return Err(err(path, "", "the file holds no centerline vertices"));
    }
    Ok(raw)
}

fn read_geojson(bytes: &[u8], path: &Path) -> Result<RawCenterline> {
    let v: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| {
        err(
            path,
            format!("line {}, column {}", e.line(), e.column()),
            format!("not valid JSON: {e}"),
        )
    })?;
    let mut out = Vec::new();
    collect_geojson(&v, path, "", &mut out)?;
    Ok(RawCenterline {
        vertices: out,
        format_crs: Some(legacy_crs(&v, path)?.unwrap_or(WGS84)),
    })
}

/// The EPSG code of a GeoJSON's legacy `crs` member (the 2008 GeoJSON
/// draft, which QGIS and GDAL still write: `{"type": "name", "properties":
/// {"name": "urn:ogc:def:crs:EPSG::25830"}}`); RFC 7946 dropped it, but a
/// file that has one means it. Other forms (`link`) are refused by name.
fn legacy_crs(v: &serde_json::Value, path: &Path) -> Result<Option<u16>> {
    let Some(crs) = v.get("crs").filter(|c| !c.is_null()) else {
        return Ok(None);
    };
    let refuse = |what: String| {
        err(
            path,
            "member \"crs\"",
            format!(
                "{what}: evroute reads a legacy crs member only as {{\"type\": \"name\", \"properties\": {{\"name\": \"urn:ogc:def:crs:EPSG::<code>\"}}}}; re-export the file as WGS 84 (RFC 7946), or remove the member and set centerline.crs"
            ),
        )
    };
    let kind = crs.get("type").and_then(|t| t.as_str()).unwrap_or("");
    let name = crs
        .get("properties")
        .and_then(|p| p.get("name"))
        .and_then(|n| n.as_str());
    let (true, Some(name)) = (kind == "name", name) else {
        return Err(refuse(format!(
            "a crs member of type \"{kind}\" without a name"
        )));
    };
    let upper = name.trim().to_ascii_uppercase();
    // OGC CRS84 is WGS 84 in lon/lat order, as GeoJSON has it.
    if upper.ends_with("CRS84") {
        return Ok(Some(WGS84));
    }
    let code = upper
        .strip_prefix("URN:OGC:DEF:CRS:EPSG:")
        .map(|rest| rest.rsplit(':').next().unwrap_or(""))
        .or_else(|| upper.strip_prefix("EPSG:"))
        .and_then(|c| c.parse::<u16>().ok());
    match code {
        Some(c) => Ok(Some(c)),
        None => Err(refuse(format!(
            "the crs name \"{name}\" is not an EPSG CRS"
        ))),
    }
}

fn collect_geojson(
    v: &serde_json::Value,
    path: &Path,
    at: &str,
    out: &mut Vec<(f64, f64)>,
) -> Result<()> {
    let kind = v.get("type").and_then(|t| t.as_str()).unwrap_or("");
    match kind {
        "FeatureCollection" => {
            let features = v
                .get("features")
                .and_then(|f| f.as_array())
                .ok_or_else(|| err(path, at, "a FeatureCollection needs a \"features\" array"))?;
            for (i, f) in features.iter().enumerate() {
                collect_geojson(f, path, &format!("{at}feature {i}"), out)?;
            }
        }
        "Feature" => {
            if let Some(g) = v.get("geometry").filter(|g| !g.is_null()) {
                collect_geojson(g, path, at, out)?;
            }
        }
        "LineString" => push_line(v.get("coordinates"), path, at, out)?,
        "MultiLineString" => {
            let lines = v
                .get("coordinates")
                .and_then(|c| c.as_array())
                .ok_or_else(|| err(path, at, "a MultiLineString needs \"coordinates\""))?;
            for (k, line) in lines.iter().enumerate() {
                push_line(Some(line), path, &format!("{at} line {k}"), out)?;
            }
        }
        "" => return Err(err(path, at, "a GeoJSON object without \"type\"")),
        other => {
            // Points and polygons are not a road axis: ignore them, say nothing.
            let _ = other;
        }
    }
    Ok(())
}

fn push_line(
    coords: Option<&serde_json::Value>,
    path: &Path,
    at: &str,
    out: &mut Vec<(f64, f64)>,
) -> Result<()> {
    let coords = coords
        .and_then(|c| c.as_array())
        .ok_or_else(|| err(path, at, "a LineString needs a \"coordinates\" array"))?;
    for (i, c) in coords.iter().enumerate() {
        let pair = c.as_array().filter(|a| a.len() >= 2);
        let xy = pair.and_then(|a| Some((a[0].as_f64()?, a[1].as_f64()?)));
        match xy {
            Some((x, y)) if x.is_finite() && y.is_finite() => out.push((x, y)),
            _ => {
                return Err(err(
                    path,
                    format!("{at} vertex {i}").trim().to_string(),
                    format!("expected [lon, lat] numbers, got {c}"),
                ));
            }
        }
    }
    Ok(())
}

fn read_gpx(bytes: &[u8], path: &Path) -> Result<RawCenterline> {
    let gpx =
        gpx::read(bytes).map_err(|e| err(path, "", format!("not a readable GPX file: {e}")))?;
    let mut out = Vec::new();
    let mut push = |p: &gpx::Waypoint, at: String| -> Result<()> {
        let pt = p.point();
        let (x, y) = (pt.x(), pt.y());
        if !(x.is_finite() && y.is_finite()) {
            return Err(err(path, at, "a point has a non-finite coordinate"));
        }
        out.push((x, y));
        Ok(())
    };
    for (t, track) in gpx.tracks.iter().enumerate() {
        for (s, seg) in track.segments.iter().enumerate() {
            for (i, p) in seg.points.iter().enumerate() {
                push(p, format!("track {t} segment {s} point {i}"))?;
            }
        }
    }
    for (r, route) in gpx.routes.iter().enumerate() {
        for (i, p) in route.points.iter().enumerate() {
            push(p, format!("route {r} point {i}"))?;
        }
    }
    Ok(RawCenterline {
        vertices: out,
        format_crs: Some(WGS84),
    })
}

fn read_csv(bytes: &[u8], path: &Path) -> Result<RawCenterline> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let headers: Vec<String> = reader
        .headers()
        .map_err(|e| err(path, "row 1", e.to_string()))?
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}').to_ascii_lowercase())
        .collect();
    let find = |names: &[&str]| headers.iter().position(|h| names.contains(&h.as_str()));
    let (xi, yi) = match (
        find(&["x", "x_m", "easting", "lon", "longitude"]),
        find(&["y", "y_m", "northing", "lat", "latitude"]),
    ) {
        (Some(x), Some(y)) => (x, y),
        _ => {
            return Err(err(
                path,
                "row 1",
                format!(
                    "expected columns x and y (or lon and lat), found {}",
                    headers.join(",")
                ),
            ));
        }
    };
    let mut out = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| {
            err(
                path,
                e.position()
                    .map_or(String::new(), |p| format!("row {}", p.line())),
                e.to_string(),
            )
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        let get = |i: usize, name: &str| -> Result<f64> {
            let raw = rec.get(i).unwrap_or("");
            let v: f64 = raw.parse().map_err(|_| {
                err(
                    path,
                    format!("row {line}, column {name}"),
                    format!("expected a number, got `{raw}`"),
                )
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err(
                    path,
                    format!("row {line}, column {name}"),
                    "expected a finite number",
                ))
            }
        };
        out.push((get(xi, &headers[xi])?, get(yi, &headers[yi])?));
    }
    Ok(RawCenterline {
        vertices: out,
        format_crs: None,
    })
}

/// A planar centerline in metres, ready to station.
#[derive(Debug, Clone)]
pub struct Centerline {
    /// Vertices (m), duplicates removed.
    pub vertices: Vec<(f64, f64)>,
    /// Cumulative arc length at each vertex (m), from 0.
    pub chainage: Vec<f64>,
}

/// Vertices closer than this to the previous kept vertex are dropped (m).
pub const DUPLICATE_TOLERANCE_M: f64 = 0.01;

/// Longest centerline accepted (m): 10,000 km, twice the longest road
/// anyone would survey in one run. A longer one is a misplaced vertex or
/// the wrong CRS, and its stations would not fit in memory.
pub const MAX_LENGTH_M: f64 = 1.0e7;

/// Most profile stations one run makes (20 million: 40,000 km at 2 m).
pub const MAX_STATIONS: usize = 20_000_000;

impl Centerline {
    /// Builds a centerline from planar vertices in metres.
    pub fn new(vertices: Vec<(f64, f64)>, path: &Path) -> Result<Centerline> {
        let mut kept: Vec<(f64, f64)> = Vec::with_capacity(vertices.len());
        // The 1-based number in the file of each kept vertex, for messages.
        let mut number: Vec<usize> = Vec::with_capacity(vertices.len());
        for (i, v) in vertices.into_iter().enumerate() {
            if !(v.0.is_finite() && v.1.is_finite()) {
                return Err(err(
                    path,
                    format!("vertex {}", i + 1),
                    format!("({}, {}) is not a finite point", v.0, v.1),
                ));
            }
            if kept
                .last()
                .is_none_or(|p| (p.0 - v.0).hypot(p.1 - v.1) > DUPLICATE_TOLERANCE_M)
            {
                kept.push(v);
                number.push(i + 1);
            }
        }
        if kept.len() < 2 {
            return Err(err(
                path,
                "",
                "the centerline has fewer than two distinct vertices: a road needs a line, not a point",
            ));
        }
        let mut chainage = vec![0.0; kept.len()];
        let mut longest = (0.0f64, 1);
        for i in 1..kept.len() {
            let chord = (kept[i].0 - kept[i - 1].0).hypot(kept[i].1 - kept[i - 1].1);
            chainage[i] = chainage[i - 1] + chord;
            if chord > longest.0 {
                longest = (chord, i);
            }
        }
        let length = chainage[kept.len() - 1];
        if !(length <= MAX_LENGTH_M) {
            let (chord, i) = longest;
            return Err(err(
                path,
                format!("vertices {} to {}", number[i - 1], number[i]),
                format!(
                    "the centerline is {:.0} km long (at most {:.0} km accepted), {:.0} km of it in this one step: check those vertices' coordinates and centerline.crs",
                    length / 1e3,
                    MAX_LENGTH_M / 1e3,
                    chord / 1e3
                ),
            ));
        }
        Ok(Centerline {
            vertices: kept,
            chainage,
        })
    }

    /// Total length (m).
    pub fn length_m(&self) -> f64 {
        *self.chainage.last().unwrap_or(&0.0)
    }

    /// How many stations [`Centerline::stations`] makes at `spacing` m.
    pub fn station_count(&self, spacing: f64) -> f64 {
        (self.length_m() / spacing).ceil().max(1.0) + 1.0
    }

    /// Stations every `spacing` metres of chainage from 0, plus the end:
    /// (s, x, y). The chainage is the polyline's; between two vertices the
    /// station sits at the same fraction of the way along the chord
    /// (`Linear`) or of the spline's parameter (`Spline`).
    ///
    /// Stations on chords lie inside every curve by up to the chord's sag
    /// (L²/8R: 0.3 m for vertices 8.5 m apart on a 30 m radius); with
    /// `Linear` the segmentation accounts for it through
    /// [`Centerline::chord_sag_m2`]. The centripetal Catmull–Rom spline
    /// passes through the vertices and follows a circle closely instead,
    /// but rings a little where a curve meets a straight.
    pub fn stations(&self, spacing: f64, interpolation: Interpolation) -> Vec<(f64, f64, f64)> {
        let last = self.vertices.len() - 1;
        self.on_chords(spacing)
            .into_iter()
            .map(|(s, seg, t)| {
                let (a, b) = (self.vertices[seg], self.vertices[seg + 1]);
                let (x, y) = match interpolation {
                    Interpolation::Linear => (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)),
                    Interpolation::Spline => {
                        // The ends continue the first and last chords.
                        let before = if seg > 0 {
                            self.vertices[seg - 1]
                        } else {
                            (2.0 * a.0 - b.0, 2.0 * a.1 - b.1)
                        };
                        let after = if seg + 1 < last {
                            self.vertices[seg + 2]
                        } else {
                            (2.0 * b.0 - a.0, 2.0 * b.1 - a.1)
                        };
                        catmull_rom(before, a, b, after, t)
                    }
                };
                (s, x, y)
            })
            .collect()
    }

    /// For each station of [`Centerline::stations`] with `Linear`
    /// interpolation, how far inside a curve of curvature κ its chord puts
    /// it, per unit κ: L² t (1 − t) / 2 (m²) for a station at fraction t of
    /// a chord of length L (the sag of a chord of a circle, to O(L⁴κ³)).
    /// Zero at the vertices; zero everywhere with `Spline`, whose stations
    /// follow the curve. The segmentation's last fit subtracts κ times this
    /// from each station's offset, which removes the radius bias of chords.
    pub fn chord_sag_m2(&self, spacing: f64, interpolation: Interpolation) -> Vec<f64> {
        self.on_chords(spacing)
            .into_iter()
            .map(|(_, seg, t)| match interpolation {
                Interpolation::Spline => 0.0,
                Interpolation::Linear => {
                    let l = self.chainage[seg + 1] - self.chainage[seg];
                    0.5 * l * l * t * (1.0 - t)
                }
            })
            .collect()
    }

    /// The stations' places on the polyline: every `spacing` metres of
    /// chainage from 0, plus the end, as (chainage, chord index, fraction t
    /// along the chord; 0 on a zero-length chord).
    fn on_chords(&self, spacing: f64) -> Vec<(f64, usize, f64)> {
        let len = self.length_m();
        let n = (len / spacing).ceil().max(1.0) as usize;
        let step = len / n as f64;
        let mut seg = 0;
        (0..=n)
            .map(|k| {
                let s = if k == n { len } else { k as f64 * step };
                while seg + 2 < self.vertices.len() && self.chainage[seg + 1] < s {
                    seg += 1;
                }
                let l = self.chainage[seg + 1] - self.chainage[seg];
                let t = if l > 0.0 {
                    ((s - self.chainage[seg]) / l).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (s, seg, t)
            })
            .collect()
    }
}

/// The centripetal Catmull–Rom spline (α = ½) through p1 and p2 with
/// neighbours p0 and p3, at parameter fraction `t` ∈ [0, 1] from p1 to p2
/// (Barry–Goldman's pyramid of linear interpolations). Centripetal knots
/// never make cusps or loops, whatever the vertex spacing.
fn catmull_rom(
    p0: (f64, f64),
    p1: (f64, f64),
    p2: (f64, f64),
    p3: (f64, f64),
    t: f64,
) -> (f64, f64) {
    // Knot steps √|Δp|, floored so that coincident points cannot divide by 0.
    let knot = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1).sqrt().max(1e-9);
    let t0 = 0.0;
    let t1 = t0 + knot(p0, p1);
    let t2 = t1 + knot(p1, p2);
    let t3 = t2 + knot(p2, p3);
    let u = t1 + t * (t2 - t1);
    let lerp = |a: (f64, f64), b: (f64, f64), ta: f64, tb: f64| {
        let w = (u - ta) / (tb - ta);
        (a.0 + w * (b.0 - a.0), a.1 + w * (b.1 - a.1))
    };
    let a1 = lerp(p0, p1, t0, t1);
    let a2 = lerp(p1, p2, t1, t2);
    let a3 = lerp(p2, p3, t2, t3);
    let b1 = lerp(a1, a2, t0, t2);
    let b2 = lerp(a2, a3, t1, t3);
    lerp(b1, b2, t1, t2)
}

/// The centerline's CRS: `centerline.crs` when set, else the format's.
pub fn resolve_crs(raw: &RawCenterline, key: &str, path: &Path) -> Result<Crs> {
    if !key.eq_ignore_ascii_case("auto") {
        return Crs::parse(key).map_err(|e| Error::config("centerline.crs", e.0));
    }
    match raw.format_crs {
        Some(code) => Crs::from_epsg(code)
            .map_err(|e| Error::config("centerline.crs", format!("{}: {}", path.display(), e.0))),
        None => Err(Error::config(
            "centerline.crs",
            format!(
                "{} (CSV) does not say its CRS: set centerline.crs, e.g. \"EPSG:25830\"",
                path.display()
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("c.geojson")
    }

    #[test]
    fn geojson_forms_join_in_order() {
        let fc = br#"{"type":"FeatureCollection","features":[
            {"type":"Feature","geometry":{"type":"LineString","coordinates":[[0,0],[1,0]]},"properties":{}},
            {"type":"Feature","geometry":{"type":"MultiLineString","coordinates":[[[1,0],[2,0,5]],[[3,0],[4,0]]]}},
            {"type":"Feature","geometry":{"type":"Point","coordinates":[9,9]}}]}"#;
        let r = read_geojson(fc, p()).unwrap();
        assert_eq!(
            r.vertices,
            vec![
                (0.0, 0.0),
                (1.0, 0.0),
                (1.0, 0.0),
                (2.0, 0.0),
                (3.0, 0.0),
                (4.0, 0.0)
            ]
        );
        assert_eq!(r.format_crs, Some(4326));
        let bad = br#"{"type":"LineString","coordinates":[[0,0],[1,"x"]]}"#;
        let e = read_geojson(bad, p()).unwrap_err().to_string();
        assert!(e.contains("vertex 1"), "{e}");
        assert!(
            read_geojson(b"{not json", p())
                .unwrap_err()
                .to_string()
                .contains("line 1")
        );
    }

    #[test]
    fn geojson_legacy_crs_member_is_honoured_or_refused_by_name() {
        let with = |crs: &str| {
            format!(
                r#"{{"type":"FeatureCollection","crs":{crs},"features":[{{"type":"Feature","geometry":{{"type":"LineString","coordinates":[[440290,4474257],[440390,4474257]]}}}}]}}"#
            )
        };
        let qgis = with(r#"{"type":"name","properties":{"name":"urn:ogc:def:crs:EPSG::25830"}}"#);
        assert_eq!(
            read_geojson(qgis.as_bytes(), p()).unwrap().format_crs,
            Some(25830)
        );
        let crs84 =
            with(r#"{"type":"name","properties":{"name":"urn:ogc:def:crs:OGC:1.3:CRS84"}}"#);
        assert_eq!(
            read_geojson(crs84.as_bytes(), p()).unwrap().format_crs,
            Some(4326)
        );
        for bad in [
            r#"{"type":"link","properties":{"href":"http://x/crs","type":"proj4"}}"#,
            r#"{"type":"name","properties":{"name":"my local grid"}}"#,
        ] {
            let e = read_geojson(with(bad).as_bytes(), p())
                .unwrap_err()
                .to_string();
            assert!(e.contains("crs") && e.contains("centerline.crs"), "{e}");
        }
    }

    #[test]
    fn gpx_tracks_and_routes() {
        let g = br#"<?xml version="1.0"?><gpx version="1.1" creator="t" xmlns="http://www.topografix.com/GPX/1/1">
          <trk><trkseg><trkpt lat="40.0" lon="-3.0"/><trkpt lat="40.001" lon="-3.0"/></trkseg></trk>
          <rte><rtept lat="40.002" lon="-3.0"/></rte></gpx>"#;
        let r = read_gpx(g, Path::new("t.gpx")).unwrap();
        assert_eq!(r.vertices.len(), 3);
        assert_eq!(r.vertices[0], (-3.0, 40.0));
    }

    #[test]
    fn csv_needs_x_and_y() {
        let r = read_csv(b"x,y\n0,0\n10,0\n", Path::new("c.csv")).unwrap();
        assert_eq!(r.vertices.len(), 2);
        assert!(r.format_crs.is_none());
        let e = read_csv(b"a,b\n0,0\n", Path::new("c.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected columns x and y"), "{e}");
        let e = read_csv(b"x,y\n0,0\nNaN,1\n", Path::new("c.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 3"), "{e}");
    }

    #[test]
    fn a_far_or_non_finite_vertex_is_named() {
        // A typo of three digits puts vertex 4 4,400 km away.
        let v = vec![
            (0.0, 0.0),
            (0.0, 0.0),
            (8.0, 0.0),
            (4.4e9, 0.0),
            (24.0, 0.0),
        ];
        let e = Centerline::new(v, p()).unwrap_err().to_string();
        assert!(e.contains("vertices 3 to 4") && e.contains("km"), "{e}");
        let e = Centerline::new(vec![(0.0, 0.0), (f64::INFINITY, 1.0)], p())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("vertex 2") && e.contains("not a finite point"),
            "{e}"
        );
        // Just inside the limit is a centerline (its stations are the stage's check).
        let c = Centerline::new(vec![(0.0, 0.0), (MAX_LENGTH_M, 0.0)], p()).unwrap();
        assert_eq!(c.station_count(2.0), MAX_LENGTH_M / 2.0 + 1.0);
    }

    #[test]
    fn stations_cover_the_arc_evenly() {
        let c = Centerline::new(
            vec![(0.0, 0.0), (0.0, 0.0), (3.0, 4.0), (3.0, 4.005), (6.0, 8.0)],
            p(),
        )
        .unwrap();
        assert_eq!(c.vertices.len(), 3);
        assert!((c.length_m() - 10.0).abs() < 1e-12);
        let st = c.stations(2.0, Interpolation::Linear);
        assert_eq!(st.len(), 6);
        assert!(
            (st[1].0 - 2.0).abs() < 1e-12
                && (st[1].1 - 1.2).abs() < 1e-12
                && (st[1].2 - 1.6).abs() < 1e-12
        );
        assert_eq!(st.last().unwrap().0, 10.0);
        // Collinear vertices: the spline is the same straight line.
        let sp = c.stations(2.0, Interpolation::Spline);
        for (a, b) in st.iter().zip(&sp) {
            assert!(
                (a.1 - b.1).abs() < 1e-9 && (a.2 - b.2).abs() < 1e-9,
                "{a:?} {b:?}"
            );
        }
        assert!(Centerline::new(vec![(1.0, 1.0), (1.0, 1.0)], p()).is_err());
    }

    #[test]
    fn spline_stations_follow_a_digitized_circle() {
        // Vertices every 8.5 m (uneven: 5–12 m) on a circle of radius 30 m.
        let r = 30.0;
        let mut angle = 0.0f64;
        let mut v = Vec::new();
        let mut k = 0;
        while angle < 2.5 {
            v.push((r * angle.sin(), r - r * angle.cos()));
            angle += [5.0, 12.0, 8.5, 7.0][k % 4] / r;
            k += 1;
        }
        let c = Centerline::new(v, p()).unwrap();
        // Inward offsets from the circle, away from the end segments (which
        // continue the end chords and so sag like them).
        let (s_first, s_last) = (c.chainage[1], c.chainage[c.chainage.len() - 2]);
        let inward = |st: &[(f64, f64, f64)]| -> Vec<f64> {
            st.iter()
                .filter(|q| q.0 >= s_first && q.0 <= s_last)
                .map(|q| r - q.1.hypot(q.2 - r))
                .collect()
        };
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let worst = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let chords = inward(&c.stations(0.5, Interpolation::Linear));
        let spline = inward(&c.stations(0.5, Interpolation::Spline));
        // Chords sag inward on average by 2/3 of L²/8R (0.2 m here, up to
        // 0.6 m on the 12 m chords); the spline's mean offset is a fifth of
        // that with these uneven gaps (a twentieth with even ones), and
        // where a 12 m gap follows a 5 m one it strays by a third of the sag.
        assert!(mean(&chords) > 0.15, "{}", mean(&chords));
        assert!(
            mean(&spline).abs() < mean(&chords) / 4.0,
            "{}",
            mean(&spline)
        );
        assert!(worst(&chords) > 0.55, "{}", worst(&chords));
        assert!(worst(&spline) < 0.25, "{}", worst(&spline));
    }

    #[test]
    fn chord_sag_predicts_the_inward_offset_of_chord_stations() {
        let r = 40.0;
        let v: Vec<(f64, f64)> = (0..12)
            .map(|i| {
                let a = i as f64 * 10.0 / r;
                (r * a.sin(), r - r * a.cos())
            })
            .collect();
        let c = Centerline::new(v, p()).unwrap();
        let st = c.stations(0.7, Interpolation::Linear);
        let sag = c.chord_sag_m2(0.7, Interpolation::Linear);
        assert_eq!(st.len(), sag.len());
        for (q, k) in st.iter().zip(&sag) {
            let inward = r - q.1.hypot(q.2 - r);
            // κ c against the exact inward offset: O(L⁴κ³) apart.
            assert!((inward - k / r).abs() < 2e-3, "{inward} vs {}", k / r);
        }
        assert!(sag.iter().cloned().fold(0.0, f64::max) > 12.0);
        assert!(
            c.chord_sag_m2(0.7, Interpolation::Spline)
                .iter()
                .all(|k| *k == 0.0)
        );
    }

    #[test]
    fn spline_survives_coincident_neighbours() {
        let q = catmull_rom((0.0, 0.0), (0.0, 0.0), (1.0, 0.0), (1.0, 0.0), 0.5);
        assert!(q.0.is_finite() && q.1.is_finite());
        assert!((q.0 - 0.5).abs() < 0.1 && q.1.abs() < 1e-12, "{q:?}");
    }
}
