//! The environment: reset to a sampled scene, step the robot and the pedestrians together,
//! reward, end the episode, and expose observations and a per-step record.

use crowd_geom::{ConvexHull, min_distance_moving_points};
use socialforce::{Agent, Sim};

use crate::action::{Action, ActionSpace, clip_velocity};
use crate::config::{CollisionTest, Dynamics, EnvConfig, RewardConfig};
use crate::dynamics::preferred_velocity;
use crate::guide::Guide;
use crate::obs::{HUMAN_STATE_LEN, JOINT_STATE_LEN, ROBOT_STATE_LEN, RobotState, rotate};
use crate::record::StepRecord;
use crate::reward::RewardTerms;
use crate::scenario::{Scene, sample_scene_among};
use crate::traffic::{Traffic, sim_start};
use crate::walls::Walls;
use crate::{Error, Real, Result, Vec2};

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The robot came within `reward.d_coll` of its goal.
    Success,
    /// The robot's disc touched a pedestrian's, or a wall, at some instant of a step (what
    /// it hit: [`Env::hit`], [`StepRecord::hit`]).
    Collision,
    /// `scene.time_limit` passed.
    Timeout,
    /// A position or velocity became NaN or infinite (a bug, counted apart).
    NonFinite,
    /// The policy gave a NaN or infinite velocity.
    InvalidAction,
}

/// What the robot hit in a collision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Hit {
    /// Pedestrian `i` (the lowest index, when several).
    Pedestrian(usize),
    /// Wall `w`: the `w`-th `[[scene.walls]]` entry.
    Wall(usize),
}

/// The result of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The reward (the sum of `terms`).
    pub reward: Real,
    /// The reward's terms.
    pub terms: RewardTerms,
    /// `Some` when this step ended the episode.
    pub outcome: Option<Outcome>,
}

/// The group crossing environment.
///
/// Pedestrians are simulated by [`socialforce::Sim`]; the robot is an external agent in it
/// (when `robot.visible`), so pedestrians feel its social force while the robot moves only
/// by its actions.
#[derive(Debug, Clone)]
pub struct Env {
    cfg: EnvConfig,
    seed: u64,
    actions: ActionSpace,
    episode: u64,
    scene: Scene,
    sim: Sim,
    robot: RobotState,
    time: Real,
    steps: u64,
    outcome: Option<Outcome>,
    hulls: Vec<ConvexHull>,
    scratch: Vec<Vec2>,
    scratch2: Vec<Vec2>,
    /// `socialgroupnav` dynamics: every agent's position and velocity (the robot last).
    state_p: Vec<Vec2>,
    state_v: Vec<Vec2>,
    /// `start_velocity` collision test: pedestrian velocities at the start of the step.
    start_v: Vec<Vec2>,
    recording: bool,
    record: StepRecord,
    walls: Walls,
    wall_scratch: Vec<u32>,
    traffic: Traffic,
    hit: Option<Hit>,
    /// Moves undone because they crossed a wall, since the environment was built.
    kept_off_walls: u64,
    /// The way round the walls to this episode's goal, built when first asked for (shared
    /// by clones, such as a lookahead's).
    guide: std::sync::Arc<std::sync::OnceLock<Option<Guide>>>,
}

impl Env {
    /// An environment with master seed `seed`, reset to episode 0.
    pub fn new(cfg: EnvConfig, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let actions = ActionSpace::new(&cfg.actions, cfg.robot.v_pref);
        let walls = Walls::new(&cfg.scene.walls);
        let scene = sample_scene_among(&cfg, &walls, seed, 0)?;
        let sim = build_sim(&cfg, &scene, &walls, None)?;
        let robot = initial_robot(&cfg, &scene);
        let traffic = Traffic::new(&scene);
        let hulls = scene
            .multi_member_groups()
            .map(|_| ConvexHull::default())
            .collect();
        Ok(Self {
            cfg,
            seed,
            actions,
            episode: 0,
            scene,
            sim,
            robot,
            time: 0.0,
            steps: 0,
            outcome: None,
            hulls,
            scratch: Vec::new(),
            scratch2: Vec::new(),
            state_p: Vec::new(),
            state_v: Vec::new(),
            start_v: Vec::new(),
            recording: false,
            record: StepRecord::default(),
            walls,
            wall_scratch: Vec::new(),
            traffic,
            hit: None,
            kept_off_walls: 0,
            guide: Default::default(),
        })
    }

