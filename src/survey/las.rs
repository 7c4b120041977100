//! LAS/LAZ tiles: a raw check of the bytes first ([`super::las_raw`], so a
//! lying header gives a clear error instead of a huge allocation or a bare
//! "failed to fill whole buffer"), the CRS from the VLRs, and streaming of
//! points in chunks. The decoders run under [`guard_decoder`], so that a
//! panic inside them on corrupt bytes becomes an error too.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::{Error, Result};
use crate::survey::crs::Crs;
use crate::survey::las_raw::tile_err;
pub use crate::survey::las_raw::{MAX_CHUNK_BYTES, RawHeader, read_raw, read_raw_header};
use crate::survey::read::Records;
use crate::survey::read::copc::{CopcIndex, CopcRead};
use crate::survey::read::laz_table::LazChunks;
use crate::survey::units::{self, Declared, GeoKeys, GeoValue};

/// Points per chunk when streaming a tile.
pub const CHUNK_POINTS: u64 = 1 << 20;

/// How many [`guard_decoder`] calls are running (any thread).
static GUARDED: AtomicUsize = AtomicUsize::new(0);

/// Whether a [`guard_decoder`] call is running: a panic hook can stay quiet
/// about a decoder's panic that the guard turns into an error.
pub fn decoder_guard_active() -> bool {
    GUARDED.load(Ordering::SeqCst) > 0
}

/// Runs a `las`/`laz` decoding step; a panic inside it (those crates assert
/// on some corrupt inputs that the raw checks do not foresee) comes back as
/// `Err` with the panic's message instead of ending the process.
pub fn guard_decoder<T>(f: impl FnOnce() -> T) -> std::result::Result<T, String> {
    GUARDED.fetch_add(1, Ordering::SeqCst);
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    GUARDED.fetch_sub(1, Ordering::SeqCst);
    out.map_err(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".into());
        format!("the LAS/LAZ decoder failed on these bytes: {what}")
    })
}

/// A tile opened for reading.
pub struct Tile {
    /// The file.
    pub path: PathBuf,
    /// Raw header facts.
    pub raw: RawHeader,
    /// Header bounds (min x, min y, max x, max y) in the file's CRS.
    pub bounds: [f64; 4],
    /// CRS from the VLRs (`None` if the file declares none or it is unusable).
    pub crs: Option<Crs>,
    /// Everything the CRS VLRs declare: CRS, horizontal and vertical units.
    pub declared: Declared,
    /// Why a declared CRS is unusable (a grid datum, an unknown unit), for
    /// the stage's error when no `survey.crs` is given.
    pub crs_error: Option<String>,
    /// How many points can be read (less than the header says when truncated).
    pub readable_points: u64,
    /// Non-fatal remarks (truncation, unusable CRS VLRs).
    pub warnings: Vec<String>,
    /// Where each LAZ chunk lies (`None` for LAS, or a LAZ the `las` crate
    /// reads alone: no chunk table, or the point-wise coder).
    pub(crate) laz: Option<LazChunks>,
    /// The record layout and the x, y, z transforms.
    pub(crate) records: Records,
    /// The octree of a COPC file (`None` for any other).
    pub(crate) copc: Option<CopcIndex>,
    /// What the last [`Tile::select_within`] of a COPC file decoded.
    pub copc_read: Option<CopcRead>,
    reader: las::Reader,
}

impl Tile {
    /// The octree of a COPC file (`None` for any other file).
    pub fn copc(&self) -> Option<&CopcIndex> {
        self.copc.as_ref()
    }

