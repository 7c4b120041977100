//! A small COPC 1.0 writer for tests and benchmarks: LAS 1.4 records in, a
//! `.copc.laz` out whose octree is built by a grid rule, without any
//! randomness. Each node of level d holds at most one point per cell of a
//! `grid_cells`³ grid over its cube; the points are taken in input order,
//! each at the shallowest level whose cell is still free, and whatever
//! reaches `max_level` stays there. Every node is one variable-size LAZ
//! chunk (laz 0.13), chunks in key order, a chunk table, and one hierarchy
//! page listing every node. The same records and settings give the same
//! bytes on any number of threads.
//!
//! Not a product writer: no GPS-time range, no spacing tuned to a density,
//! no multi-page hierarchy, one file in memory while it is written.

use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};
use std::io::{Cursor, Write};
use std::path::Path;

use rayon::prelude::*;

use super::read::copc::{ENTRY_BYTES, HIERARCHY_RECORD, INFO_BYTES, INFO_RECORD, USER_ID};
use crate::error::{Error, Result};

/// How the octree is cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CopcLayout {
    /// Cells a side of each node's grid (one point per cell per node).
    pub grid_cells: u32,
    /// Deepest level.
    pub max_level: u32,
}

impl Default for CopcLayout {
    fn default() -> Self {
        CopcLayout {
            grid_cells: 64,
            max_level: 8,
        }
    }
}

/// The header facts of the file to write.
#[derive(Debug, Clone)]
pub struct CopcHeader {
    /// Point format 6, 7 or 8 (COPC 1.0).
    pub format: u8,
    /// Scale and offset of x, y, z.
    pub transforms: las::Vector<las::Transform>,
    /// The CRS as OGC WKT, written as a WKT VLR when given.
    pub wkt: Option<Vec<u8>>,
}

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CopcWritten {
    /// Nodes holding points.
    pub nodes: usize,
    /// Deepest level holding a point.
    pub deepest_level: u32,
    /// Points.
    pub points: u64,
}

/// The raw record of `point` in `format` (its bytes in a LAS file).
pub fn raw_record(
    point: &las::Point,
    format: u8,
    transforms: &las::Vector<las::Transform>,
    out: &mut Vec<u8>,
) -> Result<()> {
    let f = las::point::Format::new(format).map_err(|e| bad(e.to_string()))?;
    point
        .clone()
        .into_raw(transforms)
        .and_then(|r| r.write_to(out, &f))
        .map_err(|e| bad(format!("cannot encode a point: {e}")))
}

fn bad(message: String) -> Error {
    Error::Argument {
        what: "write_copc",
        message,
    }
}

