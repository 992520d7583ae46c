//! The simulator: agents, groups and walls, validated once, then stepped without allocating.

use std::ops::Range;
use std::sync::{Arc, OnceLock};

use crowd_geom::{Segment, SegmentGrid, sample_count_pysocialforce, sample_segment_pysocialforce};
use serde::{Deserialize, Serialize};

use crate::config::{Profile, SocialForceConfig};
use crate::forces::group::{self, Groups};
use crate::forces::social::{self, CorrectedSocial};
use crate::forces::wall_cells::WallCells;
use crate::forces::{desired, fast_norm, hypot, normalize_with, obstacle};
use crate::numerics::social_exact_lanes;
use crate::numerics::{chunked, chunked2, parallel};
use crate::{Error, Real, Result, Vec2};

/// One agent's initial state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Agent {
    /// Position in m.
    pub position: Vec2,
    /// Velocity in m/s.
    pub velocity: Vec2,
    /// Goal position in m (fixed for the whole run).
    pub goal: Vec2,
    /// Preferred walking speed in m/s; `None` takes the initial speed (and, in the
    /// `corrected` profile, `scene.default_preferred_speed` for an agent at rest).
    pub preferred_speed: Option<Real>,
    /// An external agent (a robot) exerts forces on the others, but the simulator does not
    /// move it: the caller sets its state with [`Sim::set_agent`].
    pub external: bool,
}

impl Agent {
    /// The agent as a row of PySocialForce's state: `px, py, vx, vy, gx, gy`.
    pub fn to_pysocialforce(&self) -> [Real; 6] {
        [
            self.position.x,
            self.position.y,
            self.velocity.x,
            self.velocity.y,
            self.goal.x,
            self.goal.y,
        ]
    }

    /// An agent at `position` moving with `velocity` towards `goal`.
    pub fn new(position: Vec2, velocity: Vec2, goal: Vec2) -> Self {
        Self {
            position,
            velocity,
            goal,
            preferred_speed: None,
            external: false,
        }
    }

    /// Sets the preferred speed (m/s).
    pub fn with_preferred_speed(mut self, speed: Real) -> Self {
        self.preferred_speed = Some(speed);
        self
    }

    /// Marks the agent as externally driven (see [`Agent::external`]).
    pub fn external(mut self) -> Self {
        self.external = true;
        self
    }
}

/// Each force on each agent, as evaluated on one state (factors applied, m/s²).
///
/// `total` is their sum in PySocialForce's order
/// `((((0 + desired) + social) + obstacle) + group_coherence) + group_repulsive) + group_gaze`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Forces {
    /// Attraction to the goal.
    pub desired: Vec<Vec2>,
    /// Repulsion by the other agents.
    pub social: Vec<Vec2>,
    /// Repulsion by the walls.
    pub obstacle: Vec<Vec2>,
    /// Attraction to the group centre.
    pub group_coherence: Vec<Vec2>,
    /// Repulsion by group members standing too close.
    pub group_repulsive: Vec<Vec2>,
    /// Keeping the group in view.
    pub group_gaze: Vec<Vec2>,
    /// The sum of the six.
    pub total: Vec<Vec2>,
}

impl Forces {
    fn zeros(n: usize) -> Self {
        let z = vec![Vec2::ZERO; n];
        Self {
            desired: z.clone(),
            social: z.clone(),
            obstacle: z.clone(),
            group_coherence: z.clone(),
            group_repulsive: z.clone(),
            group_gaze: z.clone(),
            total: z,
        }
    }
}

/// A wall: its segment and the range of its sample points.
#[derive(Debug, Clone)]
pub(crate) struct Wall {
    pub(crate) segment: Segment,
    pub(crate) points: Range<usize>,
    /// `1 / |end − start|²`, for the nearest point of the corrected profile.
    pub(crate) inv_len_sq: Real,
}

/// Values that the profile decides once at construction.
#[derive(Debug, Clone)]
struct Effective {
    stop_distance: Real,
    coherence_factor: Real,
    gaze_factor: Real,
    social: CorrectedSocial,
}

