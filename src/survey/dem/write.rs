//! Writing a single-band GeoTIFF with the `tiff` crate's encoder: strips
//! or tiles, Float32/Float64/Int16/Int32/UInt16 samples, GDAL_NODATA, the
//! georeference as ModelTiepoint + ModelPixelScale (or a
//! ModelTransformation) and the GeoKeys of an EPSG CRS. `evroute synth`
//! writes its terrain with it; the tests write every layout the reader takes.

use std::io::Cursor;
use std::path::Path;

use tiff::encoder::TiffEncoder;
use tiff::tags::Tag;

use super::geotiff::RasterType;
use crate::error::{Error, Result};
use crate::io::atomic_write;

/// The samples, row-major from the first row (north for dy < 0).
#[derive(Debug, Clone, PartialEq)]
pub enum Samples {
    /// IEEE single.
    F32(Vec<f32>),
    /// IEEE double.
    F64(Vec<f64>),
    /// Signed 16-bit.
    I16(Vec<i16>),
    /// Signed 32-bit.
    I32(Vec<i32>),
    /// Unsigned 16-bit.
    U16(Vec<u16>),
}

impl Samples {
    fn len(&self) -> usize {
        match self {
            Samples::F32(v) => v.len(),
            Samples::F64(v) => v.len(),
            Samples::I16(v) => v.len(),
            Samples::I32(v) => v.len(),
            Samples::U16(v) => v.len(),
        }
    }

    /// (SampleFormat, BitsPerSample).
    fn format(&self) -> (u16, u16) {
        match self {
            Samples::F32(_) => (3, 32),
            Samples::F64(_) => (3, 64),
            Samples::I16(_) => (2, 16),
            Samples::I32(_) => (2, 32),
            Samples::U16(_) => (1, 16),
        }
    }

    /// Sample `i` in the machine's byte order (the encoder's), or zeros
    /// for padding (`None`).
    fn push_ne(&self, i: Option<usize>, out: &mut Vec<u8>) {
        match (self, i) {
            (Samples::F32(v), Some(i)) => out.extend(v[i].to_ne_bytes()),
            (Samples::F64(v), Some(i)) => out.extend(v[i].to_ne_bytes()),
            (Samples::I16(v), Some(i)) => out.extend(v[i].to_ne_bytes()),
            (Samples::I32(v), Some(i)) => out.extend(v[i].to_ne_bytes()),
            (Samples::U16(v), Some(i)) => out.extend(v[i].to_ne_bytes()),
            (s, None) => out.extend(std::iter::repeat_n(0u8, usize::from(s.format().1 / 8))),
        }
    }
}

/// Strips of `rows` rows, or tiles (sides multiples of 16, as TIFF asks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Strips of this many rows.
    Strips(u32),
    /// Tiles of width × height.
    Tiles(u32, u32),
}

/// Everything about the raster but its samples.
#[derive(Debug, Clone, PartialEq)]
pub struct GeoTiffSpec {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// x of the first sample (column 0, row 0), in the CRS's units.
    pub x0: f64,
    /// y of the first sample.
    pub y0: f64,
    /// x step per column.
    pub dx: f64,
    /// y step per row (negative: north up).
    pub dy: f64,
    /// RasterTypeGeoKey.
    pub raster_type: RasterType,
    /// ProjectedCSTypeGeoKey (or GeographicTypeGeoKey when `geographic`).
    pub epsg: Option<u16>,
    /// The CRS is geographic (degrees).
    pub geographic: bool,
    /// ProjLinearUnitsGeoKey (EPSG unit code), if written.
    pub xy_unit: Option<u16>,
    /// VerticalUnitsGeoKey (EPSG unit code), if written.
    pub z_unit: Option<u16>,
    /// GDAL_NODATA as written (e.g. "-9999").
    pub nodata: Option<String>,
    /// Strips or tiles.
    pub layout: Layout,
    /// Write a ModelTransformation instead of tiepoint + pixel scale.
    pub transformation: bool,
}

/// The GeoKeyDirectory of the spec: header, then (id, 0, 1, value) sorted by id.
fn geo_key_directory(s: &GeoTiffSpec) -> Vec<u16> {
    let raster = if s.raster_type == RasterType::PixelIsPoint {
        2
    } else {
        1
    };
    let mut keys: Vec<(u16, u16)> = vec![(1024, if s.geographic { 2 } else { 1 }), (1025, raster)];
    if let Some(e) = s.epsg {
        keys.push((if s.geographic { 2048 } else { 3072 }, e));
    }
    if let Some(u) = s.xy_unit {
        keys.push((3076, u));
    }
    if let Some(u) = s.z_unit {
        keys.push((4099, u));
    }
    keys.sort();
    let mut dir = vec![1, 1, 0, keys.len() as u16];
    for (id, v) in keys {
        dir.extend([id, 0, 1, v]);
    }
    dir
}