    /// Starts episode `episode`: the scene depends only on (seed, episode).
    pub fn reset(&mut self, episode: u64) -> Result<()> {
        let scene = sample_scene_among(&self.cfg, &self.walls, self.seed, episode)?;
        self.reset_to_scene(episode, scene)
    }

    /// Starts an episode on a given scene (hand-built scenes, tests, replays); `episode` is
    /// only recorded. Its pedestrian count must equal `humans.n_humans`.
    pub fn reset_to_scene(&mut self, episode: u64, scene: Scene) -> Result<()> {
        if scene.starts.len() != self.cfg.humans.n_humans
            || scene.goals.len() != scene.starts.len()
            || !(scene.plan.is_empty() || scene.plan.len() == scene.starts.len())
        {
            return Err(Error::InvalidConfig {
                field: "humans.n_humans",
                value: self.cfg.humans.n_humans as Real,
                expected: format!(
                    "the scene has {} starts, {} goals and {} plans (none, or one each)",
                    scene.starts.len(),
                    scene.goals.len(),
                    scene.plan.len()
                ),
            });
        }
        self.episode = episode;
        self.scene = scene;
        self.sim = build_sim(&self.cfg, &self.scene, &self.walls, Some(&self.sim))?;
        self.robot = initial_robot(&self.cfg, &self.scene);
        self.traffic = Traffic::new(&self.scene);
        self.guide = Default::default();
        self.time = 0.0;
        self.steps = 0;
        self.outcome = None;
        self.hit = None;
        self.hulls = self
            .scene
            .multi_member_groups()
            .map(|_| ConvexHull::default())
            .collect();
        self.record.clear();
        Ok(())
    }

    /// Puts the robot and the pedestrians in an observed state (a tracker's positions and
    /// velocities, as a real robot acts): the scene's goals and groups stay, the groups'
    /// hulls follow the new positions, time and outcome are unchanged. `humans` holds one
    /// `(position, velocity)` per pedestrian (`humans.n_humans` of them).
    pub fn set_observed(
        &mut self,
        robot_position: Vec2,
        robot_velocity: Vec2,
        humans: &[(Vec2, Vec2)],
    ) -> Result<()> {
        let n = self.cfg.humans.n_humans;
        if humans.len() != n {
            return Err(Error::InvalidConfig {
                field: "humans.n_humans",
                value: n as Real,
                expected: format!("{} observed pedestrians", humans.len()),
            });
        }
        for (i, (p, v)) in humans.iter().enumerate() {
            self.sim.set_agent(i, *p, *v)?;
        }
        if self.cfg.robot.visible {
            self.sim.set_agent(n, robot_position, robot_velocity)?;
        }
        self.robot.position = robot_position;
        self.robot.velocity = robot_velocity;
        self.update_hulls();
        Ok(())
    }

    /// Recomputes the multi-member groups' hulls from the pedestrians' positions.
    fn update_hulls(&mut self) {
        let humans = &self.sim.positions()[..self.cfg.humans.n_humans];
        for (hull, members) in self
            .hulls
            .iter_mut()
            .zip(self.scene.groups.iter().filter(|g| g.len() >= 2))
        {
            self.scratch2.clear();
            self.scratch2.extend(members.iter().map(|&m| humans[m]));
            hull.recompute(&self.scratch2);
        }
    }