/// The walls as the forces read them; never changed once built.
#[derive(Debug)]
struct WallSet {
    walls: Vec<Wall>,
    /// PySocialForce's sample points, wall after wall.
    points: Vec<Vec2>,
    /// Cells of half the obstacle force's reach (the `pysocialforce` profile's queries).
    grid: SegmentGrid,
    /// The corrected profile's reach (centre distance) of the wall force.
    reach: Real,
    /// The corrected profile's candidates by place: made on the first force evaluation (a
    /// simulator that never steps never makes them).
    cells: OnceLock<WallCells>,
}

impl WallSet {
    fn new(cfg: &SocialForceConfig, obstacles: &[Segment]) -> Result<Self> {
        let (walls, points) = build_walls(obstacles, cfg.scene.resolution)?;
        let r = cfg.scene.agent_radius;
        Ok(Self {
            // A query visits about 5 × 5 cells.
            grid: SegmentGrid::new(obstacles, (cfg.obstacle_force.threshold + 2.0 * r) / 2.0),
            walls,
            points,
            reach: obstacle::segment_reach(r, &cfg.obstacle_force),
            cells: OnceLock::new(),
        })
    }

    /// The cells of the corrected profile's wall force.
    fn cells(&self) -> &WallCells {
        self.cells
            .get_or_init(|| WallCells::new(&self.walls, self.reach))
    }
}

/// Checks the groups against `n` agents and lays them out as members and ranges.
fn flatten_groups(groups: &[Vec<usize>], n: usize) -> Result<(Vec<usize>, Vec<Range<usize>>)> {
    let mut group_members = Vec::new();
    let mut group_ranges = Vec::with_capacity(groups.len());
    for (g, members) in groups.iter().enumerate() {
        if members.is_empty() {
            return Err(Error::EmptyGroup { group: g });
        }
        for (k, &m) in members.iter().enumerate() {
            if m >= n {
                return Err(Error::GroupIndexOutOfRange {
                    group: g,
                    agent: m,
                    n_agents: n,
                });
            }
            if members[..k].contains(&m) {
                return Err(Error::GroupRepeatedAgent { group: g, agent: m });
            }
        }
        let start = group_members.len();
        group_members.extend_from_slice(members);
        group_ranges.push(start..group_members.len());
    }
    Ok((group_members, group_ranges))
}

/// The group social force simulator.
///
/// Build it with [`Sim::new`] (which validates everything), then call [`Sim::step`]; the
/// state and the forces of the last step are available through accessors.
///
/// Why every force is kept apart: the evaluation harness reports the social force on each
/// pedestrian and on the robot, and the golden tests compare each force with the package.
/// Keeping six small arrays costs far less than the forces themselves.
#[derive(Debug, Clone)]
pub struct Sim {
    cfg: SocialForceConfig,
    eff: Effective,
    positions: Vec<Vec2>,
    velocities: Vec<Vec2>,
    goals: Vec<Vec2>,
    desired_speeds: Vec<Real>,
    max_speeds: Vec<Real>,
    external: Vec<bool>,
    group_members: Vec<usize>,
    group_ranges: Vec<Range<usize>>,
    /// The walls and their indexes, built once and shared by the simulators rebuilt on them
    /// ([`Sim::with_agents`]).
    walls: Arc<WallSet>,
    near_walls: Vec<u32>,
    forces: Forces,
    goal_dir: Vec<(Vec2, Real)>,
    search: social::PairSearch,
    /// Pair forces of the vector-math `pysocialforce` social force (n × n, else empty).
    pair_matrix: Vec<Vec2>,
    /// The agents as arrays for the bit-exact social force's lanes.
    exact: social_exact_lanes::Scratch,
    steps: u64,
}

impl Sim {
    /// Validates the inputs and builds a simulator.
    ///
    /// Errors name the agent, group or obstacle at fault: a non-finite position, velocity,
    /// goal or preferred speed, a negative preferred speed, a group index out of range or
    /// repeated, an empty group, a zero-length or non-finite wall, an invalid config value.
    pub fn new(
        cfg: SocialForceConfig,
        agents: &[Agent],
        groups: &[Vec<usize>],
        obstacles: &[Segment],
    ) -> Result<Self> {
        cfg.validate()?;
        validate_agents(agents)?;
        let groups = flatten_groups(groups, agents.len())?;
        let walls = Arc::new(WallSet::new(&cfg, obstacles)?);
        Ok(Self::assemble(cfg, agents, groups, walls))
    }

