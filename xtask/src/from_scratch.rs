//! `cargo xtask table1 --from-scratch [--out DIR] [--lanes 2]`: Table I from nothing. Trains
//! the paper's five models from their shipped configs in `DIR/runs/` (SARL; the group-aware
//! policy and its control beside it; then the two SocialNCE students from that SARL, the
//! demonstrations collected once, by the first, and read by the second), then evaluates
//! them as `cargo xtask table1 --model ...` does into `DIR`. One progress bar per run and
//! one over the whole job with its ETA; run it again after an interruption and it goes on
//! where it stopped (each run resumes from its checkpoint).

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use groupnav_train::pipeline::{JobObserver, Stage, Wait, run_job};
use groupnav_train::{Outcome, RunSpec};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// The job's runs in the order the lanes take them: (run folder and shipped log name,
/// training config, what it waits for).
const STAGES: [(&str, &str, Wait); 5] = [
    ("sarl", "configs/train/sarl.toml", Wait::None),
    ("group_aware", "configs/train/group_aware.toml", Wait::None),
    (
        "group_unaware",
        "configs/train/group_unaware.toml",
        Wait::None,
    ),
    (
        "socialnce",
        "configs/train/socialnce.toml",
        Wait::Finished(0),
    ),
    // Its demonstrations are the first student's, written by its first unit.
    (
        "socialnce_nocl",
        "configs/train/socialnce_nocl.toml",
        Wait::Units(3, 1),
    ),
];

/// The rows of Table I, in the paper's order (stage folders).
const ROWS: [&str; 5] = [
    "group_aware",
    "sarl",
    "socialnce_nocl",
    "socialnce",
    "group_unaware",
];

/// The job's stages under `out`.
fn stages(root: &Path, out: &Path) -> Vec<Stage> {
    let runs = out.join("runs");
    STAGES
        .iter()
        .map(|&(name, config, wait)| {
            let mut spec = RunSpec {
                out: Some(runs.join(name)),
                ..RunSpec::new(config, root)
            };
            if name.starts_with("socialnce") {
                spec.expert = Some(runs.join("sarl/model.safetensors"));
            }
            if name == "socialnce_nocl" {
                spec.demonstrations = Some(runs.join("socialnce/checkpoint.safetensors"));
            }
            Stage {
                name: name.to_owned(),
                spec,
                wait,
            }
        })
        .collect()
}

/// Trains the five models under `out` on `lanes` threads; their model files in Table I's
/// row order.
pub(crate) fn train_all(out: &Path, lanes: usize) -> Result<Vec<PathBuf>> {
    let root = crate::workspace_root();
    // Where the user asked (from the working directory), as the tables are written.
    let out =
        &std::path::absolute(out).with_context(|| format!("output folder {}", out.display()))?;
    let stages = stages(&root, out);
    // Each config before anything trains; the students' need the expert the job trains,
    // so theirs are checked when they start.
    for s in stages.iter().filter(|s| s.spec.expert.is_none()) {
        groupnav_train::check(&s.spec).with_context(|| format!("stage `{}`", s.name))?;
    }
    let watch = Watch::new(&root, &stages, lanes);
    let started = Instant::now();
    let outcomes = run_job(&stages, lanes, &watch)?;
    watch.finish();
    let unfinished: Vec<&str> = outcomes
        .iter()
        .zip(&stages)
        .filter(|(o, _)| !o.as_ref().is_some_and(|o| o.finished))
        .map(|(_, s)| s.name.as_str())
        .collect();
    if !unfinished.is_empty() {
        bail!(
            "unfinished runs: {} (run the command again to go on)",
            unfinished.join(", ")
        );
    }
    eprintln!(
        "trained the five models in {} ({:.0} s this time)",
        out.join("runs").display(),
        started.elapsed().as_secs_f64()
    );
    Ok(ROWS
        .iter()
        .map(|r| out.join("runs").join(r).join("model.safetensors"))
        .collect())
}

