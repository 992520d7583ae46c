//! Scene sampling: group sizes, starts and goals of the pedestrians, and the robot's start
//! and goal, reproducible from (seed, episode) alone.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson};

use crate::config::{EnvConfig, Grouping, Layout, ScenarioKind};
use crate::seed::stream_rng;
use crate::walls::Walls;
use crate::{Error, Real, Result, Vec2};

/// What a scripted scene says about one pedestrian beyond its start and goal (see
/// `docs/scenarios.md`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PedPlan {
    /// Waypoints walked in order before the goal (m).
    pub waypoints: Vec<Vec2>,
    /// When it appears (s); until then it waits parked, out of every observation.
    pub start_time: Real,
    /// It stands still (never moved by forces).
    pub standing: bool,
    /// On reaching its goal with its whole group, it starts again from its start.
    pub reenter: bool,
    /// Whether the slot holds a pedestrian at all this episode (false: parked throughout).
    pub present: bool,
    /// Preferred speed (m/s).
    pub speed: Real,
}

/// One sampled scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// Pedestrian start positions (m), indexed contiguously by group.
    pub starts: Vec<Vec2>,
    /// Pedestrian goals (m).
    pub goals: Vec<Vec2>,
    /// Every group as a list of pedestrian indices, singletons included (in a scripted
    /// scene, the slots left empty belong to none).
    pub groups: Vec<Vec<usize>>,
    /// Robot start (m).
    pub robot_start: Vec2,
    /// Robot goal (m).
    pub robot_goal: Vec2,
    /// Per pedestrian, what a scripted scene adds (empty: everyone walks from its start to
    /// its goal from time 0, as in the paper's settings).
    pub plan: Vec<PedPlan>,
}

impl Scene {
    /// Groups of two or more: those with group forces and a group space.
    pub fn multi_member_groups(&self) -> impl Iterator<Item = &Vec<usize>> {
        self.groups.iter().filter(|g| g.len() >= 2)
    }
}

/// Group sizes: `single` is one group of everyone; `stochastic` draws Poisson(λ) + 1 until
/// the pedestrians are used up, the last group taking the remainder; `none` is all ones.
pub fn sample_group_sizes(
    n_humans: usize,
    grouping: Grouping,
    lambda: Real,
    rng: &mut ChaCha8Rng,
) -> Vec<usize> {
    match grouping {
        Grouping::Single => vec![n_humans],
        Grouping::None => vec![1; n_humans],
        Grouping::Stochastic => {
            let poisson = Poisson::new(lambda).expect("lambda validated > 0");
            let mut sizes = Vec::new();
            let mut remaining = n_humans;
            while remaining > 0 {
                let draw = poisson.sample(rng) as usize + 1;
                let size = draw.min(remaining);
                sizes.push(size);
                remaining -= size;
            }
            sizes
        }
    }
}

/// Attempts per group placement, and whole-scene restarts, before giving up.
const GROUP_ATTEMPTS: usize = 200;
const SCENE_ATTEMPTS: usize = 50;

/// Samples episode `episode` of the configured setting with master seed `seed`.
///
/// Each group draws a centre (on the circle, or on one side of the square) and a goal
/// centre (the antipode, or a point on the other side); its members are laid out around the
/// centre, each at least `min_separation` from the others, and keep the same offsets at the
/// goal. A group whose starts or goals come closer than `min_separation` to anyone already
/// placed (the robot's start and goal included) is re-drawn.
pub fn sample_scene(cfg: &EnvConfig, seed: u64, episode: u64) -> Result<Scene> {
    sample_scene_among(cfg, &Walls::new(&cfg.scene.walls), seed, episode)
}