    /// A simulator with the same config and walls as this one and new agents and groups,
    /// as [`Sim::new`] builds it (same errors, same steps bit for bit), without indexing the
    /// walls again: the index is shared. An environment's reset on a scene with many walls.
    pub fn with_agents(&self, agents: &[Agent], groups: &[Vec<usize>]) -> Result<Self> {
        validate_agents(agents)?;
        let groups = flatten_groups(groups, agents.len())?;
        Ok(Self::assemble(
            self.cfg.clone(),
            agents,
            groups,
            Arc::clone(&self.walls),
        ))
    }

    /// The simulator of validated parts.
    fn assemble(
        cfg: SocialForceConfig,
        agents: &[Agent],
        (group_members, group_ranges): (Vec<usize>, Vec<Range<usize>>),
        walls: Arc<WallSet>,
    ) -> Self {
        let n = agents.len();
        let (desired_speeds, max_speeds): (Vec<Real>, Vec<Real>) = agents
            .iter()
            .map(|a| speeds(&cfg, a.velocity, a.preferred_speed))
            .unzip();
        let eff = match cfg.profile {
            Profile::PySocialForce => Effective {
                stop_distance: 0.5,
                coherence_factor: cfg.group_coherence_force.alt_factor,
                gaze_factor: cfg.group_gaze_force.alt_factor,
                social: CorrectedSocial::new(&cfg.social_force),
            },
            Profile::Corrected => Effective {
                stop_distance: cfg.scene.goal_stop_distance,
                coherence_factor: cfg.group_coherence_force.factor,
                gaze_factor: cfg.group_gaze_force.factor,
                social: CorrectedSocial::new(&cfg.social_force),
            },
        };
        Self {
            eff,
            positions: agents.iter().map(|a| a.position).collect(),
            velocities: agents.iter().map(|a| a.velocity).collect(),
            goals: agents.iter().map(|a| a.goal).collect(),
            desired_speeds,
            max_speeds,
            external: agents.iter().map(|a| a.external).collect(),
            group_members,
            group_ranges,
            walls,
            near_walls: Vec::new(),
            forces: Forces::zeros(n),
            goal_dir: vec![(Vec2::ZERO, 0.0); n],
            search: social::PairSearch::default(),
            exact: social_exact_lanes::Scratch::default(),
            pair_matrix: if cfg.profile == Profile::PySocialForce && cfg.social_force.vector_math {
                vec![Vec2::ZERO; n * n]
            } else {
                Vec::new()
            },
            steps: 0,
            cfg,
        }
    }

    /// Advances the simulation by one step of `scene.step_width` seconds.
    ///
    /// All forces are evaluated on the current state, then each agent's velocity becomes
    /// `v + Δt·F`, capped at its maximum speed and set to zero for good once the agent is
    /// within the stop distance of its goal; the position moves with the new velocity
    /// (semi-implicit Euler). External agents are not moved.
    pub fn step(&mut self) {
        if parallel(self.positions.len()) {
            // On one of rayon's threads, which then works on the chunks itself: the state
            // stays in that core's caches between the step's serial and parallel parts.
            rayon::scope(|_| self.step_here());
        } else {
            self.step_here();
        }
    }

    /// [`Sim::step`] on the calling thread.
    fn step_here(&mut self) {
        self.compute_forces();
        let dt = self.cfg.scene.step_width;
        let (external, total) = (&self.external, &self.forces.total);
        let (max_speeds, goal_dir) = (&self.max_speeds, &self.goal_dir);
        let stop_distance = self.eff.stop_distance;
        chunked2(
            &mut self.positions,
            &mut self.velocities,
            |first, positions, velocities| {
                for (k, (p, v)) in positions.iter_mut().zip(velocities).enumerate() {
                    let i = first + k;
                    if external[i] {
                        continue;
                    }
                    let f = total[i];
                    let mut w = Vec2::new(v.x + dt * f.x, v.y + dt * f.y);
                    let speed = (w.x * w.x + w.y * w.y).sqrt();
                    let k = if speed == 0.0 {
                        0.0
                    } else {
                        numpy_min(1.0, max_speeds[i] / speed)
                    };
                    w = Vec2::new(w.x * k, w.y * k);
                    if goal_dir[i].1 < stop_distance {
                        w = Vec2::ZERO;
                    }
                    *p = Vec2::new(p.x + w.x * dt, p.y + w.y * dt);
                    *v = w;
                }
            },
        );
        self.steps += 1;
        debug_assert!(
            self.positions
                .iter()
                .chain(&self.velocities)
                .all(|v| v.is_finite()),
            "non-finite state after step {}",
            self.steps
        );
    }

