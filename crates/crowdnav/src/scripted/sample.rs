//! Sampling a scripted scene: the robot's start and goal, then every entry's groups, each
//! placed clear of the walls and of the others, reproducible from (seed, episode).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::{PedestrianEntry, Place, ScenarioSpec};
use crate::scenario::{PedPlan, Scene, formation, sample_group_sizes};
use crate::walls::Walls;
use crate::{EnvConfig, Error, Grouping, Real, Result, Vec2};

/// Tries per robot end point and per group before the entry is reported unplaceable.
pub(crate) const PLACE_ATTEMPTS: usize = 500;
/// Margin in m beyond an agent's radius that a start keeps from every wall.
pub(crate) const WALL_MARGIN: Real = 0.05;

/// Where a parked (not yet present) pedestrian waits: far from everything, 100 m apart.
pub(crate) fn park(slot: usize) -> Vec2 {
    Vec2::new(1.0e5 + 100.0 * slot as Real, 1.0e5)
}

fn draw(place: &Place, rng: &mut ChaCha8Rng) -> Vec2 {
    let (lo, hi) = place.corners();
    Vec2::new(
        lo.x + (hi.x - lo.x) * rng.random::<Real>(),
        lo.y + (hi.y - lo.y) * rng.random::<Real>(),
    )
}

/// Offsets of an F-formation of `k` standing members: a circle on which neighbours are
/// 1.1 × `sep` apart, at a random rotation (members face the centre).
fn ring(k: usize, sep: Real, rng: &mut ChaCha8Rng) -> Vec<Vec2> {
    if k == 1 {
        return vec![Vec2::ZERO];
    }
    let radius = 1.1 * sep / (2.0 * (std::f64::consts::PI / k as Real).sin());
    let phase = rng.random_range(0.0..std::f64::consts::TAU);
    (0..k)
        .map(|i| {
            let a = phase + std::f64::consts::TAU * i as Real / k as Real;
            radius * Vec2::new(a.cos(), a.sin())
        })
        .collect()
}

/// A point of `place` whose clearance from the walls is at least `clear`, inside `bounds`.
#[allow(clippy::too_many_arguments)]
fn free_point(
    place: &Place,
    bounds: &Place,
    clear: Real,
    walls: &Walls,
    sc: &mut Vec<u32>,
    rng: &mut ChaCha8Rng,
    what: &str,
    episode: u64,
) -> Result<Vec2> {
    for _ in 0..PLACE_ATTEMPTS {
        let p = draw(place, rng);
        if bounds.contains(p) && walls.clearance(p, clear, sc) >= clear {
            return Ok(p);
        }
    }
    Err(Error::Scenario {
        field: what.to_owned(),
        message: format!(
            "no point of {place:?} inside the bounds is {clear} m clear of the walls after {PLACE_ATTEMPTS} tries (episode {episode})"
        ),
    })
}

/// The entry's group sizes this episode: `groups` draws from `group_sizes`, else the count
/// split by Poisson(λ) + 1 or by draws from `group_sizes`, the last group the remainder.
fn group_sizes(entry: &PedestrianEntry, n_slots: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    match entry.groups {
        Some(n_groups) => (0..n_groups)
            .map(|_| entry.group_sizes[rng.random_range(0..entry.group_sizes.len())])
            .collect(),
        None => match entry.poisson_lambda {
            Some(lambda) => sample_group_sizes(n_slots, Grouping::Stochastic, lambda, rng),
            None => {
                let mut sizes = Vec::new();
                let mut left = n_slots;
                while left > 0 {
                    let s = entry.group_sizes[rng.random_range(0..entry.group_sizes.len())];
                    sizes.push(s.min(left));
                    left -= s.min(left);
                }
                sizes
            }
        },
    }
}

