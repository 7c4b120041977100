//! The LAZ chunk table, checked against the file (moved here from
//! [`super::super::las_raw`], which calls it) and kept: where each chunk's
//! compressed bytes lie and how many points it holds, so that the chunks can
//! be decoded independently and in parallel ([`super::laz`]).

use std::io::{BufReader, Seek, SeekFrom};
use std::path::Path;

use crate::error::{Error, Result};
use crate::survey::las_raw::{
    MAX_CHUNK_BYTES, RawHeader, bytes_at, tile_err, u16_at, u32_at, u64_at,
};

/// One compressed chunk of a LAZ file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LazChunk {
    /// Byte offset of its compressed data in the file.
    pub start: u64,
    /// Compressed bytes.
    pub bytes: u64,
    /// Points to decode from it (the header's count caps the last ones).
    pub points: u64,
    /// Index of its first point in the file.
    pub first_point: u64,
}

/// The laszip VLR and the chunks, as [`check_laz`] found them valid.
#[derive(Debug, Clone)]
pub struct LazChunks {
    /// The laszip VLR (the point items and the compressor).
    pub vlr: laz::LazVlr,
    /// Every chunk holding one of the header's points, in file order.
    pub chunks: Vec<LazChunk>,
}

/// Where each chunk lies: they follow one another from just after the
/// chunk table offset (8 bytes at the start of the point data). Fixed-size
/// tables store no point counts: every chunk but the last holds the VLR's
/// chunk size, and the header's point count says how many the last holds.
fn chunk_layout(
    raw: &RawHeader,
    vlr: &laz::LazVlr,
    table: &laz::laszip::ChunkTable,
) -> Vec<LazChunk> {
    let mut start = u64::from(raw.offset_to_points) + 8;
    let mut left = raw.number_of_points;
    let mut out = Vec::with_capacity(table.len());
    for entry in table.as_ref() {
        if left == 0 {
            break;
        }
        let holds = if vlr.uses_variable_size_chunks() {
            entry.point_count
        } else {
            u64::from(vlr.chunk_size())
        };
        let points = holds.min(left);
        out.push(LazChunk {
            start,
            bytes: entry.byte_count,
            points,
            first_point: raw.number_of_points - left,
        });
        left -= points;
        start = start.saturating_add(entry.byte_count);
    }
    out
}

