//! Value-based acting (SARL, Chen et al. 2019): one-step lookahead over the discrete
//! actions, `value(a) = r(s, a) + γ^(Δt·v_pref) · V(s'_a)`, with the pedestrians propagated
//! once per step ([`crowdnav::Lookahead`]) and the candidates' next states evaluated by the
//! value head of a [`policy::AttentionNet`] as one batch.
//!
//! How it acts is a [`LookaheadRule`] that the model file records: the discount, the
//! propagation (CrowdNav's `query_env`), which candidates are bootstrapped, and the reward
//! the values were learned under. It never reads the reward of the world it is evaluated
//! in, so a SARL model acts the same in every world (`docs/learned-baselines.md`). Nor,
//! where the rule records one, that world's action space: the candidates are then the
//! model's own (CrowdNav's policies own theirs, `cadrl.build_action_space`), and where they
//! differ from the world's it acts by velocity.

use std::sync::Arc;

use crowdnav::{
    Action, ActionConfig, ActionSpace, Env, JOINT_STATE_LEN, Lookahead, Propagation, RewardConfig,
    Vec2,
};
use policy::{AttentionNet, NetConfig};
use serde::{Deserialize, Serialize};

use crate::Policy;

/// The discount of one step: `gamma^(dt · v_pref)` (CrowdNav's time-scaled discount).
pub fn step_discount(gamma: f64, env: &crowdnav::EnvConfig) -> f64 {
    gamma.powf(env.scene.time_step * env.robot.v_pref)
}

/// Which candidates get `γ̄·V(s')` added to their reward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Bootstrap {
    /// Every candidate, those that end the episode included (CrowdNav's
    /// `MultiHumanRL.predict`).
    #[default]
    All,
    /// Only candidates that do not end the episode (this project's first SARL).
    NonTerminal,
}

/// How a candidate's immediate reward is scored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Score {
    /// The recorded training reward, by `Env::step`'s own collision test and terms, at the
    /// propagated pedestrians (progress, goal, discomfort, collision, group).
    #[default]
    TrainingReward,
    /// CrowdNav's `MultiHumanRL.compute_reward` with the training reward's constants:
    /// centre distances at the next positions, no progress, group or time term
    /// ([`crowdnav::Lookahead::judge_crowdnav`]).
    Crowdnav,
}

/// The lookahead's switches, as a training config writes them (`[lookahead]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LookaheadMode {
    /// How the pedestrians move one step ahead (default: `constant-velocity`, the
    /// authors' fork's `query_env = false`).
    pub propagation: Propagation,
    /// Which candidates are bootstrapped (default: `all`, CrowdNav's).
    pub bootstrap: Bootstrap,
    /// How candidates are scored (default: `training-reward`).
    pub score: Score,
}

/// Everything a value network needs to act: what its model file's `acting` records
/// (written by [`LookaheadRule::to_metadata`], read by [`LookaheadRule::from_metadata`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LookaheadRule {
    /// Discount per second (CrowdNav: 0.9).
    pub gamma: f64,
    /// Propagation and bootstrapping.
    #[serde(flatten)]
    pub mode: LookaheadMode,
    /// The reward the values were learned under (the training world's); candidates are
    /// scored with it (see [`Score`]).
    pub reward: RewardConfig,
    /// The candidate actions the values were learned over (the training world's), built
    /// for the evaluated robot's preferred speed; `None` (files written before it was
    /// recorded): the evaluated world's action space.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actions: Option<ActionConfig>,
}

