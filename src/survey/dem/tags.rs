//! The GeoTIFF directory of a DTM read and checked: the header, the
//! sample type, the strip or tile layout, GeoKeys, georeferencing and
//! nodata. Each check names what is wrong, for [`super::geotiff::DemFile::open`].

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use tiff::decoder::Decoder;
use tiff::tags::Tag;

use super::geotiff::{Georef, MAX_CHUNK_BYTES, MAX_SIDE, RasterType, SampleKind, dem_err};
use crate::error::{Error, Result};
use crate::survey::units::{GeoKeys, GeoValue};

/// The decoder a DTM is read with.
pub(super) type Dec = Decoder<BufReader<File>>;

/// Runs a step of the TIFF decoder; a panic inside it on corrupt bytes
/// comes back as `Err` with its message. Shares the LAS decoders' guard, so
/// the binary's panic hook stays quiet about a panic that becomes an error.
pub(super) fn guarded<T>(f: impl FnOnce() -> T) -> std::result::Result<T, String> {
    crate::survey::las::guard_decoder(f)
        .map_err(|m| m.replacen("the LAS/LAZ decoder", "the TIFF decoder", 1))
}

/// A tag's value through the guarded decoder: None when absent, an error
/// naming the tag when present and unreadable.
pub(super) fn tag_value(
    path: &Path,
    dec: &mut Dec,
    tag: Tag,
    name: &str,
) -> Result<Option<tiff::decoder::ifd::Value>> {
    match guarded(|| dec.find_tag(tag)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(dem_err(path, format!("the {name} tag is unreadable: {e}"))),
        Err(m) => Err(dem_err(path, format!("the {name} tag: {m}"))),
    }
}

pub(super) fn doubles(
    path: &Path,
    dec: &mut Dec,
    tag: Tag,
    name: &str,
) -> Result<Option<Vec<f64>>> {
    let Some(v) = tag_value(path, dec, tag, name)? else {
        return Ok(None);
    };
    v.into_f64_vec().map(Some).map_err(|e| {
        dem_err(
            path,
            format!("the {name} tag is not a list of doubles: {e}"),
        )
    })
}

pub(super) fn unsigned(
    path: &Path,
    dec: &mut Dec,
    tag: Tag,
    name: &str,
) -> Result<Option<Vec<u64>>> {
    let Some(v) = tag_value(path, dec, tag, name)? else {
        return Ok(None);
    };
    v.into_u64_vec().map(Some).map_err(|e| {
        dem_err(
            path,
            format!("the {name} tag is not a list of integers: {e}"),
        )
    })
}

/// One unsigned tag that must be present.
pub(super) fn required(path: &Path, dec: &mut Dec, tag: Tag, name: &str) -> Result<u64> {
    unsigned(path, dec, tag, name)?
        .and_then(|v| v.first().copied())
        .ok_or_else(|| dem_err(path, format!("no {name} tag: not a valid TIFF image")))
}

/// The 8-byte TIFF header: byte order, magic 42 (43: BigTIFF), and the
/// first directory's offset (bytes 4–7) inside the file.
pub(super) fn check_header(path: &Path, file: &File, file_len: u64) -> Result<()> {
    use std::io::{Read, Seek};
    let mut head = [0u8; 8];
    let mut r = file;
    let read = r.read_exact(&mut head);
    r.rewind().map_err(|e| Error::io(path, e))?;
    if read.is_err() {
        return Err(dem_err(
            path,
            format!("{file_len} bytes: too short for a TIFF header (8 bytes)"),
        ));
    }
    let little = match &head[..2] {
        b"II" => true,
        b"MM" => false,
        _ => {
            return Err(dem_err(
                path,
                "bytes 0-1 are not \"II\" or \"MM\": not a TIFF (a DTM must be a GeoTIFF)",
            ));
        }
    };
    let word = |b: [u8; 2]| {
        if little {
            u16::from_le_bytes(b)
        } else {
            u16::from_be_bytes(b)
        }
    };
    let magic = word([head[2], head[3]]);
    if magic == 43 {
        return Ok(()); // BigTIFF: its 8-byte offset is the decoder's to check.
    }
    if magic != 42 {
        return Err(dem_err(
            path,
            format!("bytes 2-3 hold {magic}, not the TIFF magic number 42"),
        ));
    }
    let b4 = [head[4], head[5], head[6], head[7]];
    let ifd = u64::from(if little {
        u32::from_le_bytes(b4)
    } else {
        u32::from_be_bytes(b4)
    });
    if ifd + 2 > file_len {
        return Err(dem_err(
            path,
            format!(
                "truncated: byte 4 puts the image directory at byte {ifd}, past the end of the file (byte {file_len})"
            ),
        ));
    }
    Ok(())
}

