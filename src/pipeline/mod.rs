//! `evroute run`: every stage in order, each reused when its inputs and
//! config are unchanged.
//!
//! synth (when the configured point clouds are the synthetic survey's:
//! redone when its keys changed or its tiles are gone) → ingest →
//! sections → validate (against `sections.reference`) → simulate (on the
//! extracted sections) → optimize (on them). A stage's key is a 64-bit
//! FNV-1a hash of its name, its config sections (as TOML) and the contents of
//! its input files. Each stage's key and a hash of the outputs it wrote are
//! recorded in `out/stages.json`; a stage whose key is unchanged is skipped
//! when its outputs are still the bytes it wrote. An output changed since
//! (edited by hand, as the stage files are meant to be) is kept and the
//! stage line says so; the stage commands run on their own (`evroute
//! sections`, …) drop their stage's record, so the next `run` redoes that
//! stage with pipeline.toml's settings rather than reuse a result made with
//! others. A failing stage stops the run and leaves every earlier output as
//! it was (each file is written atomically).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::config::Config;
use crate::error::{Error, Result};
use crate::io::atomic_write;

mod stages;

/// What a stage did.
#[derive(Debug, Clone, PartialEq)]
pub struct StageLine {
    /// Stage name.
    pub stage: &'static str,
    /// Reused from an earlier run (its key had not changed).
    pub cached: bool,
    /// Not run: it had nothing to work on (validate without a reference
    /// table); `summary` says why.
    pub skipped: bool,
    /// One line of what it did.
    pub summary: String,
    /// Wall time of the stage (s).
    pub seconds: f64,
}

/// Progress of the long stages, for a terminal's bars.
pub trait Progress {
    /// Ingest is about to read tile `i` of `n`.
    fn tile(&mut self, _i: usize, _n: usize) {}
    /// The drape has done `done` of `count` stations.
    fn drape(&mut self, _done: usize, _count: usize) {}
    /// The optimizer finished generation `g` of at most `max`.
    fn generation(&mut self, _g: usize, _max: usize) {}
    /// A stage ended.
    fn stage(&mut self, _line: &StageLine) {}
    /// A stage has something to say (shown at once: it may explain a
    /// failure that follows).
    fn warning(&mut self, _message: &str) {}
}

/// No progress display.
pub struct Quiet;
impl Progress for Quiet {}

/// FNV-1a 64.
#[derive(Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn file(&mut self, path: &Path) -> Result<()> {
        let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        self.bytes(path.to_string_lossy().as_bytes());
        self.bytes(&(data.len() as u64).to_le_bytes());
        self.bytes(&data);
        Ok(())
    }
}

fn toml_of<T: serde::Serialize>(v: &T) -> String {
    toml::to_string(v).unwrap_or_default()
}

fn key(stage: &str, parts: &[String], files: &[PathBuf]) -> Result<String> {
    let mut h = Fnv::new();
    h.bytes(stage.as_bytes());
    for p in parts {
        h.bytes(p.as_bytes());
    }
    for f in files {
        h.file(f)?;
    }
    Ok(format!("{:016x}", h.0))
}

/// What `out/stages.json` records of one stage.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Record {
    /// The stage's key (config and inputs).
    key: String,
    /// Each output's path and the hash of its bytes as the stage wrote them.
    outputs: BTreeMap<String, String>,
}

/// Each file's path and the hash of its contents; `None` if one is missing.
fn outputs_hash(files: &[PathBuf]) -> Option<BTreeMap<String, String>> {
    files
        .iter()
        .map(|f| {
            let mut h = Fnv::new();
            h.file(f).ok()?;
            Some((f.display().to_string(), format!("{:016x}", h.0)))
        })
        .collect()
}