impl LookaheadRule {
    /// The rule a model file's metadata records: `acting` (`gamma`, `propagation`,
    /// `bootstrap`, `reward`). Files written before the rule was recorded carry only
    /// `gamma`: they get the simulator's propagation and non-terminal bootstrapping they
    /// were trained with, and the reward of their `train_config.world.reward`.
    pub fn from_metadata(extra: &serde_json::Value) -> std::result::Result<Self, String> {
        let acting = &extra["acting"];
        if acting["kind"].as_str() != Some("value-lookahead") {
            return Err("it does not act by value lookahead (not a SARL model)".into());
        }
        let gamma = acting["gamma"]
            .as_f64()
            .ok_or("acting.gamma is missing or not a number")?;
        let field = |name: &str| acting.get(name).cloned();
        fn parse<T: serde::de::DeserializeOwned>(
            name: &str,
            v: serde_json::Value,
        ) -> std::result::Result<T, String> {
            serde_json::from_value(v.clone()).map_err(|e| format!("acting.{name} = {v}: {e}"))
        }
        let propagation = match field("propagation") {
            Some(v) => parse("propagation", v)?,
            None => Propagation::Simulator,
        };
        let bootstrap = match field("bootstrap") {
            Some(v) => parse("bootstrap", v)?,
            None => Bootstrap::NonTerminal,
        };
        let score = match field("score") {
            Some(v) => parse("score", v)?,
            None => Score::TrainingReward,
        };
        let reward = match field("reward") {
            Some(v) => parse("reward", v)?,
            None => {
                let v = extra["train_config"]["world"]["reward"].clone();
                if v.is_null() {
                    return Err(
                        "neither acting.reward nor train_config.world.reward: the reward its values were learned under is unknown"
                            .into(),
                    );
                }
                parse("reward", v)?
            }
        };
        let actions = match field("actions") {
            Some(v) => Some(parse::<ActionConfig>("actions", v)?),
            None => None,
        };
        if !(gamma > 0.0 && gamma <= 1.0) {
            return Err(format!("acting.gamma = {gamma}: must be in (0, 1]"));
        }
        if let Some(a) = &actions
            && (a.speed_samples == 0 || a.rotation_samples == 0)
        {
            return Err(format!(
                "acting.actions = {a:?}: needs at least one speed and one heading"
            ));
        }
        Ok(Self {
            gamma,
            mode: LookaheadMode {
                propagation,
                bootstrap,
                score,
            },
            reward,
            actions,
        })
    }

    /// The `acting` metadata of a model file that acts by this rule.
    pub fn to_metadata(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).expect("a lookahead rule serialises");
        v["kind"] = "value-lookahead".into();
        v
    }
}

/// Interleaves rotated rows and their mask into network input rows (features, then mask).
pub fn interleave(cfg: &NetConfig, rows: &[f32], mask: &[f32], out: &mut [f32]) {
    let w = cfg.input_width();
    for (slot, o) in out.chunks_exact_mut(w).enumerate() {
        o[..JOINT_STATE_LEN]
            .copy_from_slice(&rows[slot * JOINT_STATE_LEN..(slot + 1) * JOINT_STATE_LEN]);
        o[JOINT_STATE_LEN] = mask[slot];
    }
}

/// A value network acting by one-step lookahead.
#[derive(Debug, Clone)]
pub struct ValueLookahead {
    net: Arc<AttentionNet>,
    flat: Arc<Vec<f32>>,
    rule: LookaheadRule,
    look: Lookahead,
    /// The rule's own action space and the preferred speed it was built for.
    own: Option<(f64, ActionSpace)>,
    /// The candidates' velocities at the last step.
    candidates: Vec<Vec2>,
    rows: Vec<f32>,
    mask: Vec<f32>,
    input: Vec<f32>,
    /// The value of each action at the last step (`r + γ̄·V(s')`; `r` alone where the step
    /// would end the episode and the rule bootstraps non-terminal candidates only).
    pub values: Vec<f64>,
    /// The attention weights behind the chosen action.
    pub attention: Vec<f32>,
}

impl ValueLookahead {
    /// A policy from a network whose value head estimates V, acting by `rule`; the
    /// parameters are shared, cheap to clone per trial.
    pub fn new(net: Arc<AttentionNet>, flat: Arc<Vec<f32>>, rule: LookaheadRule) -> Self {
        Self {
            net,
            flat,
            rule,
            look: Lookahead::default(),
            own: None,
            candidates: Vec::new(),
            rows: Vec::new(),
            mask: Vec::new(),
            input: Vec::new(),
            values: Vec::new(),
            attention: Vec::new(),
        }
    }