/// One band of a supported sample type.
pub(super) fn sample_kind(path: &Path, dec: &mut Dec) -> Result<SampleKind> {
    let bands = unsigned(path, dec, Tag::SamplesPerPixel, "SamplesPerPixel")?
        .and_then(|v| v.first().copied())
        .unwrap_or(1);
    if bands != 1 {
        return Err(dem_err(
            path,
            format!(
                "{bands} samples per pixel: a DTM has one band of elevations (extract it first, e.g. `gdal_translate -b 1`)"
            ),
        ));
    }
    let bits = unsigned(path, dec, Tag::BitsPerSample, "BitsPerSample")?
        .and_then(|v| v.first().copied())
        .unwrap_or(1);
    let format = unsigned(path, dec, Tag::SampleFormat, "SampleFormat")?
        .and_then(|v| v.first().copied())
        .unwrap_or(1);
    let (f16, b16) = (
        u16::try_from(format).unwrap_or(0),
        u16::try_from(bits).unwrap_or(0),
    );
    SampleKind::from_tags(f16, b16).ok_or_else(|| {
        let name = match format {
            1 => "unsigned integer",
            2 => "signed integer",
            3 => "floating point",
            4 => "undefined",
            5 => "complex integer",
            6 => "complex floating point",
            _ => "an unknown sample format",
        };
        dem_err(
            path,
            format!(
                "unsupported samples: SampleFormat {format} ({name}) of {bits} bits; a DTM must be Float32, Float64, Int16, Int32, UInt16 (or 8-bit / UInt32)"
            ),
        )
    })
}

/// ("strips" | "tiles", chunk width, chunk height), checked.
pub(super) fn chunk_layout(
    path: &Path,
    dec: &mut Dec,
    width: u32,
    height: u32,
) -> Result<(&'static str, u32, u32)> {
    let tw = unsigned(path, dec, Tag::TileWidth, "TileWidth")?.and_then(|v| v.first().copied());
    let th = unsigned(path, dec, Tag::TileLength, "TileLength")?.and_then(|v| v.first().copied());
    let (layout, w, h) = match (tw, th) {
        (Some(w), Some(h)) => ("tiles", w, h),
        (None, None) => {
            let rows = unsigned(path, dec, Tag::RowsPerStrip, "RowsPerStrip")?
                .and_then(|v| v.first().copied())
                .unwrap_or(u64::from(height));
            ("strips", u64::from(width), rows.min(u64::from(height)))
        }
        _ => {
            return Err(dem_err(
                path,
                "TileWidth without TileLength (or the reverse): the tile layout is corrupt",
            ));
        }
    };
    if w == 0
        || h == 0
        || w > u64::from(MAX_SIDE)
        || h > u64::from(MAX_SIDE)
        || w * h * 8 > MAX_CHUNK_BYTES as u64
    {
        return Err(dem_err(
            path,
            format!(
                "{layout} of {w} × {h} pixels: an absurd chunk size (at most {} MiB decoded); the header is corrupt",
                MAX_CHUNK_BYTES >> 20
            ),
        ));
    }
    Ok((layout, w as u32, h as u32))
}

