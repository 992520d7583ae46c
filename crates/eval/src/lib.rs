//! `eval`: the evaluation harness of groupnav: runs policies on the same scenes, computes
//! the paper's metrics per trial, t-tests them against a reference policy and writes Table I.
//!
//! Layer 3: it depends on `crowdnav`, `policy` (learned policies act through
//! [`Learned`]) and `crowd-geom`, and never on the trainers.
//!
//! ```
//! use eval::{BuiltIn, Setting, SettingReport, markdown, run_setting};
//!
//! let cfg = crowdnav::EnvConfig::default();
//! let setting = Setting::PAPER[0];
//! let trials = run_setting(&cfg, setting, 0, 4, "straight", || BuiltIn::Straight, &|| {}).unwrap();
//! let report = SettingReport::new(setting, &[("straight".into(), trials)], "straight");
//! println!("{}", markdown(&[report]));
//! ```
#![warn(missing_docs)]

pub mod agents;
mod error;
pub mod learned;
pub mod lookahead;
pub mod metrics;
pub mod paper;
mod report;
mod runner;
pub mod sail;
pub mod stats;
mod trial;
mod validation;

pub use agents::{Evaluated, Progress, evaluate};
pub use error::{Error, Result};
pub use learned::Learned;
pub use lookahead::{Bootstrap, LookaheadMode, LookaheadRule, Score, ValueLookahead};
pub use metrics::{Metric, trial_metrics};
pub use report::{
    Columns, MetricSummary, PolicyReport, SettingReport, csv, csv_with, latex, latex_with,
    markdown, markdown_with,
};
pub use runner::{
    BuiltIn, Outputs, Policy, Setting, TrialRecorder, run_setting, run_setting_recording,
    run_trial, run_trial_recording,
};
pub use sail::SailPolicy;
pub use trial::Trial;
pub use validation::{ValidationRow, validate};

/// The scalar type (`f64`, from `crowd-geom`).
pub use crowd_geom::Real;