/// Seconds each unit took in the shipped run (`models/logs/NAME.csv.gz`'s `wall_s`), the
/// ETA's prior; `None` without the log.
fn shipped_unit_seconds(root: &Path, name: &str) -> Option<Vec<f64>> {
    let file = std::fs::File::open(root.join(format!("models/logs/{name}.csv.gz"))).ok()?;
    let mut csv = csv::Reader::from_reader(flate2::read::GzDecoder::new(file));
    let column = csv.headers().ok()?.iter().position(|h| h == "wall_s")?;
    let mut last = 0.0;
    let mut costs = Vec::new();
    for row in csv.records() {
        let wall: f64 = row.ok()?.get(column)?.parse().ok()?;
        // A resumed run's clock starts again at 0.
        costs.push(if wall >= last { wall - last } else { wall });
        last = wall;
    }
    Some(costs)
}

/// One stage as the ETA sees it.
#[derive(Clone)]
struct Progress {
    /// Prior seconds of each unit (the shipped run's).
    prior: Vec<f64>,
    /// Units in all.
    total: u64,
    done: u64,
    /// Units done when this invocation started it, and when.
    from: Option<(u64, Instant)>,
    finished: bool,
}

impl Progress {
    fn prior_of(&self, units: std::ops::Range<u64>) -> f64 {
        let mean = self.prior.iter().sum::<f64>() / self.prior.len().max(1) as f64;
        units
            .map(|u| self.prior.get(u as usize).copied().unwrap_or(mean))
            .sum()
    }

    /// Actual over prior seconds of the units done since it started here.
    fn pace(&self) -> Option<f64> {
        let (from, at) = self.from?;
        let prior = self.prior_of(from..self.done);
        (self.done > from && prior > 0.0).then(|| at.elapsed().as_secs_f64() / prior)
    }
}

/// Seconds left for the whole job: the lanes' list schedule replayed with what is left of
/// each stage, at the pace seen so far.
fn eta(stages: &[(Wait, Progress)], lanes: usize) -> f64 {
    let paces: Vec<f64> = stages.iter().filter_map(|(_, p)| p.pace()).collect();
    let pace = if paces.is_empty() {
        1.0
    } else {
        paces.iter().sum::<f64>() / paces.len() as f64
    };
    let n = stages.len();
    let mut lane_free = vec![0.0f64; lanes.max(1)];
    let (mut start, mut end) = (vec![0.0f64; n], vec![0.0f64; n]);
    for (i, (wait, p)) in stages.iter().enumerate() {
        let left = if p.finished {
            0.0
        } else {
            p.prior_of(p.done..p.total) * p.pace().unwrap_or(pace)
        };
        let ready = match *wait {
            Wait::None => 0.0,
            Wait::Finished(j) => end[j],
            Wait::Units(j, u) => {
                let q = &stages[j].1;
                if q.done >= u || q.finished {
                    0.0
                } else {
                    start[j] + q.prior_of(q.done..u) * q.pace().unwrap_or(pace)
                }
            }
        };
        let running = p.from.is_some();
        let (lane, free) = lane_free
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("one lane");
        start[i] = if running || p.finished {
            0.0
        } else {
            free.max(ready)
        };
        end[i] = start[i] + left;
        if !p.finished {
            lane_free[lane] = if running { left.max(free) } else { end[i] };
        }
    }
    end.iter().copied().fold(0.0, f64::max)
}

/// The job's bars: one per stage, one over the whole job.
struct Watch {
    bars: MultiProgress,
    job: ProgressBar,
    stage_bars: Vec<ProgressBar>,
    state: Mutex<Vec<(Wait, Progress)>>,
    lanes: usize,
}

