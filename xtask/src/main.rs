//! `cargo xtask`: the user-facing commands of groupnav (thin glue over the library crates).

mod bench;
mod bench_crowd;
mod bench_snce;
mod eval_cmd;
mod from_scratch;
mod layers;
mod render;
mod replay;
mod scenarios;
mod table1;
mod tidy;
mod train;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

// Training allocates and frees large tensor buffers; glibc's malloc returns them to the
// system each time (docs/perf.md).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "groupnav: group-aware robot navigation in crowds"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Replay a scenario in the PySocialForce golden format and print its trajectory as JSON.
    SfReplay(replay::Args),
    /// Run a benchmark suite and print a table (or JSON).
    Bench(bench::Args),
    /// Train a policy with PPO (no arguments: the shipped group-aware policy).
    Train(train::Args),
    /// Evaluate policies on the paper's settings and write Table I.
    Eval(eval_cmd::Args),
    /// Table I: the six shipped models (the paper's four, groupnav's recipe, the control) in the four settings of the paper's world, beside the paper's numbers; with --from-scratch, the paper's five models trained first.
    Table1(table1::Args),
    /// Draw one trial: trajectories (.png) or an animation (.gif); --compare adds a second policy.
    Render(render::Args),
    /// Sample scenes of a setting, print their group statistics, optionally draw one.
    Scenarios(scenarios::Args),
    /// Check that every crate depends only on lower layers (docs/ARCHITECTURE.md).
    CheckLayers,
    /// Check the source conventions: `//!` headers, no bare f64 in sim crates.
    Tidy,
}

/// candle's CPU backend splits element-wise ops over a spinning thread pool and, for every
/// matrix product, reads the CPU list from /proc unless `RAYON_NUM_THREADS` is set. On the
/// small tensors of the SocialNCE student that made an epoch 4× slower than one thread
/// (docs/perf.md); our own parallelism (rayon, over environments and batch halves) is
/// unaffected, and results are the same either way (tested bit for bit).
///
/// Under `cargo xtask`, `.cargo/config.toml` has already set `RAYON_NUM_THREADS = 2` (the
/// project machine's cores) unless the caller set it; this default (the core count) applies
/// to the binary run directly.
fn set_thread_defaults() {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for (key, value) in [("CANDLE_NUM_THREADS", 1), ("RAYON_NUM_THREADS", cores)] {
        if std::env::var_os(key).is_none() {
            // SAFETY: called first thing in `main`, before any other thread exists, so no
            // thread can read the environment concurrently.
            #[allow(unsafe_code)]
            unsafe {
                std::env::set_var(key, value.to_string());
            }
        }
    }
}

fn main() -> ExitCode {
    set_thread_defaults();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::SfReplay(args) => replay::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Scenarios(args) => scenarios::run(&args),
        Command::Eval(args) => eval_cmd::run(&args),
        Command::Train(args) => train::run(&args),
        Command::Render(args) => render::run(&args),
        Command::Table1(args) => table1::run(&args),
        Command::CheckLayers => layers::check(&workspace_root()).map(|()| println!("layers ok")),
        Command::Tidy => tidy::check(&workspace_root()).map(|()| println!("tidy ok")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// The workspace root (the parent of this crate's directory).
pub(crate) fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace root")
        .to_path_buf()
}
