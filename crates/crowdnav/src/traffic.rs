//! The pedestrians' timetable in a scripted scene: who is present (late starts wait parked
//! far away, out of every observation), who walks a route (the goal moves to the next
//! waypoint within a metre of the current one), and who re-enters at its start on reaching
//! its goal. Scenes without a plan (the paper's settings) have everyone present throughout.

use socialforce::Sim;

use crate::scenario::Scene;
use crate::scripted::park;
use crate::{Real, Result, Vec2};

/// Distance in m from a waypoint at which a pedestrian turns to the next one (beyond the
/// simulator's 0.5 m stop distance, so nobody halts at a corner).
pub(crate) const WAYPOINT_RADIUS: Real = 1.0;
/// Distance in m from its goal within which a pedestrian counts as arrived, for re-entry.
const ARRIVED: Real = 0.6;

/// Per-pedestrian progress through the scene's plan.
#[derive(Debug, Clone, Default)]
pub(crate) struct Traffic {
    /// Whether each pedestrian is in the scene now.
    active: Vec<bool>,
    /// Index of the waypoint each one walks to (`waypoints.len()`: the goal).
    next: Vec<usize>,
    /// Whether each pedestrian appeared or re-entered at the start of the last step.
    entered: Vec<bool>,
    /// Whether any pedestrian has a plan (else every method is a no-op).
    planned: bool,
}

/// How the traffic starts a pedestrian: position, velocity, goal.
pub(crate) fn initial_state(scene: &Scene, i: usize, persistent: bool) -> (Vec2, Vec2, Vec2) {
    let plan = &scene.plan[i];
    let start = scene.starts[i];
    let goal = plan.waypoints.first().copied().unwrap_or(scene.goals[i]);
    let v = if persistent && !plan.standing {
        plan.speed * (goal - start).normalize_or_zero()
    } else {
        Vec2::ZERO
    };
    (start, v, goal)
}

impl Traffic {
    /// The plan's state at time 0.
    pub(crate) fn new(scene: &Scene) -> Self {
        let n = scene.starts.len();
        if scene.plan.is_empty() {
            return Self {
                active: vec![true; n],
                next: vec![0; n],
                entered: vec![false; n],
                planned: false,
            };
        }
        Self {
            active: scene
                .plan
                .iter()
                .map(|p| p.present && p.start_time <= 0.0)
                .collect(),
            next: vec![0; n],
            entered: vec![false; n],
            planned: true,
        }
    }

    /// Whether each pedestrian is in the scene now.
    pub(crate) fn active(&self) -> &[bool] {
        &self.active
    }

    /// Whether each pedestrian appeared or re-entered at the start of the last step (its
    /// move that step began at its start, not where it was).
    pub(crate) fn entered(&self) -> &[bool] {
        &self.entered
    }

    /// Whether the scene has a plan.
    pub(crate) fn planned(&self) -> bool {
        self.planned
    }

    /// Before a step at episode time `time`: groups whose start time has come appear, and
    /// groups that have arrived re-enter, each once its start is `sep` clear of the robot
    /// and of everyone present.
    pub(crate) fn before_step(
        &mut self,
        scene: &Scene,
        sim: &mut Sim,
        time: Real,
        robot: Vec2,
        sep: Real,
        persistent: bool,
    ) -> Result<()> {
        if !self.planned {
            return Ok(());
        }
        self.entered.fill(false);
        for group in &scene.groups {
            let lead = &scene.plan[group[0]];
            let waiting = !self.active[group[0]] && lead.present && time + 1e-9 >= lead.start_time;
            let arrived = lead.reenter
                && self.active[group[0]]
                && group.iter().all(|&m| {
                    self.next[m] >= scene.plan[m].waypoints.len()
                        && (sim.positions()[m] - scene.goals[m]).length() < ARRIVED
                });
            if !(waiting || arrived) {
                continue;
            }
            let positions = sim.positions();
            let clear = group.iter().all(|&m| {
                let s = scene.starts[m];
                (s - robot).length() >= sep
                    && (0..self.active.len())
                        .filter(|&j| self.active[j] && !group.contains(&j))
                        .all(|j| (s - positions[j]).length() >= sep)
            });
            if !clear {
                continue;
            }
            for &m in group {
                let (p, v, goal) = initial_state(scene, m, persistent);
                sim.set_agent(m, p, v)?;
                sim.set_goal(m, goal)?;
                sim.set_external(m, scene.plan[m].standing)?;
                self.active[m] = true;
                self.next[m] = 0;
                self.entered[m] = true;
            }
        }
        Ok(())
    }

    /// After a step: pedestrians within [`WAYPOINT_RADIUS`] of their waypoint turn to the
    /// next one (or to their goal).
    pub(crate) fn after_step(&mut self, scene: &Scene, sim: &mut Sim) -> Result<()> {
        if !self.planned {
            return Ok(());
        }
        for i in 0..self.active.len() {
            let wps = &scene.plan[i].waypoints;
            if !self.active[i] || self.next[i] >= wps.len() {
                continue;
            }
            if (sim.positions()[i] - wps[self.next[i]]).length() < WAYPOINT_RADIUS {
                self.next[i] += 1;
                let goal = wps.get(self.next[i]).copied().unwrap_or(scene.goals[i]);
                sim.set_goal(i, goal)?;
            }
        }
        Ok(())
    }
}

/// Where each pedestrian starts in the simulator: present ones at their start, the others
/// parked; with its velocity, goal and whether it is fixed (standing or parked).
pub(crate) fn sim_start(scene: &Scene, i: usize, persistent: bool) -> (Vec2, Vec2, Vec2, bool) {
    let plan = &scene.plan[i];
    if !plan.present || plan.start_time > 0.0 {
        let p = park(i);
        return (p, Vec2::ZERO, p, true);
    }
    let (p, v, goal) = initial_state(scene, i, persistent);
    (p, v, goal, plan.standing)
}
