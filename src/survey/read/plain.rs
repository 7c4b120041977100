//! Uncompressed LAS: the records in runs of about 4 MiB, each read with one
//! positioned read and decoded by a rayon worker.

use std::path::Path;

use super::records::{Part, Records, Select, select_records};
use super::{Span, Stop, in_parallel, read_at};
use crate::error::Result;
use crate::survey::las_raw::RawHeader;

/// Bytes of records per task: large enough that a read costs little next
/// to its decoding, small enough that the workers' buffers stay at a few MiB.
pub const SPAN_BYTES: u64 = 4 << 20;

/// The runs of records of `points` records from the start of the point data.
pub(crate) fn spans(raw: &RawHeader, points: u64) -> Vec<Span> {
    let len = u64::from(raw.record_length);
    let per = (SPAN_BYTES / len).max(1);
    (0..points.div_ceil(per))
        .map(|k| Span {
            index: k as usize,
            first_point: k * per,
            start: u64::from(raw.offset_to_points) + k * per * len,
        })
        .collect()
}

/// Every readable record of the file through `s`, in parallel; the parts in
/// file order.
pub(crate) fn select<T, K>(
    path: &Path,
    file: &std::fs::File,
    raw: &RawHeader,
    points: u64,
    layout: &Records,
    s: &Select<T, K>,
) -> Vec<(Span, std::result::Result<Part, Stop>)>
where
    T: Fn(&mut [(f64, f64)]) -> Result<()> + Sync,
    K: Fn(f64, f64) -> bool + Sync,
{
    let len = u64::from(raw.record_length);
    let per = (SPAN_BYTES / len).max(1);
    in_parallel(&spans(raw, points), |buf: &mut Vec<u8>, span| {
        let n = per.min(points - span.first_point);
        buf.resize((n * len) as usize, 0);
        read_at(path, file, span.start, buf).map_err(|e| Stop::Read(e.to_string()))?;
        let mut part = Part::default();
        select_records(buf, layout, s, &mut part).map_err(Stop::Fail)?;
        Ok(part)
    })
}
