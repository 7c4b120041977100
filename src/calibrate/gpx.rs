//! GPX tracks as telemetry: `<trkpt lat lon>` with `<time>`, optional
//! `<ele>` and a speed in m/s (`<speed>` of GPX 1.0, or any `<…:speed>`
//! inside `<extensions>`, as Garmin's TrackPointExtension writes it). Without
//! a speed on every point it is derived from positions and times.

use std::path::Path;

use xml::common::Position;
use xml::reader::{EventReader, ParserConfig, XmlEvent};

use super::telemetry::{Axis, Sample, Telemetry};
use crate::error::{Error, Result};

/// Mean Earth radius (m), IUGG.
const EARTH_RADIUS_M: f64 = 6_371_008.8;

#[derive(Debug, Default, Clone)]
struct Point {
    lat: f64,
    lon: f64,
    line: u64,
    ele: Option<f64>,
    time_s: Option<f64>,
    speed: Option<f64>,
}

fn err(path: &Path, line: u64, message: String) -> Error {
    Error::Table {
        path: path.to_path_buf(),
        location: if line > 0 {
            format!("line {line}: ")
        } else {
            String::new()
        },
        message,
    }
}

/// Reads the track points of a GPX file (all tracks and segments in order).
pub fn read(path: &Path, bytes: &[u8]) -> Result<Telemetry> {
    let points = parse_points(path, bytes)?;
    if points.len() < 2 {
        return Err(err(
            path,
            0,
            format!(
                "{} track points (<trkpt>); a calibration needs a logged run of at least 2",
                points.len()
            ),
        ));
    }
    let mut s = vec![0.0];
    for w in points.windows(2) {
        s.push(s.last().copied().unwrap_or(0.0) + haversine_m(&w[0], &w[1]));
    }
    let all_speed = points.iter().all(|p| p.speed.is_some());
    let speeds = if all_speed {
        points.iter().map(|p| p.speed.unwrap_or(0.0)).collect()
    } else {
        derived_speeds(path, &points, &s)?
    };
    let t0 = points[0].time_s;
    let samples = points
        .iter()
        .zip(&s)
        .zip(&speeds)
        .map(|((p, &s_m), &v_ms)| Sample {
            s_m,
            t_s: p.time_s.zip(t0).map(|(t, t0)| t - t0),
            v_ms,
            lat_accel_ms2: None,
            z_m: p.ele,
        })
        .collect();
    Ok(Telemetry {
        path: path.to_path_buf(),
        samples,
        axis: Axis::Positions,
        columns: vec![
            "distance: great-circle between <trkpt> positions".into(),
            if all_speed {
                "speed: <speed> (m/s)".into()
            } else {
                "speed: derived from positions and <time>".into()
            },
        ],
        warnings: Vec::new(),
    })
}

fn parse_points(path: &Path, bytes: &[u8]) -> Result<Vec<Point>> {
    let mut config = ParserConfig::new();
    config.trim_whitespace = true;
    config.ignore_comments = true;
    let mut reader = EventReader::new_with_config(bytes, config);
    let mut points = Vec::new();
    let mut current: Option<Point> = None;
    let mut element = String::new();
    loop {
        let line = reader.position().row + 1;
        let event = reader.next().map_err(|e| {
            err(
                path,
                e.position().row + 1,
                format!("not well-formed XML ({})", e.msg()),
            )
        })?;
        match event {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                element = name.local_name.clone();
                if element == "trkpt" {
                    let attr = |k: &str| {
                        attributes
                            .iter()
                            .find(|a| a.name.local_name == k)
                            .map(|a| a.value.trim().to_string())
                    };
                    let coord = |k: &str, limit: f64| -> Result<f64> {
                        let text = attr(k).ok_or_else(|| {
                            err(path, line, format!("<trkpt> without its `{k}` attribute"))
                        })?;
                        match text.parse::<f64>() {
                            Ok(x) if x.is_finite() && x.abs() <= limit => Ok(x),
                            _ => Err(err(
                                path,
                                line,
                                format!("<trkpt {k}=\"{text}\">: expected degrees within ±{limit}"),
                            )),
                        }
                    };
                    current = Some(Point {
                        lat: coord("lat", 90.0)?,
                        lon: coord("lon", 180.0)?,
                        line,
                        ..Point::default()
                    });
                }
            }
            XmlEvent::Characters(text) => {
                if let Some(p) = current.as_mut() {
                    fill(path, line, p, &element, text.trim())?;
                }
            }
            XmlEvent::EndElement { name } => {
                if name.local_name == "trkpt"
                    && let Some(p) = current.take()
                {
                    points.push(p);
                }
                element.clear();
            }
            XmlEvent::EndDocument => return Ok(points),
            _ => {}
        }
    }
}

