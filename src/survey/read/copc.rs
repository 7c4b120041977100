//! COPC (Cloud Optimized Point Cloud, COPC 1.0): a LAZ 1.4 file whose
//! chunks are the nodes of an octree. The info VLR (user "copc", record 1)
//! gives the root cube (centre and half size); the hierarchy EVLR (user
//! "copc", record 1000) lists the nodes by key (level d, x, y, z): node
//! (d, x, y, z) is the cube of side 2·halfsize/2ᵈ whose lowest corner is
//! centre − halfsize + side·(x, y, z). Each node's points are one
//! variable-size LAZ chunk, decoded here by laz 0.13 like any other chunk
//! ([`super::compressed`]); only the nodes whose square (x, y) touches the
//! corridor are decoded, and their points then pass the same per-point test
//! as a full read, so the kept points are the full read's.
//!
//! The hierarchy is checked as it is read: pages and chunks inside the file,
//! no page visited twice (a cycle), keys inside their level, node counts
//! adding up to the header's. A failure names the file and the byte.

use std::collections::HashSet;
use std::path::Path;

use super::laz_table::{LazChunk, LazChunks, find_vlr};
use crate::error::Result;
use crate::survey::las_raw::{MAX_CHUNK_BYTES, RawHeader, bytes_at, tile_err, u64_at};

/// The COPC VLRs' user id.
pub const USER_ID: &str = "copc";
/// Record id of the info VLR.
pub const INFO_RECORD: u16 = 1;
/// Record id of the hierarchy EVLR.
pub const HIERARCHY_RECORD: u16 = 1000;
/// Bytes of the info VLR's data.
pub const INFO_BYTES: usize = 160;
/// Bytes of one hierarchy entry.
pub const ENTRY_BYTES: usize = 32;
/// Deepest level accepted: 2³⁰ cells a side is finer than any survey's
/// millimetre over any extent a LAS file's i32 coordinates reach.
pub const MAX_LEVEL: i32 = 30;

/// The octree's cube, from the info VLR.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CopcInfo {
    /// Centre of the root cube (file units).
    pub center: [f64; 3],
    /// Half the root cube's side (file units).
    pub halfsize: f64,
    /// Spacing between points at the root (file units), as written.
    pub spacing: f64,
    /// Byte offset of the root hierarchy page.
    pub root_offset: u64,
    /// Bytes of the root hierarchy page.
    pub root_bytes: u64,
}

/// One node of the octree that holds points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CopcNode {
    /// Level, x, y, z of the key.
    pub key: [i32; 4],
    /// Byte offset of its LAZ chunk.
    pub offset: u64,
    /// Compressed bytes of the chunk.
    pub bytes: u64,
    /// Points in it.
    pub points: u64,
}

/// A COPC file's octree: the cube and every node holding points.
#[derive(Debug, Clone)]
pub struct CopcIndex {
    /// The cube.
    pub info: CopcInfo,
    /// The nodes with points, in file order (by offset).
    pub nodes: Vec<CopcNode>,
    /// The laszip VLR the chunks are decoded with.
    pub vlr: laz::LazVlr,
}

/// What a corridor read of a COPC file decoded, against the file's totals.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct CopcRead {
    /// Nodes decoded.
    pub nodes_read: u64,
    /// Nodes holding points in the file.
    pub nodes_total: u64,
    /// Points decoded.
    pub points_read: u64,
    /// Points in the file.
    pub points_total: u64,
}

fn f64_at(b: &[u8], o: usize) -> f64 {
    f64::from_bits(u64_at(b, o))
}

fn i32_at(b: &[u8], o: usize) -> i32 {
    i32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}

