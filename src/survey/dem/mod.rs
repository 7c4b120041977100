//! Gridded terrain models (GeoTIFF DTMs, `survey.dem`): the drape where the
//! point clouds have no ground, or everywhere when there is no cloud.
//!
//! * [`geotiff`] — one file: TIFF structure (the `tiff` crate), GeoKeys,
//!   georeferencing, nodata, strips and tiles decoded on demand;
//! * `tags` — its directory read and checked (layout, GeoKeys, georeference);
//! * [`sample`] — bilinear interpolation over a mosaic of files and its
//!   error bound;
//! * [`write`] — GeoTIFF output (`evroute synth`'s DTM, tests).
//!
//! A station on the DTM gets z by bilinear interpolation and
//! z_std = √(σ_dtm² + q²/12 + b²): σ_dtm the DTM's stated vertical accuracy
//! (`survey.dem_accuracy_m`), q the step of integer samples (one unit; 0
//! for floating point), b the interpolation error bound for the local
//! curvature ([`sample::sample`]). A station on nodata or outside every file
//! stays uncovered.

pub mod geotiff;
pub mod sample;
mod tags;
pub mod write;

use std::path::PathBuf;

use geotiff::{DemFile, dem_err};
use sample::Scale;

use super::crs::Crs;
use super::drape::{Station, Support};
use super::frame::{Frame, TileUnits};
use super::units::{self, LinearUnit};
use crate::config::SurveyConfig;
use crate::error::{Error, Result};

/// The DTM files of `survey.dem`, in one CRS.
pub struct Dem {
    /// The files, in the order of `survey.dem` (globs sorted).
    pub files: Vec<DemFile>,
    /// Their horizontal CRS.
    pub crs: Crs,
    /// Units of each file.
    pub units: Vec<TileUnits>,
    scales: Vec<Scale>,
    accuracy_m: f64,
}

/// What the DTM did in a drape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DemCounts {
    /// Files read.
    pub files: usize,
    /// Stations draped on the DTM.
    pub stations: usize,
    /// Stations that needed it (no trusted cloud plane) and found nodata or
    /// no file there.
    pub uncovered: usize,
}

/// The paths of `survey.dem` (paths or globs), as `survey.point_clouds`'.
pub fn expand(patterns: &[String]) -> Result<Vec<PathBuf>> {
    super::las::expand(patterns).map_err(|e| match e {
        Error::ConfigValue { message, .. } => Error::config(
            "survey.dem",
            message.replace(
                "run `evroute synth` to make a synthetic survey, or point survey.point_clouds at your tiles",
                "point survey.dem at your GeoTIFF DTMs, e.g. [\"dtm/*.tif\"]",
            ),
        ),
        other => other,
    })
}

impl Dem {
    /// Opens the files of `survey.dem`; None when the key is empty.
    pub fn open(sv: &SurveyConfig) -> Result<Option<Dem>> {
        if sv.dem.is_empty() {
            return Ok(None);
        }
        let paths = expand(&sv.dem)?;
        let mut files = Vec::with_capacity(paths.len());
        for p in &paths {
            files.push(DemFile::open(p)?);
        }
        let crs = mosaic_crs(sv, &files)?;
        let forced = !sv.crs.eq_ignore_ascii_case("auto");
        let mut units = Vec::new();
        let mut scales = Vec::new();
        for f in &files {
            let declared = units::from_geotiff(&f.keys).map_err(|e| {
                Error::config("survey.crs", format!("{}: {}", f.path.display(), e.0))
            })?;
            let u = file_units(sv, &crs, forced, &declared);
            let native_m = if crs.is_geographic() {
                1.0
            } else {
                crs.to_meter()
            };
            scales.push(Scale {
                file_per_native: if crs.is_geographic() {
                    1.0
                } else {
                    native_m / u.xy.m_per_unit
                },
                z_m: u.z.m_per_unit,
                quantum_m: if f.sample.is_integer() {
                    u.z.m_per_unit
                } else {
                    0.0
                },
            });
            units.push(u);
        }
        Ok(Some(Dem {
            files,
            crs,
            units,
            scales,
            accuracy_m: sv.dem_accuracy_m,
        }))
    }

    /// The working frame of a run with no point cloud: the DTM's CRS (its
    /// units scaled to metres), or the UTM zone of its centre when it is
    /// geographic.
    pub fn frame(&self) -> Result<Frame> {
        let cloud = self.crs.clone();
        let geographic = cloud.is_geographic();
        let work = if geographic {
            let f = &self.files[0];
            let (lon, lat) = f
                .georef
                .at(0.5 * f64::from(f.width), 0.5 * f64::from(f.height));
            Crs::utm_for(lon, lat).map_err(|e| {
                Error::config("survey.crs", format!("{}: {}", f.path.display(), e.0))
            })?
        } else {
            cloud.clone()
        };
        Ok(Frame {
            crs_m_per_unit: if geographic { 1.0 } else { cloud.to_meter() },
            cloud,
            work,
            tiles: self.units.clone(),
        })
    }

