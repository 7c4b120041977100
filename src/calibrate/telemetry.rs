//! A logged run: CSV exports of data loggers (header spellings in
//! [`super::columns`]) or GPX, read into speed against distance.

use std::path::{Path, PathBuf};

use super::columns::{HeaderCell, Kind, kind_of, si_factor, split_header};
use crate::error::{Error, Result};

/// One logged sample, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Distance from the log's first sample (m): logged, or integrated
    /// from the speed over time.
    pub s_m: f64,
    /// Time from the log's first sample (s), when logged.
    pub t_s: Option<f64>,
    /// Speed (m/s).
    pub v_ms: f64,
    /// Lateral acceleration (m/s²), when logged.
    pub lat_accel_ms2: Option<f64>,
    /// Elevation (m), when logged.
    pub z_m: Option<f64>,
}

/// What the distance of each sample comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// A logged distance column.
    Distance,
    /// Speed integrated over a logged time column (trapezoids).
    Time,
    /// GPX positions (great-circle distance between track points).
    Positions,
}

/// A logged run.
#[derive(Debug, Clone, PartialEq)]
pub struct Telemetry {
    /// The file.
    pub path: PathBuf,
    /// Samples in logged order.
    pub samples: Vec<Sample>,
    /// Where the distances come from.
    pub axis: Axis,
    /// The columns used, as `kind: header (unit)`.
    pub columns: Vec<String>,
    /// Rows skipped and similar remarks.
    pub warnings: Vec<String>,
}

impl Telemetry {
    /// Reads a CSV log or, for a `.gpx` file (or one that starts with
    /// `<?xml`/`<gpx`), a GPX track.
    pub fn read(path: &Path) -> Result<Telemetry> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let head = String::from_utf8_lossy(&bytes[..bytes.len().min(256)]).to_lowercase();
        let is_gpx = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("gpx"))
            || head
                .trim_start_matches('\u{feff}')
                .trim_start()
                .starts_with("<?xml")
            || head.trim_start().starts_with("<gpx");
        if is_gpx {
            return super::gpx::read(path, &bytes);
        }
        let text = std::str::from_utf8(&bytes).map_err(|e| Error::Table {
            path: path.to_path_buf(),
            location: format!("byte {}: ", e.valid_up_to()),
            message: "not UTF-8 text; export the log as a UTF-8 (or ASCII) CSV".into(),
        })?;
        read_csv(path, text.trim_start_matches('\u{feff}'))
    }
}

fn table_error(path: &Path, line: u64, column: Option<(usize, &str)>, message: String) -> Error {
    let location = match column {
        Some((i, name)) => format!("row {line}, column {} (`{}`): ", i + 1, name.trim()),
        None if line > 0 => format!("row {line}: "),
        None => String::new(),
    };
    Error::Table {
        path: path.to_path_buf(),
        location,
        message,
    }
}

/// The delimiter the first lines use most: `,`, `;` or tab.
fn delimiter(text: &str) -> u8 {
    let head: String = text.lines().take(20).collect::<Vec<_>>().join("\n");
    let count = |c: char| head.matches(c).count();
    let (comma, semi, tab) = (count(','), count(';'), count('\t'));
    if tab > comma && tab >= semi {
        b'\t'
    } else if semi > comma {
        b';'
    } else {
        b','
    }
}

/// One recognized column: index, kind, factor to SI and header text.
#[derive(Debug, Clone)]
struct Column {
    index: usize,
    kind: Kind,
    factor: f64,
    header: String,
}