/// A multiplicative hash for the cell keys (already spread integers).
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x100_0000_01b3);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (v ^ (v >> 29)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

/// Writes `records` (whole records of `header.format`) as a COPC file.
pub fn write_copc(
    path: &Path,
    header: &CopcHeader,
    records: &[u8],
    layout: CopcLayout,
) -> Result<CopcWritten> {
    let fmt = las::point::Format::new(header.format).map_err(|e| bad(e.to_string()))?;
    let len = fmt.len() as usize;
    if !(6..=8).contains(&header.format) || !records.len().is_multiple_of(len) || records.is_empty()
    {
        return Err(bad(format!(
            "{}: COPC wants whole records of point format 6–8 (got format {}, {} bytes, {len} a record)",
            path.display(),
            header.format,
            records.len()
        )));
    }
    let g = u64::from(layout.grid_cells.max(1));
    let res = g << layout.max_level;
    if res > 1 << 21 {
        return Err(bad(format!(
            "grid_cells × 2^max_level = {res} cells a side, at most 2^21 accepted"
        )));
    }
    let t = &header.transforms;
    let coord = |r: &[u8], a: usize| {
        let v = i32::from_le_bytes([r[4 * a], r[4 * a + 1], r[4 * a + 2], r[4 * a + 3]]);
        let tr = [t.x, t.y, t.z][a];
        tr.scale * f64::from(v) + tr.offset
    };
    let n = records.len() / len;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for r in records.chunks_exact(len) {
        for a in 0..3 {
            lo[a] = lo[a].min(coord(r, a));
            hi[a] = hi[a].max(coord(r, a));
        }
    }
    let center = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
    let span = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
    // A little larger than the points' extent, so that none lies on the far faces.
    let halfsize = 0.5 * span * (1.0 + 1e-6) + t.x.scale.max(t.y.scale).max(t.z.scale);
    // Each point's cell at the finest resolution, res cells a side.
    let cells: Vec<[u64; 3]> = records
        .par_chunks_exact(len)
        .map(|r| {
            [0, 1, 2].map(|a| {
                let u = (coord(r, a) - (center[a] - halfsize)) / (2.0 * halfsize) * res as f64;
                (u.max(0.0) as u64).min(res - 1)
            })
        })
        .collect();
    // Levels by the grid rule, in input order.
    let mut level = vec![layout.max_level as u8; n];
    let mut pending: Vec<u32> = (0..n as u32).collect();
    for d in 0..layout.max_level {
        let shift = layout.max_level - d;
        let mut taken: HashSet<u64, BuildHasherDefault<CellHasher>> = HashSet::default();
        pending.retain(|&i| {
            let c = cells[i as usize];
            let key = (c[0] >> shift) | (c[1] >> shift) << 21 | (c[2] >> shift) << 42;
            if taken.insert(key) {
                level[i as usize] = d as u8;
                false
            } else {
                true
            }
        });
    }
    drop(pending);
    // Points grouped by node key, in input order within a node.
    let mut order: Vec<([i32; 4], u32)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let d = u32::from(level[i]);
            let per = g << (layout.max_level - d);
            let c = cells[i];
            let key = [
                d as i32,
                (c[0] / per) as i32,
                (c[1] / per) as i32,
                (c[2] / per) as i32,
            ];
            (key, i as u32)
        })
        .collect();
    drop(cells);
    order.par_sort_unstable();
    let mut nodes: Vec<([i32; 4], std::ops::Range<usize>)> = Vec::new();
    for (k, (key, _)) in order.iter().enumerate() {
        match nodes.last_mut() {
            Some((last, r)) if last == key => r.end = k + 1,
            _ => nodes.push((*key, k..k + 1)),
        }
    }
    let vlr = laz::LazVlrBuilder::default()
        .with_point_format(header.format, 0)
        .map_err(|e| bad(e.to_string()))?
        .with_variable_chunk_size()
        .build();
    // Each node compressed on its own (one chunk each), in parallel.
    let chunks: Vec<Vec<u8>> = nodes
        .par_iter()
        .map(|(_, r)| {
            let mut raw = Vec::with_capacity(r.len() * len);
            for &(_, i) in &order[r.clone()] {
                raw.extend_from_slice(&records[i as usize * len..][..len]);
            }
            let mut c = laz::LasZipCompressor::new(Cursor::new(Vec::new()), vlr.clone())
                .map_err(|e| e.to_string())?;
            c.compress_many(&raw).map_err(|e| e.to_string())?;
            c.finish_current_chunk().map_err(|e| e.to_string())?;
            let mut bytes = c.into_inner().into_inner();
            bytes.drain(..8);
            Ok(bytes)
        })
        .collect::<std::result::Result<_, String>>()
        .map_err(|e| bad(format!("{}: cannot compress a node: {e}", path.display())))?;
    let deepest_level = nodes.iter().map(|(k, _)| k[0] as u32).max().unwrap_or(0);
    let spacing = 2.0 * halfsize / g as f64;
    let out = assemble(
        header,
        &fmt,
        records,
        &vlr,
        &nodes,
        &chunks,
        (center, halfsize, spacing),
        (lo, hi),
    )?;
    crate::io::atomic_write(path, &out)?;
    Ok(CopcWritten {
        nodes: nodes.len(),
        deepest_level,
        points: n as u64,
    })
}

fn vlr_header(out: &mut Vec<u8>, user: &str, record: u16, len: u64, extended: bool) {
    out.extend([0, 0]);
    let mut u = [0u8; 16];
    u[..user.len()].copy_from_slice(user.as_bytes());
    out.extend(u);
    out.extend(record.to_le_bytes());
    if extended {
        out.extend(len.to_le_bytes());
    } else {
        out.extend((len as u16).to_le_bytes());
    }
    out.extend([0u8; 32]);
}