/// The raster's chunks as bytes: each strip's rows, or each tile padded
/// to its full size, row of tiles by row of tiles.
fn chunks(s: &GeoTiffSpec, samples: &Samples) -> Vec<Vec<u8>> {
    let (w, h) = (s.width as usize, s.height as usize);
    let (cw, ch) = match s.layout {
        Layout::Strips(rows) => (w, (rows as usize).clamp(1, h)),
        Layout::Tiles(tw, th) => (tw as usize, th as usize),
    };
    let mut out = Vec::new();
    for r0 in (0..h).step_by(ch) {
        for c0 in (0..w).step_by(cw) {
            let mut bytes = Vec::new();
            let rows = if matches!(s.layout, Layout::Strips(_)) {
                ch.min(h - r0)
            } else {
                ch
            };
            for r in r0..r0 + rows {
                for c in c0..c0 + cw {
                    let inside = r < h && c < w;
                    samples.push_ne(inside.then_some(r * w + c), &mut bytes);
                }
            }
            out.push(bytes);
        }
    }
    out
}

/// The GeoTIFF as bytes.
pub fn encode(s: &GeoTiffSpec, samples: &Samples) -> std::result::Result<Vec<u8>, String> {
    if samples.len() != (s.width as usize) * (s.height as usize) {
        return Err(format!(
            "{} samples for a {} × {} raster",
            samples.len(),
            s.width,
            s.height
        ));
    }
    let e = |e: tiff::TiffError| e.to_string();
    let mut buf = Cursor::new(Vec::new());
    {
        let mut enc = TiffEncoder::new(&mut buf).map_err(e)?;
        let mut dir = enc.image_directory().map_err(e)?;
        let (format, bits) = samples.format();
        let mut offsets = Vec::new();
        let mut counts = Vec::new();
        for c in chunks(s, samples) {
            offsets.push(dir.write_data(&c[..]).map_err(e)? as u32);
            counts.push(c.len() as u32);
        }
        dir.write_tag(Tag::ImageWidth, s.width).map_err(e)?;
        dir.write_tag(Tag::ImageLength, s.height).map_err(e)?;
        dir.write_tag(Tag::BitsPerSample, bits).map_err(e)?;
        dir.write_tag(Tag::Compression, 1u16).map_err(e)?;
        dir.write_tag(Tag::PhotometricInterpretation, 1u16)
            .map_err(e)?;
        dir.write_tag(Tag::SamplesPerPixel, 1u16).map_err(e)?;
        dir.write_tag(Tag::PlanarConfiguration, 1u16).map_err(e)?;
        dir.write_tag(Tag::SampleFormat, format).map_err(e)?;
        match s.layout {
            Layout::Strips(rows) => {
                dir.write_tag(Tag::RowsPerStrip, rows.clamp(1, s.height))
                    .map_err(e)?;
                dir.write_tag(Tag::StripOffsets, &offsets[..]).map_err(e)?;
                dir.write_tag(Tag::StripByteCounts, &counts[..])
                    .map_err(e)?;
            }
            Layout::Tiles(tw, th) => {
                dir.write_tag(Tag::TileWidth, tw).map_err(e)?;
                dir.write_tag(Tag::TileLength, th).map_err(e)?;
                dir.write_tag(Tag::TileOffsets, &offsets[..]).map_err(e)?;
                dir.write_tag(Tag::TileByteCounts, &counts[..]).map_err(e)?;
            }
        }
        // Raster (0, 0): the first pixel's corner (PixelIsArea) or its sample.
        let half = if s.raster_type == RasterType::PixelIsArea {
            0.5
        } else {
            0.0
        };
        let (x, y) = (s.x0 - half * s.dx, s.y0 - half * s.dy);
        if s.transformation {
            let m = [
                s.dx, 0.0, 0.0, x, 0.0, s.dy, 0.0, y, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ];
            dir.write_tag(Tag::ModelTransformationTag, &m[..])
                .map_err(e)?;
        } else {
            dir.write_tag(Tag::ModelPixelScaleTag, &[s.dx, -s.dy, 0.0][..])
                .map_err(e)?;
            dir.write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, x, y, 0.0][..])
                .map_err(e)?;
        }
        dir.write_tag(Tag::GeoKeyDirectoryTag, &geo_key_directory(s)[..])
            .map_err(e)?;
        if let Some(nd) = &s.nodata {
            dir.write_tag(Tag::GdalNodata, nd.as_str()).map_err(e)?;
        }
        dir.finish().map_err(e)?;
    }
    Ok(buf.into_inner())
}

/// Writes the GeoTIFF atomically.
pub fn write(path: &Path, s: &GeoTiffSpec, samples: &Samples) -> Result<()> {
    let bytes = encode(s, samples).map_err(|m| Error::Table {
        path: path.to_path_buf(),
        location: String::new(),
        message: format!("cannot encode the GeoTIFF: {m}"),
    })?;
    atomic_write(path, &bytes)
}
