//! A training run's folder, shared by the three trainers: where it is (`--out`, else
//! `runs/<config stem>`), its files (`config.toml`, `run.json`, `log.csv`,
//! `checkpoint.safetensors`), the checks that keep a new run from overwriting an old one
//! and a resume from starting without a checkpoint, and the append-only log, one row per
//! unit of work serialised from the trainer's row struct (its leaf field names, nested
//! structs' included, are the header: `columns.rs`).

use std::fs::File;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::file;
use crate::{Error, Result, RunSpec};

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    groupnav_files::write_atomic(path, bytes)
        .map_err(|e| file(path, format!("cannot write it ({e})")))
}

/// The folder of one run.
pub(crate) struct RunDir {
    /// The folder.
    pub(crate) out: PathBuf,
    /// Its checkpoint.
    pub(crate) ckpt: PathBuf,
    /// Its CSV log.
    pub(crate) log: PathBuf,
}

impl RunDir {
    /// The run folder `spec` names, created; with `resume` it must hold a checkpoint,
    /// without it it must not.
    pub(crate) fn open(spec: &RunSpec) -> Result<Self> {
        let stem = spec
            .config
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("run")
            .to_owned();
        let out = spec
            .out
            .as_ref()
            .map_or_else(|| spec.root.join("runs").join(&stem), |o| spec.resolve(o));
        std::fs::create_dir_all(&out).map_err(|e| file(&out, format!("cannot create it ({e})")))?;
        let dir = Self {
            ckpt: out.join("checkpoint.safetensors"),
            log: out.join("log.csv"),
            out,
        };
        let refuse = |why: &str| Error::RunDir {
            path: dir.out.clone(),
            why: why.to_owned(),
        };
        match (spec.resume, dir.ckpt.exists()) {
            (true, false) => Err(refuse("resume: it has no checkpoint.safetensors")),
            (false, true) => Err(refuse(
                "it already holds a run (checkpoint.safetensors); resume it (--resume) or choose another output folder (--out)",
            )),
            _ => Ok(dir),
        }
    }

    /// Starts a new run: the resolved config, `run` (what the run is: its config file, seed,
    /// commit, world) and the log's header, written first so that a run is described even
    /// if it is interrupted at once.
    pub(crate) fn start<Row: Serialize + Default>(
        &self,
        cfg: &impl Serialize,
        run: serde_json::Value,
    ) -> Result<()> {
        write_atomic(
            &self.out.join("config.toml"),
            toml::to_string(cfg)
                .map_err(|e| file(&self.out.join("config.toml"), e))?
                .as_bytes(),
        )?;
        write_atomic(
            &self.out.join("run.json"),
            serde_json::to_string_pretty(&run)
                .map_err(|e| file(&self.out.join("run.json"), e))?
                .as_bytes(),
        )?;
        write_atomic(&self.log, format!("{}\n", header::<Row>()?).as_bytes())
    }

    /// On resume: cuts the log back to the `units` rows the checkpoint holds.
    pub(crate) fn resumed<Row: Serialize + Default>(&self, units: u64) -> Result<()> {
        truncate_log_to(&self.log, units, &header::<Row>()?)
    }

    /// The log, opened for appending rows.
    pub(crate) fn append_log(&self) -> Result<Log> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&self.log)
            .map_err(|e| file(&self.log, format!("cannot append to it ({e})")))?;
        Ok(Log {
            writer: csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(file),
            path: self.log.clone(),
        })
    }
}

/// `log.csv`, open for appending.
pub(crate) struct Log {
    writer: csv::Writer<File>,
    path: PathBuf,
}

impl Log {
    /// Appends one row.
    pub(crate) fn write(&mut self, row: &impl Serialize) -> Result<()> {
        self.writer
            .serialize(row)
            .map_err(|e| file(&self.path, format!("cannot write it ({e})")))
    }

    /// Writes what is buffered (before a checkpoint, so the log holds every row it covers).
    pub(crate) fn flush(&mut self) -> Result<()> {
        self.writer
            .flush()
            .map_err(|e| file(&self.path, format!("cannot write it ({e})")))
    }
}

/// The header line of a log of `Row`s: its field names.
fn header<Row: Serialize + Default>() -> Result<String> {
    let mut names = Vec::new();
    Row::default()
        .serialize(crate::columns::Names(&mut names))
        .map_err(|e| file(Path::new("log.csv"), format!("no header ({e})")))?;
    Ok(names.join(","))
}

/// Drops the rows after unit `units` (written after the checkpoint a run resumes from).
fn truncate_log_to(path: &Path, units: u64, header: &str) -> Result<()> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|_| format!("{header}\n"));
    let mut kept = String::new();
    for (k, line) in text.lines().enumerate() {
        let keep = k == 0
            || line
                .split(',')
                .next()
                .and_then(|x| x.parse::<u64>().ok())
                .is_some_and(|i| i <= units);
        if keep {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    write_atomic(path, kept.as_bytes())
}