    /// Opens a tile: raw header check, las reader, CRS from WKT or GeoTIFF keys.
    pub fn open(path: &Path) -> Result<Tile> {
        let (raw, laz) = read_raw(path)?;
        let copc = {
            let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
            crate::survey::read::copc::read_index(path, &mut f, &raw)?
        };
        let opened = guard_decoder(|| las::Reader::from_path(path)).map_err(|m| {
            tile_err(
                path,
                format!("cannot read the header or VLRs: {m}: the file is corrupt"),
            )
        })?;
        let reader = opened.map_err(|e| {
            let hint = if e.to_string().contains("PointWise") {
                ": this LAZ uses the point-wise compressor of LASzip 1.2r0, which the laz crate cannot read; re-compress it with a current LASzip (e.g. `pdal translate in.laz out.laz`)"
            } else {
                ""
            };
            tile_err(path, format!("cannot read the header or VLRs: {e}{hint}"))
        })?;
        let header = reader.header();
        let records = Records::new(raw.point_format, raw.record_length, header.transforms());
        let b = header.bounds();
        let bounds = [b.min.x, b.min.y, b.max.x, b.max.y];
        let mut warnings = Vec::new();
        let (declared, crs_error) = match declared_crs(header) {
            Ok((d, remark)) => {
                if let Some(r) = remark {
                    warnings.push(format!("{}: {r}", path.display()));
                }
                (d, None)
            }
            Err(e) => {
                let e = format!("{}: {e}", path.display());
                warnings.push(e.clone());
                (Declared::default(), Some(e))
            }
        };
        let crs = declared.crs.clone();
        let mut readable_points = raw.number_of_points;
        if !raw.compressed {
            let fit =
                (raw.file_length - u64::from(raw.offset_to_points)) / u64::from(raw.record_length);
            if fit < readable_points {
                warnings.push(format!(
                    "{}: truncated: the header says {} points, the file holds {fit} (it ends at byte {}); reading those",
                    path.display(),
                    raw.number_of_points,
                    raw.file_length
                ));
                readable_points = fit;
            }
        }
        if raw.number_of_points > 0 && readable_points == 0 {
            return Err(tile_err(
                path,
                format!(
                    "the header claims {} points but the file ends at byte {}, where the points should start (offset {}): it holds no point records",
                    raw.number_of_points, raw.file_length, raw.offset_to_points
                ),
            ));
        }
        Ok(Tile {
            path: path.to_path_buf(),
            raw,
            bounds,
            crs,
            declared,
            crs_error,
            readable_points,
            warnings,
            laz,
            records,
            copc,
            copc_read: None,
            reader,
        })
    }

    /// Streams the points in chunks: `f(x, y, z, class)` per chunk. Returns
    /// the number of points read; a read error after some points is a warning
    /// (the readable part is kept), before any point an error.
    pub fn stream(&mut self, mut f: impl FnMut(&[f64], &[f64], &[f64], &[u8])) -> Result<u64> {
        self.stream_with_flags(|x, y, z, c, _| f(x, y, z, c))
    }

    /// [`Tile::stream`] with each point's [`PointFlags`] bits too:
    /// `f(x, y, z, class, flags)`.
    pub fn stream_with_flags(
        &mut self,
        mut f: impl FnMut(&[f64], &[f64], &[f64], &[u8], &[u8]),
    ) -> Result<u64> {
        self.stream_chunks(|c| f(c.x, c.y, c.z, c.class, c.flags))
    }

    /// Streams the points in chunks with every attribute evroute reads
    /// ([`Chunk`]: x, y, z, class, flags, intensity, point_source_id).
    /// Returns the number of points read; a read error after some points is
    /// a warning (the readable part is kept), before any point an error.
    pub fn stream_chunks(&mut self, mut f: impl FnMut(&Chunk)) -> Result<u64> {
        let header = self.reader.header().clone();
        let mut data = las::PointDataBuilder::new().for_header(&header).build();
        let mut buf = ChunkBuf::default();
        let mut read = 0u64;
        while read < self.readable_points {
            let want = CHUNK_POINTS.min(self.readable_points - read);
            let filled = guard_decoder(|| self.reader.fill_points(want, &mut data))
                .unwrap_or_else(|m| Err(las::Error::Io(std::io::Error::other(m))));
            match filled {
                Ok(0) => break,
                Ok(k) => {
                    buf.fill(&data);
                    f(&buf.chunk());
                    read += k;
                }
                Err(e) => {
                    let offset = u64::from(self.raw.offset_to_points)
                        + read * u64::from(self.raw.record_length);
                    let msg = format!(
                        "{}: reading stopped after {read} of {} points (near byte {offset}): {e}",
                        self.path.display(),
                        self.raw.number_of_points
                    );
                    if read == 0 {
                        return Err(tile_err(
                            &self.path,
                            format!("no point could be read (near byte {offset}): {e}"),
                        ));
                    }
                    self.warnings.push(msg);
                    break;
                }
            }
        }
        Ok(read)
    }
}