/// The laszip VLR's point layout against the header, and the chunk table
/// against the file's size.
/// Returns the chunks when the file has a chunk table of the chunked
/// compressors (`None` leaves the file to the `las` crate, which reports
/// what is missing itself).
pub(crate) fn check_laz(
    path: &Path,
    f: &mut std::fs::File,
    raw: &RawHeader,
) -> Result<Option<LazChunks>> {
    let Some((at, data)) = laszip_vlr(path, f, raw)? else {
        // The `las` crate says "no laszip VLR" itself.
        return Ok(None);
    };
    let vlr = laz::LazVlr::from_buffer(&data).map_err(|e| {
        tile_err(
            path,
            format!("byte {at}: the laszip VLR cannot be read ({e}): the file is corrupt"),
        )
    })?;
    let item_bytes: u64 = vlr.items().iter().map(|i| u64::from(i.size())).sum();
    if item_bytes != u64::from(raw.record_length) {
        return Err(tile_err(
            path,
            format!(
                "byte {at}: the laszip VLR describes points of {item_bytes} bytes, but the header (byte 105) says {}: one of them is corrupt",
                raw.record_length
            ),
        ));
    }
    // Compressor 1 (LASzip 1.2r0's point-wise coder) has no chunk table,
    // and the `laz` crate refuses it with its own message.
    if u16_at(&data, 0) < 2 {
        return Ok(None);
    }
    let record = u64::from(raw.record_length);
    if !vlr.uses_variable_size_chunks() && u64::from(vlr.chunk_size()) * record > MAX_CHUNK_BYTES {
        return Err(tile_err(
            path,
            format!(
                "byte {}: the laszip VLR's chunk size of {} points ({} MiB uncompressed) is beyond any writer's (at most {} MiB accepted): the VLR is corrupt",
                at + 12,
                vlr.chunk_size(),
                (u64::from(vlr.chunk_size()) * record) >> 20,
                MAX_CHUNK_BYTES >> 20
            ),
        ));
    }
    // The points start with the i64 offset of the chunk table (or, when the
    // writer could not go back to fill it in, the file's last 8 bytes hold it).
    let points = u64::from(raw.offset_to_points);
    if raw.file_length < points + 8 {
        return Err(tile_err(
            path,
            format!(
                "the LAZ point data should start at byte {points}, but the file ends at byte {}: it holds no compressed points",
                raw.file_length
            ),
        ));
    }
    let mut table_at = u64_at(&bytes_at(path, f, points, 8, "the chunk table offset")?, 0);
    let mut named_at = points;
    if table_at <= points {
        named_at = raw.file_length - 8;
        table_at = u64_at(
            &bytes_at(path, f, named_at, 8, "the chunk table offset")?,
            0,
        );
        if table_at <= points {
            // No chunk table: the `laz` crate reports that itself.
            return Ok(None);
        }
    }
    if table_at > raw.file_length.saturating_sub(8) {
        return Err(tile_err(
            path,
            format!(
                "byte {named_at}: the LAZ chunk table is said to start at byte {table_at}, beyond the end of the file ({} bytes): it is truncated or corrupt",
                raw.file_length
            ),
        ));
    }
    let chunks = u32_at(&bytes_at(path, f, table_at, 8, "the chunk table")?, 4);
    // Every chunk holds at least one byte of compressed data.
    let data_bytes = table_at - (points + 8);
    if u64::from(chunks) > data_bytes.max(1) {
        return Err(tile_err(
            path,
            format!(
                "byte {}: the LAZ chunk table counts {chunks} chunks in {data_bytes} bytes of compressed points: the count is corrupt",
                table_at + 4
            ),
        ));
    }
    let mut reader = BufReader::new(&mut *f);
    reader
        .seek(SeekFrom::Start(points))
        .map_err(|e| Error::io(path, e))?;
    let table = crate::survey::las::guard_decoder(|| laz::laszip::ChunkTable::read_from(&mut reader, &vlr))
        .map_err(|m| tile_err(path, format!("byte {table_at}: the LAZ chunk table cannot be decoded ({m})")))?
        .map_err(|e| {
            tile_err(
                path,
                format!("byte {table_at}: the LAZ chunk table cannot be read ({e}): the file is truncated or corrupt"),
            )
        })?;
    let mut total_bytes = 0u64;
    for (k, entry) in table.as_ref().iter().enumerate() {
        total_bytes = total_bytes.saturating_add(entry.byte_count);
        if entry.point_count.saturating_mul(record) > MAX_CHUNK_BYTES {
            return Err(tile_err(
                path,
                format!(
                    "byte {table_at}: chunk {k} of the LAZ chunk table claims {} points ({} MiB uncompressed, at most {} MiB accepted): the table is corrupt",
                    entry.point_count,
                    entry.point_count.saturating_mul(record) >> 20,
                    MAX_CHUNK_BYTES >> 20
                ),
            ));
        }
    }
    // Every point lives in a chunk: the table bounds the point count.
    let capacity: u64 = if vlr.uses_variable_size_chunks() {
        table
            .as_ref()
            .iter()
            .map(|e| e.point_count)
            .fold(0u64, u64::saturating_add)
    } else {
        u64::from(vlr.chunk_size()).saturating_mul(table.as_ref().len() as u64)
    };
    if raw.number_of_points > capacity {
        let at = if raw.version >= (1, 4) { 247 } else { 107 };
        return Err(tile_err(
            path,
            format!(
                "byte {at}: the header claims {} points, but the LAZ chunk table (byte {table_at}) holds at most {capacity}: the point count is corrupt — rewrite the file (e.g. `pdal translate in.laz out.laz`)",
                raw.number_of_points
            ),
        ));
    }
    if total_bytes > raw.file_length {
        return Err(tile_err(
            path,
            format!(
                "byte {table_at}: the LAZ chunk table's chunks add up to {total_bytes} bytes, more than the whole file ({} bytes): the table is corrupt",
                raw.file_length
            ),
        ));
    }
    let chunks = chunk_layout(raw, &vlr, &table);
    Ok(Some(LazChunks { vlr, chunks }))
}

/// Finds the laszip VLR ("laszip encoded", record 22204): its byte offset
/// and data, if the file has one (a VLR running past the end of the file is
/// an error, as it is for the decoder).
fn laszip_vlr(
    path: &Path,
    f: &mut std::fs::File,
    raw: &RawHeader,
) -> Result<Option<(u64, Vec<u8>)>> {
    find_vlr(
        path,
        f,
        raw,
        laz::LazVlr::USER_ID,
        laz::LazVlr::RECORD_ID,
        "the laszip VLR",
    )
}

/// The VLR of `user`/`record`: the byte offset of its data and the data
/// (`what` names it in an error).
pub(crate) fn find_vlr(
    path: &Path,
    f: &mut std::fs::File,
    raw: &RawHeader,
    user: &str,
    record: u16,
    what: &str,
) -> Result<Option<(u64, Vec<u8>)>> {
    // The VLRs as the `las` crate reads them, so that this sees the VLR the
    // decoder will use: one after another from the end of the header (never
    // before the end its version defines, whatever header_size says),
    // lengths taken as written even past the points.
    let version_size = match raw.version {
        (1, 0..=2) => 227,
        (1, 3) => 235,
        _ => 375,
    };
    let mut at = u64::from(raw.header_size.max(version_size));
    for _ in 0..raw.number_of_vlrs {
        let head = bytes_at(path, f, at, 54, "a VLR header")?;
        let len = u64::from(u16_at(&head, 20));
        let name = head[2..18].split(|&c| c == 0).next().unwrap_or(&[]);
        if name == user.as_bytes() && u16_at(&head, 18) == record {
            let data = bytes_at(path, f, at + 54, len as usize, what)?;
            return Ok(Some((at + 54, data)));
        }
        at += 54 + len;
    }
    Ok(None)
}
