//! The student's configuration (sizes of the network and its contrastive heads, stored in
//! its model files) and the layout of its flat parameter vector (name order).

use serde::{Deserialize, Serialize};

use crate::layers::{ParamSpec, lay_out};
use crate::{Error, Result};

/// Sizes of the student and its contrastive heads (default: the authors').
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SailConfig {
    /// Pedestrian rows (default: 10; the authors' network was built for 5).
    pub max_humans: usize,
    /// Hidden and embedding width (default: 64).
    pub hidden: usize,
    /// Width of the robot and pedestrian encodings (default: 32).
    pub local: usize,
    /// Projection head's hidden width (default: 16).
    pub head_hidden: usize,
    /// Width of the contrastive embedding (default: 8).
    pub head_dim: usize,
    /// Event encoder's hidden width (default: 8).
    pub event_hidden: usize,
}

impl Default for SailConfig {
    fn default() -> Self {
        Self {
            max_humans: 10,
            hidden: 64,
            local: 32,
            head_hidden: 16,
            head_dim: 8,
            event_hidden: 8,
        }
    }
}

impl SailConfig {
    /// Checks the sizes.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [
            ("max_humans", self.max_humans),
            ("hidden", self.hidden),
            ("local", self.local),
            ("head_hidden", self.head_hidden),
            ("head_dim", self.head_dim),
            ("event_hidden", self.event_hidden),
        ] {
            if v == 0 {
                return Err(Error::InvalidConfig {
                    field,
                    why: "must be at least 1".into(),
                });
            }
        }
        Ok(())
    }

    /// Features of one pedestrian row: its own (px, py, vx, vy), then every other slot's
    /// state relative to it.
    pub fn human_features(&self) -> usize {
        4 * self.max_humans
    }

    /// Every linear layer as (name, input, output), sorted by name.
    pub fn layers(&self) -> Vec<(String, usize, usize)> {
        let (h, l, n) = (self.hidden, self.local, self.human_features());
        let mut v: Vec<(String, usize, usize)> = [
            ("attention.0", h, h),
            ("attention.1", h, 1),
            ("event.encoder.0", 2 * self.event_hidden, self.event_hidden),
            ("event.encoder.1", self.event_hidden, self.head_dim),
            ("event.spatial", 2, self.event_hidden),
            ("event.temporal", 1, self.event_hidden),
            ("head.0", h, self.head_hidden),
            ("head.1", self.head_hidden, self.head_dim),
            ("human_encoder.0", n, h),
            ("human_encoder.1", h, h),
            ("human_head", h, l),
            ("joint_embedding", 2 * l, h),
            ("joint_encoder", 2 * h, h),
            ("pairwise.0", h, h),
            ("pairwise.1", h, h),
            ("planner", h, 2),
            ("robot_encoder.0", 4, l),
            ("robot_encoder.1", l, l),
            ("task_encoder.0", 4, h),
            ("task_encoder.1", h, h),
        ]
        .into_iter()
        .map(|(name, i, o)| (name.to_owned(), i, o))
        .collect();
        v.sort();
        v
    }

    /// Every tensor and its place in the flat vector, in name order, and the total length.
    pub fn tensors(&self) -> (Vec<ParamSpec>, usize) {
        let mut named: Vec<(String, Vec<usize>)> = Vec::new();
        for (name, i, o) in self.layers() {
            named.push((format!("{name}.bias"), vec![o]));
            named.push((format!("{name}.weight"), vec![o, i]));
        }
        lay_out(named)
    }
}