    /// Advances the episode by one time step under `action`.
    ///
    /// Order: pedestrians react to the robot's current state and all move (socialforce),
    /// the robot moves by its action, a collision is any instant of the step at which the
    /// robot's disc overlaps a pedestrian's (both move linearly), and the reward terms use
    /// the distances at the end of the step.
    /// Outcome priority: invalid action, non-finite state, collision, success, timeout.
    /// Stepping a finished episode changes nothing and reports its outcome again.
    pub fn step(&mut self, action: Action) -> Result<Step> {
        if let Some(outcome) = self.outcome {
            return Ok(Step {
                reward: 0.0,
                terms: RewardTerms::default(),
                outcome: Some(outcome),
            });
        }
        let velocity = match action {
            Action::Discrete(index) => self.actions.velocity(index)?,
            Action::Velocity(v) => match clip_velocity(v, self.cfg.robot.v_pref) {
                Some(v) => v,
                None => return Ok(self.finish(Outcome::InvalidAction)),
            },
        };
        let dt = self.cfg.scene.time_step;
        let n = self.cfg.humans.n_humans;
        let robot_before = self.robot.position;
        let robot_after = robot_before + velocity * dt;
        let fresh = self.cfg.humans.dynamics == Dynamics::SocialGroupNav;
        if self.cfg.reward.collision_test == CollisionTest::StartVelocity {
            // The pedestrians' velocities at the start of the step, as observed (before the
            // socialgroupnav restart replaces them by the preferred ones).
            self.start_v.clear();
            self.start_v.extend_from_slice(&self.sim.velocities()[..n]);
        }
        self.traffic.before_step(
            &self.scene,
            &mut self.sim,
            self.time,
            robot_before,
            self.cfg.scene.min_separation,
            !fresh,
        )?;
        if fresh {
            self.restart_from_preferred(robot_before)?;
        } else if self.cfg.robot.visible {
            self.sim.set_agent(n, robot_before, self.robot.velocity)?;
        }
        if self.recording {
            self.record.begin(&self.sim, n, self.cfg.robot.visible);
        }
        self.scratch.clear();
        self.scratch.extend_from_slice(&self.sim.positions()[..n]);
        self.sim.step();
        if fresh {
            self.move_by_new_velocities(robot_after, velocity, dt)?;
        }
        self.keep_off_walls()?;
        self.traffic.after_step(&self.scene, &mut self.sim)?;
        self.robot.position = robot_after;
        self.robot.velocity = velocity;
        self.time += dt;
        self.steps += 1;
        self.update_hulls();
        let humans = &self.sim.positions()[..n];
        let wall = self
            .walls
            .swept_hit(
                robot_before,
                robot_after,
                self.cfg.robot.radius,
                &mut self.wall_scratch,
            )
            .map(|s| self.walls.owner(s));
        let (terms, outcome, hit) = judge(
            &self.cfg,
            &self.cfg.reward,
            self.robot.goal,
            (robot_before, robot_after),
            &self.scratch,
            humans,
            &self.start_v,
            &self.hulls,
            self.time,
            wall,
        );
        self.hit = hit;
        let finite = outcome != Some(Outcome::NonFinite);
        self.outcome = outcome;
        if self.recording {
            // Moving the record out keeps its buffers and frees `self` for reading.
            let mut record = std::mem::take(&mut self.record);
            record.finish(self, &terms, outcome);
            self.record = record;
        }
        let reward = if finite { terms.total() } else { 0.0 };
        Ok(Step {
            reward,
            terms,
            outcome,
        })
    }

    /// No pedestrian walks through a wall: one whose move this step crosses a wall is put
    /// back where it started the step, at rest (the obstacle force alone cannot promise it
    /// under pressure; `docs/scenarios.md`).
    fn keep_off_walls(&mut self) -> Result<()> {
        if self.walls.is_empty() {
            return Ok(());
        }
        for i in 0..self.cfg.humans.n_humans {
            let (before, after) = (self.scratch[i], self.sim.positions()[i]);
            if self.traffic.active()[i]
                && after.is_finite()
                && self.walls.crosses(before, after, &mut self.wall_scratch)
            {
                self.sim.set_agent(i, before, Vec2::ZERO)?;
                self.kept_off_walls += 1;
            }
        }
        Ok(())
    }

    /// `socialgroupnav` dynamics, before the simulator steps: every agent restarts at its
    /// position with its preferred velocity (the robot, when visible, last, at `robot`).
    fn restart_from_preferred(&mut self, robot: Vec2) -> Result<()> {
        let n = self.cfg.humans.n_humans;
        self.state_p.clear();
        self.state_p.extend_from_slice(&self.sim.positions()[..n]);
        if self.cfg.robot.visible {
            self.state_p.push(robot);
        }
        let goals = self.sim.goals();
        self.state_v.clear();
        self.state_v.extend(
            self.state_p
                .iter()
                .zip(goals)
                .map(|(p, g)| preferred_velocity(*p, *g)),
        );
        self.sim.restart(&self.state_p, &self.state_v)?;
        Ok(())
    }