/// Stores the text of a point's child element.
fn fill(path: &Path, line: u64, p: &mut Point, element: &str, text: &str) -> Result<()> {
    let number = |what: &str| -> Result<f64> {
        match text.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(err(
                path,
                line,
                format!("<{what}>{text}</{what}>: expected a number"),
            )),
        }
    };
    match element {
        "ele" => p.ele = Some(number("ele")?),
        "speed" => {
            let v = number("speed")?;
            if v < 0.0 {
                return Err(err(path, line, format!("<speed>{v}</speed>: a speed cannot be negative")));
            }
            p.speed = Some(v);
        }
        "time" => {
            p.time_s = Some(iso8601_s(text).ok_or_else(|| {
                err(
                    path,
                    line,
                    format!("<time>{text}</time>: expected an ISO 8601 UTC time such as 2026-05-01T10:00:00.5Z"),
                )
            })?)
        }
        _ => {}
    }
    Ok(())
}

/// Central differences of distance over time (one-sided at the ends).
fn derived_speeds(path: &Path, points: &[Point], s: &[f64]) -> Result<Vec<f64>> {
    let mut t = Vec::with_capacity(points.len());
    for (k, p) in points.iter().enumerate() {
        let Some(time) = p.time_s else {
            return Err(err(
                path,
                p.line,
                "a track point without <speed> or <time>: the speed cannot be derived; export the log with times or speeds".into(),
            ));
        };
        if let Some(&prev) = t.last()
            && time <= prev
        {
            return Err(err(
                path,
                p.line,
                format!(
                    "track point {k}: its <time> does not increase; a log must be in driving order"
                ),
            ));
        }
        t.push(time);
    }
    let n = points.len();
    Ok((0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            (s[b] - s[a]) / (t[b] - t[a])
        })
        .collect())
}

fn haversine_m(a: &Point, b: &Point) -> f64 {
    let (p1, p2) = (a.lat.to_radians(), b.lat.to_radians());
    let dp = p2 - p1;
    let dl = (b.lon - a.lon).to_radians();
    let h = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
    2.0 * EARTH_RADIUS_M * h.sqrt().min(1.0).asin()
}

/// Seconds since 1970 of `YYYY-MM-DDTHH:MM:SS[.fff][Z|±HH:MM]`.
pub fn iso8601_s(text: &str) -> Option<f64> {
    let (date, rest) = text.split_once(['T', ' '])?;
    let mut d = date.split('-');
    let year: i64 = d.next()?.parse().ok()?;
    let month: i64 = d.next()?.parse().ok()?;
    let day: i64 = d.next()?.parse().ok()?;
    if d.next().is_some() || !(1..=12).contains(&month) || !(1..=31).contains(&day) {
        return None;
    }
    let (clock, offset_s) = match rest.find(['Z', 'z', '+', '-']) {
        Some(i) => (&rest[..i], zone_offset_s(&rest[i..])?),
        None => (rest, 0.0),
    };
    let mut c = clock.split(':');
    let hour: f64 = c.next()?.parse().ok()?;
    let minute: f64 = c.next()?.parse().ok()?;
    let second: f64 = c.next()?.parse().ok()?;
    if c.next().is_some()
        || !(0.0..24.0).contains(&hour)
        || !(0.0..60.0).contains(&minute)
        || !(0.0..61.0).contains(&second)
    {
        return None;
    }
    // Days from the civil date (Howard Hinnant's algorithm).
    let y = if month <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (month + 9) % 12;
    let doy = (153 * mp + 2) / 5 + day - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    Some(days as f64 * 86_400.0 + hour * 3600.0 + minute * 60.0 + second - offset_s)
}

fn zone_offset_s(zone: &str) -> Option<f64> {
    if zone.eq_ignore_ascii_case("z") {
        return Some(0.0);
    }
    let sign = if zone.starts_with('-') { -1.0 } else { 1.0 };
    let (h, m) = zone[1..].split_once(':').unwrap_or((&zone[1..], "0"));
    Some(sign * (h.parse::<f64>().ok()? * 3600.0 + m.parse::<f64>().ok()? * 60.0))
}

#[cfg(test)]
mod tests {
    use super::iso8601_s;

    #[test]
    fn iso_times_count_seconds_from_the_epoch() {
        assert_eq!(iso8601_s("1970-01-01T00:00:00Z"), Some(0.0));
        assert_eq!(iso8601_s("2000-03-01T00:00:01.5Z"), Some(951_868_801.5));
        assert_eq!(iso8601_s("1970-01-01T01:00:00+01:00"), Some(0.0));
        assert_eq!(iso8601_s("2026-13-01T00:00:00Z"), None);
        assert_eq!(iso8601_s("garbage"), None);
    }
}