/// Every strip or tile inside the file; names the first that is not.
pub(super) fn check_chunks(path: &Path, dec: &mut Dec, layout: &str, file_len: u64) -> Result<()> {
    let (off_tag, len_tag, what) = if layout == "tiles" {
        (Tag::TileOffsets, Tag::TileByteCounts, "tile")
    } else {
        (Tag::StripOffsets, Tag::StripByteCounts, "strip")
    };
    let offsets = unsigned(path, dec, off_tag, &format!("{what} offsets"))?.ok_or_else(|| {
        dem_err(
            path,
            format!("no {what} offsets: the image data cannot be found"),
        )
    })?;
    let counts =
        unsigned(path, dec, len_tag, &format!("{what} byte counts"))?.ok_or_else(|| {
            dem_err(
                path,
                format!("no {what} byte counts: the image data cannot be found"),
            )
        })?;
    let chunks = match guarded(|| {
        if layout == "tiles" {
            dec.tile_count()
        } else {
            dec.strip_count()
        }
    }) {
        Ok(Ok(n)) => n as usize,
        Ok(Err(e)) => return Err(dem_err(path, format!("the {what} layout is corrupt: {e}"))),
        Err(m) => return Err(dem_err(path, format!("the {what} layout: {m}"))),
    };
    if offsets.len() < chunks || counts.len() < chunks {
        return Err(dem_err(
            path,
            format!(
                "the image needs {chunks} {what}s but the file lists {} offsets and {} byte counts: it is corrupt",
                offsets.len(),
                counts.len()
            ),
        ));
    }
    for (k, (&o, &n)) in offsets.iter().zip(&counts).take(chunks).enumerate() {
        if o.checked_add(n).is_none_or(|end| end > file_len) {
            return Err(dem_err(
                path,
                format!(
                    "truncated: {what} {k} runs from byte {o} for {n} bytes, past the end of the file (byte {file_len})"
                ),
            ));
        }
    }
    Ok(())
}

/// The GeoKeyDirectory (34735) with its double (34736) and ASCII (34737)
/// parameters: header (version, revision, minor, count), then per key
/// (id, location, count, value or offset).
pub(super) fn geo_keys(path: &Path, dec: &mut Dec) -> Result<GeoKeys> {
    let Some(dir) = unsigned(path, dec, Tag::GeoKeyDirectoryTag, "GeoKeyDirectory")? else {
        return Ok(GeoKeys::new());
    };
    let dbl = doubles(path, dec, Tag::GeoDoubleParamsTag, "GeoDoubleParams")?.unwrap_or_default();
    let ascii = match tag_value(path, dec, Tag::GeoAsciiParamsTag, "GeoAsciiParams")? {
        Some(v) => v.into_string().unwrap_or_default(),
        None => String::new(),
    };
    let bad = |m: String| {
        dem_err(
            path,
            format!("the GeoKeyDirectory (tag 34735) is corrupt: {m}"),
        )
    };
    if dir.len() < 4 {
        return Err(bad(format!(
            "{} values, fewer than its 4-value header",
            dir.len()
        )));
    }
    let n = dir[3] as usize;
    if dir.len() < 4 + 4 * n {
        return Err(bad(format!(
            "it announces {n} keys but holds {} values (needs {})",
            dir.len(),
            4 + 4 * n
        )));
    }
    let mut keys = GeoKeys::new();
    for k in 0..n {
        let e = &dir[4 + 4 * k..8 + 4 * k];
        let (id, loc, count, value) = (e[0] as u16, e[1], e[2] as usize, e[3] as usize);
        let v =
            match loc {
                0 => GeoValue::Short(e[3] as u16),
                34736 => GeoValue::Doubles(
                    dbl.get(value..value.saturating_add(count))
                        .ok_or_else(|| {
                            bad(format!(
                                "key {id} points at doubles {value}..{} of {}",
                                value.saturating_add(count),
                                dbl.len()
                            ))
                        })?
                        .to_vec(),
                ),
                34737 => GeoValue::Text(
                    ascii
                        .get(value..value.saturating_add(count))
                        .unwrap_or("")
                        .trim_end_matches(['|', '\0'])
                        .to_string(),
                ),
                34735 => GeoValue::Short(*dir.get(value).ok_or_else(|| {
                    bad(format!("key {id} points at value {value} of {}", dir.len()))
                })? as u16),
                other => {
                    return Err(bad(format!(
                        "key {id} is stored in tag {other}, not a GeoTIFF parameter tag"
                    )));
                }
            };
        keys.insert(id, v);
    }
    Ok(keys)
}