    /// `socialgroupnav` dynamics, after the one-step simulation: each pedestrian moves from
    /// where it was by its new velocity for `dt`; the simulator's own move is discarded.
    /// A non-finite velocity is left in the simulator for the caller to see.
    fn move_by_new_velocities(
        &mut self,
        robot: Vec2,
        robot_velocity: Vec2,
        dt: Real,
    ) -> Result<()> {
        let n = self.cfg.humans.n_humans;
        let v = &self.sim.velocities()[..n];
        if !v.iter().all(|v| v.is_finite()) {
            return Ok(());
        }
        self.state_v.clear();
        self.state_v.extend_from_slice(v);
        for (p, v) in self.state_p[..n].iter_mut().zip(&self.state_v) {
            *p = Vec2::new(p.x + v.x * dt, p.y + v.y * dt);
        }
        if self.cfg.robot.visible {
            self.state_p[n] = robot;
            self.state_v.push(robot_velocity);
        }
        if self.state_p.iter().all(|p| p.is_finite()) {
            self.sim.set_state(&self.state_p, &self.state_v)?;
        }
        Ok(())
    }

    fn finish(&mut self, outcome: Outcome) -> Step {
        self.outcome = Some(outcome);
        Step {
            reward: 0.0,
            terms: RewardTerms::default(),
            outcome: Some(outcome),
        }
    }

    /// Turns the per-step record on or off (off by default; on costs a few µs per step).
    pub fn set_recording(&mut self, on: bool) {
        self.recording = on;
    }

    /// The record of the last step, when recording is on.
    pub fn record(&self) -> Option<&StepRecord> {
        self.recording.then_some(&self.record)
    }

    /// Writes the rotated joint state, one 13-feature row per pedestrian slot
    /// (`humans.max_humans` rows), and the mask (1 for a real pedestrian, 0 for padding).
    /// `out` needs `max_humans × 13` values and `mask` `max_humans`.
    /// Pedestrians not in the scene (a scripted scene's late starts and empty slots) are
    /// left out: the rows hold the present ones in index order, then padding.
    pub fn write_joint_state(&self, out: &mut [f32], mask: &mut [f32]) {
        let (pos, vel) = (self.sim.positions(), self.sim.velocities());
        let mut present = self.present();
        for (row, m) in out.chunks_exact_mut(JOINT_STATE_LEN).zip(mask.iter_mut()) {
            if let Some(i) = present.next() {
                rotate(&self.robot, pos[i], vel[i], self.cfg.humans.radius, row);
                *m = 1.0;
            } else {
                row.fill(0.0);
                *m = 0.0;
            }
        }
    }