/// Samples episode `episode` of the scripted scene `spec` among `walls` (those of
/// `cfg.scene.walls`, indexed once by the caller).
pub(crate) fn sample_scripted(
    cfg: &EnvConfig,
    spec: &ScenarioSpec,
    walls: &Walls,
    episode: u64,
    rng: &mut ChaCha8Rng,
) -> Result<Scene> {
    let mut sc = Vec::new();
    let b = &spec.bounds;
    let r_robot = cfg.robot.radius + WALL_MARGIN;
    let robot_start = free_point(
        &spec.robot.start,
        b,
        r_robot,
        walls,
        &mut sc,
        rng,
        "scenario.robot.start",
        episode,
    )?;
    let robot_goal = free_point(
        &spec.robot.goal,
        b,
        r_robot,
        walls,
        &mut sc,
        rng,
        "scenario.robot.goal",
        episode,
    )?;
    let mut scene = Scene {
        robot_start,
        robot_goal,
        ..Scene::default()
    };
    let slots = spec.slots(&cfg.scene.walls);
    for (k, (entry, &n_slots)) in spec.pedestrians.iter().zip(&slots).enumerate() {
        let sizes = group_sizes(entry, n_slots, rng);
        let first_slot = scene.starts.len();
        let speed = entry.speed.unwrap_or(cfg.humans.v_pref);
        let goal_place = entry.final_goal();
        let waypoints: Vec<Vec2> = match entry.goal {
            Some(_) => entry.route.iter().map(|p| Vec2::from(*p)).collect(),
            None => entry.route[..entry.route.len().saturating_sub(1)]
                .iter()
                .map(|p| Vec2::from(*p))
                .collect(),
        };
        for &size in &sizes {
            let (centre, offsets) = place_group(
                cfg,
                spec,
                (k, entry),
                size,
                &scene,
                (walls, &mut sc),
                episode,
                rng,
            )?;
            let goal_centre = match &goal_place {
                Some(place) if !entry.standing => draw(place, rng),
                _ => centre,
            };
            let first = scene.starts.len();
            for o in &offsets {
                scene.starts.push(centre + *o);
                scene.goals.push(if entry.standing {
                    centre + *o
                } else {
                    goal_centre + *o
                });
                scene.plan.push(PedPlan {
                    waypoints: if entry.standing {
                        Vec::new()
                    } else {
                        waypoints.clone()
                    },
                    start_time: entry.start_time,
                    standing: entry.standing,
                    reenter: entry.reenter && !entry.standing,
                    present: true,
                    speed: if entry.standing { 0.0 } else { speed },
                });
            }
            scene.groups.push((first..first + size).collect());
        }
        // Slots this episode leaves empty (groups smaller than the largest size).
        while scene.starts.len() < first_slot + n_slots {
            let p = park(scene.starts.len());
            scene.starts.push(p);
            scene.goals.push(p);
            scene.plan.push(PedPlan {
                present: false,
                ..PedPlan::default()
            });
        }
    }
    Ok(scene)
}

/// Draws a group's centre and member offsets (a formation, or an F-formation when standing)
/// until every member is inside the bounds, clear of the walls, `sep` from the robot's start
/// and goal and from everyone placed with the same start time; an error names the entry.
#[allow(clippy::too_many_arguments)]
fn place_group(
    cfg: &EnvConfig,
    spec: &ScenarioSpec,
    (k, entry): (usize, &PedestrianEntry),
    size: usize,
    scene: &Scene,
    (walls, sc): (&Walls, &mut Vec<u32>),
    episode: u64,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec2, Vec<Vec2>)> {
    let (b, sep) = (&spec.bounds, cfg.scene.min_separation);
    let r_ped = cfg.humans.radius + WALL_MARGIN;
    for _ in 0..PLACE_ATTEMPTS {
        let offsets = if entry.standing {
            ring(size, sep, rng)
        } else {
            match formation(size, sep, rng) {
                Some(o) => o,
                None => continue,
            }
        };
        let centre = draw(&entry.spawn, rng);
        let ok = offsets.iter().map(|o| centre + *o).all(|p| {
            b.contains(p)
                && walls.clearance(p, r_ped, sc) >= r_ped
                && (p - scene.robot_start).length() >= sep
                && (p - scene.robot_goal).length() >= sep
                && scene
                    .starts
                    .iter()
                    .zip(&scene.plan)
                    .filter(|(_, q)| q.present && q.start_time == entry.start_time)
                    .all(|(q, _)| (p - *q).length() >= sep)
        });
        if ok {
            return Ok((centre, offsets));
        }
    }
    Err(Error::Scenario {
        field: format!("scenario.pedestrians[{k}]"),
        message: format!(
            "cannot place a group of {size} in {:?} clear of the walls, the robot and the others after {PLACE_ATTEMPTS} tries (episode {episode}): lower its count or density, or widen its spawn region",
            entry.spawn
        ),
    })
}