/// The pixel-centre georeference from ModelTransformation, else
/// ModelTiepoint + ModelPixelScale.
pub(super) fn georeference(path: &Path, dec: &mut Dec, rt: RasterType) -> Result<Georef> {
    // PixelIsArea: raster (0, 0) is the first pixel's corner, its sample at
    // (0.5, 0.5); PixelIsPoint: (0, 0) is the sample itself.
    let half = if rt == RasterType::PixelIsArea {
        0.5
    } else {
        0.0
    };
    let (x_at_0, y_at_0, dx, dy) = if let Some(m) = doubles(
        path,
        dec,
        Tag::ModelTransformationTag,
        "ModelTransformation",
    )? {
        if m.len() < 16 {
            return Err(dem_err(
                path,
                format!(
                    "ModelTransformation (tag 34264) has {} values, not 16",
                    m.len()
                ),
            ));
        }
        // x = m0·i + m1·j + m3, y = m4·i + m5·j + m7.
        if m[1] != 0.0 || m[4] != 0.0 {
            return Err(dem_err(
                path,
                format!(
                    "ModelTransformation (tag 34264) rotates or shears the raster ({}, {}): unsupported; warp it north-up first (`gdalwarp in.tif out.tif`)",
                    m[1], m[4]
                ),
            ));
        }
        (m[3], m[7], m[0], m[5])
    } else {
        let scale = doubles(path, dec, Tag::ModelPixelScaleTag, "ModelPixelScale")?;
        let tie = doubles(path, dec, Tag::ModelTiepointTag, "ModelTiepoint")?;
        let (Some(s), Some(t)) = (scale, tie) else {
            return Err(dem_err(
                path,
                "missing georeferencing: no ModelTransformation and no ModelTiepoint + ModelPixelScale; the TIFF is a plain image, not a GeoTIFF (georeference it, e.g. `gdal_translate -a_ullr ulx uly lrx lry -a_srs EPSG:25830`)",
            ));
        };
        if s.len() < 2 || t.len() < 6 {
            return Err(dem_err(
                path,
                format!(
                    "ModelPixelScale has {} values (needs 3) or ModelTiepoint {} (needs 6)",
                    s.len(),
                    t.len()
                ),
            ));
        }
        // Raster (I, J) is at model (X, Y); y grows down the rows.
        (t[3] - t[0] * s[0], t[4] + t[1] * s[1], s[0], -s[1])
    };
    let ok = |v: f64| v.is_finite() && v.abs() < 1e12;
    if !(ok(x_at_0) && ok(y_at_0) && ok(dx) && ok(dy)) || dx == 0.0 || dy == 0.0 {
        return Err(dem_err(
            path,
            format!(
                "the georeferencing gives origin ({x_at_0}, {y_at_0}) and pixel size ({dx}, {dy}): not a usable grid (finite, non-zero pixel size expected)"
            ),
        ));
    }
    Ok(Georef {
        x0: x_at_0 + half * dx,
        y0: y_at_0 + half * dy,
        dx,
        dy,
    })
}

/// GDAL_NODATA (42113): ASCII, e.g. "-9999" or "nan".
pub(super) fn nodata(path: &Path, dec: &mut Dec) -> Result<Option<f64>> {
    let Some(v) = tag_value(path, dec, Tag::GdalNodata, "GDAL_NODATA")? else {
        return Ok(None);
    };
    let text = v.into_string().unwrap_or_default();
    let t = text.trim().trim_end_matches('\0');
    if t.is_empty() {
        return Ok(None);
    }
    t.parse::<f64>().map(Some).map_err(|_| {
        dem_err(
            path,
            format!("GDAL_NODATA (tag 42113) is \"{t}\", not a number"),
        )
    })
}
