//! The fast point reader of ingest: the fields the stage uses, decoded
//! straight from the record bytes, in parallel over runs of records (LAS)
//! or over the LAZ chunks (each decoded on its own, only the layers the
//! stage reads), through the corridor's test as they are decoded, so that
//! a point off the corridor is never stored.
//!
//! * [`records`] — the record layout of formats 0–10 and the filter;
//! * [`plain`] — uncompressed LAS: large positioned reads, runs of records;
//! * [`compressed`] — LAZ: one decoder per chunk of the chunk table;
//! * [`laz_table`] — the chunk table checked against the file, kept;
//! * [`near`] — a bitmap of the cells near the road: most points' cheap no;
//! * [`copc`] — COPC: the octree's nodes that touch the corridor, alone.
//!
//! Every check of [`crate::survey::las_raw`] has run when a [`Tile`] is
//! open; a LAZ file without a usable chunk table (LASzip 1.2r0's point-wise
//! coder, a writer that never filled the table) is read by the `las` crate
//! as before ([`Tile::stream_chunks`]), through the same filter. Plain
//! buffered reads, not a memory map: the crate forbids `unsafe`, which a
//! map needs, and reads of 4 MiB already run far faster than the decoding
//! (docs/PERFORMANCE.md).

pub mod compressed;
pub mod copc;
pub mod laz_table;
pub mod near;
pub mod plain;
pub mod records;

use std::path::Path;

use rayon::prelude::*;

pub use self::near::NearCells;
pub use self::records::{Part, Records, Select};
use crate::error::{Error, Result};
use crate::survey::las::{Chunk, Tile};
use crate::survey::las_raw::tile_err;

/// A run of records decoded as one task.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Span {
    /// Its place among the tile's spans (the LAZ chunk's index).
    pub index: usize,
    /// Index of its first point in the file.
    pub first_point: u64,
    /// Byte offset of its data (records, or the compressed chunk).
    pub start: u64,
}

/// Why a task stopped.
pub(crate) enum Stop {
    /// The bytes could not be read or decoded: the points before are kept.
    Read(String),
    /// The stage's own step failed (the frame transform): the read fails.
    Fail(Error),
}

impl Tile {
    /// Whether [`Tile::select`] decodes this tile in parallel from its
    /// bytes (LAS, and LAZ with a chunk table) rather than through the
    /// `las` crate's sequential reader.
    pub fn reads_in_parallel(&self) -> bool {
        !self.raw.compressed || self.laz.is_some()
    }

    /// Reads the tile's points through `s`: each decoded, counted by flag
    /// and class, and kept (as a [`crate::road::RoadPoint`] in the working
    /// frame) when admitted and inside the corridor. The same points in the
    /// same order as [`Tile::stream_chunks`] run through the same test.
    /// A read error after some points is a warning (the points before it are
    /// kept), before any point an error; an error of `s.to_work` is an error.
    pub fn select<T, K>(&mut self, s: &Select<T, K>) -> Result<Part>
    where
        T: Fn(&mut [(f64, f64)]) -> Result<()> + Sync,
        K: Fn(f64, f64) -> bool + Sync,
    {
        self.select_within(s, |_| true)
    }

    /// [`Tile::select`] of a COPC file's nodes whose (x, y) square (file
    /// units: min x, min y, max x, max y) `meets` accepts, alone; every
    /// point of them passes `s` as in a full read, so when `meets` accepts
    /// every square that holds a point `s` keeps, the kept points are the
    /// full read's, in the same order. What was decoded is in
    /// [`Tile::copc_read`]. Any other file is read whole.
    pub fn select_within<T, K, M>(&mut self, s: &Select<T, K>, meets: M) -> Result<Part>
    where
        T: Fn(&mut [(f64, f64)]) -> Result<()> + Sync,
        K: Fn(f64, f64) -> bool + Sync,
        M: Fn([f64; 4]) -> bool,
    {
        let layout = self.records;
        if let Some(index) = &self.copc {
            let chosen = index.chunks(meets);
            let nodes_total = index.nodes.len() as u64;
            let file = std::fs::File::open(&self.path).map_err(|e| Error::io(&self.path, e))?;
            let parts = compressed::select(&self.path, &file, &chosen, &layout, s);
            let part = self.merge(parts)?;
            self.copc_read = Some(copc::CopcRead {
                nodes_read: chosen.chunks.len() as u64,
                nodes_total,
                points_read: part.read,
                points_total: self.raw.number_of_points,
            });
            return Ok(part);
        }
        let parts = if !self.raw.compressed {
            let file = std::fs::File::open(&self.path).map_err(|e| Error::io(&self.path, e))?;
            plain::select(
                &self.path,
                &file,
                &self.raw,
                self.readable_points,
                &layout,
                s,
            )
        } else if let Some(chunks) = &self.laz {
            let file = std::fs::File::open(&self.path).map_err(|e| Error::io(&self.path, e))?;
            compressed::select(&self.path, &file, chunks, &layout, s)
        } else {
            return self.select_by_las_crate(&layout, s);
        };
        self.merge(parts)
    }