    /// Runs `n` steps.
    pub fn step_n(&mut self, n: usize) {
        for _ in 0..n {
            self.step();
        }
    }

    /// Evaluates every force on the current state into [`Sim::forces`] without moving anyone.
    pub fn compute_forces(&mut self) {
        match self.cfg.profile {
            Profile::PySocialForce => self.compute_forces_with(hypot),
            Profile::Corrected => self.compute_forces_with(fast_norm),
        }
    }

    fn compute_forces_with(&mut self, norm: impl Fn(Vec2) -> Real + Copy + Sync) {
        if self.cfg.profile == Profile::Corrected && parallel(self.positions.len()) {
            // A crowd's social force (whose neighbour search is partly serial) beside the
            // desired force and the walls on rayon's pool: each into its own forces, so the
            // same values as one after another.
            let Sim {
                cfg,
                eff,
                positions,
                velocities,
                goals,
                desired_speeds,
                walls,
                near_walls,
                forces,
                goal_dir,
                search,
                ..
            } = self;
            let Forces {
                desired: desired_out,
                social: social_out,
                obstacle: obstacle_out,
                ..
            } = forces;
            rayon::join(
                || social::social_corrected(&eff.social, positions, velocities, search, social_out),
                || {
                    let (speeds, d) = (&desired_speeds[..], &cfg.desired_force);
                    desired_forces(
                        positions,
                        goals,
                        velocities,
                        speeds,
                        d,
                        norm,
                        goal_dir,
                        desired_out,
                    );
                    wall_forces(cfg, walls, near_walls, positions, norm, obstacle_out);
                },
            );
        } else {
            self.desired_social_walls(norm);
        }
        self.group_forces(norm);
        let grouped = self.has_group_forces();
        let f = &mut self.forces;
        let all: [&[Vec2]; 6] = [
            &f.desired,
            &f.social,
            &f.obstacle,
            &f.group_coherence,
            &f.group_repulsive,
            &f.group_gaze,
        ];
        // Without groups their three forces are zeros, and adding +0 to a sum that starts
        // at +0 changes no bit (such a sum is never −0): the first three alone.
        if grouped {
            sum_forces(all, &mut f.total);
        } else {
            sum_forces([all[0], all[1], all[2]], &mut f.total);
        }
    }

    /// The desired, social and wall forces one after another.
    fn desired_social_walls(&mut self, norm: impl Fn(Vec2) -> Real + Copy + Sync) {
        desired_forces(
            &self.positions,
            &self.goals,
            &self.velocities,
            &self.desired_speeds,
            &self.cfg.desired_force,
            norm,
            &mut self.goal_dir,
            &mut self.forces.desired,
        );
        self.social_force();
        wall_forces(
            &self.cfg,
            &self.walls,
            &mut self.near_walls,
            &self.positions,
            norm,
            &mut self.forces.obstacle,
        );
    }

    /// Whether the group forces can be other than zero: groups, and their forces on.
    fn has_group_forces(&self) -> bool {
        self.cfg.scene.enable_group && !self.group_ranges.is_empty()
    }

    /// The social force of the profile into `forces.social`.
    fn social_force(&mut self) {
        let cfg = &self.cfg;
        let out = &mut self.forces.social;
        match cfg.profile {
            Profile::PySocialForce if cfg.social_force.vector_math => {
                social::social_pysocialforce_x4(
                    &self.positions,
                    &self.velocities,
                    &cfg.social_force,
                    &mut self.pair_matrix,
                    out,
                )
            }
            Profile::PySocialForce => social_exact_lanes::social_pysocialforce_lanes(
                &self.positions,
                &self.velocities,
                &cfg.social_force,
                &mut self.exact,
                out,
            ),
            Profile::Corrected => social::social_corrected(
                &self.eff.social,
                &self.positions,
                &self.velocities,
                &mut self.search,
                out,
            ),
        }
    }