/// The whole file: header, VLRs (COPC info first, laszip, WKT), the chunk
/// table offset, the chunks, the chunk table, the hierarchy EVLR.
#[allow(clippy::too_many_arguments)]
fn assemble(
    header: &CopcHeader,
    fmt: &las::point::Format,
    records: &[u8],
    vlr: &laz::LazVlr,
    nodes: &[([i32; 4], std::ops::Range<usize>)],
    chunks: &[Vec<u8>],
    (center, halfsize, spacing): ([f64; 3], f64, f64),
    (lo, hi): ([f64; 3], [f64; 3]),
) -> Result<Vec<u8>> {
    let len = fmt.len() as usize;
    let mut laszip = Vec::new();
    vlr.write_to(&mut laszip).map_err(|e| bad(e.to_string()))?;
    let wkt = header.wkt.clone().unwrap_or_default();
    let n_vlrs = 2 + u32::from(header.wkt.is_some());
    let offset_to_points = 375
        + 54
        + INFO_BYTES
        + 54
        + laszip.len()
        + if header.wkt.is_some() {
            54 + wkt.len()
        } else {
            0
        };
    let mut by_return = [0u64; 15];
    for r in records.chunks_exact(len) {
        let ret = usize::from(r[14] & 0x0f);
        if (1..=15).contains(&ret) {
            by_return[ret - 1] += 1;
        }
    }
    let total_chunk_bytes: usize = chunks.iter().map(Vec::len).sum();
    let mut out = Vec::with_capacity(offset_to_points + 8 + total_chunk_bytes + 1024);
    out.resize(375, 0);
    // VLRs: the COPC info (filled in below), laszip, WKT.
    let info_at = out.len() + 54;
    vlr_header(&mut out, USER_ID, INFO_RECORD, INFO_BYTES as u64, false);
    out.resize(out.len() + INFO_BYTES, 0);
    vlr_header(
        &mut out,
        laz::LazVlr::USER_ID,
        laz::LazVlr::RECORD_ID,
        laszip.len() as u64,
        false,
    );
    out.extend(&laszip);
    if header.wkt.is_some() {
        vlr_header(&mut out, "LASF_Projection", 2112, wkt.len() as u64, false);
        out.extend(&wkt);
    }
    debug_assert_eq!(out.len(), offset_to_points);
    let table_offset_at = out.len();
    out.extend([0u8; 8]);
    let mut table = laz::laszip::ChunkTable::with_capacity(chunks.len());
    let mut entries = Vec::with_capacity(nodes.len() * ENTRY_BYTES);
    for ((key, r), c) in nodes.iter().zip(chunks) {
        for v in key {
            entries.extend(v.to_le_bytes());
        }
        entries.extend((out.len() as u64).to_le_bytes());
        entries.extend((c.len() as i32).to_le_bytes());
        entries.extend((r.len() as i32).to_le_bytes());
        table.push(laz::laszip::ChunkTableEntry {
            point_count: r.len() as u64,
            byte_count: c.len() as u64,
        });
        out.extend(c);
    }
    let table_at = out.len() as u64;
    out[table_offset_at..table_offset_at + 8].copy_from_slice(&table_at.to_le_bytes());
    table
        .write_to(&mut out, vlr)
        .map_err(|e| bad(e.to_string()))?;
    let evlr_at = out.len() as u64;
    vlr_header(
        &mut out,
        USER_ID,
        HIERARCHY_RECORD,
        entries.len() as u64,
        true,
    );
    let hier_at = out.len() as u64;
    out.extend(&entries);
    // The info VLR: centre, half size, spacing, root page, GPS time range.
    let mut info = Vec::with_capacity(INFO_BYTES);
    for v in [center[0], center[1], center[2], halfsize, spacing] {
        info.extend(v.to_le_bytes());
    }
    info.extend(hier_at.to_le_bytes());
    info.extend((entries.len() as u64).to_le_bytes());
    info.resize(INFO_BYTES, 0);
    out[info_at..info_at + INFO_BYTES].copy_from_slice(&info);
    // The public header (LAS 1.4 R15, table 3).
    let n = (records.len() / len) as u64;
    let mut h = Cursor::new(&mut out[..375]);
    let t = &header.transforms;
    let global: u16 = if header.wkt.is_some() { 0x10 } else { 0 };
    let mut put = |b: &[u8]| h.write_all(b).map_err(|e| bad(e.to_string()));
    put(b"LASF")?;
    put(&0u16.to_le_bytes())?;
    put(&global.to_le_bytes())?;
    put(&[0u8; 16])?;
    put(&[1, 4])?;
    let mut name = [0u8; 32];
    name[..7].copy_from_slice(b"evroute");
    put(&name)?;
    put(&name)?;
    put(&1u16.to_le_bytes())?;
    put(&2026u16.to_le_bytes())?;
    put(&375u16.to_le_bytes())?;
    put(&(offset_to_points as u32).to_le_bytes())?;
    put(&n_vlrs.to_le_bytes())?;
    put(&[header.format | 0x80])?;
    put(&(len as u16).to_le_bytes())?;
    put(&[0u8; 4 + 20])?;
    for v in [
        t.x.scale, t.y.scale, t.z.scale, t.x.offset, t.y.offset, t.z.offset,
    ] {
        put(&v.to_le_bytes())?;
    }
    for v in [hi[0], lo[0], hi[1], lo[1], hi[2], lo[2]] {
        put(&v.to_le_bytes())?;
    }
    put(&0u64.to_le_bytes())?;
    put(&evlr_at.to_le_bytes())?;
    put(&1u32.to_le_bytes())?;
    put(&n.to_le_bytes())?;
    for c in by_return {
        put(&c.to_le_bytes())?;
    }
    Ok(out)
}