    /// The parts in file order up to the first that stopped.
    fn merge(&mut self, parts: Vec<(Span, std::result::Result<Part, Stop>)>) -> Result<Part> {
        let mut all = Part::default();
        for (span, part) in parts {
            match part {
                Ok(p) => {
                    all.points.extend(p.points);
                    all.counts.add(&p.counts);
                    all.read += p.read;
                }
                Err(Stop::Fail(e)) => return Err(e),
                Err(Stop::Read(e)) => {
                    debug_assert_eq!(span.first_point, all.read);
                    self.stopped(all.read, span.start, &e)?;
                    break;
                }
            }
        }
        Ok(all)
    }

    /// A read that stopped after `read` points near byte `offset`: an error
    /// when no point was read, else a warning.
    fn stopped(&mut self, read: u64, offset: u64, e: &str) -> Result<()> {
        if read == 0 {
            return Err(tile_err(
                &self.path,
                format!("no point could be read (near byte {offset}): {e}"),
            ));
        }
        self.warnings.push(format!(
            "{}: reading stopped after {read} of {} points (near byte {offset}): {e}",
            self.path.display(),
            self.raw.number_of_points
        ));
        Ok(())
    }

    /// The `las` crate's streaming through the same filter, for the LAZ
    /// files the chunk reader does not take.
    fn select_by_las_crate<T, K>(&mut self, layout: &Records, s: &Select<T, K>) -> Result<Part>
    where
        T: Fn(&mut [(f64, f64)]) -> Result<()>,
        K: Fn(f64, f64) -> bool,
    {
        let mut part = Part::default();
        let mut failed = None;
        let mut xy = Vec::new();
        let read = self.stream_chunks(|c| {
            if failed.is_none()
                && let Err(e) = select_columns(c, layout.extended, s, &mut xy, &mut part)
            {
                failed = Some(e);
            }
        })?;
        if let Some(e) = failed {
            return Err(e);
        }
        part.read = read;
        Ok(part)
    }
}

/// [`records::select_records`] on decoded columns.
fn select_columns<T, K>(
    c: &Chunk,
    extended: bool,
    s: &Select<T, K>,
    xy: &mut Vec<(f64, f64)>,
    part: &mut Part,
) -> Result<()>
where
    T: Fn(&mut [(f64, f64)]) -> Result<()>,
    K: Fn(f64, f64) -> bool,
{
    xy.clear();
    xy.extend(c.x.iter().zip(c.y).map(|(&x, &y)| (x, y)));
    (s.to_work)(xy)?;
    for (k, &(x, y)) in xy.iter().enumerate() {
        if part
            .counts
            .admit(c.class[k], c.flags[k], extended, s.drop_overlap)
            && (s.keep)(x, y)
        {
            part.points.push(crate::road::RoadPoint {
                x,
                y,
                z: c.z[k] * s.z_m_per_unit,
                intensity: c.intensity[k],
                source_id: c.source_id[k],
                class: c.class[k],
            });
        }
    }
    Ok(())
}

/// Runs `task` on every span in parallel (rayon), each worker with its own
/// scratch, and gives the results back in file order.
pub(crate) fn in_parallel<S, F>(
    spans: &[Span],
    task: F,
) -> Vec<(Span, std::result::Result<Part, Stop>)>
where
    S: Default,
    F: Fn(&mut S, &Span) -> std::result::Result<Part, Stop> + Sync,
{
    spans
        .par_iter()
        .map_init(S::default, |scratch, span| (*span, task(scratch, span)))
        .collect()
}

/// Fills `buf` from byte `offset` of the file: a positioned read, so that
/// the workers share one handle without seeking it.
pub(crate) fn read_at(
    path: &Path,
    file: &std::fs::File,
    offset: u64,
    buf: &mut [u8],
) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        let _ = path;
        std::os::unix::fs::FileExt::read_exact_at(file, buf, offset)
    }
    #[cfg(not(unix))]
    {
        use std::io::{Read, Seek, SeekFrom};
        let _ = file;
        let mut f = std::fs::File::open(path)?;
        f.seek(SeekFrom::Start(offset))?;
        f.read_exact(buf)
    }
}