    /// Indices of the pedestrians in the scene now, ascending.
    pub fn present(&self) -> impl Iterator<Item = usize> + '_ {
        let active = self.traffic.active();
        (0..self.cfg.humans.n_humans).filter(move |&i| active[i])
    }

    /// Whether each pedestrian is in the scene now (all true outside scripted scenes).
    pub fn human_active(&self) -> &[bool] {
        self.traffic.active()
    }

    /// Whether each pedestrian appeared or re-entered at its start during the last step
    /// (so its move that step began there, not where it was before).
    pub fn human_entered(&self) -> &[bool] {
        self.traffic.entered()
    }

    /// Whether the scene has a timetable (late starts, routes, re-entry, standing groups).
    pub fn has_plan(&self) -> bool {
        self.traffic.planned()
    }

    /// The walls.
    pub fn walls(&self) -> &Walls {
        &self.walls
    }

    /// The shortest way round the walls to the robot's goal (`None` without walls, or where
    /// the scene is too large for it); built on first use in an episode.
    pub fn guide(&self) -> Option<&Guide> {
        if self.walls.is_empty() {
            return None;
        }
        self.guide
            .get_or_init(|| {
                let (mut lo, mut hi) = match self.cfg.scenario.as_ref().map(|s| s.bounds.corners())
                {
                    Some(b) => b,
                    None => {
                        let pts = self.walls.segments().iter().flat_map(|s| [s.start, s.end]);
                        let (lo, hi) = pts.fold(
                            (Vec2::splat(Real::INFINITY), Vec2::splat(Real::NEG_INFINITY)),
                            |(lo, hi), p| (lo.min(p), hi.max(p)),
                        );
                        (lo - Vec2::splat(2.0), hi + Vec2::splat(2.0))
                    }
                };
                for p in [self.scene.robot_start, self.scene.robot_goal] {
                    lo = lo.min(p - Vec2::splat(1.0));
                    hi = hi.max(p + Vec2::splat(1.0));
                }
                Guide::new(&self.walls, lo, hi, self.robot.goal, self.cfg.robot.radius)
            })
            .as_ref()
    }

    /// The built-in robots' preferred direction in a scene with walls: along the shortest
    /// way round them ([`Env::guide`]); `None` without walls (go straight at the goal).
    pub fn guided_direction(&self) -> Option<Vec2> {
        self.guide()?.direction(&self.walls, self.robot.position)
    }

    /// How many pedestrian moves were undone because they crossed a wall, since the
    /// environment was built (how often the obstacle force alone would have let one
    /// through).
    pub fn kept_off_walls(&self) -> u64 {
        self.kept_off_walls
    }

    /// What the robot hit, when the episode ended in a collision.
    pub fn hit(&self) -> Option<Hit> {
        self.hit
    }

    /// Writes the raw states: the robot's 9 values into `robot`, and each pedestrian slot's
    /// `[px, py, vx, vy, r]` into `humans` (zeros for padding; the present pedestrians
    /// first, as [`Env::write_joint_state`]).
    pub fn write_raw(&self, robot: &mut [f32], humans: &mut [f32]) {
        self.robot.write_raw(robot);
        let (pos, vel) = (self.sim.positions(), self.sim.velocities());
        let mut present = self.present();
        for row in humans.chunks_exact_mut(HUMAN_STATE_LEN) {
            if let Some(i) = present.next() {
                let v = [
                    pos[i].x,
                    pos[i].y,
                    vel[i].x,
                    vel[i].y,
                    self.cfg.humans.radius,
                ];
                for (o, x) in row.iter_mut().zip(v) {
                    *o = x as f32;
                }
            } else {
                row.fill(0.0);
            }
        }
    }

    /// Size of the joint-state buffer: `max_humans × 13`.
    pub fn joint_state_len(&self) -> usize {
        self.cfg.humans.max_humans * JOINT_STATE_LEN
    }

    /// Size of the raw buffers: robot 9, pedestrians `max_humans × 5`.
    pub fn raw_lens(&self) -> (usize, usize) {
        (
            ROBOT_STATE_LEN,
            self.cfg.humans.max_humans * HUMAN_STATE_LEN,
        )
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }
    /// The discrete action space.
    pub fn action_space(&self) -> &ActionSpace {
        &self.actions
    }
    /// The current scene (starts, goals, groups).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// The pedestrian simulator (the robot, when visible, is its last agent).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }
    /// The robot's state.
    pub fn robot(&self) -> &RobotState {
        &self.robot
    }
    /// Pedestrian positions (m).
    pub fn human_positions(&self) -> &[Vec2] {
        &self.sim.positions()[..self.cfg.humans.n_humans]
    }
    /// Pedestrian velocities (m/s).
    pub fn human_velocities(&self) -> &[Vec2] {
        &self.sim.velocities()[..self.cfg.humans.n_humans]
    }
    /// Convex hulls of the multi-member groups at the end of the last step.
    pub fn group_hulls(&self) -> &[ConvexHull] {
        &self.hulls
    }
    /// Simulated time in the episode (s).
    pub fn time(&self) -> Real {
        self.time
    }
    /// Steps taken in the episode.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// The episode index.
    pub fn episode(&self) -> u64 {
        self.episode
    }
    /// How the episode ended, if it has.
    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }
}