impl Watch {
    fn new(root: &Path, stages: &[Stage], lanes: usize) -> Self {
        let bars = MultiProgress::new();
        let job = bars.add(ProgressBar::new(1000));
        job.set_style(
            ProgressStyle::with_template("{elapsed_precise} job [{bar:30}] {percent:>3}% {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        let style = ProgressStyle::with_template("{prefix:>15} [{bar:30}] {pos}/{len} {msg}")
            .expect("valid template")
            .progress_chars("=> ");
        let state: Vec<(Wait, Progress)> = stages
            .iter()
            .map(|s| {
                let prior = shipped_unit_seconds(root, &s.name).unwrap_or_else(|| vec![1.0]);
                let p = Progress {
                    total: prior.len() as u64,
                    prior,
                    done: 0,
                    from: None,
                    finished: false,
                };
                (s.wait, p)
            })
            .collect();
        let stage_bars = stages
            .iter()
            .zip(&state)
            .map(|(s, (_, p))| {
                let bar = bars.add(ProgressBar::new(p.total));
                bar.set_style(style.clone());
                bar.set_prefix(s.name.clone());
                bar.set_message("waiting");
                bar
            })
            .collect();
        Self {
            bars,
            job,
            stage_bars,
            state: Mutex::new(state),
            lanes,
        }
    }

    /// Redraws the job's bar from the stages' state.
    fn update(&self, state: &[(Wait, Progress)]) {
        let all: f64 = state.iter().map(|(_, p)| p.prior_of(0..p.total)).sum();
        let done: f64 = state.iter().map(|(_, p)| p.prior_of(0..p.done)).sum();
        self.job
            .set_position((1000.0 * done / all.max(1e-9)).round() as u64);
        self.job
            .set_message(format!("ETA {}", hms(eta(state, self.lanes))));
    }

    fn finish(&self) {
        self.job.finish();
        let _ = self.bars.clear();
    }
}

fn hms(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

impl JobObserver for Watch {
    fn stage_start(&self, stage: usize, done: u64, total: u64) {
        let bar = &self.stage_bars[stage];
        bar.set_length(total);
        bar.set_position(done);
        bar.set_message(if done > 0 { "resumed" } else { "started" });
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let p = &mut state[stage].1;
        p.done = done;
        p.from = Some((done, Instant::now()));
        p.total = total;
        self.update(&state);
    }

    fn stage_unit(&self, stage: usize, done: u64, _total: u64, message: &str) {
        let bar = &self.stage_bars[stage];
        bar.set_position(done);
        bar.set_message(message.to_owned());
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        state[stage].1.done = done;
        self.update(&state);
    }

    fn stage_end(&self, stage: usize, outcome: &Outcome) {
        let bar = &self.stage_bars[stage];
        bar.set_position(outcome.done);
        bar.finish_with_message(if outcome.finished { "done" } else { "stopped" });
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let p = &mut state[stage].1;
        p.done = outcome.done;
        p.finished = outcome.finished;
        p.from = None;
        self.update(&state);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stage(wait: Wait, units: usize, s: f64) -> (Wait, Progress) {
        let p = Progress {
            prior: vec![s; units],
            total: units as u64,
            done: 0,
            from: None,
            finished: false,
        };
        (wait, p)
    }

    #[test]
    fn the_eta_replays_the_lanes_schedule() {
        // SARL 100 s beside two 20 s runs, then a 30 s student after SARL and a 10 s one
        // after the first's first unit: 100 + 30 on one lane, the rest fits beside it.
        let job = [
            stage(Wait::None, 10, 10.0),
            stage(Wait::None, 2, 10.0),
            stage(Wait::None, 2, 10.0),
            stage(Wait::Finished(0), 3, 10.0),
            stage(Wait::Units(3, 1), 1, 10.0),
        ];
        assert_eq!(eta(&job, 2), 130.0);
        assert_eq!(eta(&job, 1), 100.0 + 20.0 + 20.0 + 30.0 + 10.0);
        let mut done = job.clone();
        for (_, p) in &mut done[..3] {
            p.finished = true;
            p.done = p.total;
        }
        assert_eq!(eta(&done, 2), 30.0, "the students, side by side");
        assert_eq!(eta(&done, 1), 40.0, "the students, one after the other");
    }

    #[test]
    fn the_stages_train_what_table_i_evaluates() {
        let root = crate::workspace_root();
        let stages = stages(&root, Path::new("out/x"));
        for row in ROWS {
            let s = stages
                .iter()
                .find(|s| s.name == row)
                .expect("a stage per row");
            assert!(root.join(&s.spec.config).exists(), "{row}");
            assert!(
                root.join(format!("models/{row}.safetensors")).exists(),
                "{row}"
            );
        }
        assert!(shipped_unit_seconds(&root, "sarl").is_some_and(|c| c.len() > 10000));
    }
}
