//! A training run's folder, shared by the three trainers: where it is (`--out`, else
//! `runs/<config stem>`), its files (`config.toml`, `run.json`, `log.csv`,
//! `checkpoint.safetensors`), the checks that keep a new run from overwriting an old one
//! and a resume from starting without a checkpoint, and the append-only log.

use std::fs::File;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use crate::eval_cmd::write_atomic;
use crate::train::{Args, truncate_log_to};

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
    /// The run folder `args` names, created; with `--resume` it must hold a checkpoint,
    /// without it it must not.
    pub(crate) fn open(args: &Args) -> Result<Self> {
        let stem = args
            .config
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("run")
            .to_owned();
        let out = args
            .out
            .clone()
            .unwrap_or_else(|| crate::workspace_root().join("runs").join(&stem));
        std::fs::create_dir_all(&out)
            .with_context(|| format!("cannot create {}", out.display()))?;
        let dir = Self {
            ckpt: out.join("checkpoint.safetensors"),
            log: out.join("log.csv"),
            out,
        };
        match (args.resume, dir.ckpt.exists()) {
            (true, false) => bail!(
                "--resume: {} has no checkpoint.safetensors",
                dir.out.display()
            ),
            (false, true) => bail!(
                "{} already holds a run (checkpoint.safetensors); pass --resume to continue it or --out for a new one",
                dir.out.display()
            ),
            _ => Ok(dir),
        }
    }

    /// Starts a new run: the resolved config, `run` (what the run is: its config file, seed,
    /// commit, world) and the log's header, written first so that a run is described even
    /// if it is interrupted at once.
    pub(crate) fn start(
        &self,
        cfg: &impl serde::Serialize,
        run: serde_json::Value,
        header: &str,
    ) -> Result<()> {
        write_atomic(
            &self.out.join("config.toml"),
            toml::to_string(cfg)?.as_bytes(),
        )?;
        write_atomic(
            &self.out.join("run.json"),
            serde_json::to_string_pretty(&run)?.as_bytes(),
        )?;
        write_atomic(&self.log, format!("{header}\n").as_bytes())
    }

    /// On resume: cuts the log back to the `units` rows the checkpoint holds.
    pub(crate) fn resumed(&self, units: u64, header: &str) -> Result<()> {
        truncate_log_to(&self.log, units, header)?;
        eprintln!("resuming {} at unit {units}", self.out.display());
        Ok(())
    }

    /// The log, opened for appending.
    pub(crate) fn append_log(&self) -> Result<File> {
        std::fs::OpenOptions::new()
            .append(true)
            .open(&self.log)
            .with_context(|| format!("cannot append to {}", self.log.display()))
    }
}
