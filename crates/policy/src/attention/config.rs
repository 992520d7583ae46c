//! The network's configuration: layer sizes of the paper's Table II and the observation
//! shape; stored in every model file, so that a model is always rebuilt as it was trained.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Layer sizes of the attention actor-critic (default: the paper's Table II).
///
/// Per pedestrian row (`row_features` values, the first `self_features` of which are the
/// robot's own state, the same in every row): MLP1 (`mlp1`, ReLU after every layer) gives
/// the embedding e; [e, mean of e over the real pedestrians] through MLP3 (`mlp3`, ReLU
/// after every layer, then a linear layer to 1) gives the attention score; MLP2 (`mlp2`,
/// ReLU between layers, none after the last) gives the interaction vector. The
/// attention-weighted sum of interaction vectors, after the robot's own state, goes
/// through MLP4 (`mlp4`, ReLU after every layer) to the policy head (`n_actions` logits)
/// and the value head (1).
///
/// A wall-aware network (`max_walls > 0`) reads `max_walls` more rows after the pedestrian
/// rows, one per wall piece in sensing range, of the same width: they go through their own
/// embedding MLP (`mlp_walls`, ReLU after every layer, ending at MLP1's width) and then into
/// the same attention pool as the pedestrians' embeddings. With `max_walls = 0` (the
/// default) it is the paper's network, and neither field is written to a model file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetConfig {
    /// Features per pedestrian row (default: 13, SARL's rotated joint state).
    pub row_features: usize,
    /// Leading features of every row that are the robot's own state (default: 6).
    pub self_features: usize,
    /// Pedestrian rows per observation, real ones first, the rest masked (default: 10).
    pub max_humans: usize,
    /// MLP1 widths (default: [150, 100]).
    pub mlp1: Vec<usize>,
    /// MLP2 widths (default: [100, 50]).
    pub mlp2: Vec<usize>,
    /// MLP3 hidden widths, before its final layer to one score (default: [100, 100]).
    pub mlp3: Vec<usize>,
    /// MLP4 widths (default: [150, 100, 100]).
    pub mlp4: Vec<usize>,
    /// Discrete actions, the policy head's width (default: 81).
    pub n_actions: usize,
    /// Wall rows per observation, after the pedestrian rows (default: 0, no walls).
    #[serde(skip_serializing_if = "is_zero")]
    pub max_walls: usize,
    /// The wall rows' embedding MLP widths, the last equal to MLP1's (default: none; needed
    /// when `max_walls > 0`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub mlp_walls: Vec<usize>,
    /// The frame the rows are written in when `max_walls > 0` (default: `guided`, along the
    /// way round the walls, input `wall-rows/1`; `goal`: straight at the goal, the paper's,
    /// input `wall-rows-goal/1`, the guided frame's ablation). Not written when the default.
    #[serde(skip_serializing_if = "is_default")]
    pub wall_frame: WallFrame,
}

/// The frame of a wall-aware network's rows ([`NetConfig::wall_frame`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WallFrame {
    /// Along the way round the walls (a global planner's next waypoint).
    #[default]
    Guided,
    /// Straight at the goal, whatever the walls.
    Goal,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn is_default<T: Default + PartialEq>(x: &T) -> bool {
    *x == T::default()
}

impl Default for NetConfig {
    fn default() -> Self {
        Self {
            row_features: 13,
            self_features: 6,
            max_humans: 10,
            mlp1: vec![150, 100],
            mlp2: vec![100, 50],
            mlp3: vec![100, 100],
            mlp4: vec![150, 100, 100],
            n_actions: 81,
            max_walls: 0,
            mlp_walls: Vec::new(),
            wall_frame: WallFrame::Guided,
        }
    }
}

impl NetConfig {
    /// Checks every size, naming the first field that is wrong.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &'static str, why: String| Err(Error::InvalidConfig { field, why });
        if self.row_features == 0 {
            return bad("row_features", "must be at least 1".into());
        }
        if self.self_features > self.row_features {
            return bad(
                "self_features",
                format!(
                    "{} is more than row_features = {}",
                    self.self_features, self.row_features
                ),
            );
        }
        if self.max_humans == 0 {
            return bad("max_humans", "must be at least 1".into());
        }
        for (field, dims) in [
            ("mlp1", &self.mlp1),
            ("mlp2", &self.mlp2),
            ("mlp3", &self.mlp3),
            ("mlp4", &self.mlp4),
        ] {
            if dims.is_empty() || dims.contains(&0) {
                return bad(
                    field,
                    format!("{dims:?}: needs at least one layer, none of width 0"),
                );
            }
        }
        if self.n_actions < 2 {
            return bad("n_actions", format!("{}: needs at least 2", self.n_actions));
        }
        if self.max_walls > 0 {
            if self.mlp_walls.is_empty() || self.mlp_walls.contains(&0) {
                return bad(
                    "mlp_walls",
                    format!(
                        "{:?}: a network with max_walls = {} needs at least one layer, none of width 0",
                        self.mlp_walls, self.max_walls
                    ),
                );
            }
            if self.mlp_walls.last() != self.mlp1.last() {
                return bad(
                    "mlp_walls",
                    format!(
                        "{:?} must end at MLP1's width {} (walls and pedestrians share one attention pool)",
                        self.mlp_walls,
                        self.embed()
                    ),
                );
            }
        } else if !self.mlp_walls.is_empty() {
            return bad(
                "mlp_walls",
                format!("{:?} is set but max_walls = 0", self.mlp_walls),
            );
        } else if self.wall_frame != WallFrame::default() {
            return bad(
                "wall_frame",
                format!("{:?} is set but max_walls = 0", self.wall_frame),
            );
        }
        Ok(())
    }

    /// Width of the embedding e (MLP1's last layer).
    pub fn embed(&self) -> usize {
        *self.mlp1.last().expect("validated: mlp1 has a layer")
    }

    /// Width of the interaction vector (MLP2's last layer).
    pub fn interaction(&self) -> usize {
        *self.mlp2.last().expect("validated: mlp2 has a layer")
    }

    /// Width of MLP4's output.
    pub fn joint(&self) -> usize {
        *self.mlp4.last().expect("validated: mlp4 has a layer")
    }

    /// Rows per observation: the pedestrian rows, then the wall rows.
    pub fn rows(&self) -> usize {
        self.max_humans + self.max_walls
    }

    /// Whether the network reads wall rows.
    pub fn sees_walls(&self) -> bool {
        self.max_walls > 0
    }

    /// Width of one output row: logits, value, then the attention weight of every slot.
    pub fn output_width(&self) -> usize {
        self.n_actions + 1 + self.rows()
    }

    /// Width of one input row: the features and the mask.
    pub fn input_width(&self) -> usize {
        self.row_features + 1
    }
}