    /// The rule it acts by.
    pub fn rule(&self) -> &LookaheadRule {
        &self.rule
    }

    /// The index of the largest of [`ValueLookahead::values`] (the lowest among equal ones).
    pub fn values_argmax(&self) -> usize {
        let mut best = 0;
        for (k, v) in self.values.iter().enumerate() {
            if *v > self.values[best] {
                best = k;
            }
        }
        best
    }

    /// The velocity of candidate `index` at the last step (stop if out of range).
    pub fn candidate(&self, index: usize) -> Vec2 {
        self.candidates.get(index).copied().unwrap_or(Vec2::ZERO)
    }

    /// The best action's velocity (see [`ValueLookahead::best_action`]).
    pub fn best_velocity(&mut self, env: &Env) -> Vec2 {
        let k = self.best_action(env);
        self.candidate(k)
    }

    /// Fills the candidates' velocities: the rule's own action space if it records one,
    /// else the environment's.
    fn fill_candidates(&mut self, env: &Env) {
        self.candidates.clear();
        let space = match &self.rule.actions {
            None => env.action_space(),
            Some(cfg) => {
                let v_pref = env.config().robot.v_pref;
                if !matches!(&self.own, Some((v, _)) if *v == v_pref) {
                    self.own = Some((v_pref, ActionSpace::new(cfg, v_pref)));
                }
                match &self.own {
                    Some((_, space)) => space,
                    None => env.action_space(),
                }
            }
        };
        self.candidates
            .extend((0..space.len()).map(|k| space.velocity(k).unwrap_or(Vec2::ZERO)));
    }

    /// Fills [`ValueLookahead::values`] for the environment's current state and returns
    /// the best candidate's index (the lowest among equal values) in the rule's action
    /// space (the environment's if the rule records none). A lookahead that fails leaves
    /// the robot standing.
    pub fn best_action(&mut self, env: &Env) -> usize {
        self.fill_candidates(env);
        if env
            .lookahead_by(self.rule.mode.propagation, &mut self.look)
            .is_err()
        {
            return 0;
        }
        let cfg = self.net.config();
        let (a, m) = (self.candidates.len(), cfg.max_humans);
        let w = m * cfg.input_width();
        self.rows.resize(m * JOINT_STATE_LEN, 0.0);
        self.mask.resize(m, 0.0);
        self.input.resize(a * w, 0.0);
        let gamma_bar = step_discount(self.rule.gamma, env.config());
        self.values.clear();
        let mut done = Vec::with_capacity(a);
        for (out, v) in self.input.chunks_exact_mut(w).zip(&self.candidates) {
            let v = *v;
            let (reward, outcome) = match self.rule.mode.score {
                Score::Crowdnav => self.look.judge_crowdnav(env, v, &self.rule.reward),
                Score::TrainingReward => {
                    let (r, _, o) = self.look.judge_with(env, v, &self.rule.reward);
                    (r, o)
                }
            };
            self.values.push(reward);
            done.push(outcome.is_some() && self.rule.mode.bootstrap == Bootstrap::NonTerminal);
            self.look
                .write_joint_state(env, v, &mut self.rows, &mut self.mask);
            interleave(cfg, &self.rows, &self.mask, out);
        }
        let out = self.net.forward_with(&self.flat, &self.input, a);
        for ((value, next), done) in self.values.iter_mut().zip(&out.values).zip(done) {
            if !done {
                *value += gamma_bar * *next as f64;
            }
        }
        let best = self.values_argmax();
        self.attention.clear();
        self.attention
            .extend_from_slice(&out.attention[best * m..(best + 1) * m]);
        best
    }
}

