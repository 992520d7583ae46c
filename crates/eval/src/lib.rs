//! `eval`: acting and the evaluation harness of groupnav. [`acting`] puts every kind of
//! policy (built-in robots, the actor-critic, SARL's lookahead, SocialNCE's student) behind
//! one [`Policy`] trait; the harness runs policies on the same scenes (`runner`), computes
//! the paper's metrics per trial ([`metrics`]), t-tests them against a reference policy
//! ([`stats`]) and writes Table I (`report`, [`paper`]).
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

pub mod acting;
mod error;
mod evaluate;
pub mod metrics;
pub mod paper;
mod report;
mod runner;
pub mod stats;
mod trial;
mod validation;

pub use acting::learned::Learned;
pub use acting::lookahead::{Bootstrap, LookaheadMode, LookaheadRule, Score, ValueLookahead};
pub use acting::sail::SailPolicy;
pub use acting::{Agent, AttentionRows, BuiltIn, Choice, Outputs, Policy};
pub use error::{Error, Result};
pub use evaluate::{Evaluated, Progress, evaluate, evaluate_scenarios, report_json};
pub use metrics::{Metric, trial_metrics};
pub use report::{
    Columns, MetricSummary, PolicyReport, SettingReport, csv, csv_with, latex, latex_with,
    markdown, markdown_with, scenario_markdown,
};
pub use runner::{
    Setting, TrialRecorder, run_config_recording, run_setting, run_setting_recording, run_trial,
    run_trial_recording,
};
pub use trial::{Trial, WallWeight};
pub use validation::{ValidationRow, validate};

/// The scalar type (`f64`, from `crowd-geom`).
pub use crowd_geom::Real;
