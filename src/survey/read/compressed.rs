//! LAZ: every chunk of the chunk table decoded on its own by a rayon
//! worker (a LAZ chunk starts its arithmetic coder afresh, so chunks need
//! nothing from one another), into a buffer of that chunk's records that
//! the filter reads at once. Point formats 6–10 store each field in a
//! layer of its own: only the layers of x, y, z, the class, the flags, the
//! intensity and the point source are decoded (GPS time, scan angle, user
//! data, colour, NIR, waveform and extra bytes are skipped).

use std::path::Path;

use laz::DecompressionSelection;
use laz::laszip::ChunkTableEntry;

use super::laz_table::LazChunks;
use super::records::{Part, Records, Select, select_records};
use super::{Span, Stop, in_parallel, read_at};
use crate::error::Result;
use crate::survey::las::guard_decoder;

/// The layers ingest reads (x, y and the return numbers always come).
pub fn selection() -> DecompressionSelection {
    DecompressionSelection::base()
        .decompress_z()
        .decompress_classification()
        .decompress_flags()
        .decompress_intensity()
        .decompress_point_source_id()
}

/// A worker's buffers: the compressed chunk and its records.
#[derive(Default)]
pub(crate) struct Buffers {
    packed: Vec<u8>,
    records: Vec<u8>,
}

/// Every chunk through `s`, in parallel; the parts in file order.
pub(crate) fn select<T, K>(
    path: &Path,
    file: &std::fs::File,
    laz: &LazChunks,
    layout: &Records,
    s: &Select<T, K>,
) -> Vec<(Span, std::result::Result<Part, Stop>)>
where
    T: Fn(&mut [(f64, f64)]) -> Result<()> + Sync,
    K: Fn(f64, f64) -> bool + Sync,
{
    let spans: Vec<Span> = laz
        .chunks
        .iter()
        .enumerate()
        .map(|(index, c)| Span {
            index,
            first_point: c.first_point,
            start: c.start,
        })
        .collect();
    in_parallel(&spans, |b: &mut Buffers, span| {
        let k = span.index;
        let chunk = &laz.chunks[k];
        b.packed.resize(chunk.bytes as usize, 0);
        read_at(path, file, chunk.start, &mut b.packed).map_err(|e| {
            Stop::Read(format!(
                "chunk {k} ({} bytes at byte {}): {e}",
                chunk.bytes, chunk.start
            ))
        })?;
        b.records
            .resize((chunk.points * layout.len as u64) as usize, 0);
        let entry = ChunkTableEntry {
            point_count: chunk.points,
            byte_count: chunk.bytes,
        };
        guard_decoder(|| {
            laz::par_decompress_selective(
                &b.packed,
                &mut b.records,
                &laz.vlr,
                &[entry],
                selection(),
            )
        })
        .and_then(|r| r.map_err(|e| e.to_string()))
        .map_err(|e| Stop::Read(format!("chunk {k}: {e}")))?;
        let mut part = Part::default();
        select_records(&b.records, layout, s, &mut part).map_err(Stop::Fail)?;
        Ok(part)
    })
}