    /// The three group forces (coherence, repulsion, gaze) into `forces`, or zeros when
    /// groups are off.
    fn group_forces(&mut self, norm: impl Fn(Vec2) -> Real + Copy) {
        if !self.has_group_forces() {
            let f = &self.forces;
            // Zero since the simulator was made (the groups and the config are fixed), and
            // written nowhere else: nothing to do each step (a crowd without groups would
            // otherwise write and read three arrays of zeros).
            debug_assert!(
                [&f.group_coherence, &f.group_repulsive, &f.group_gaze]
                    .iter()
                    .all(|g| g.iter().all(|v| *v == Vec2::ZERO))
            );
            return;
        }
        let cfg = &self.cfg;
        let f = &mut self.forces;
        let groups = Groups {
            members: &self.group_members,
            ranges: &self.group_ranges,
        };
        match cfg.profile {
            Profile::PySocialForce => group::coherence_pysocialforce(
                &self.positions,
                &groups,
                self.eff.coherence_factor,
                &mut f.group_coherence,
            ),
            Profile::Corrected => group::coherence_corrected(
                &self.positions,
                &groups,
                self.eff.coherence_factor,
                &mut f.group_coherence,
            ),
        }
        let threshold = cfg.group_repulsive_force.threshold;
        let corrected = cfg.profile == Profile::Corrected;
        group::repulsive(
            &self.positions,
            &groups,
            cfg.group_repulsive_force.factor,
            // The corrected profile compares squares: no square root per pair.
            |d| {
                if corrected {
                    d.length_squared() <= threshold * threshold
                } else {
                    norm(d) <= threshold
                }
            },
            &mut f.group_repulsive,
        );
        group::gaze(
            &self.positions,
            &self.goal_dir,
            &groups,
            self.eff.gaze_factor,
            corrected,
            norm,
            &mut f.group_gaze,
        );
    }

