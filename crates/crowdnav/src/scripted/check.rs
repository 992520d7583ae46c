//! Checking a scripted scene before any episode runs: every value in range, every start and
//! goal in the open, a free path from each start to its goal (through the route), and one
//! sampled episode, so that a scene that cannot be built fails at load, naming its entry.

use std::collections::VecDeque;

use super::{Place, ScenarioSpec, sample::WALL_MARGIN};
use crate::cells::Cells;
use crate::walls::Walls;
use crate::{EnvConfig, Error, Real, Result};

/// Side in m of the cells of the free-path check (0.1 m up to 2,500 m² of bounds).
const CELL: Real = 0.1;
/// Most cells the free-path check lays over the bounds; larger bounds get larger cells
/// (and are refused beyond 1 m cells: 250,000 m²).
const MAX_CELLS: usize = 250_000;
/// Most pedestrian slots of a scenario.
const MAX_SLOTS: usize = 1_000;

fn bad(field: impl Into<String>, message: impl Into<String>) -> Error {
    Error::Scenario {
        field: field.into(),
        message: message.into(),
    }
}

fn check_place(field: &str, place: &Place, bounds: &Place) -> Result<()> {
    let (lo, hi) = place.corners();
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(bad(field, format!("{place:?} has a non-finite coordinate")));
    }
    if lo.x > hi.x || lo.y > hi.y {
        return Err(bad(field, format!("{place:?}: min must not exceed max")));
    }
    if !(bounds.contains(lo) && bounds.contains(hi)) {
        return Err(bad(
            field,
            format!("{place:?} is not inside the scenario's bounds {bounds:?}"),
        ));
    }
    Ok(())
}

/// Clearance to the walls of every cell centre of the bounds, for the free-path check.
struct Clearance {
    cells: Cells,
    clear: Vec<Real>,
}

impl Clearance {
    fn new(bounds: &Place, walls: &Walls, range: Real) -> Result<Self> {
        let mut sc = Vec::new();
        let (lo, hi) = bounds.corners();
        let area = (hi.x - lo.x) * (hi.y - lo.y);
        let cell = CELL.max((area / MAX_CELLS as Real).sqrt());
        if cell > 1.0 {
            return Err(bad(
                "scenario.bounds",
                format!("{bounds:?}: {area} m², more than the 250,000 m² a scenario may span"),
            ));
        }
        let cells = Cells::over(lo, hi, cell);
        let clear = (0..cells.len())
            .map(|c| walls.clearance(cells.centre(c), range, &mut sc))
            .collect();
        Ok(Self { cells, clear })
    }

    /// Free cells of a place for a disc of `radius` (a point's own cell, if free).
    fn cells_of(&self, place: &Place, radius: Real) -> Vec<usize> {
        let (lo, hi) = place.corners();
        let nx = self.cells.nx;
        let (a, b) = (self.cells.at_clamped(lo), self.cells.at_clamped(hi));
        let (ax, ay, bx, by) = (a % nx, a / nx, b % nx, b / nx);
        let mut out = Vec::new();
        for y in ay..=by {
            for x in ax..=bx {
                let c = y * nx + x;
                if self.clear[c] >= radius {
                    out.push(c);
                }
            }
        }
        out
    }

    /// Whether a disc of `radius` can get from some cell of `from` to some cell of `to`
    /// through cells at least `radius` clear (8-connected).
    fn connected(&self, from: &[usize], to: &[usize], radius: Real) -> bool {
        let mut goal = vec![false; self.clear.len()];
        for &c in to {
            goal[c] = true;
        }
        let mut seen = vec![false; self.clear.len()];
        let mut queue: VecDeque<usize> = from.iter().copied().collect();
        for &c in from {
            seen[c] = true;
        }
        while let Some(c) = queue.pop_front() {
            if goal[c] {
                return true;
            }
            for (n, _) in self.cells.neighbours(c) {
                if !seen[n] && self.clear[n] >= radius {
                    seen[n] = true;
                    queue.push_back(n);
                }
            }
        }
        false
    }
}

/// Everything about `spec` that can be known before an episode runs (see the module).
pub(crate) fn check_scenario(cfg: &EnvConfig, spec: &ScenarioSpec) -> Result<()> {
    let bounds = &spec.bounds;
    let (lo, hi) = bounds.corners();
    if !(lo.is_finite() && hi.is_finite() && hi.x > lo.x && hi.y > lo.y) {
        return Err(bad(
            "scenario.bounds",
            format!("{bounds:?} must be a region with min < max, finite"),
        ));
    }
    check_place("scenario.robot.start", &spec.robot.start, bounds)?;
    check_place("scenario.robot.goal", &spec.robot.goal, bounds)?;
    for (k, e) in spec.pedestrians.iter().enumerate() {
        check_entry(k, e, bounds)?;
    }
    let n = spec.total_slots(&cfg.scene.walls);
    if n > MAX_SLOTS {
        return Err(bad(
            "scenario.pedestrians",
            format!("{n} pedestrian slots in all: at most {MAX_SLOTS}"),
        ));
    }
    if cfg.humans.n_humans != n {
        return Err(bad(
            "humans.n_humans",
            format!(
                "{} but the scenario has {n} pedestrian slots (EnvConfig::resolve sets it)",
                cfg.humans.n_humans
            ),
        ));
    }
    let walls = Walls::new(&cfg.scene.walls);
    check_paths(cfg, spec, &walls)?;
    // One episode, so that a count or density that cannot be placed fails now.
    let mut rng = crate::seed::stream_rng(0, "scene", 0);
    super::sample_scripted(cfg, spec, &walls, 0, &mut rng).map(|_| ())
}

