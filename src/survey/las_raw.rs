//! The raw layer of a LAS/LAZ file: what its bytes say, checked before the
//! `las` and `laz` crates see them.
//!
//! Those crates trust the counts and sizes they read: a corrupt LAZ chunk
//! table count makes them allocate up to 64 GiB (the process aborts, which no
//! error handling can catch), a laszip VLR whose item sizes disagree with the
//! header's record length trips an assertion in the decompressor, an EVLR
//! length of 2⁶⁴ − 1 asks for that many bytes. Every such field is checked
//! here against the file's size, and a lie is an error that names the byte.

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use crate::error::{Error, Result};
use crate::survey::read::laz_table::{LazChunks, check_laz};

/// What the public header bytes say (LAS 1.0–1.4 common part).
#[derive(Debug, Clone, PartialEq)]
pub struct RawHeader {
    /// Major, minor version.
    pub version: (u8, u8),
    /// Header size (bytes).
    pub header_size: u16,
    /// Offset to the point records (bytes).
    pub offset_to_points: u32,
    /// Number of VLRs.
    pub number_of_vlrs: u32,
    /// Point data format id (compression bits removed).
    pub point_format: u8,
    /// LAZ compression bit set.
    pub compressed: bool,
    /// Bytes per point record.
    pub record_length: u16,
    /// Point count (the 1.4 64-bit count when present and larger).
    pub number_of_points: u64,
    /// File size (bytes).
    pub file_length: u64,
}

/// Largest decompressed LAZ chunk accepted (bytes). Writers use 50,000
/// points a chunk (1.7–3.4 MB); this allows 20 times the largest seen while
/// keeping a corrupt chunk size from asking for more memory than the machine has.
pub const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// The error for a file whose bytes are at fault.
pub(crate) fn tile_err(path: &Path, message: String) -> Error {
    Error::Table {
        path: path.to_path_buf(),
        location: String::new(),
        message,
    }
}

pub(crate) fn u16_at(b: &[u8], o: usize) -> u16 {
    u16::from_le_bytes([b[o], b[o + 1]])
}

pub(crate) fn u32_at(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}

pub(crate) fn u64_at(b: &[u8], o: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[o..o + 8]);
    u64::from_le_bytes(a)
}

/// Reads and checks the raw public header, the first EVLR's size and, for
/// LAZ, the laszip VLR and the chunk table.
pub fn read_raw_header(path: &Path) -> Result<RawHeader> {
    read_raw(path).map(|(raw, _)| raw)
}

/// [`read_raw_header`], and for a LAZ file with a chunk table, where each
/// chunk lies ([`LazChunks`], for the parallel reader).
pub fn read_raw(path: &Path) -> Result<(RawHeader, Option<LazChunks>)> {
    let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let file_length = f.metadata().map_err(|e| Error::io(path, e))?.len();
    let mut b = vec![0u8; 375];
    let n = read_up_to(&mut f, &mut b).map_err(|e| Error::io(path, e))?;
    if n < 227 || &b[0..4] != b"LASF" {
        return Err(tile_err(
            path,
            format!("not a LAS/LAZ file (no LASF signature in the first {n} bytes)"),
        ));
    }
    let version = (b[24], b[25]);
    let header_size = u16_at(&b, 94);
    let offset_to_points = u32_at(&b, 96);
    let number_of_vlrs = u32_at(&b, 100);
    let pf_byte = b[104];
    let record_length = u16_at(&b, 105);
    let legacy = u64::from(u32_at(&b, 107));
    let number_of_points = if version >= (1, 4) && n >= 255 {
        u64_at(&b, 247).max(legacy)
    } else {
        legacy
    };
    let raw = RawHeader {
        version,
        header_size,
        offset_to_points,
        number_of_vlrs,
        point_format: pf_byte & 0x3f,
        compressed: pf_byte & 0xc0 != 0,
        record_length,
        number_of_points,
        file_length,
    };
    if u64::from(offset_to_points) > file_length || offset_to_points < u32::from(header_size) {
        return Err(tile_err(
            path,
            format!(
                "byte 96: the header puts the points at offset {offset_to_points}, outside the file of {file_length} bytes (header size {header_size})"
            ),
        ));
    }
    // Every VLR has a 54-byte header of its own.
    let room = u64::from(offset_to_points - u32::from(header_size));
    if u64::from(number_of_vlrs) * 54 > room {
        return Err(tile_err(
            path,
            format!(
                "byte 100: the header claims {number_of_vlrs} VLRs, but only {room} bytes lie between the header and the points (at least 54 per VLR): the VLR count is corrupt"
            ),
        ));
    }
    if record_length == 0 {
        return Err(tile_err(path, "byte 105: point record length 0".into()));
    }
    check_fields(path, &b, &raw)?;
    check_vlrs(path, &mut f, &raw)?;
    // LAS 1.4: the `las` crate reads the first EVLR whole.
    if version >= (1, 4) && n >= 247 {
        let (start, count) = (u64_at(&b, 235), u32_at(&b, 243));
        if start > 0 && count > 0 {
            check_evlr_room(path, start, count, &raw)?;
            check_first_evlr(path, &mut f, start, file_length)?;
        }
    }
    let chunks = if raw.compressed {
        check_laz(path, &mut f, &raw)?
    } else {
        None
    };
    Ok((raw, chunks))
}