/// The end of a step, shared by [`Env::step`] and the lookahead: whether the robot's disc
/// met a pedestrian's during the step (`cfg.reward.collision_test`) or touched wall `wall`,
/// the reward terms at the end of it (a wall hit costs one collision term), the outcome and
/// what was hit. `time` is the episode time after the step.
/// Outcome priority: non-finite state, collision, success, timeout.
#[allow(clippy::too_many_arguments)]
pub(crate) fn judge(
    cfg: &EnvConfig,
    reward: &RewardConfig,
    goal: Vec2,
    (robot_before, robot_after): (Vec2, Vec2),
    humans_before: &[Vec2],
    humans_after: &[Vec2],
    start_v: &[Vec2],
    hulls: &[ConvexHull],
    time: Real,
    wall: Option<usize>,
) -> (RewardTerms, Option<Outcome>, Option<Hit>) {
    let finite = robot_after.is_finite() && humans_after.iter().all(|p| p.is_finite());
    let reach = cfg.robot.radius + cfg.humans.radius;
    let dt = cfg.scene.time_step;
    let pedestrian = if !finite {
        None
    } else {
        match reward.collision_test {
            CollisionTest::Swept => humans_before.iter().zip(humans_after).position(|(h0, h1)| {
                min_distance_moving_points(robot_before, robot_after, *h0, *h1) < reach
            }),
            CollisionTest::StartVelocity => {
                humans_before.iter().zip(start_v).position(|(h0, v0)| {
                    let h1 = *h0 + *v0 * dt;
                    min_distance_moving_points(robot_before, robot_after, *h0, h1) < reach
                })
            }
        }
    };
    let hit = match (pedestrian, wall.filter(|_| finite)) {
        (Some(i), _) => Some(Hit::Pedestrian(i)),
        (None, Some(w)) => Some(Hit::Wall(w)),
        (None, None) => None,
    };
    let collided = hit.is_some();
    let mut terms = RewardTerms::compute(
        reward,
        (goal - robot_before).length(),
        (goal - robot_after).length(),
        humans_after.iter().map(|h| (*h - robot_after).length()),
        hulls.iter().map(|hull| hull.distance_to_point(robot_after)),
    );
    if wall.is_some() && finite {
        terms.collision -= reward.collision;
    }
    let outcome = if !finite {
        Some(Outcome::NonFinite)
    } else if collided {
        Some(Outcome::Collision)
    } else if (goal - robot_after).length() < reward.d_coll {
        Some(Outcome::Success)
    } else if time >= cfg.scene.time_limit - 1e-9 {
        Some(Outcome::Timeout)
    } else {
        None
    };
    (terms, outcome, hit)
}

fn initial_robot(cfg: &EnvConfig, scene: &Scene) -> RobotState {
    // Facing the goal: +y in the paper's crossings (exactly π/2), the goal's bearing in a
    // scripted scene.
    let theta = if cfg.scenario.is_some() {
        let d = scene.robot_goal - scene.robot_start;
        d.y.atan2(d.x)
    } else {
        std::f64::consts::FRAC_PI_2
    };
    RobotState {
        position: scene.robot_start,
        velocity: Vec2::ZERO,
        radius: cfg.robot.radius,
        goal: scene.robot_goal,
        v_pref: cfg.robot.v_pref,
        theta,
    }
}

/// Pedestrians start walking at their preferred speed towards their goal (`persistent`
/// dynamics) or at rest (`socialgroupnav`, as the authors' humans); the robot, when visible,
/// is the last agent, external. In a scripted scene they walk to their first waypoint at
/// their own speed, standing ones are fixed, and those not present yet wait parked.
/// The simulator of an episode; `previous` (the last episode's, on the same config and
/// walls) lends its index of the walls, so a reset does not build it again.
fn build_sim(cfg: &EnvConfig, scene: &Scene, walls: &Walls, previous: Option<&Sim>) -> Result<Sim> {
    let v_pref = cfg.humans.v_pref;
    let persistent = cfg.humans.dynamics == Dynamics::Persistent;
    let mut agents: Vec<Agent> = if scene.plan.is_empty() {
        scene
            .starts
            .iter()
            .zip(&scene.goals)
            .map(|(s, g)| match cfg.humans.dynamics {
                Dynamics::Persistent => {
                    let dir = (*g - *s).normalize_or_zero();
                    Agent::new(*s, v_pref * dir, *g).with_preferred_speed(v_pref)
                }
                Dynamics::SocialGroupNav => Agent::new(*s, Vec2::ZERO, *g),
            })
            .collect()
    } else {
        (0..scene.starts.len())
            .map(|i| {
                let (p, v, goal, fixed) = sim_start(scene, i, persistent);
                let speed = scene.plan[i].speed;
                let a = Agent::new(p, v, goal);
                let a = if persistent {
                    a.with_preferred_speed(speed)
                } else {
                    a
                };
                if fixed { a.external() } else { a }
            })
            .collect()
    };
    if cfg.robot.visible {
        agents.push(
            Agent::new(scene.robot_start, Vec2::ZERO, scene.robot_goal)
                .with_preferred_speed(0.0)
                .external(),
        );
    }
    let groups: Vec<Vec<usize>> = scene.multi_member_groups().cloned().collect();
    match previous {
        Some(sim) => sim.with_agents(&agents, &groups),
        None => Sim::new(cfg.sim_config(), &agents, &groups, walls.segments()),
    }
    .map_err(Error::from)
}