/// The values of pedestrian entry `k`, each error naming its field.
fn check_entry(k: usize, e: &super::PedestrianEntry, bounds: &Place) -> Result<()> {
    let f = |name: &str| format!("scenario.pedestrians[{k}].{name}");
    let given = [e.count.is_some(), e.density.is_some(), e.groups.is_some()];
    if given.iter().filter(|g| **g).count() != 1 {
        return Err(bad(
            f("count"),
            "give exactly one of count, density and groups",
        ));
    }
    if e.count == Some(0) || e.groups == Some(0) {
        return Err(bad(f("count"), "must be at least 1"));
    }
    if let Some(d) = e.density
        && !(d.is_finite() && d > 0.0)
    {
        return Err(bad(
            f("density"),
            format!("{d}: must be finite and > 0 (ped/m²)"),
        ));
    }
    if e.group_sizes.iter().any(|&g| g > 100) {
        return Err(bad(
            f("group_sizes"),
            format!("{:?}: at most 100 per group", e.group_sizes),
        ));
    }
    if e.group_sizes.is_empty() || e.group_sizes.contains(&0) {
        return Err(bad(
            f("group_sizes"),
            format!("{:?}: sizes must be >= 1, at least one", e.group_sizes),
        ));
    }
    if let Some(l) = e.poisson_lambda
        && !(l.is_finite() && l > 0.0)
    {
        return Err(bad(
            f("poisson_lambda"),
            format!("{l}: must be finite and > 0"),
        ));
    }
    if e.poisson_lambda.is_some() && e.groups.is_some() {
        return Err(bad(
            f("poisson_lambda"),
            "with `groups`, sizes come from group_sizes",
        ));
    }
    if let Some(s) = e.speed
        && !(s.is_finite() && s >= 0.0)
    {
        return Err(bad(
            f("speed"),
            format!("{s}: must be finite and >= 0 (m/s)"),
        ));
    }
    if !(e.start_time.is_finite() && e.start_time >= 0.0) {
        return Err(bad(
            f("start_time"),
            format!("{}: must be finite and >= 0 (s)", e.start_time),
        ));
    }
    check_place(&f("spawn"), &e.spawn, bounds)?;
    for (i, p) in e.route.iter().enumerate() {
        check_place(
            &format!("scenario.pedestrians[{k}].route[{i}]"),
            &Place::Point(*p),
            bounds,
        )?;
    }
    match (e.final_goal(), e.standing) {
        (Some(g), _) => check_place(&f("goal"), &g, bounds)?,
        (None, false) => return Err(bad(f("goal"), "a walking entry needs a goal or a route")),
        (None, true) => {}
    }
    if e.standing && e.reenter {
        return Err(bad(
            f("reenter"),
            "a standing entry does not walk, so cannot re-enter",
        ));
    }
    Ok(())
}

/// Starts and goals in the open, joined by a free path (through each route's waypoints).
fn check_paths(cfg: &EnvConfig, spec: &ScenarioSpec, walls: &Walls) -> Result<()> {
    let (r_robot, r_ped) = (cfg.robot.radius, cfg.humans.radius);
    let map = Clearance::new(&spec.bounds, walls, r_robot.max(r_ped) + WALL_MARGIN + 1.0)?;
    let open = |field: &str, place: &Place, r: Real| -> Result<Vec<usize>> {
        let cells = map.cells_of(place, r);
        if cells.is_empty() {
            return Err(bad(
                field,
                format!("{place:?} is inside a wall: no point of it is {r} m clear of the walls"),
            ));
        }
        Ok(cells)
    };
    let start = open("scenario.robot.start", &spec.robot.start, r_robot)?;
    let goal = open("scenario.robot.goal", &spec.robot.goal, r_robot)?;
    if !map.connected(&start, &goal, r_robot) {
        return Err(bad(
            "scenario.robot.goal",
            format!(
                "{:?}: no free path from the robot's start reaches it",
                spec.robot.goal
            ),
        ));
    }
    for (k, e) in spec.pedestrians.iter().enumerate() {
        let mut from = open(&format!("scenario.pedestrians[{k}].spawn"), &e.spawn, r_ped)?;
        if e.standing {
            continue;
        }
        let mut legs: Vec<(String, Place)> = e
            .route
            .iter()
            .enumerate()
            .map(|(i, p)| {
                (
                    format!("scenario.pedestrians[{k}].route[{i}]"),
                    Place::Point(*p),
                )
            })
            .collect();
        if let Some(g) = e.goal {
            legs.push((format!("scenario.pedestrians[{k}].goal"), g));
        }
        for (field, place) in legs {
            let to = open(&field, &place, r_ped)?;
            if !map.connected(&from, &to, r_ped) {
                return Err(bad(
                    field,
                    format!(
                        "{place:?}: no free path reaches it from the entry's spawn (through the route before it)"
                    ),
                ));
            }
            from = to;
        }
    }
    Ok(())
}
