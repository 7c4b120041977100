//! One GeoTIFF DTM opened for sampling: the TIFF structure through the
//! `tiff` crate, the GeoTIFF part (GeoKeyDirectory, ModelPixelScale,
//! ModelTiepoint, ModelTransformation, GDAL_NODATA) read here, and the
//! strips or tiles decoded only when a station needs them.
//!
//! Every check that can fail on a file a user brings names the file and
//! what is wrong; the decoder runs under a panic guard, so corrupt bytes
//! never end the process.

use std::collections::HashMap;
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::Tag;

use super::tags::{
    check_chunks, check_header, chunk_layout, geo_keys, georeference, guarded, nodata, required,
    sample_kind,
};
use crate::error::{Error, Result};
use crate::survey::units::{GeoKeys, GeoValue};

/// Largest raster side accepted (pixels): 2²⁰ is a 1 m DTM 1,000 km wide.
pub const MAX_SIDE: u32 = 1 << 20;
/// Largest decoded strip or tile (bytes).
pub const MAX_CHUNK_BYTES: usize = 256 << 20;
/// Decoded samples kept in memory per file before the cache is emptied.
const CACHE_SAMPLES: usize = 16 << 20;

/// The sample types a DTM may hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleKind {
    /// Unsigned 8-bit.
    U8,
    /// Unsigned 16-bit.
    U16,
    /// Unsigned 32-bit.
    U32,
    /// Signed 8-bit.
    I8,
    /// Signed 16-bit.
    I16,
    /// Signed 32-bit.
    I32,
    /// IEEE single.
    F32,
    /// IEEE double.
    F64,
}

impl SampleKind {
    /// From SampleFormat (1 uint, 2 int, 3 float) and BitsPerSample.
    pub(super) fn from_tags(format: u16, bits: u16) -> Option<SampleKind> {
        Some(match (format, bits) {
            (1, 8) => SampleKind::U8,
            (1, 16) => SampleKind::U16,
            (1, 32) => SampleKind::U32,
            (2, 8) => SampleKind::I8,
            (2, 16) => SampleKind::I16,
            (2, 32) => SampleKind::I32,
            (3, 32) => SampleKind::F32,
            (3, 64) => SampleKind::F64,
            _ => return None,
        })
    }

    /// True for the integer kinds (their values step by one unit).
    pub fn is_integer(self) -> bool {
        !matches!(self, SampleKind::F32 | SampleKind::F64)
    }
}

/// How a pixel's value relates to its position (RasterTypeGeoKey, 1025).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RasterType {
    /// 1, the default: a value is the cell's; raster (0, 0) is the first
    /// pixel's outer corner, its value sits at (0.5, 0.5).
    PixelIsArea,
    /// 2: a value is a point sample; raster (0, 0) is the first sample.
    PixelIsPoint,
}

/// The affine georeference of the pixel centres: the sample of column c,
/// row r lies at (x0 + c·dx, y0 + r·dy) in the file's CRS units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Georef {
    /// x of the first sample (column 0, row 0).
    pub x0: f64,
    /// y of the first sample.
    pub y0: f64,
    /// x step per column (may be negative).
    pub dx: f64,
    /// y step per row (negative for the usual north-up raster).
    pub dy: f64,
}

impl Georef {
    /// The fractional sample indices (column, row) of a point.
    pub fn to_index(&self, x: f64, y: f64) -> (f64, f64) {
        ((x - self.x0) / self.dx, (y - self.y0) / self.dy)
    }

    /// The position of sample (c, r).
    pub fn at(&self, c: f64, r: f64) -> (f64, f64) {
        (self.x0 + c * self.dx, self.y0 + r * self.dy)
    }
}

/// An open DTM file.
pub struct DemFile {
    /// The file.
    pub path: PathBuf,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Where the samples are.
    pub georef: Georef,
    /// PixelIsArea or PixelIsPoint.
    pub raster_type: RasterType,
    /// Sample type.
    pub sample: SampleKind,
    /// GDAL_NODATA (tag 42113), if set.
    pub nodata: Option<f64>,
    /// The GeoKeys (CRS and units: [`crate::survey::units::from_geotiff`]).
    pub keys: GeoKeys,
    /// "strips" or "tiles", for messages and docs.
    pub layout: &'static str,
    chunk_w: u32,
    chunk_h: u32,
    across: u32,
    decoder: Decoder<BufReader<File>>,
    cache: HashMap<u32, Vec<f64>>,
}

/// An error about a DTM file.
pub fn dem_err(path: &Path, message: impl Into<String>) -> Error {
    Error::Table {
        path: path.to_path_buf(),
        location: String::new(),
        message: message.into(),
    }
}