/// One chunk of streamed points, column by column (all of one length).
pub struct Chunk<'a> {
    /// Easting (file units).
    pub x: &'a [f64],
    /// Northing (file units).
    pub y: &'a [f64],
    /// Elevation (file units).
    pub z: &'a [f64],
    /// ASPRS class.
    pub class: &'a [u8],
    /// [`PointFlags`] bits.
    pub flags: &'a [u8],
    /// Raw intensity (0 where the survey recorded none).
    pub intensity: &'a [u16],
    /// LAS `point_source_id` (the flight line).
    pub source_id: &'a [u16],
}

/// The columns a chunk is decoded into, reused from chunk to chunk.
#[derive(Default)]
struct ChunkBuf {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    class: Vec<u8>,
    flags: Vec<u8>,
    intensity: Vec<u16>,
    source_id: Vec<u16>,
}

impl ChunkBuf {
    fn fill(&mut self, data: &las::PointData) {
        self.x.clear();
        self.x.extend(data.x());
        self.y.clear();
        self.y.extend(data.y());
        self.z.clear();
        self.z.extend(data.z());
        self.class.clear();
        self.class.extend(data.classification());
        self.flags.clear();
        self.flags.extend(point_flags(data));
        self.intensity.clear();
        self.intensity.extend(data.intensity());
        self.source_id.clear();
        self.source_id.extend(data.point_source_id());
    }

    fn chunk(&self) -> Chunk<'_> {
        Chunk {
            x: &self.x,
            y: &self.y,
            z: &self.z,
            class: &self.class,
            flags: &self.flags,
            intensity: &self.intensity,
            source_id: &self.source_id,
        }
    }
}

/// Flag bits of a point, as [`Tile::stream_with_flags`] gives them.
pub struct PointFlags;

impl PointFlags {
    /// LAS "withheld": the spec (1.4 R15) says to treat the point as deleted.
    pub const WITHHELD: u8 = 1;
    /// LAS 1.4 "overlap" (formats 6–10; formats 0–5 use class 12 instead).
    pub const OVERLAP: u8 = 2;
}

/// The withheld and overlap bits of each record: byte 15 bit 7 in formats
/// 0–5; the classification flags of byte 15 (bit 2 withheld, bit 3
/// overlap) in formats 6–10.
fn point_flags(data: &las::PointData) -> impl Iterator<Item = u8> + '_ {
    let extended = data.format().is_extended;
    let len = data.record_len().max(1);
    data.raw_bytes().chunks_exact(len).map(move |rec| {
        let b = rec.get(15).copied().unwrap_or(0);
        if extended {
            (b >> 2) & 1 | ((b >> 3) & 1) << 1
        } else {
            b >> 7
        }
    })
}