impl Policy for ValueLookahead {
    fn act(&mut self, env: &Env) -> Action {
        let k = self.best_action(env);
        match &self.rule.actions {
            Some(own) if own != &env.config().actions => Action::Velocity(self.candidate(k)),
            _ => Action::Discrete(k),
        }
    }

    fn attention(&self) -> Option<&[f32]> {
        Some(&self.attention)
    }

    fn outputs(&self) -> Option<crate::Outputs<'_>> {
        Some(crate::Outputs::Values(&self.values))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crowdnav::{EnvConfig, Grouping, Scene};

    /// A network whose value is the constant `c` everywhere (all weights 0, value bias c).
    fn constant(c: f32) -> (Arc<AttentionNet>, Arc<Vec<f32>>) {
        let cfg = NetConfig::default();
        let net = AttentionNet::new(cfg, 0).unwrap();
        let mut flat = vec![0f32; net.layout().size];
        let bias = net
            .layout()
            .params
            .iter()
            .find(|p| p.name == "value.bias")
            .unwrap();
        flat[bias.offset] = c;
        net.set_flat(&flat).unwrap();
        (Arc::new(net), Arc::new(flat))
    }

    #[test]
    fn lookahead_picks_the_best_action_on_a_hand_built_scene() {
        // One pedestrian standing 0.75 m straight ahead of the robot, walking towards the
        // robot's start; the robot's goal is 8 m up. With a constant value the best action
        // is the step of best immediate reward (progress, discomfort, collision): never the
        // collision straight up.
        let mut cfg = EnvConfig::paper();
        cfg.humans.n_humans = 1;
        cfg.humans.grouping = Grouping::None;
        let mut env = Env::new(cfg, 0).unwrap();
        let scene = Scene {
            starts: vec![Vec2::new(0.0, -3.25)],
            goals: vec![Vec2::new(0.0, -8.0)],
            groups: vec![vec![0]],
            robot_start: Vec2::new(0.0, -4.0),
            robot_goal: Vec2::new(0.0, 4.0),
            plan: Vec::new(),
        };
        env.reset_to_scene(0, scene).unwrap();
        let (net, flat) = constant(0.5);
        // The simulator's propagation, the world's reward, terminal candidates not
        // bootstrapped: exactly what stepping a copy gives.
        let rule = LookaheadRule {
            gamma: 0.9,
            mode: LookaheadMode {
                propagation: Propagation::Simulator,
                bootstrap: Bootstrap::NonTerminal,
                score: Score::TrainingReward,
            },
            reward: env.config().reward.clone(),
            actions: None,
        };
        let mut policy = ValueLookahead::new(net, flat, rule);
        let best = policy.best_action(&env);
        let gamma_bar = 0.9f64.powf(0.25);
        // Check every value by stepping a copy of the environment.
        let mut top = (f64::NEG_INFINITY, 0);
        for k in 0..env.action_space().len() {
            let mut copy = env.clone();
            let step = copy.step(Action::Discrete(k)).unwrap();
            let want = step.reward
                + if step.outcome.is_some() {
                    0.0
                } else {
                    gamma_bar * 0.5
                };
            assert!(
                (policy.values[k] - want).abs() < 1e-6,
                "action {k}: {} vs {want}",
                policy.values[k]
            );
            if want > top.0 + 1e-12 {
                top = (want, k);
            }
        }
        assert_eq!(best, top.1);
        // Full speed straight up (index 1 + 4·5 + 4 = 25) runs into the pedestrian.
        let mut copy = env.clone();
        let up = copy.step(Action::Discrete(25)).unwrap();
        assert_eq!(up.outcome, Some(crowdnav::Outcome::Collision));
        assert_ne!(best, 25);
        // The chosen step does not collide.
        let mut copy = env.clone();
        assert_eq!(copy.step(Action::Discrete(best)).unwrap().outcome, None);
    }

