//! Learned policies in the evaluation: a [`policy::AttentionNet`] acting by the argmax of its
//! logits (the paper's choice), fed the input `crowdnav::InputLayout` writes.

use std::sync::Arc;

use crowdnav::{Action, Env, InputLayout};
use policy::{AttentionNet, NetConfig};

use crate::Policy;

/// The input layout a network reads: `rotated-rows/1` with its `max_humans` rows, or for a
/// wall-aware network `wall-rows/1` (or `wall-rows-goal/1`, as its `wall_frame` says) with
/// its `max_humans` and `max_walls` rows.
pub fn layout(cfg: &NetConfig) -> InputLayout {
    if cfg.sees_walls() {
        let frame = match cfg.wall_frame {
            policy::WallFrame::Guided => crowdnav::WallFrame::Guided,
            policy::WallFrame::Goal => crowdnav::WallFrame::Goal,
        };
        InputLayout::wall_rows_in(frame, cfg.max_humans, cfg.max_walls)
    } else {
        InputLayout::rotated_rows(cfg.max_humans)
    }
}

/// Whether a network fits an environment configuration ([`InputLayout::check_fits`]).
pub fn check_fits(cfg: &NetConfig, env: &crowdnav::EnvConfig) -> std::result::Result<(), String> {
    layout(cfg).check_fits(cfg.row_features, cfg.n_actions, env)
}

/// A network acting greedily, one environment at a time.
#[derive(Debug, Clone)]
pub struct Learned {
    net: Arc<AttentionNet>,
    flat: Arc<Vec<f32>>,
    input: Vec<f32>,
    scratch: crowdnav::InputScratch,
    /// The attention weights of the last action (one per pedestrian slot, then per wall slot).
    pub attention: Vec<f32>,
    /// The logits behind the last action.
    pub logits: Vec<f32>,
    /// A wall-aware network's rows behind the last action.
    rows: Option<crate::acting::AttentionRows>,
}

impl Learned {
    /// A policy from a network (its parameters are read once).
    pub fn new(net: Arc<AttentionNet>) -> policy::Result<Self> {
        let flat = Arc::new(net.flat()?);
        Ok(Self::with_flat(net, flat))
    }

    /// A policy sharing already-read parameters (cheap to clone per trial).
    pub fn with_flat(net: Arc<AttentionNet>, flat: Arc<Vec<f32>>) -> Self {
        let n = net.config().rows() * net.config().input_width();
        Self {
            net,
            flat,
            input: vec![0.0; n],
            scratch: Default::default(),
            attention: Vec::new(),
            logits: Vec::new(),
            rows: None,
        }
    }
}

impl Policy for Learned {
    fn act(&mut self, env: &Env) -> Action {
        layout(self.net.config()).write(env, &mut self.scratch, &mut self.input);
        let out = self.net.forward_with(&self.flat, &self.input, 1);
        self.attention.clone_from(&out.attention);
        let action = policy::act::argmax(&out.logits);
        self.logits = out.logits;
        let cfg = self.net.config();
        if cfg.sees_walls() {
            // Whom the rows just written held, so the weights go back to them.
            let rows = self.rows.get_or_insert_with(Default::default);
            rows.people.clear();
            rows.people.extend_from_slice(self.scratch.sensed_people());
            rows.first_wall_row = cfg.max_humans;
            rows.walls.clear();
            rows.walls
                .extend(self.scratch.sensed_pieces().iter().map(|p| [p.a, p.b]));
        }
        Action::Discrete(action)
    }

    fn attention(&self) -> Option<&[f32]> {
        Some(&self.attention)
    }

    fn attention_rows(&self) -> Option<&crate::acting::AttentionRows> {
        self.rows.as_ref()
    }

    fn outputs(&self) -> Option<crate::Outputs<'_>> {
        Some(crate::Outputs::Logits(&self.logits))
    }
}
