//! The layout of the student's flat parameter vector: every linear layer and tensor by
//! name, in name order (the order of its model files and of the fused passes).

use super::SailConfig;
use crate::layers::{ParamSpec, lay_out};

impl SailConfig {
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