fn read_csv(path: &Path, text: &str) -> Result<Telemetry> {
    let delim = delimiter(text);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(delim)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut records = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            table_error(path, line, None, format!("not readable as CSV ({e})"))
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        records.push((line, rec));
    }
    // Exports often start with metadata lines (session, venue, driver): the
    // header is the first row naming a speed and a distance or time.
    let Some(h) = records.iter().take(200).position(|(_, r)| {
        let kinds: Vec<Option<Kind>> = r.iter().map(|c| kind_of(&split_header(c).name)).collect();
        kinds.contains(&Some(Kind::Speed))
            && (kinds.contains(&Some(Kind::Distance)) || kinds.contains(&Some(Kind::Time)))
    }) else {
        return Err(table_error(
            path,
            0,
            None,
            "no header row naming a speed and a distance or time column; name them with units, e.g. `Distance (m),Speed (km/h)` or `Time (s),Speed (mph)`".into(),
        ));
    };
    let header: Vec<HeaderCell> = records[h].1.iter().map(split_header).collect();
    let raw_header: Vec<String> = records[h].1.iter().map(str::to_string).collect();
    // Rows under the header with no number: the first is the units row
    // (MoTeC, AiM, RaceChrono), any further ones (RaceChrono's sources) are
    // skipped; three at most.
    let wordy = |r: &csv::StringRecord| {
        r.iter()
            .all(|c| c.trim().is_empty() || parse_number(c, delim).is_none())
            && r.iter().any(|c| !c.trim().is_empty())
    };
    let extra = records[h + 1..]
        .iter()
        .take(3)
        .take_while(|(_, r)| wordy(r))
        .count();
    let units_row = (extra > 0).then(|| &records[h + 1]);
    let columns = pick_columns(
        path,
        records[h].0,
        &header,
        &raw_header,
        units_row.map(|u| &u.1),
    )?;
    let first_data = h + 1 + extra;
    let mut out = Vec::new();
    let mut skipped = 0usize;
    for (line, rec) in &records[first_data..] {
        if rec.iter().all(|c| c.trim().is_empty()) {
            continue;
        }
        match parse_row(path, *line, rec, &columns, delim)? {
            Some(row) => out.push(row),
            None => skipped += 1,
        }
    }
    let mut warnings = Vec::new();
    if skipped > 0 {
        warnings.push(format!(
            "{}: {skipped} rows without a speed or a distance/time value were skipped",
            path.display()
        ));
    }
    let axis = if columns.iter().any(|c| c.kind == Kind::Distance) {
        Axis::Distance
    } else {
        Axis::Time
    };
    let samples = to_samples(path, &out, axis)?;
    Ok(Telemetry {
        path: path.to_path_buf(),
        samples,
        axis,
        columns: columns
            .iter()
            .map(|c| format!("{}: `{}`", c.kind.name(), c.header.trim()))
            .collect(),
        warnings,
    })
}

/// The first column of each kind, with its unit's factor to SI.
fn pick_columns(
    path: &Path,
    line: u64,
    header: &[HeaderCell],
    raw: &[String],
    units: Option<&csv::StringRecord>,
) -> Result<Vec<Column>> {
    let mut columns: Vec<Column> = Vec::new();
    for (index, cell) in header.iter().enumerate() {
        let Some(kind) = kind_of(&cell.name) else {
            continue;
        };
        if columns.iter().any(|c| c.kind == kind) {
            continue;
        }
        let unit = cell
            .unit
            .clone()
            .or_else(|| {
                units
                    .and_then(|u| u.get(index))
                    .map(|u| u.trim().to_string())
            })
            .filter(|u| !u.is_empty());
        let col = Some((index, raw[index].as_str()));
        let Some(unit) = unit else {
            return Err(table_error(
                path,
                line,
                col,
                format!(
                    "the {} column has no unit; write it in the header, e.g. `{}` (units: {})",
                    kind.name(),
                    kind.example(),
                    kind.units()
                ),
            ));
        };
        let Some(factor) = si_factor(kind, &unit) else {
            return Err(table_error(
                path,
                line,
                col,
                format!(
                    "unit `{unit}` is not a {} unit; expected {}",
                    kind.name(),
                    kind.units()
                ),
            ));
        };
        columns.push(Column {
            index,
            kind,
            factor,
            header: raw[index].clone(),
        });
    }
    Ok(columns)
}

/// A number; with `;` or tab as delimiter a decimal comma is accepted.
fn parse_number(cell: &str, delim: u8) -> Option<f64> {
    let t = cell.trim().trim_matches('"').trim();
    let owned;
    let t = if delim != b',' && t.contains(',') && !t.contains('.') {
        owned = t.replace(',', ".");
        owned.as_str()
    } else {
        t
    };
    t.parse::<f64>().ok()
}