    /// Overwrites the state of every agent (e.g. to evaluate forces on a recorded frame).
    ///
    /// Speeds and groups are kept. Errors if a length differs or a value is not finite.
    pub fn set_state(&mut self, positions: &[Vec2], velocities: &[Vec2]) -> Result<()> {
        let n = self.positions.len();
        for (field, xs) in [("position", positions), ("velocity", velocities)] {
            if xs.len() != n {
                return Err(Error::WrongLength {
                    field,
                    got: xs.len(),
                    n_agents: n,
                });
            }
            if let Some((agent, v)) = xs.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(Error::NonFiniteAgent {
                    agent,
                    field,
                    value: format!("{v:?}"),
                });
            }
        }
        self.positions.copy_from_slice(positions);
        self.velocities.copy_from_slice(velocities);
        Ok(())
    }

    /// Starts every agent afresh from a new state, as [`Sim::new`] would build it from agents
    /// with these positions and velocities and no preferred speed: the desired and maximum
    /// speeds are derived again from the velocities (PySocialForce: max speed = multiplier ×
    /// initial speed), the step count returns to 0; goals, groups and walls are kept.
    ///
    /// This is how the authors' environment drives PySocialForce (a fresh one-step simulator
    /// per environment step), without allocating. Errors if a length differs or a value is
    /// not finite, and then changes nothing.
    pub fn restart(&mut self, positions: &[Vec2], velocities: &[Vec2]) -> Result<()> {
        self.set_state(positions, velocities)?;
        for (i, v) in velocities.iter().enumerate() {
            let (desired, max) = speeds(&self.cfg, *v, None);
            self.desired_speeds[i] = desired;
            self.max_speeds[i] = max;
        }
        self.steps = 0;
        Ok(())
    }

    /// Sets one agent's position and velocity, typically an external agent's (a robot)
    /// before the next step. Non-finite values are ignored and reported as an error.
    pub fn set_agent(&mut self, agent: usize, position: Vec2, velocity: Vec2) -> Result<()> {
        if agent >= self.positions.len() {
            return Err(Error::AgentOutOfRange {
                agent,
                n_agents: self.positions.len(),
            });
        }
        for (field, v) in [("position", position), ("velocity", velocity)] {
            if !v.is_finite() {
                return Err(Error::NonFiniteAgent {
                    agent,
                    field,
                    value: format!("{v:?}"),
                });
            }
        }
        self.positions[agent] = position;
        self.velocities[agent] = velocity;
        Ok(())
    }

    /// Sets one agent's goal (a route's next waypoint). Errors on a non-finite goal or an
    /// agent out of range, and then changes nothing.
    pub fn set_goal(&mut self, agent: usize, goal: Vec2) -> Result<()> {
        if agent >= self.goals.len() {
            return Err(Error::AgentOutOfRange {
                agent,
                n_agents: self.goals.len(),
            });
        }
        if !goal.is_finite() {
            return Err(Error::NonFiniteAgent {
                agent,
                field: "goal",
                value: format!("{goal:?}"),
            });
        }
        self.goals[agent] = goal;
        Ok(())
    }

    /// Makes an agent external (it exerts forces but is never moved: a standing person, a
    /// robot) or moves it again by its forces.
    pub fn set_external(&mut self, agent: usize, external: bool) -> Result<()> {
        match self.external.get_mut(agent) {
            Some(e) => {
                *e = external;
                Ok(())
            }
            None => Err(Error::AgentOutOfRange {
                agent,
                n_agents: self.goals.len(),
            }),
        }
    }

    /// The obstacle force that an agent at `position` would feel from the walls (the
    /// profile's norm, `scene.agent_radius`): e.g. on a robot that walks like a pedestrian.
    pub fn obstacle_force_at(&self, position: Vec2) -> Vec2 {
        let mut out = [Vec2::ZERO];
        let (w, r, cfg) = (
            &*self.walls,
            self.cfg.scene.agent_radius,
            &self.cfg.obstacle_force,
        );
        match self.cfg.profile {
            Profile::PySocialForce => obstacle::obstacle(
                &[position],
                &w.walls,
                &w.grid,
                &mut Vec::new(),
                &w.points,
                r,
                cfg,
                hypot,
                &mut out,
            ),
            Profile::Corrected => {
                obstacle::obstacle_segments(&[position], w.cells(), r, cfg, &mut out)
            }
        }
        out[0]
    }

    /// The walls, as given to [`Sim::new`].
    pub fn walls(&self) -> &[Segment] {
        self.walls.grid.segments()
    }

    /// The social force on agent `i` from agent `j` alone on the current state (factor
    /// applied), by the active profile's formula: e.g. the robot's share of a pedestrian's
    /// social force. Zero for `i == j`.
    pub fn social_force_between(&self, i: usize, j: usize) -> Vec2 {
        if i == j {
            return Vec2::ZERO;
        }
        let (pi, vi, pj, vj) = (
            self.positions[i],
            self.velocities[i],
            self.positions[j],
            self.velocities[j],
        );
        pair_force(&self.cfg, &self.eff.social, pi, vi, pj, vj)
    }

    /// The configuration the simulator runs with.
    pub fn config(&self) -> &SocialForceConfig {
        &self.cfg
    }
    /// The candidate pairs of the last `corrected` social force (0 for `pysocialforce`,
    /// which evaluates every pair): what the pair search left to the per-pair bound.
    pub fn social_candidates(&self) -> u64 {
        self.search.candidates()
    }

    /// Number of agents.
    pub fn n_agents(&self) -> usize {
        self.positions.len()
    }
    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Simulated time in s.
    pub fn time(&self) -> Real {
        self.steps as Real * self.cfg.scene.step_width
    }
    /// Positions (m).
    pub fn positions(&self) -> &[Vec2] {
        &self.positions
    }
    /// Velocities (m/s).
    pub fn velocities(&self) -> &[Vec2] {
        &self.velocities
    }
    /// Goals (m).
    pub fn goals(&self) -> &[Vec2] {
        &self.goals
    }
    /// Speeds the desired force accelerates towards (m/s).
    pub fn desired_speeds(&self) -> &[Real] {
        &self.desired_speeds
    }
    /// Speed caps (m/s).
    pub fn max_speeds(&self) -> &[Real] {
        &self.max_speeds
    }
    /// Whether each agent has stopped for good at its goal (within the stop distance).
    pub fn arrived(&self, agent: usize) -> bool {
        (self.goals[agent] - self.positions[agent]).length() < self.eff.stop_distance
    }
    /// The forces evaluated by the last [`Sim::step`] or [`Sim::compute_forces`].
    pub fn forces(&self) -> &Forces {
        &self.forces
    }
    /// Wall sample points, wall after wall.
    pub fn obstacle_points(&self) -> &[Vec2] {
        &self.walls.points
    }
    /// Number of groups.
    pub fn n_groups(&self) -> usize {
        self.group_ranges.len()
    }
    /// Members of group `g`, in the order given.
    pub fn group(&self, g: usize) -> &[usize] {
        &self.group_members[self.group_ranges[g].clone()]
    }
}

