//! The fields ingest reads, straight from the bytes of a point record
//! (LAS 1.4 R15, tables 7–17: formats 0–10 share the first 20 bytes' meaning
//! up to the classification; 6–10 move it and the point source id).

use crate::road::RoadPoint;
use crate::survey::classes::ClassCounts;

/// Where the fields sit in one tile's records, and how x, y, z are scaled.
#[derive(Debug, Clone, Copy)]
pub struct Records {
    /// Bytes per record (the header's, extra bytes included).
    pub len: usize,
    /// Point formats 6–10.
    pub extended: bool,
    /// Scale of x, y, z (the header's).
    pub scale: [f64; 3],
    /// Offset of x, y, z (the header's).
    pub offset: [f64; 3],
}

impl Records {
    /// The layout of `format` records of `len` bytes with the header's
    /// transforms.
    pub fn new(format: u8, len: u16, transforms: &las::Vector<las::Transform>) -> Records {
        let t = transforms;
        Records {
            len: usize::from(len),
            extended: format >= 6,
            scale: [t.x.scale, t.y.scale, t.z.scale],
            offset: [t.x.offset, t.y.offset, t.z.offset],
        }
    }

    /// The ASPRS class and the [`crate::survey::las::PointFlags`] bits:
    /// formats 0–5 keep the class in the low 5 bits of byte 15 and
    /// "withheld" in its bit 7; formats 6–10 the flags in byte 15 (bit 2
    /// withheld, bit 3 overlap) and the class in byte 16.
    #[inline]
    pub fn class_flags(&self, rec: &[u8]) -> (u8, u8) {
        let b = rec[15];
        if self.extended {
            (rec[16], (b >> 2) & 1 | ((b >> 3) & 1) << 1)
        } else {
            (b & 0x1f, b >> 7)
        }
    }

    /// Coordinate `axis` (0 x, 1 y, 2 z) in file units: scale × the stored
    /// i32 + offset, the `las` crate's own expression, so bit for bit the same.
    #[inline]
    pub fn coord(&self, rec: &[u8], axis: usize) -> f64 {
        let at = 4 * axis;
        let n = i32::from_le_bytes([rec[at], rec[at + 1], rec[at + 2], rec[at + 3]]);
        self.scale[axis] * f64::from(n) + self.offset[axis]
    }

    /// Raw intensity (bytes 12–13 in every format).
    #[inline]
    pub fn intensity(&self, rec: &[u8]) -> u16 {
        u16::from_le_bytes([rec[12], rec[13]])
    }

    /// The point source id (flight line): bytes 18–19, or 20–21 in 6–10.
    #[inline]
    pub fn source_id(&self, rec: &[u8]) -> u16 {
        let at = if self.extended { 20 } else { 18 };
        u16::from_le_bytes([rec[at], rec[at + 1]])
    }
}

/// What ingest keeps of a tile's points, and how to decide.
pub struct Select<T, K> {
    /// File x, y into the working frame, in place (the stage's
    /// `Frame::tile_to_work` for this tile).
    pub to_work: T,
    /// Whether a working-frame (x, y) is kept (the corridor's test).
    pub keep: K,
    /// Metres per unit of the file's z.
    pub z_m_per_unit: f64,
    /// `survey.drop_overlap`.
    pub drop_overlap: bool,
}

/// The kept points of a run of records and the counts of all of them.
#[derive(Debug, Default)]
pub struct Part {
    /// Admitted points inside the corridor, in file order.
    pub points: Vec<RoadPoint>,
    /// Flag and class counts of every record decoded.
    pub counts: ClassCounts,
    /// Records decoded.
    pub read: u64,
}

/// Records per batch: the admitted points' x, y wait in a scratch buffer of
/// this many (64 KiB) for the frame transform, small enough to stay in cache.
const BATCH: usize = 4096;

/// Decodes whole records in `bytes` into `part`: every record is counted
/// ([`ClassCounts::admit`]), only the admitted ones' x, y are decoded and
/// transformed, only those the corridor keeps get z, intensity, source id.
pub fn select_records<T, K>(
    bytes: &[u8],
    layout: &Records,
    s: &Select<T, K>,
    part: &mut Part,
) -> crate::Result<()>
where
    T: Fn(&mut [(f64, f64)]) -> crate::Result<()>,
    K: Fn(f64, f64) -> bool,
{
    let len = layout.len;
    let mut xy: Vec<(f64, f64)> = Vec::with_capacity(BATCH);
    let mut at: Vec<u32> = Vec::with_capacity(BATCH);
    for batch in bytes.chunks(BATCH * len) {
        xy.clear();
        at.clear();
        for (k, rec) in batch.chunks_exact(len).enumerate() {
            let (class, flags) = layout.class_flags(rec);
            if part
                .counts
                .admit(class, flags, layout.extended, s.drop_overlap)
            {
                xy.push((layout.coord(rec, 0), layout.coord(rec, 1)));
                at.push(k as u32);
            }
        }
        (s.to_work)(&mut xy)?;
        for (&(x, y), &k) in xy.iter().zip(&at) {
            if (s.keep)(x, y) {
                let rec = &batch[k as usize * len..][..len];
                part.points.push(RoadPoint {
                    x,
                    y,
                    z: layout.coord(rec, 2) * s.z_m_per_unit,
                    intensity: layout.intensity(rec),
                    source_id: layout.source_id(rec),
                    class: layout.class_flags(rec).0,
                });
            }
        }
        part.read += (batch.len() / len) as u64;
    }
    Ok(())
}
