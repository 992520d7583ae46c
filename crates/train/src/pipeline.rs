//! Several training runs as one job (`cargo xtask table1 --from-scratch`): the stages run on
//! a few lanes (threads), each lane taking the first stage, in the job's order, whose
//! dependency is met (another stage finished, or past some units: a SocialNCE student can
//! start once its sibling's demonstrations are written). A stage whose folder holds a
//! checkpoint is resumed, so a job run again after an interruption goes on where it
//! stopped; a stage that fails stops the others after their current unit (they stay
//! resumable) and the job returns the first error.
//!
//! A stage's results do not depend on the lane it runs on or on what runs beside it: every
//! trainer is deterministic on any number of threads (`tests/it`: a job equals its stages
//! run one by one, byte for byte).

use std::sync::{Condvar, Mutex};

use crate::{Error, Observer, Outcome, Result, RunSpec, train};

/// What a stage waits for before it starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wait {
    /// Nothing.
    None,
    /// Stage `index` (an earlier one) has finished every unit.
    Finished(usize),
    /// Stage `index` (an earlier one) has done at least this many units, each written
    /// (its checkpoint and model saved) before the wait ends.
    Units(usize, u64),
}

/// One run of the job.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// Its name (progress and errors).
    pub name: String,
    /// The run; its `out` is the stage's folder and must be set. `resume` is set by the
    /// job (a folder with a checkpoint is resumed).
    pub spec: RunSpec,
    /// What it waits for.
    pub wait: Wait,
}

/// Watches a job; called from the lanes' threads.
pub trait JobObserver: Sync {
    /// Stage `stage` starts (or resumes) with `done` of `total` units done.
    fn stage_start(&self, _stage: usize, _done: u64, _total: u64) {}
    /// Stage `stage` wrote a unit: `done` of `total`, and its summary.
    fn stage_unit(&self, _stage: usize, _done: u64, _total: u64, _message: &str) {}
    /// Stage `stage` ended (finished, or stopped because another failed).
    fn stage_end(&self, _stage: usize, _outcome: &Outcome) {}
}

/// A [`JobObserver`] that watches nothing.
impl JobObserver for crate::Quiet {}

/// Where each stage is.
struct Board {
    started: Vec<bool>,
    done: Vec<u64>,
    outcomes: Vec<Option<Outcome>>,
    running: usize,
    failed: Option<Error>,
}

impl Board {
    fn finished(&self, i: usize) -> bool {
        self.outcomes[i].as_ref().is_some_and(|o| o.finished)
    }

    fn met(&self, wait: Wait) -> bool {
        match wait {
            Wait::None => true,
            Wait::Finished(i) => self.finished(i),
            Wait::Units(i, n) => self.finished(i) || self.done[i] >= n,
        }
    }
}

struct Shared<'a> {
    board: Mutex<Board>,
    changed: Condvar,
    job: &'a dyn JobObserver,
}

impl Shared<'_> {
    fn board(&self) -> std::sync::MutexGuard<'_, Board> {
        // A lane that panicked left the board consistent (every write is one assignment).
        self.board.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The next stage a lane may start, waiting until one is ready; `None` when none is
    /// left, none can become ready (what they wait for stopped unfinished) or the job
    /// failed.
    fn next(&self, stages: &[Stage]) -> Option<usize> {
        let mut board = self.board();
        loop {
            if board.failed.is_some() || board.started.iter().all(|s| *s) {
                return None;
            }
            let ready = (0..stages.len()).find(|&i| !board.started[i] && board.met(stages[i].wait));
            if let Some(i) = ready {
                board.started[i] = true;
                board.running += 1;
                return Some(i);
            }
            if board.running == 0 {
                return None;
            }
            board = self.changed.wait(board).unwrap_or_else(|e| e.into_inner());
        }
    }
}

/// One stage's [`Observer`]: reports to the board and the job's observer.
struct Watch<'a, 'b> {
    stage: usize,
    shared: &'a Shared<'b>,
}

impl Observer for Watch<'_, '_> {
    fn start(&mut self, done: u64, total: u64) {
        self.shared.board().done[self.stage] = done;
        self.shared.changed.notify_all();
        self.shared.job.stage_start(self.stage, done, total);
    }

    fn unit(&mut self, done: u64, total: u64, message: &str) {
        self.shared.board().done[self.stage] = done;
        self.shared.changed.notify_all();
        self.shared.job.stage_unit(self.stage, done, total, message);
    }

    fn should_stop(&mut self) -> bool {
        self.shared.board().failed.is_some()
    }
}

/// Runs `stages` on `lanes` threads; the outcomes in the stages' order, `None` for a stage
/// that never started because what it waits for stopped unfinished (a stage's
/// `spec.stop_after`).
pub fn run_job(
    stages: &[Stage],
    lanes: usize,
    job: &dyn JobObserver,
) -> Result<Vec<Option<Outcome>>> {
    check(stages)?;
    let n = stages.len();
    let shared = Shared {
        board: Mutex::new(Board {
            started: vec![false; n],
            done: vec![0; n],
            outcomes: vec![None; n],
            running: 0,
            failed: None,
        }),
        changed: Condvar::new(),
        job,
    };
    std::thread::scope(|scope| {
        for _ in 0..lanes.clamp(1, n.max(1)) {
            scope.spawn(|| {
                while let Some(i) = shared.next(stages) {
                    let stage = &stages[i];
                    let out = stage.spec.out.as_ref().expect("checked");
                    let spec = RunSpec {
                        resume: stage
                            .spec
                            .resolve(out)
                            .join("checkpoint.safetensors")
                            .exists(),
                        ..stage.spec.clone()
                    };
                    let result = train(
                        &spec,
                        &mut Watch {
                            stage: i,
                            shared: &shared,
                        },
                    );
                    if let Ok(outcome) = &result {
                        shared.job.stage_end(i, outcome);
                    }
                    let mut board = shared.board();
                    board.running -= 1;
                    match result {
                        Ok(outcome) => {
                            board.done[i] = outcome.done;
                            board.outcomes[i] = Some(outcome);
                        }
                        Err(e) => {
                            board.failed.get_or_insert(Error::Stage {
                                stage: stage.name.clone(),
                                source: Box::new(e),
                            });
                        }
                    }
                    drop(board);
                    shared.changed.notify_all();
                }
            });
        }
    });
    let board = shared.board.into_inner().unwrap_or_else(|e| e.into_inner());
    if let Some(e) = board.failed {
        return Err(e);
    }
    Ok(board.outcomes)
}

/// Every stage has a folder of its own and waits only for an earlier stage.
fn check(stages: &[Stage]) -> Result<()> {
    let mut folders = Vec::new();
    for (i, s) in stages.iter().enumerate() {
        let bad = |why: String| {
            crate::error::config(s.spec.config.clone(), format!("stage `{}`: {why}", s.name))
        };
        let Some(out) = &s.spec.out else {
            return Err(bad("has no run folder (spec.out)".into()));
        };
        let out = s.spec.resolve(out);
        if folders.contains(&out) {
            return Err(bad(format!(
                "shares its run folder {} with another stage",
                out.display()
            )));
        }
        folders.push(out);
        if let Wait::Finished(j) | Wait::Units(j, _) = s.wait
            && j >= i
        {
            return Err(bad(format!(
                "waits for stage {j}, which is not an earlier one"
            )));
        }
    }
    Ok(())
}