/// The desired and maximum speed of an agent that starts with `velocity`, by the profile:
/// PySocialForce accelerates to and caps at `multiplier × initial speed` (or × the preferred
/// speed when one is given); the corrected profile accelerates to the preferred speed (the
/// initial speed, or `scene.default_preferred_speed` for an agent at rest) and caps at
/// `multiplier ×` that.
fn speeds(cfg: &SocialForceConfig, velocity: Vec2, preferred: Option<Real>) -> (Real, Real) {
    let multiplier = cfg.scene.max_speed_multiplier;
    let initial = hypot(velocity);
    match cfg.profile {
        Profile::PySocialForce => {
            let max = multiplier * preferred.unwrap_or(initial);
            (max, max)
        }
        Profile::Corrected => {
            let pref = match preferred {
                Some(s) => s,
                None if initial > 0.0 => initial,
                None => cfg.scene.default_preferred_speed,
            };
            (pref, multiplier * pref)
        }
    }
}

/// numpy's `minimum`: NaN if either is NaN (Rust's `min` would return the other value).
#[inline]
fn numpy_min(a: Real, b: Real) -> Real {
    if a.is_nan() || b.is_nan() {
        Real::NAN
    } else {
        a.min(b)
    }
}

fn validate_agents(agents: &[Agent]) -> Result<()> {
    for (i, a) in agents.iter().enumerate() {
        for (field, v) in [
            ("position", a.position),
            ("velocity", a.velocity),
            ("goal", a.goal),
        ] {
            if !v.is_finite() {
                return Err(Error::NonFiniteAgent {
                    agent: i,
                    field,
                    value: format!("{v:?}"),
                });
            }
        }
        if let Some(s) = a.preferred_speed {
            if !s.is_finite() {
                return Err(Error::NonFiniteAgent {
                    agent: i,
                    field: "preferred_speed",
                    value: format!("{s}"),
                });
            }
            if s < 0.0 {
                return Err(Error::NegativeSpeed { agent: i, value: s });
            }
        }
    }
    Ok(())
}

/// Validates the walls and samples each into PySocialForce's points.
/// The most sample points the walls may make in all (PySocialForce's sampling; 160 MB).
pub const MAX_WALL_POINTS: usize = 10_000_000;

/// Checks walls before a simulator is built on them: finite end points, no zero-length
/// segment, and at most [`MAX_WALL_POINTS`] sample points at `resolution` (points per m) in
/// all, so that a long wall at a fine resolution is an error, not an allocation the machine
/// cannot make. [`Sim::new`] runs it; a config check can run it first.
pub fn check_obstacles(obstacles: &[Segment], resolution: Real) -> Result<()> {
    let mut total = 0.0;
    for (o, seg) in obstacles.iter().enumerate() {
        if !(seg.start.is_finite() && seg.end.is_finite()) {
            return Err(Error::BadObstacle {
                obstacle: o,
                reason: format!("non-finite end point in {seg:?}"),
            });
        }
        if seg.start == seg.end {
            return Err(Error::BadObstacle {
                obstacle: o,
                reason: format!("zero length at {:?}", seg.start),
            });
        }
        total += sample_count_pysocialforce(seg, resolution).max(1.0);
        if total.is_nan() || total > MAX_WALL_POINTS as Real {
            return Err(Error::BadObstacle {
                obstacle: o,
                reason: format!(
                    "{seg:?} at scene.resolution {resolution} points/m takes the walls past {MAX_WALL_POINTS} sample points in all: shorten the walls or lower the resolution"
                ),
            });
        }
    }
    Ok(())
}