/// The CRS and units a header's VLRs declare: the WKT VLR when it is
/// usable, else the GeoTIFF keys. An unusable WKT beside usable keys is a
/// warning (the second item); with nothing usable, the first reason is the error.
fn declared_crs(header: &las::Header) -> std::result::Result<(Declared, Option<String>), String> {
    let mut wkt_error = None;
    if let Some(bytes) = header.get_wkt_crs_bytes() {
        let wkt = String::from_utf8_lossy(bytes);
        match units::from_wkt(wkt.trim_end_matches('\0')) {
            Ok(d) => return Ok((d, None)),
            Err(e) => wkt_error = Some(format!("WKT CRS not usable ({e})")),
        }
    }
    let keys = match header.get_geotiff_crs() {
        Ok(Some(gt)) => geo_keys(&gt),
        Ok(None) => return wkt_error.map_or(Ok((Declared::default(), None)), Err),
        Err(e) => return Err(wkt_error.unwrap_or(format!("GeoTIFF keys are malformed ({e})"))),
    };
    match units::from_geotiff(&keys) {
        Ok(d) if d.crs.is_some() => Ok((d, wkt_error)),
        Ok(d) => wkt_error.map_or(Ok((d, None)), Err),
        Err(e) => Err(wkt_error.unwrap_or(format!("GeoTIFF CRS keys not usable ({e})"))),
    }
}

/// The `las` crate's GeoTIFF entries as [`GeoKeys`].
fn geo_keys(gt: &las::crs::GeoTiffCrs) -> GeoKeys {
    gt.entries
        .iter()
        .map(|e| {
            let v = match &e.data {
                las::crs::GeoTiffData::U16(v) => GeoValue::Short(*v),
                las::crs::GeoTiffData::Doubles(d) => GeoValue::Doubles(d.clone()),
                las::crs::GeoTiffData::String(t) => GeoValue::Text(t.clone()),
            };
            (e.id, v)
        })
        .collect()
}

/// Expands paths and simple globs (`*` and `?` in the file name) in order;
/// each pattern must match at least one file.
pub fn expand(patterns: &[String]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for pat in patterns {
        let path = Path::new(pat);
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !name.contains(['*', '?']) {
            if !path.is_file() {
                return Err(Error::config(
                    "survey.point_clouds",
                    format!(
                        "{pat}: no such file (run `evroute synth` to make a synthetic survey, or point survey.point_clouds at your tiles)"
                    ),
                ));
            }
            out.push(path.to_path_buf());
            continue;
        }
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let mut matched: Vec<PathBuf> = std::fs::read_dir(dir)
            .map(|rd| {
                rd.filter_map(|e| e.ok())
                    .map(|e| e.path())
                    .filter(|p| {
                        p.is_file()
                            && p.file_name()
                                .is_some_and(|n| glob_match(&name, &n.to_string_lossy()))
                    })
                    .collect()
            })
            .unwrap_or_default();
        matched.sort();
        if matched.is_empty() {
            return Err(Error::config(
                "survey.point_clouds",
                format!(
                    "{pat} matches no file (run `evroute synth` to make a synthetic survey, or point survey.point_clouds at your tiles)"
                ),
            ));
        }
        out.extend(matched);
    }
    Ok(out)
}

/// `*` (any run) and `?` (one character) matching.
fn glob_match(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    let (mut pi, mut ni, mut star, mut mark) = (0, 0, None, 0);
    while ni < n.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == n[ni]) {
            pi += 1;
            ni += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some(pi);
            mark = ni;
            pi += 1;
        } else if let Some(s) = star {
            pi = s + 1;
            mark += 1;
            ni = mark;
        } else {
            return false;
        }
    }
    while pi < p.len() && p[pi] == '*' {
        pi += 1;
    }
    pi == p.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_decoder_panic_comes_back_as_an_error() {
        let e = guard_decoder(|| -> u32 { panic!("chunk {} is short", 3) }).unwrap_err();
        assert!(
            e.contains("decoder failed") && e.contains("chunk 3 is short"),
            "{e}"
        );
        assert!(!decoder_guard_active());
        assert_eq!(guard_decoder(|| 7), Ok(7));
    }

    #[test]
    fn globs() {
        assert!(glob_match("*.laz", "tile_1.laz"));
        assert!(glob_match("t?le_*.la?", "tile_12.las"));
        assert!(!glob_match("*.laz", "tile.las"));
        assert!(glob_match("*", ""));
    }
}