impl CopcInfo {
    /// The info VLR's 160 bytes (COPC 1.0: centre x, y, z, halfsize,
    /// spacing as f64, root hierarchy offset and size as u64, GPS time
    /// range, 11 reserved u64), or why they are unusable (`at` is the byte
    /// of the data in the file).
    pub fn parse(path: &Path, at: u64, data: &[u8]) -> Result<CopcInfo> {
        if data.len() < INFO_BYTES {
            return Err(tile_err(
                path,
                format!(
                    "byte {at}: the COPC info VLR holds {} bytes, the COPC 1.0 specification says {INFO_BYTES}: the file is corrupt",
                    data.len()
                ),
            ));
        }
        let info = CopcInfo {
            center: [f64_at(data, 0), f64_at(data, 8), f64_at(data, 16)],
            halfsize: f64_at(data, 24),
            spacing: f64_at(data, 32),
            root_offset: u64_at(data, 40),
            root_bytes: u64_at(data, 48),
        };
        if !(info.center.iter().all(|c| c.is_finite())
            && info.halfsize.is_finite()
            && info.halfsize > 0.0)
        {
            return Err(tile_err(
                path,
                format!(
                    "byte {at}: the COPC info VLR's cube (centre {:?}, half size {}) is not a finite cube: the file is corrupt",
                    info.center, info.halfsize
                ),
            ));
        }
        Ok(info)
    }

    /// The (x, y) square of node `key`: min x, min y, max x, max y.
    pub fn node_square(&self, key: [i32; 4]) -> [f64; 4] {
        let side = 2.0 * self.halfsize / f64::from(1u32 << key[0].clamp(0, MAX_LEVEL));
        let x0 = self.center[0] - self.halfsize + side * f64::from(key[1]);
        let y0 = self.center[1] - self.halfsize + side * f64::from(key[2]);
        [x0, y0, x0 + side, y0 + side]
    }
}

/// The octree of a COPC file, or `None` when the file has no COPC info VLR
/// (a plain LAZ). The hierarchy is read and checked whole.
pub fn read_index(
    path: &Path,
    f: &mut std::fs::File,
    raw: &RawHeader,
) -> Result<Option<CopcIndex>> {
    if !raw.compressed || raw.version < (1, 4) {
        return Ok(None);
    }
    let Some((at, data)) = find_vlr(path, f, raw, USER_ID, INFO_RECORD, "the COPC info VLR")?
    else {
        return Ok(None);
    };
    let info = CopcInfo::parse(path, at, &data)?;
    let Some((vat, vdata)) = find_vlr(
        path,
        f,
        raw,
        laz::LazVlr::USER_ID,
        laz::LazVlr::RECORD_ID,
        "the laszip VLR",
    )?
    else {
        return Err(tile_err(
            path,
            "the file has a COPC info VLR but no laszip VLR: its nodes cannot be decoded (the file is corrupt)".into(),
        ));
    };
    let vlr = laz::LazVlr::from_buffer(&vdata).map_err(|e| {
        tile_err(
            path,
            format!("byte {vat}: the laszip VLR cannot be read ({e}): the file is corrupt"),
        )
    })?;
    let nodes = read_hierarchy(path, f, raw, &info)?;
    Ok(Some(CopcIndex { info, nodes, vlr }))
}

