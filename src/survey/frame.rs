//! The ingest stage's working frame: which CRS the tiles are in, which
//! length units their x, y and z are in, and the metric frame every later
//! stage works in. Coordinates in feet are converted to metres here, before
//! anything else sees them.

use super::crs::Crs;
use super::las::Tile;
use super::units::LinearUnit;
use crate::config::SurveyConfig;
use crate::error::{Error, Result};

/// Metres per file unit of one tile's coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct TileUnits {
    /// Horizontal unit (1 for metres; unused for a geographic cloud).
    pub xy: LinearUnit,
    /// Vertical unit.
    pub z: LinearUnit,
    /// Where the vertical unit came from.
    pub z_source: &'static str,
}

/// The resolved frame.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The cloud's horizontal CRS.
    pub cloud: Crs,
    /// The metric working CRS: the cloud's (its coordinates scaled to
    /// metres) or, for a geographic cloud, the UTM zone of its centre.
    pub work: Crs,
    /// Metres per unit of `cloud`'s own (EPSG) axes: working coordinates
    /// are the cloud CRS's coordinates times this (1 for geographic clouds).
    pub crs_m_per_unit: f64,
    /// Units of each tile, in the order given.
    pub tiles: Vec<TileUnits>,
}

/// The cloud CRS: `survey.crs` when set, else the tiles' (all the same).
fn cloud_crs(sv: &SurveyConfig, tiles: &[Tile]) -> Result<Crs> {
    if !sv.crs.eq_ignore_ascii_case("auto") {
        return Crs::parse(&sv.crs).map_err(|e| Error::config("survey.crs", e.0));
    }
    let described = |t: &Tile| {
        t.crs
            .as_ref()
            .map_or("undeclared".to_string(), |c| format!("{c:?}"))
    };
    let first = tiles[0].crs.clone().ok_or_else(|| {
        let why = match &tiles[0].crs_error {
            Some(e) => format!("{e}; set survey.crs to override it"),
            None => format!(
                "{} declares no CRS (no WKT or GeoTIFF keys): set survey.crs, e.g. \"EPSG:25830\"",
                tiles[0].path.display()
            ),
        };
        Error::config("survey.crs", why)
    })?;
    for t in &tiles[1..] {
        if t.crs.as_ref() != Some(&first) {
            return Err(Error::config(
                "survey.crs",
                format!(
                    "tiles are in different CRSs: {} is {first:?} but {} is {}; evroute refuses to mix them — reproject them to one CRS, or set survey.crs to force one",
                    tiles[0].path.display(),
                    t.path.display(),
                    t.crs_error.clone().unwrap_or_else(|| described(t))
                ),
            ));
        }
    }
    Ok(first)
}

/// Resolves the frame. Horizontal unit: a forced `survey.crs` uses its own
/// unit; otherwise a unit the file declares (GeoTIFF ProjLinearUnits, a
/// WKT `UNIT`) wins over the EPSG CRS's. Vertical unit: `survey.z_unit`,
/// else the file's declared vertical unit, else the horizontal one.
pub fn resolve(sv: &SurveyConfig, tiles: &[Tile]) -> Result<Frame> {
    let cloud = cloud_crs(sv, tiles)?;
    let forced = !sv.crs.eq_ignore_ascii_case("auto");
    let crs_m_per_unit = if cloud.is_geographic() {
        1.0
    } else {
        cloud.to_meter()
    };
    let z_forced = LinearUnit::from_key(&sv.z_unit);
    let units = tiles
        .iter()
        .map(|t| {
            let xy = match &t.declared.xy_unit {
                Some(u) if !forced && !cloud.is_geographic() => u.clone(),
                _ => LinearUnit::from_factor(crs_m_per_unit),
            };
            let (z, z_source) = match (&z_forced, &t.declared.z_unit) {
                (Some(u), _) => (u.clone(), "survey.z_unit"),
                (None, Some(u)) => (u.clone(), "declared by the file"),
                (None, None) if cloud.is_geographic() => (LinearUnit::metre(), "assumed"),
                (None, None) => (xy.clone(), "assumed as x, y"),
            };
            TileUnits { xy, z, z_source }
        })
        .collect();
    let work = if cloud.is_geographic() {
        let b = tiles[0].bounds;
        cloud
            .check_degrees(&[(b[0], b[1]), (b[2], b[3])])
            .map_err(|e| {
                Error::config(
                    "survey.crs",
                    format!("{}: header bounds: {}", tiles[0].path.display(), e.0),
                )
            })?;
        Crs::utm_for(0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]))
            .map_err(|e| Error::config("survey.crs", e.0))?
    } else {
        cloud.clone()
    };
    Ok(Frame {
        cloud,
        work,
        crs_m_per_unit,
        tiles: units,
    })
}

impl Frame {
    /// Tile `k`'s file coordinates into the working frame, in place.
    pub fn tile_to_work(&self, k: usize, pts: &mut [(f64, f64)]) -> Result<()> {
        if self.cloud.is_geographic() {
            return self
                .cloud
                .transform(&self.work, pts)
                .map_err(|e| Error::config("survey.crs", e.0));
        }
        let f = self.tiles[k].xy.m_per_unit;
        for p in pts.iter_mut() {
            *p = (p.0 * f, p.1 * f);
        }
        Ok(())
    }

    /// Points in the cloud CRS's own units into the working frame.
    pub fn crs_to_work(&self, pts: &mut [(f64, f64)]) -> Result<()> {
        if self.cloud.is_geographic() {
            return self
                .cloud
                .transform(&self.work, pts)
                .map_err(|e| Error::config("survey.crs", e.0));
        }
        for p in pts.iter_mut() {
            *p = (p.0 * self.crs_m_per_unit, p.1 * self.crs_m_per_unit);
        }
        Ok(())
    }

    /// Working-frame points to WGS 84 lon/lat, in place.
    pub fn work_to_wgs84(&self, pts: &mut [(f64, f64)]) -> Result<()> {
        let wgs =
            Crs::from_epsg(super::crs::WGS84).map_err(|e| Error::config("survey.crs", e.0))?;
        let from = if self.cloud.is_geographic() {
            &self.work
        } else {
            for p in pts.iter_mut() {
                *p = (p.0 / self.crs_m_per_unit, p.1 / self.crs_m_per_unit);
            }
            &self.cloud
        };
        from.transform(&wgs, pts)
            .map_err(|e| Error::config("survey.crs", e.0))
    }

    /// The EPSG code later stages read from ingest.json: the cloud's CRS
    /// (working coordinates = its coordinates × its own metres per unit).
    pub fn epsg(&self) -> u16 {
        self.work.epsg
    }

    /// The working CRS as the summary names it.
    pub fn label(&self) -> String {
        if self.crs_m_per_unit != 1.0 {
            format!("EPSG:{} (its units scaled to metres)", self.work.epsg)
        } else {
            format!("EPSG:{}", self.work.epsg)
        }
    }
}