/// [`sample_scene`] with `cfg`'s walls already indexed (an environment's, kept between
/// episodes).
pub(crate) fn sample_scene_among(
    cfg: &EnvConfig,
    walls: &Walls,
    seed: u64,
    episode: u64,
) -> Result<Scene> {
    let mut rng = stream_rng(seed, "scene", episode);
    if let Some(spec) = &cfg.scenario {
        return crate::scripted::sample_scripted(cfg, spec, walls, episode, &mut rng);
    }
    let h = &cfg.humans;
    let radius = cfg.scene.circle_radius;
    let robot_start = Vec2::new(0.0, -radius);
    let robot_goal = Vec2::new(0.0, radius);
    let sep = cfg.scene.min_separation;
    let sizes = sample_group_sizes(h.n_humans, h.grouping, h.poisson_lambda, &mut rng);
    if cfg.scene.layout == Layout::SocialGroupNav {
        return nudged_scene(cfg, &sizes, robot_start, robot_goal, episode, &mut rng);
    }
    'scene: for _ in 0..SCENE_ATTEMPTS {
        let mut starts: Vec<Vec2> = Vec::with_capacity(h.n_humans);
        let mut goals: Vec<Vec2> = Vec::with_capacity(h.n_humans);
        let mut groups = Vec::with_capacity(sizes.len());
        for &size in &sizes {
            let mut placed = false;
            for _ in 0..GROUP_ATTEMPTS {
                let Some(offsets) = formation(size, sep, &mut rng) else {
                    continue;
                };
                let (centre, goal_centre) = group_centres(cfg, &mut rng);
                let ok = offsets.iter().all(|o| {
                    let (s, g) = (centre + *o, goal_centre + *o);
                    let clear =
                        |p: Vec2, others: &[Vec2]| others.iter().all(|q| (p - *q).length() >= sep);
                    clear(s, &starts)
                        && clear(g, &goals)
                        && clear(s, &[robot_start, robot_goal])
                        && clear(g, &[robot_start, robot_goal])
                });
                if ok {
                    let first = starts.len();
                    starts.extend(offsets.iter().map(|o| centre + *o));
                    goals.extend(offsets.iter().map(|o| goal_centre + *o));
                    groups.push((first..first + size).collect());
                    placed = true;
                    break;
                }
            }
            if !placed {
                continue 'scene;
            }
        }
        return Ok(Scene {
            starts,
            goals,
            groups,
            robot_start,
            robot_goal,
            plan: Vec::new(),
        });
    }
    Err(Error::SceneTooCrowded {
        n_humans: h.n_humans,
        attempts: SCENE_ATTEMPTS * GROUP_ATTEMPTS,
        episode,
    })
}

/// Random nudges per pedestrian before a `socialgroupnav` scene gives up.
const NUDGE_ATTEMPTS: usize = 10_000;

/// The authors' placement (`Layout::SocialGroupNav`): per group one centre (and goal); the
/// members start one after another from the centre, each nudged by random steps of one
/// pedestrian radius (direction from two uniform draws in [-0.5, 0.5)) until it is
/// `min_separation` clear of the robot's start and of every pedestrian placed; the next
/// member starts where the last one stopped. All members share the goal.
fn nudged_scene(
    cfg: &EnvConfig,
    sizes: &[usize],
    robot_start: Vec2,
    robot_goal: Vec2,
    episode: u64,
    rng: &mut ChaCha8Rng,
) -> Result<Scene> {
    let n = cfg.humans.n_humans;
    let sep = cfg.scene.min_separation;
    let step = cfg.humans.radius;
    let mut starts: Vec<Vec2> = Vec::with_capacity(n);
    let mut goals: Vec<Vec2> = Vec::with_capacity(n);
    let mut groups = Vec::with_capacity(sizes.len());
    for &size in sizes {
        let (centre, goal_centre) = group_centres(cfg, rng);
        let goal = match cfg.scene.kind {
            ScenarioKind::CircleCrossing => -cfg.scene.far_goal_scale * centre,
            ScenarioKind::SquareCrossing => goal_centre,
        };
        let first = starts.len();
        let mut p = centre;
        for _ in 0..size {
            let mut nudges = 0;
            while (p - robot_start).length() < sep || starts.iter().any(|q| (p - *q).length() < sep)
            {
                if nudges == NUDGE_ATTEMPTS {
                    return Err(Error::SceneTooCrowded {
                        n_humans: n,
                        attempts: NUDGE_ATTEMPTS,
                        episode,
                    });
                }
                nudges += 1;
                let d = Vec2::new(rng.random::<Real>() - 0.5, rng.random::<Real>() - 0.5);
                let len = d.length();
                if len > 0.0 {
                    p += d / len * step;
                }
            }
            starts.push(p);
            goals.push(goal);
        }
        groups.push((first..first + size).collect());
    }
    Ok(Scene {
        starts,
        goals,
        groups,
        robot_start,
        robot_goal,
        plan: Vec::new(),
    })
}