/// Every page from the root, depth first; the nodes holding points sorted
/// by their chunk's offset.
fn read_hierarchy(
    path: &Path,
    f: &mut std::fs::File,
    raw: &RawHeader,
    info: &CopcInfo,
) -> Result<Vec<CopcNode>> {
    let points_start = u64::from(raw.offset_to_points);
    let mut pages = vec![(info.root_offset, info.root_bytes, None::<u64>)];
    let mut visited = HashSet::new();
    let mut keys = HashSet::new();
    let mut nodes = Vec::new();
    let record = u64::from(raw.record_length);
    while let Some((offset, bytes, named_at)) = pages.pop() {
        let by = match named_at {
            None => "the COPC info VLR's root hierarchy page".to_string(),
            Some(e) => format!("the hierarchy entry at byte {e}"),
        };
        if bytes % ENTRY_BYTES as u64 != 0
            || offset < points_start
            || offset
                .checked_add(bytes)
                .is_none_or(|e| e > raw.file_length)
        {
            return Err(tile_err(
                path,
                format!(
                    "{by} puts a page of {bytes} bytes at byte {offset}, which is not whole {ENTRY_BYTES}-byte entries between the point data (byte {points_start}) and the end of the file ({} bytes): the hierarchy is corrupt",
                    raw.file_length
                ),
            ));
        }
        if !visited.insert(offset) {
            return Err(tile_err(
                path,
                format!(
                    "{by} points back to the page at byte {offset}, already read: the hierarchy has a cycle (it is corrupt)"
                ),
            ));
        }
        let page = bytes_at(path, f, offset, bytes as usize, "a COPC hierarchy page")?;
        for (k, e) in page.chunks_exact(ENTRY_BYTES).enumerate() {
            let at = offset + (k * ENTRY_BYTES) as u64;
            let key = [i32_at(e, 0), i32_at(e, 4), i32_at(e, 8), i32_at(e, 12)];
            let (off, size, count) = (u64_at(e, 16), i32_at(e, 24), i32_at(e, 28));
            let d = key[0];
            let inside = (0..=MAX_LEVEL).contains(&d)
                && key[1..].iter().all(|&c| c >= 0 && i64::from(c) < 1i64 << d);
            if !inside {
                return Err(tile_err(
                    path,
                    format!(
                        "byte {at}: hierarchy entry with key {key:?}, outside the octree (level 0–{MAX_LEVEL}, x, y, z from 0 to 2^level − 1): the hierarchy is corrupt"
                    ),
                ));
            }
            if size < 0 || count < -1 {
                return Err(tile_err(
                    path,
                    format!(
                        "byte {at}: hierarchy entry {key:?} has byte size {size} and point count {count} (expected sizes ≥ 0, counts ≥ −1): the hierarchy is corrupt"
                    ),
                ));
            }
            if count == -1 {
                pages.push((off, size as u64, Some(at)));
                continue;
            }
            if !keys.insert(key) {
                return Err(tile_err(
                    path,
                    format!(
                        "byte {at}: node {key:?} is listed twice in the hierarchy: it is corrupt"
                    ),
                ));
            }
            if count == 0 {
                continue;
            }
            let (size, count) = (size as u64, count as u64);
            if off < points_start + 8
                || off.checked_add(size).is_none_or(|e| e > raw.file_length)
                || size == 0
            {
                return Err(tile_err(
                    path,
                    format!(
                        "byte {at}: node {key:?} puts its {size} compressed bytes at byte {off}, outside the point data (bytes {} to {}): the hierarchy is corrupt",
                        points_start + 8,
                        raw.file_length
                    ),
                ));
            }
            if count.saturating_mul(record) > MAX_CHUNK_BYTES {
                return Err(tile_err(
                    path,
                    format!(
                        "byte {at}: node {key:?} claims {count} points ({} MiB uncompressed, at most {} MiB accepted): the hierarchy is corrupt",
                        count.saturating_mul(record) >> 20,
                        MAX_CHUNK_BYTES >> 20
                    ),
                ));
            }
            nodes.push(CopcNode {
                key,
                offset: off,
                bytes: size,
                points: count,
            });
        }
    }
    let total: u64 = nodes.iter().map(|n| n.points).sum();
    if total != raw.number_of_points {
        return Err(tile_err(
            path,
            format!(
                "byte {}: the COPC hierarchy's nodes hold {total} points, the header (byte 247) says {}: one of them is corrupt",
                info.root_offset, raw.number_of_points
            ),
        ));
    }
    nodes.sort_by_key(|n| n.offset);
    for w in nodes.windows(2) {
        if w[0].offset + w[0].bytes > w[1].offset {
            return Err(tile_err(
                path,
                format!(
                    "byte {}: the chunks of nodes {:?} and {:?} overlap: the hierarchy is corrupt",
                    w[1].offset, w[0].key, w[1].key
                ),
            ));
        }
    }
    Ok(nodes)
}

impl CopcIndex {
    /// The nodes whose (x, y) square `meets` accepts, as LAZ chunks in file
    /// order (first points counted among the chosen ones).
    pub fn chunks(&self, meets: impl Fn([f64; 4]) -> bool) -> LazChunks {
        let mut first = 0;
        let chunks = self
            .nodes
            .iter()
            .filter(|n| meets(self.info.node_square(n.key)))
            .map(|n| {
                let c = LazChunk {
                    start: n.offset,
                    bytes: n.bytes,
                    points: n.points,
                    first_point: first,
                };
                first += n.points;
                c
            })
            .collect();
        LazChunks {
            vlr: self.vlr.clone(),
            chunks,
        }
    }
}