    /// The robot 0.7 m below its goal, no pedestrian within 5 m, a constant value `c`.
    fn near_the_goal() -> Env {
        let mut cfg = EnvConfig::paper();
        cfg.humans.n_humans = 1;
        cfg.humans.grouping = Grouping::None;
        let mut env = Env::new(cfg, 0).unwrap();
        let scene = Scene {
            starts: vec![Vec2::new(6.0, -3.0)],
            goals: vec![Vec2::new(6.0, 3.0)],
            groups: vec![vec![0]],
            robot_start: Vec2::new(0.0, 3.3),
            robot_goal: Vec2::new(0.0, 4.0),
            plan: Vec::new(),
        };
        env.reset_to_scene(0, scene).unwrap();
        env
    }

    #[test]
    fn the_goal_reaching_candidate_wins_when_every_candidate_is_bootstrapped() {
        // V = 1.2 everywhere, as our first SARL put it just outside the goal: arriving is
        // worth 1 + γ̄·1.2 under CrowdNav's rule and only 1 < γ̄·1.2 ≈ 1.17 when terminal
        // candidates are not bootstrapped, so the old rule keeps the robot outside.
        let env = near_the_goal();
        let (net, flat) = constant(1.2);
        for propagation in [Propagation::ConstantVelocity, Propagation::Simulator] {
            let rule = |bootstrap| LookaheadRule {
                gamma: 0.9,
                mode: LookaheadMode {
                    propagation,
                    bootstrap,
                    score: Score::TrainingReward,
                },
                reward: env.config().reward.clone(),
                actions: None,
            };
            let arrives = |a: usize| {
                let mut copy = env.clone();
                copy.step(Action::Discrete(a)).unwrap().outcome == Some(crowdnav::Outcome::Success)
            };
            let mut all = ValueLookahead::new(net.clone(), flat.clone(), rule(Bootstrap::All));
            let best = all.best_action(&env);
            assert!(
                arrives(best),
                "{propagation:?}: action {best} does not arrive"
            );
            let mut old =
                ValueLookahead::new(net.clone(), flat.clone(), rule(Bootstrap::NonTerminal));
            let best = old.best_action(&env);
            assert!(!arrives(best), "{propagation:?}: action {best} arrives");
        }
    }

    #[test]
    fn a_model_acts_with_its_own_action_space_in_any_world() {
        // A rule recording CrowdNav's exponential speeds, evaluated in the paper's world
        // (linear speeds from 0.2 m/s) and in a world with the exponential speeds: the same
        // candidates, values and chosen velocity in both: by velocity in the paper's world,
        // by index in its own (the clipped velocity may differ in its last bit, so the test
        // compares positions only where a step at exactly that velocity is taken).
        let net = Arc::new(AttentionNet::new(NetConfig::default(), 3).unwrap());
        let flat = Arc::new(net.flat().unwrap());
        let exponential = ActionConfig {
            spacing: crowdnav::SpeedSpacing::Exponential,
            ..ActionConfig::default()
        };
        let mut linear_world = EnvConfig::paper();
        linear_world.humans.n_humans = 5;
        let mut own_world = linear_world.clone();
        own_world.actions = exponential.clone();
        let rule = LookaheadRule {
            gamma: 0.9,
            mode: LookaheadMode::default(),
            reward: linear_world.reward.clone(),
            actions: Some(exponential.clone()),
        };
        let space = ActionSpace::new(&exponential, linear_world.robot.v_pref);
        let mut slowest_differs = false;
        for episode in 0..3 {
            let mut a = Env::new(linear_world.clone(), 5).unwrap();
            let mut b = Env::new(own_world.clone(), 5).unwrap();
            a.reset(episode).unwrap();
            b.reset(episode).unwrap();
            let mut pa = ValueLookahead::new(net.clone(), flat.clone(), rule.clone());
            let mut pb = ValueLookahead::new(net.clone(), flat.clone(), rule.clone());
            for _ in 0..12 {
                let (va, vb) = (pa.act(&a), pb.act(&b));
                // By velocity in the other world, by index where the spaces agree.
                let Action::Discrete(kb) = vb else {
                    panic!("acts by index in its own world, got {vb:?}")
                };
                assert_eq!(va, Action::Velocity(b.action_space().velocity(kb).unwrap()));
                assert_eq!(pa.values, pb.values);
                assert_eq!(pa.candidates.len(), space.len());
                for (k, v) in pa.candidates.iter().enumerate() {
                    assert_eq!(*v, space.velocity(k).unwrap());
                }
                let Action::Velocity(v) = va else {
                    panic!("acts by velocity, got {va:?}")
                };
                assert_eq!(v, pa.candidate(pa.values_argmax()));
                // The world's own space differs from the model's (the test has teeth).
                slowest_differs |=
                    a.action_space().velocity(1).unwrap() != space.velocity(1).unwrap();
                let (sa, sb) = (a.step(va).unwrap(), b.step(vb).unwrap());
                assert!((a.robot().position - b.robot().position).length() < 1e-9);
                if sa.outcome.is_some() | sb.outcome.is_some() {
                    break;
                }
            }
        }
        assert!(slowest_differs);
        // The rule survives the model file's metadata.
        let meta = serde_json::json!({ "acting": rule.to_metadata() });
        assert_eq!(LookaheadRule::from_metadata(&meta).unwrap(), rule);
        let mut old = meta.clone();
        old["acting"].as_object_mut().unwrap().remove("actions");
        assert_eq!(LookaheadRule::from_metadata(&old).unwrap().actions, None);
        let mut bad = meta;
        bad["acting"]["actions"]["speed_samples"] = 0.into();
        let err = LookaheadRule::from_metadata(&bad).unwrap_err();
        assert!(err.contains("acting.actions"), "{err}");
    }