impl DemFile {
    /// Opens a GeoTIFF DTM: the TIFF header and first image directory, the
    /// sample type, the layout and where every strip or tile lies (inside
    /// the file), the georeferencing and the GeoKeys. No sample is decoded.
    pub fn open(path: &Path) -> Result<DemFile> {
        let file = File::open(path).map_err(|e| Error::io(path, e))?;
        let file_len = file.metadata().map_err(|e| Error::io(path, e))?.len();
        check_header(path, &file, file_len)?;
        let mut limits = Limits::default();
        limits.decoding_buffer_size = MAX_CHUNK_BYTES;
        let mut dec = match guarded(|| Decoder::new(BufReader::new(file))) {
            Ok(Ok(d)) => d.with_limits(limits),
            Ok(Err(e)) => {
                return Err(dem_err(
                    path,
                    format!("not a readable TIFF ({e}): a DTM must be a GeoTIFF (.tif)"),
                ));
            }
            Err(m) => return Err(dem_err(path, format!("not a readable TIFF: {m}"))),
        };
        let width = required(path, &mut dec, Tag::ImageWidth, "ImageWidth")?;
        let height = required(path, &mut dec, Tag::ImageLength, "ImageLength")?;
        if width == 0 || height == 0 || width > u64::from(MAX_SIDE) || height > u64::from(MAX_SIDE)
        {
            return Err(dem_err(
                path,
                format!(
                    "the image is {width} × {height} pixels: an absurd size for a DTM (each side must be 1 to {MAX_SIDE}); the header is corrupt"
                ),
            ));
        }
        let (width, height) = (width as u32, height as u32);
        let sample = sample_kind(path, &mut dec)?;
        let (layout, chunk_w, chunk_h) = chunk_layout(path, &mut dec, width, height)?;
        check_chunks(path, &mut dec, layout, file_len)?;
        let keys = geo_keys(path, &mut dec)?;
        let raster_type = match keys.get(&1025) {
            None | Some(GeoValue::Short(1)) => RasterType::PixelIsArea,
            Some(GeoValue::Short(2)) => RasterType::PixelIsPoint,
            Some(other) => {
                return Err(dem_err(
                    path,
                    format!(
                        "RasterTypeGeoKey (1025) is {other:?}: expected 1 (PixelIsArea) or 2 (PixelIsPoint)"
                    ),
                ));
            }
        };
        let georef = georeference(path, &mut dec, raster_type)?;
        let nodata = nodata(path, &mut dec)?;
        Ok(DemFile {
            path: path.to_path_buf(),
            width,
            height,
            georef,
            raster_type,
            sample,
            nodata,
            keys,
            layout,
            chunk_w,
            chunk_h,
            across: width.div_ceil(chunk_w),
            decoder: dec,
            cache: HashMap::new(),
        })
    }

    /// The sample of column `c`, row `r` in file units: None where it is
    /// nodata (GDAL_NODATA, or NaN) or outside the raster.
    pub fn value(&mut self, c: i64, r: i64) -> Result<Option<f64>> {
        if c < 0 || r < 0 || c >= i64::from(self.width) || r >= i64::from(self.height) {
            return Ok(None);
        }
        let (c, r) = (c as u32, r as u32);
        let index = (r / self.chunk_h) * self.across + c / self.chunk_w;
        if !self.cache.contains_key(&index) {
            if self.cache.len() * (self.chunk_w as usize) * (self.chunk_h as usize) > CACHE_SAMPLES
            {
                self.cache.clear();
            }
            let chunk = self.decode(index)?;
            self.cache.insert(index, chunk);
        }
        let chunk = &self.cache[&index];
        let data_w = self
            .chunk_w
            .min(self.width - (c / self.chunk_w) * self.chunk_w);
        let at = ((r % self.chunk_h) * data_w + c % self.chunk_w) as usize;
        let v = chunk.get(at).copied().unwrap_or(f64::NAN);
        Ok(v.is_finite().then_some(v))
    }

    /// Decodes strip or tile `index` into f64 with nodata as NaN.
    fn decode(&mut self, index: u32) -> Result<Vec<f64>> {
        let what = if self.layout == "tiles" {
            "tile"
        } else {
            "strip"
        };
        let dec = &mut self.decoder;
        let result = match guarded(|| dec.read_chunk(index)) {
            Ok(Ok(r)) => r,
            Ok(Err(e)) => {
                return Err(dem_err(
                    &self.path,
                    format!(
                        "{what} {index} cannot be decoded ({e}): the file is truncated or corrupt"
                    ),
                ));
            }
            Err(m) => return Err(dem_err(&self.path, format!("{what} {index}: {m}"))),
        };
        let mut out = to_f64(result, self.sample).ok_or_else(|| {
            dem_err(
                &self.path,
                format!(
                    "{what} {index} decoded to a sample type other than the header's {:?}",
                    self.sample
                ),
            )
        })?;
        if let Some(nd) = self.nodata {
            // A Float32 raster's nodata is compared at single precision (GDAL
            // writes e.g. -3.4028234663852886e+38 for f32::MIN).
            let nd = if self.sample == SampleKind::F32 {
                f64::from(nd as f32)
            } else {
                nd
            };
            for v in &mut out {
                if *v == nd {
                    *v = f64::NAN;
                }
            }
        }
        Ok(out)
    }
}

/// Decoded samples as f64, if of the expected type.
fn to_f64(r: DecodingResult, kind: SampleKind) -> Option<Vec<f64>> {
    Some(match (r, kind) {
        (DecodingResult::U8(v), SampleKind::U8) => v.into_iter().map(f64::from).collect(),
        (DecodingResult::U16(v), SampleKind::U16) => v.into_iter().map(f64::from).collect(),
        (DecodingResult::U32(v), SampleKind::U32) => v.into_iter().map(f64::from).collect(),
        (DecodingResult::I8(v), SampleKind::I8) => v.into_iter().map(f64::from).collect(),
        (DecodingResult::I16(v), SampleKind::I16) => v.into_iter().map(f64::from).collect(),
        (DecodingResult::I32(v), SampleKind::I32) => v.into_iter().map(f64::from).collect(),
        (DecodingResult::F32(v), SampleKind::F32) => v.into_iter().map(f64::from).collect(),
        (DecodingResult::F64(v), SampleKind::F64) => v,
        _ => return None,
    })
}