/// Smallest record of each point format 0–10 (LAS 1.4 R15, tables 7–17);
/// a writer may add extra bytes after it, never fewer.
const MIN_RECORD: [u16; 11] = [20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67];

/// Header sizes the versions define: 1.0–1.2, 1.3, 1.4.
fn version_header_size(version: (u8, u8)) -> u16 {
    match version {
        (1, 0..=2) => 227,
        (1, 3) => 235,
        _ => 375,
    }
}

/// The header fields the reader uses, against the specification: header
/// size, point format and record length, scale factors, offsets and bounds.
fn check_fields(path: &Path, b: &[u8], raw: &RawHeader) -> Result<()> {
    let fail = |m: String| Err(tile_err(path, m));
    let need = version_header_size(raw.version);
    if raw.version.0 != 1 || raw.version.1 > 4 {
        return fail(format!(
            "bytes 24-25: version {}.{} is not a LAS version (1.0-1.4): the file is corrupt or not LAS",
            raw.version.0, raw.version.1
        ));
    }
    if raw.header_size < need {
        return fail(format!(
            "byte 94: header size {} is smaller than the {need} bytes LAS {}.{} defines: the header is corrupt",
            raw.header_size, raw.version.0, raw.version.1
        ));
    }
    let Some(&min) = MIN_RECORD.get(usize::from(raw.point_format)) else {
        return fail(format!(
            "byte 104: point data format {} does not exist (LAS defines 0-10): the header is corrupt",
            raw.point_format
        ));
    };
    if raw.record_length < min {
        return fail(format!(
            "byte 105: point record length {} is shorter than the {min} bytes point format {} needs: the header is corrupt",
            raw.record_length, raw.point_format
        ));
    }
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let at = 131 + 8 * k;
        let scale = f64_at(b, at);
        // Writers use 0.01-0.0001 (metres, feet) and 1e-7 (degrees); a
        // scale outside 1e-9..1000 would put the i32 grid at nanometres or
        // kilometres, so it is a corrupt field, not a choice.
        if !(scale.is_finite() && (1e-9..=1e3).contains(&scale)) {
            return fail(format!(
                "byte {at}: the {axis} scale factor is {scale}; LAS needs a positive, finite one (typically 0.01 or 0.001; 1e-7 for degrees, at least 1e-9, at most 1000): the header is corrupt — rewrite the file with a valid scale (e.g. `pdal translate in.las out.las --writers.las.scale_{axis}=0.01`)"
            ));
        }
        let at = 155 + 8 * k;
        let offset = f64_at(b, at);
        if !(offset.is_finite() && offset.abs() <= 1e10) {
            return fail(format!(
                "byte {at}: the {axis} offset is {offset}; it must be a finite number of the CRS's units (at most 1e10 in size): the header is corrupt"
            ));
        }
    }
    // Bounds: max x, min x, max y, min y, max z, min z. Tiles off the
    // corridor are skipped by them.
    for (k, name) in ["max x", "min x", "max y", "min y", "max z", "min z"]
        .iter()
        .enumerate()
    {
        let at = 179 + 8 * k;
        let v = f64_at(b, at);
        if !v.is_finite() {
            return fail(format!(
                "byte {at}: the header's {name} bound is {v}: the header is corrupt — rewrite the file (e.g. `pdal translate in.las out.las`), which recomputes the bounds"
            ));
        }
    }
    Ok(())
}