    #[test]
    fn a_model_acts_with_its_own_reward_in_any_world() {
        // The same scenes in two worlds that differ only in the group term of their
        // reward: a model acting by its recorded (group-free) reward takes the same
        // actions with the same values in both, under either propagation.
        let net = Arc::new(AttentionNet::new(NetConfig::default(), 7).unwrap());
        let flat = Arc::new(net.flat().unwrap());
        let mut grouped = EnvConfig::paper();
        grouped.humans.n_humans = 10;
        grouped.humans.grouping = Grouping::Single;
        grouped.reward.group = 0.25;
        let mut plain = grouped.clone();
        plain.reward.group = 0.0;
        let mut worlds_differ = 0;
        for propagation in [Propagation::ConstantVelocity, Propagation::Simulator] {
            let rule = LookaheadRule {
                gamma: 0.9,
                mode: LookaheadMode {
                    propagation,
                    bootstrap: Bootstrap::All,
                    score: Score::TrainingReward,
                },
                reward: plain.reward.clone(),
                actions: None,
            };
            for episode in 0..2 {
                let mut a = Env::new(grouped.clone(), 11).unwrap();
                let mut b = Env::new(plain.clone(), 11).unwrap();
                a.reset(episode).unwrap();
                b.reset(episode).unwrap();
                let mut pa = ValueLookahead::new(net.clone(), flat.clone(), rule.clone());
                let mut pb = ValueLookahead::new(net.clone(), flat.clone(), rule.clone());
                let mut look = Lookahead::default();
                for _ in 0..24 {
                    let (ka, kb) = (pa.best_action(&a), pb.best_action(&b));
                    assert_eq!((ka, &pa.values), (kb, &pb.values));
                    // The worlds' own rewards do differ somewhere (the test has teeth).
                    a.lookahead(&mut look).unwrap();
                    for k in 0..a.action_space().len() {
                        let v = a.action_space().velocity(k).unwrap();
                        if look.judge(&a, v).0 != look.judge(&b, v).0 {
                            worlds_differ += 1;
                        }
                    }
                    let sa = a.step(Action::Discrete(ka)).unwrap();
                    b.step(Action::Discrete(kb)).unwrap();
                    if sa.outcome.is_some() {
                        break;
                    }
                }
            }
        }
        assert!(worlds_differ > 0);
    }
}