/// The start and goal centres of one group.
fn group_centres(cfg: &EnvConfig, rng: &mut ChaCha8Rng) -> (Vec2, Vec2) {
    match cfg.scene.kind {
        ScenarioKind::CircleCrossing => {
            let angle = rng.random_range(0.0..std::f64::consts::TAU);
            let c = cfg.scene.circle_radius * Vec2::new(angle.cos(), angle.sin());
            (c, -c)
        }
        ScenarioKind::SquareCrossing => {
            let w = cfg.scene.square_width;
            let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let start = Vec2::new(
                rng.random::<Real>() * w / 2.0 * sign,
                (rng.random::<Real>() - 0.5) * w,
            );
            let goal = Vec2::new(
                rng.random::<Real>() * w / 2.0 * -sign,
                (rng.random::<Real>() - 0.5) * w,
            );
            (start, goal)
        }
    }
}

/// Offsets of `size` members around their centre: the first at the centre, each next one
/// 1–1.25 × `sep` from a random earlier member, at least `sep` from all; centred on their mean.
pub(crate) fn formation(size: usize, sep: Real, rng: &mut ChaCha8Rng) -> Option<Vec<Vec2>> {
    let mut offsets = vec![Vec2::ZERO];
    for _ in 1..size {
        let mut found = None;
        for _ in 0..100 {
            let base = offsets[rng.random_range(0..offsets.len())];
            let angle = rng.random_range(0.0..std::f64::consts::TAU);
            let o = base
                + sep * (1.0 + 0.25 * rng.random::<Real>()) * Vec2::new(angle.cos(), angle.sin());
            if offsets.iter().all(|q| (o - *q).length() >= sep) {
                found = Some(o);
                break;
            }
        }
        offsets.push(found?);
    }
    let mean = offsets.iter().copied().sum::<Vec2>() / size as Real;
    Some(offsets.into_iter().map(|o| o - mean).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_sum_to_the_count() {
        let mut rng = stream_rng(1, "t", 0);
        for n in 1..15 {
            for grouping in [Grouping::Single, Grouping::Stochastic, Grouping::None] {
                let sizes = sample_group_sizes(n, grouping, 1.2, &mut rng);
                assert_eq!(sizes.iter().sum::<usize>(), n);
                assert!(sizes.iter().all(|&s| s >= 1));
            }
        }
    }

    #[test]
    fn socialgroupnav_layout_follows_the_authors() {
        let cfg = EnvConfig::paper();
        for n in [5, 10] {
            for grouping in [Grouping::Single, Grouping::Stochastic] {
                let mut cfg = cfg.clone();
                cfg.humans.n_humans = n;
                cfg.humans.grouping = grouping;
                for episode in 0..50 {
                    let scene = sample_scene(&cfg, 7, episode).unwrap();
                    assert_eq!(scene, sample_scene(&cfg, 7, episode).unwrap());
                    assert_eq!(scene.starts.len(), n);
                    // Everyone 0.8 m clear of the robot and of each other.
                    for (i, p) in scene.starts.iter().enumerate() {
                        assert!((*p - scene.robot_start).length() >= 0.8);
                        for q in &scene.starts[..i] {
                            assert!((*p - *q).length() >= 0.8 - 1e-12);
                        }
                    }
                    for g in &scene.groups {
                        // One shared goal, 100 x the group's 4 m centre through the origin;
                        // the first member stands on the centre whenever it was clear.
                        let goal = scene.goals[g[0]];
                        assert!(g.iter().all(|&m| scene.goals[m] == goal));
                        assert!((goal.length() - 400.0).abs() < 1e-9);
                        let centre = -goal / 100.0;
                        let clear = (centre - scene.robot_start).length() >= 0.8
                            && scene.starts[..g[0]]
                                .iter()
                                .all(|q| (centre - *q).length() >= 0.8);
                        if clear {
                            assert!((scene.starts[g[0]] - centre).length() < 1e-12);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn scenes_are_separated_and_reproducible() {
        for kind in [ScenarioKind::CircleCrossing, ScenarioKind::SquareCrossing] {
            let mut cfg = EnvConfig::default();
            cfg.scene.kind = kind;
            cfg.humans.n_humans = 10;
            for episode in 0..30 {
                let scene = sample_scene(&cfg, 3, episode).unwrap();
                assert_eq!(scene, sample_scene(&cfg, 3, episode).unwrap());
                let mut all = scene.starts.clone();
                all.push(scene.robot_start);
                for i in 0..all.len() {
                    for j in i + 1..all.len() {
                        assert!((all[i] - all[j]).length() >= 0.8 - 1e-12);
                    }
                }
                assert_eq!(scene.groups.iter().map(Vec::len).sum::<usize>(), 10);
            }
        }
    }
}