/// Each VLR's header and data lie inside the file (the decoder reads them
/// all before the points).
fn check_vlrs(path: &Path, f: &mut std::fs::File, raw: &RawHeader) -> Result<()> {
    let mut at = u64::from(raw.header_size.max(version_header_size(raw.version)));
    for k in 0..raw.number_of_vlrs {
        let head = bytes_at(path, f, at, 54, &format!("the header of VLR {k}"))?;
        let len = u64::from(u16_at(&head, 20));
        if at + 54 + len > raw.file_length {
            return Err(tile_err(
                path,
                format!(
                    "byte {}: VLR {k} claims {len} bytes of data, running past the end of the file ({} bytes): the VLR or the VLR count (byte 100) is corrupt",
                    at + 20,
                    raw.file_length
                ),
            ));
        }
        at += 54 + len;
    }
    Ok(())
}

/// The EVLRs: after the points start, and room for each 60-byte header.
fn check_evlr_room(path: &Path, start: u64, count: u32, raw: &RawHeader) -> Result<()> {
    if start < u64::from(raw.offset_to_points) {
        return Err(tile_err(
            path,
            format!(
                "byte 235: the first EVLR is said to start at byte {start}, before the point data (byte {}): the offset is corrupt",
                raw.offset_to_points
            ),
        ));
    }
    let room = raw.file_length.saturating_sub(start);
    if u64::from(count) * 60 > room {
        return Err(tile_err(
            path,
            format!(
                "byte 243: the header claims {count} EVLRs, but only {room} bytes follow the first one's start (at least 60 per EVLR): the EVLR count is corrupt"
            ),
        ));
    }
    Ok(())
}

fn f64_at(b: &[u8], o: usize) -> f64 {
    f64::from_bits(u64_at(b, o))
}

/// `read` until `buf` is full or the file ends; the number of bytes read.
pub(crate) fn read_up_to(f: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match f.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

/// Reads `len` bytes at `offset`, or says which field pointed there.
pub(crate) fn bytes_at(
    path: &Path,
    f: &mut std::fs::File,
    offset: u64,
    len: usize,
    what: &str,
) -> Result<Vec<u8>> {
    let mut buf = vec![0u8; len];
    f.seek(SeekFrom::Start(offset))
        .map_err(|e| Error::io(path, e))?;
    let n = read_up_to(f, &mut buf).map_err(|e| Error::io(path, e))?;
    if n < len {
        return Err(tile_err(
            path,
            format!(
                "{what} at byte {offset} runs past the end of the file: it is truncated or corrupt"
            ),
        ));
    }
    Ok(buf)
}

fn check_first_evlr(
    path: &Path,
    f: &mut std::fs::File,
    start: u64,
    file_length: u64,
) -> Result<()> {
    // An EVLR header is 60 bytes: reserved, user id, record id, a u64 length, description.
    let room = file_length.saturating_sub(start);
    if room < 60 {
        return Err(tile_err(
            path,
            format!(
                "byte 235: the header puts the first EVLR at byte {start}, but the file ends at byte {file_length}: it is truncated or the offset is corrupt"
            ),
        ));
    }
    let head = bytes_at(path, f, start, 60, "the first EVLR")?;
    let len = u64_at(&head, 20);
    if len > room - 60 {
        return Err(tile_err(
            path,
            format!(
                "byte {}: the first EVLR claims {len} bytes of data, but only {} remain in the file: it is truncated or the length is corrupt",
                start + 20,
                room - 60
            ),
        ));
    }
    Ok(())
}