/// The row's values by kind (SI), or `None` when the speed or the axis
/// cell is empty (loggers leave them blank before a fix).
type Row = (u64, [Option<f64>; 5]);

fn slot(kind: Kind) -> usize {
    match kind {
        Kind::Distance => 0,
        Kind::Time => 1,
        Kind::Speed => 2,
        Kind::LateralAccel => 3,
        Kind::Elevation => 4,
    }
}

fn parse_row(
    path: &Path,
    line: u64,
    rec: &csv::StringRecord,
    columns: &[Column],
    delim: u8,
) -> Result<Option<Row>> {
    let mut values = [None; 5];
    for c in columns {
        let cell = rec.get(c.index).unwrap_or("");
        if cell.trim().is_empty() {
            continue;
        }
        let col = Some((c.index, c.header.as_str()));
        let Some(x) = parse_number(cell, delim) else {
            return Err(table_error(
                path,
                line,
                col,
                format!(
                    "expected a number ({} in {}), got `{}`",
                    c.kind.name(),
                    c.kind.units(),
                    cell.trim()
                ),
            ));
        };
        if !x.is_finite() {
            return Err(table_error(
                path,
                line,
                col,
                format!("expected a finite number, got `{}`", cell.trim()),
            ));
        }
        if c.kind == Kind::Speed && x < 0.0 {
            return Err(table_error(
                path,
                line,
                col,
                format!("a speed cannot be negative, got {x}; check the column's sign"),
            ));
        }
        values[slot(c.kind)] = Some(x * c.factor);
    }
    let has_axis = values[0].is_some() || values[1].is_some();
    Ok((values[2].is_some() && has_axis).then_some((line, values)))
}

/// Samples from parsed rows: distances as logged or integrated over time,
/// both measured from the first sample; each must not go backwards.
fn to_samples(path: &Path, rows: &[Row], axis: Axis) -> Result<Vec<Sample>> {
    if rows.len() < 2 {
        return Err(table_error(
            path,
            0,
            None,
            format!(
                "{} usable rows; a calibration needs a logged run (at least 2 rows with speed and distance or time)",
                rows.len()
            ),
        ));
    }
    let key = if axis == Axis::Distance { 0 } else { 1 };
    let first_axis = rows[0].1[key].unwrap_or(0.0);
    let first_t = rows.iter().find_map(|r| r.1[1]);
    let mut samples: Vec<Sample> = Vec::with_capacity(rows.len());
    for (k, (line, v)) in rows.iter().enumerate() {
        let Some(x) = v[key] else {
            return Err(table_error(
                path,
                *line,
                None,
                format!(
                    "no {} value in this row; fill it or drop the row",
                    if key == 0 { "distance" } else { "time" }
                ),
            ));
        };
        let speed = v[2].unwrap_or(0.0);
        let s_m = match (axis, samples.last()) {
            (Axis::Distance, _) => x - first_axis,
            (_, None) => 0.0,
            (_, Some(prev)) => {
                let dt = (x - first_axis) - prev.t_s.unwrap_or(0.0);
                prev.s_m + 0.5 * (prev.v_ms + speed) * dt
            }
        };
        if let Some(prev) = samples.last() {
            let back = match axis {
                Axis::Distance => s_m < prev.s_m,
                _ => x - first_axis <= prev.t_s.unwrap_or(0.0),
            };
            if back {
                return Err(table_error(
                    path,
                    *line,
                    None,
                    format!(
                        "the {} goes backwards from the previous row (sample {k}); a log must be in driving order with {}",
                        if key == 0 { "distance" } else { "time" },
                        if key == 0 {
                            "non-decreasing distances"
                        } else {
                            "increasing times"
                        }
                    ),
                ));
            }
        }
        samples.push(Sample {
            s_m,
            t_s: v[1].map(|t| t - first_t.unwrap_or(0.0)),
            v_ms: speed,
            lat_accel_ms2: v[3],
            z_m: v[4],
        });
    }
    Ok(samples)
}