fn build_walls(obstacles: &[Segment], resolution: Real) -> Result<(Vec<Wall>, Vec<Vec2>)> {
    check_obstacles(obstacles, resolution)?;
    let mut walls = Vec::with_capacity(obstacles.len());
    let mut wall_points = Vec::new();
    for seg in obstacles {
        let start = wall_points.len();
        wall_points.extend(sample_segment_pysocialforce(seg, resolution));
        walls.push(Wall {
            segment: *seg,
            points: start..wall_points.len(),
            inv_len_sq: 1.0 / (seg.end - seg.start).length_squared(),
        });
    }
    Ok((walls, wall_points))
}

/// The social force on an agent at `pi` moving at `vi` from one at `pj` moving at `vj`
/// (factor applied), by the formula of `cfg.profile`, without building a simulator: e.g. for
/// a robot controller that walks like a pedestrian.
pub fn social_force_pair(cfg: &SocialForceConfig, pi: Vec2, vi: Vec2, pj: Vec2, vj: Vec2) -> Vec2 {
    pair_force(
        cfg,
        &CorrectedSocial::new(&cfg.social_force),
        pi,
        vi,
        pj,
        vj,
    )
}

/// One pair's social force by the profile's formula (factor applied); `corrected` holds the
/// corrected profile's constants for `cfg`.
fn pair_force(
    cfg: &SocialForceConfig,
    corrected: &CorrectedSocial,
    pi: Vec2,
    vi: Vec2,
    pj: Vec2,
    vj: Vec2,
) -> Vec2 {
    match cfg.profile {
        Profile::PySocialForce => {
            let f = social::pair_pysocialforce(pi, vi, pj, vj, &cfg.social_force);
            Vec2::new(f.x * cfg.social_force.factor, f.y * cfg.social_force.factor)
        }
        Profile::Corrected => corrected.pair(pi, vi, pj, vj).unwrap_or(Vec2::ZERO),
    }
}

/// Each agent's direction to its goal and distance (`goal_dir`) and its desired force, by
/// chunks of agents.
#[allow(clippy::too_many_arguments)]
fn desired_forces(
    positions: &[Vec2],
    goals: &[Vec2],
    velocities: &[Vec2],
    speeds: &[Real],
    cfg: &crate::config::DesiredForceConfig,
    norm: impl Fn(Vec2) -> Real + Copy + Sync,
    goal_dir: &mut [(Vec2, Real)],
    desired: &mut [Vec2],
) {
    chunked2(goal_dir, desired, |first, goal_dir, desired| {
        let of = first..first + goal_dir.len();
        for (gd, (p, g)) in goal_dir
            .iter_mut()
            .zip(positions[of.clone()].iter().zip(&goals[of.clone()]))
        {
            *gd = normalize_with(*g - *p, norm);
        }
        desired::desired(&velocities[of.clone()], goal_dir, &speeds[of], cfg, desired);
    });
}

/// The walls' force on every agent into `out`, by the profile's wall model.
fn wall_forces(
    cfg: &SocialForceConfig,
    w: &WallSet,
    near_walls: &mut Vec<u32>,
    positions: &[Vec2],
    norm: impl Fn(Vec2) -> Real + Copy,
    out: &mut [Vec2],
) {
    if cfg.profile == Profile::PySocialForce {
        obstacle::obstacle(
            positions,
            &w.walls,
            &w.grid,
            near_walls,
            &w.points,
            cfg.scene.agent_radius,
            &cfg.obstacle_force,
            norm,
            out,
        );
    } else {
        obstacle::obstacle_segments(
            positions,
            w.cells(),
            cfg.scene.agent_radius,
            &cfg.obstacle_force,
            out,
        );
    }
}

/// `total[k]` = the sum of `parts[..][k]` in order from +0, by chunks of agents.
fn sum_forces<const N: usize>(parts: [&[Vec2]; N], total: &mut [Vec2]) {
    chunked(total, |first, total| {
        for (k, out) in total.iter_mut().enumerate() {
            let mut t = Vec2::ZERO;
            for part in parts {
                t.x += part[first + k].x;
                t.y += part[first + k].y;
            }
            *out = t;
        }
    });
}
