//! The SAIL student and its contrastive heads written as candle's own model files are
//! written: structs of `candle_nn::Linear` built from a `VarBuilder` whose prefixes are the
//! tensor names, and a `forward` with one layer per line. This is the network to read;
//! the fused step (`fused.rs`) and the event loss op (`nce_op.rs`) are tested against it.

use candle_core::{Module, Tensor};
use candle_nn::{Linear, VarBuilder, linear};

use crate::Result;
use crate::sail::{SailConfig, SailOutput, l2_normalise, masked_softmax};

/// `relu(layer(x))`.
fn relu(layer: &Linear, x: &Tensor) -> Result<Tensor> {
    Ok(layer.forward(x)?.relu()?)
}

/// The authors' `ExtendedNetwork` and Social-NCE's projection head and event encoder.
pub struct SailReference {
    cfg: SailConfig,
    robot_encoder: [Linear; 2],
    human_encoder: [Linear; 2],
    human_head: Linear,
    joint_embedding: Linear,
    pairwise: [Linear; 2],
    attention: [Linear; 2],
    task_encoder: [Linear; 2],
    joint_encoder: Linear,
    planner: Linear,
    head: [Linear; 2],
    event_temporal: Linear,
    event_spatial: Linear,
    event_encoder: [Linear; 2],
}

impl SailReference {
    /// The layers of `cfg`, with their tensors from `vb` (`robot_encoder.0.weight`, …).
    pub fn new(cfg: &SailConfig, vb: VarBuilder) -> Result<Self> {
        let (h, l, n) = (cfg.hidden, cfg.local, cfg.human_features());
        let (e, hh, d) = (cfg.event_hidden, cfg.head_hidden, cfg.head_dim);
        let two = |name, first, second| pair(&vb, name, first, second);
        let event = vb.pp("event");
        Ok(Self {
            robot_encoder: two("robot_encoder", (4, l), (l, l))?,
            human_encoder: two("human_encoder", (n, h), (h, h))?,
            human_head: linear(h, l, vb.pp("human_head"))?,
            joint_embedding: linear(2 * l, h, vb.pp("joint_embedding"))?,
            pairwise: two("pairwise", (h, h), (h, h))?,
            attention: two("attention", (h, h), (h, 1))?,
            task_encoder: two("task_encoder", (4, h), (h, h))?,
            joint_encoder: linear(2 * h, h, vb.pp("joint_encoder"))?,
            planner: linear(h, 2, vb.pp("planner"))?,
            head: two("head", (h, hh), (hh, d))?,
            event_temporal: linear(1, e, event.pp("temporal"))?,
            event_spatial: linear(2, e, event.pp("spatial"))?,
            event_encoder: pair(&event, "encoder", (2 * e, e), (e, d))?,
            cfg: cfg.clone(),
        })
    }

    /// `robot (b, 6)`, `humans (b, max_humans, 4·max_humans)`, `mask (b, max_humans)` (see
    /// [`crate::sail::sail_input`]) to the velocities and the joint feature.
    pub fn forward(&self, robot: &Tensor, humans: &Tensor, mask: &Tensor) -> Result<SailOutput> {
        let (b, n) = (robot.dims()[0], self.cfg.max_humans);
        let r4 = robot.narrow(1, 0, 4)?; // (b, 4): position, velocity
        let emb_robot = relu(&self.robot_encoder[0], &r4)?;
        let emb_robot = relu(&self.robot_encoder[1], &emb_robot)?; // (b, l)
        let feat_human = relu(&self.human_encoder[0], humans)?;
        let feat_human = relu(&self.human_encoder[1], &feat_human)?; // (b, n, h)
        let emb_human = relu(&self.human_head, &feat_human)?; // (b, n, l)
        let emb_robot = emb_robot
            .unsqueeze(1)?
            .broadcast_as((b, n, self.cfg.local))?;
        let emb_concat = Tensor::cat(&[&emb_robot.contiguous()?, &emb_human], 2)?; // (b, n, 2l)
        let emb_pairwise = relu(&self.joint_embedding, &emb_concat)?; // (b, n, h)
        let feat_pairwise = relu(&self.pairwise[0], &emb_pairwise)?;
        let feat_pairwise = self.pairwise[1].forward(&feat_pairwise)?; // (b, n, h)
        let logit = relu(&self.attention[0], &emb_pairwise)?;
        let logit = self.attention[1].forward(&logit)?.squeeze(2)?; // (b, n)
        let score = masked_softmax(&logit, mask)?; // (b, n)
        let feat_crowd = feat_pairwise.broadcast_mul(&score.unsqueeze(2)?)?.sum(1)?; // (b, h)
        let goal_rel = (robot.narrow(1, 4, 2)? - robot.narrow(1, 0, 2)?)?;
        let task_in = Tensor::cat(&[&goal_rel, &robot.narrow(1, 2, 2)?], 1)?; // (b, 4)
        let feat_task = relu(&self.task_encoder[0], &task_in)?;
        let feat_task = relu(&self.task_encoder[1], &feat_task)?; // (b, h)
        let joint_in = Tensor::cat(&[&feat_task, &feat_crowd], 1)?; // (b, 2h)
        let feat_joint = relu(&self.joint_encoder, &joint_in)?; // (b, h)
        let action = self.planner.forward(&feat_joint)?; // (b, 2)
        Ok(SailOutput { action, feat_joint })
    }

    /// The normalised query of the contrastive loss: `feat (b, hidden)` → `(b, head_dim)`.
    pub fn query(&self, feat: &Tensor) -> Result<Tensor> {
        let q = relu(&self.head[0], feat)?;
        let q = self.head[1].forward(&q)?;
        l2_normalise(&q)
    }

    /// The normalised keys of events: `space (.., 2)` and `time (.., 1)` → `(.., head_dim)`
    /// (the authors' EventEncoder: time and space embedded apart, then joined).
    pub fn key(&self, space: &Tensor, time: &Tensor) -> Result<Tensor> {
        let t = relu(&self.event_temporal, time)?;
        let s = relu(&self.event_spatial, space)?;
        let joined = Tensor::cat(&[&t, &s], t.dims().len() - 1)?;
        let k = relu(&self.event_encoder[0], &joined)?;
        let k = self.event_encoder[1].forward(&k)?;
        l2_normalise(&k)
    }
}

/// The two layers `name.0` and `name.1` under `vb`.
fn pair(
    vb: &VarBuilder,
    name: &str,
    (i0, o0): (usize, usize),
    (i1, o1): (usize, usize),
) -> Result<[Linear; 2]> {
    let vb = vb.pp(name);
    Ok([linear(i0, o0, vb.pp("0"))?, linear(i1, o1, vb.pp("1"))?])
}
