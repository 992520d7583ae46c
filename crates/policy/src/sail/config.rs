//! The student's configuration: sizes of the network and its contrastive heads, stored in
//! its model files.

use serde::{Deserialize, Serialize};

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
}