    /// Drapes on the DTM every station the cloud left without a trusted
    /// plane (`filled`); the others keep theirs. Stations the DTM covers
    /// become `Support::Dem`, unflagged; the rest stay as they were, for
    /// [`super::drape::fill_gaps`] to interpolate and flag. Stations off
    /// the road's level (`Support::OffLevel`: a deck the cloud lost over
    /// its valley) are left to the fill: a bare-earth DTM has the valley
    /// floor there, not the road.
    pub fn drape_uncovered(
        &mut self,
        frame: &Frame,
        stations: &mut [Station],
    ) -> Result<DemCounts> {
        let need: Vec<usize> = (0..stations.len())
            .filter(|&i| stations[i].filled && stations[i].support != Support::OffLevel)
            .collect();
        let mut pts: Vec<(f64, f64)> = need
            .iter()
            .map(|&i| (stations[i].x, stations[i].y))
            .collect();
        self.work_to_native(frame, &mut pts)?;
        let mut counts = DemCounts {
            files: self.files.len(),
            ..DemCounts::default()
        };
        for (&i, &p) in need.iter().zip(&pts) {
            let Some(s) = sample::sample(&mut self.files, &self.scales, p)? else {
                counts.uncovered += 1;
                continue;
            };
            let q = self.scales[s.file].quantum_m;
            let st = &mut stations[i];
            st.z_m = s.z_m;
            st.z_std_m = self.z_std(q, s.bound_m);
            st.n_points = 0;
            st.filled = false;
            st.support = Support::Dem;
            counts.stations += 1;
        }
        Ok(counts)
    }

    /// The DTM at a point in its CRS's native units: (z, z_std) in metres,
    /// or None where it has no data (nodata, outside every file).
    pub fn at(&mut self, x: f64, y: f64) -> Result<Option<(f64, f64)>> {
        Ok(
            sample::sample(&mut self.files, &self.scales, (x, y))?.map(|s| {
                let q = self.scales[s.file].quantum_m;
                (s.z_m, self.z_std(q, s.bound_m))
            }),
        )
    }

    /// z_std = √(σ_dtm² + q²/12 + b²): the stated accuracy, the rounding of
    /// integer samples (uniform over one step q) and the interpolation bound.
    fn z_std(&self, quantum_m: f64, bound_m: f64) -> f64 {
        (self.accuracy_m.powi(2) + quantum_m * quantum_m / 12.0 + bound_m.powi(2)).sqrt()
    }

    /// Working-frame points to the DTM CRS's native units (metres or feet
    /// as its EPSG definition says; degrees when geographic).
    fn work_to_native(&self, frame: &Frame, pts: &mut [(f64, f64)]) -> Result<()> {
        let from = if frame.cloud.is_geographic() {
            &frame.work
        } else {
            &frame.cloud
        };
        for p in pts.iter_mut() {
            *p = (p.0 / frame.crs_m_per_unit, p.1 / frame.crs_m_per_unit);
        }
        from.transform(&self.crs, pts).map_err(|e| {
            Error::config(
                "survey.dem",
                format!(
                    "the stations cannot be placed on the DTM ({:?}): {}",
                    self.crs, e.0
                ),
            )
        })
    }
}

/// The DTM's CRS: `survey.crs` when set, else the files' GeoKeys (all the same).
fn mosaic_crs(sv: &SurveyConfig, files: &[DemFile]) -> Result<Crs> {
    if !sv.crs.eq_ignore_ascii_case("auto") {
        return Crs::parse(&sv.crs).map_err(|e| Error::config("survey.crs", e.0));
    }
    let mut first: Option<Crs> = None;
    for f in files {
        let declared = units::from_geotiff(&f.keys).map_err(|e| {
            Error::config(
                "survey.crs",
                format!(
                    "{}: {}; set survey.crs to override it",
                    f.path.display(),
                    e.0
                ),
            )
        })?;
        let Some(c) = declared.crs else {
            return Err(Error::config(
                "survey.crs",
                format!(
                    "{} declares no CRS (no ProjectedCSTypeGeoKey or GeographicTypeGeoKey): set survey.crs, e.g. \"EPSG:25830\"",
                    f.path.display()
                ),
            ));
        };
        match &first {
            None => first = Some(c),
            Some(a) if *a != c => {
                return Err(Error::config(
                    "survey.crs",
                    format!(
                        "DTM files are in different CRSs: {} is {a:?} but {} is {c:?}; reproject them to one CRS (gdalwarp -t_srs), or set survey.crs to force one",
                        files[0].path.display(),
                        f.path.display()
                    ),
                ));
            }
            Some(_) => {}
        }
    }
    first.ok_or_else(|| dem_err(&files[0].path, "no DTM file"))
}

/// A file's units, by the rules of the point clouds' ([`super::frame::resolve`]).
fn file_units(sv: &SurveyConfig, crs: &Crs, forced: bool, declared: &units::Declared) -> TileUnits {
    let native = if crs.is_geographic() {
        1.0
    } else {
        crs.to_meter()
    };
    let xy = match &declared.xy_unit {
        Some(u) if !forced && !crs.is_geographic() => u.clone(),
        _ => LinearUnit::from_factor(native),
    };
    let (z, z_source) = match (LinearUnit::from_key(&sv.z_unit), &declared.z_unit) {
        (Some(u), _) => (u, "survey.z_unit"),
        (None, Some(u)) => (u.clone(), "declared by the file"),
        (None, None) if crs.is_geographic() => (LinearUnit::metre(), "assumed"),
        (None, None) => (xy.clone(), "assumed as x, y"),
    };
    TileUnits { xy, z, z_source }
}