/// The recorded stages (none when the file is missing, unreadable or of an
/// older layout: every stage is then redone).
fn load_keys(out: &Path) -> BTreeMap<String, Record> {
    std::fs::read_to_string(out.join("stages.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default()
}

fn save_keys(out: &Path, keys: &BTreeMap<String, Record>) -> Result<()> {
    let text = serde_json::to_string_pretty(keys).unwrap_or_default() + "\n";
    atomic_write(&out.join("stages.json"), text.as_bytes())
}

/// Drops the records of `stages` from `out_dir/stages.json`, so that the
/// next `evroute run` redoes them: for the stage commands run on their own,
/// whose settings or inputs may differ from the pipeline's. A missing
/// record file is not an error.
pub fn forget(out_dir: &Path, stages: &[&str]) -> Result<()> {
    let mut keys = load_keys(out_dir);
    let before = keys.len();
    keys.retain(|k, _| !stages.contains(&k.as_str()));
    if keys.len() == before {
        return Ok(());
    }
    save_keys(out_dir, &keys)
}

/// An error naming `key` unless `path` is a file.
fn require_file(key: &str, path: &Path, what: &str) -> Result<()> {
    if path.is_file() {
        return Ok(());
    }
    Err(Error::config(
        key,
        format!(
            "{}: no such file; expected {what}. A relative path in a config file is relative to that file's directory",
            path.display()
        ),
    ))
}

/// The run's state: its config and output folder, the recorded stages,
/// the lines so far and the progress display.
struct Runner<'a> {
    config: &'a Config,
    out: PathBuf,
    keys: BTreeMap<String, Record>,
    lines: Vec<StageLine>,
    progress: &'a mut dyn Progress,
}

impl Runner<'_> {
    /// Runs `work` unless `stage`'s recorded key is `k` and its `outputs`
    /// are still there (then it is reused, or kept as edited by hand);
    /// records what it wrote, shows the line and keeps it.
    fn step(
        &mut self,
        stage: &'static str,
        k: String,
        outputs: &[PathBuf],
        work: impl FnOnce(&mut dyn Progress) -> Result<String>,
    ) -> Result<StageLine> {
        let started = std::time::Instant::now();
        let recorded = self.keys.get(stage).filter(|r| r.key == k);
        let now = recorded.and_then(|_| outputs_hash(outputs));
        let line = if let (Some(r), Some(now)) = (recorded, now) {
            let edited: Vec<&str> = now
                .iter()
                .filter(|(path, hash)| r.outputs.get(*path) != Some(*hash))
                .map(|(path, _)| path.as_str())
                .collect();
            let summary = if edited.is_empty() {
                "unchanged, reused".to_string()
            } else {
                format!(
                    "kept as edited: {} changed since this stage wrote it (`evroute run --force` redoes it)",
                    edited.join(", ")
                )
            };
            StageLine {
                stage,
                cached: true,
                skipped: false,
                summary,
                seconds: started.elapsed().as_secs_f64(),
            }
        } else {
            self.keys.remove(stage);
            let mut summary = work(&mut *self.progress)?;
            if let Some(first) = outputs.first() {
                let names: Vec<String> = outputs
                    .iter()
                    .map(|p| {
                        p.file_name()
                            .map_or(String::new(), |n| n.to_string_lossy().into_owned())
                    })
                    .collect();
                summary = format!(
                    "{summary} -> {}/{{{}}}",
                    first
                        .parent()
                        .map_or(String::new(), |d| d.display().to_string()),
                    names.join(",")
                );
            }
            let written = outputs_hash(outputs).unwrap_or_default();
            self.keys.insert(
                stage.to_string(),
                Record {
                    key: k,
                    outputs: written,
                },
            );
            save_keys(&self.out, &self.keys)?;
            StageLine {
                stage,
                cached: false,
                skipped: false,
                summary,
                seconds: started.elapsed().as_secs_f64(),
            }
        };
        self.push(line.clone());
        Ok(line)
    }

    /// Shows `line` and keeps it in the run's lines.
    fn push(&mut self, line: StageLine) {
        self.progress.stage(&line);
        self.lines.push(line);
    }
}

/// Runs every stage. `force` redoes all of them.
pub fn run(config: &Config, force: bool, progress: &mut dyn Progress) -> Result<Vec<StageLine>> {
    let out = config.project.out_dir.clone();
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
    let keys = if force {
        BTreeMap::new()
    } else {
        load_keys(&out)
    };
    let mut r = Runner {
        config,
        out,
        keys,
        lines: Vec::new(),
        progress,
    };
    stages::synth(&mut r)?;
    let relocating = stages::ingest(&mut r)?;
    stages::sections(&mut r, relocating)?;
    stages::validate(&mut r)?;
    stages::simulate(&mut r)?;
    stages::optimize(&mut r)?;
    stages::report(&mut r)?;
    Ok(r.lines)
}
