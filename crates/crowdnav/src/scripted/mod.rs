//! Scripted scenes (`configs/scenarios/NAME.toml`): walls, the robot's start and goal, and
//! pedestrian entries (counts or densities, group sizes, spawn regions, goals or routes,
//! speeds, start times, standing groups, re-entry), as one `[scenario]` table of an
//! environment config. See `docs/scenarios.md`.

mod check;
mod sample;

use serde::{Deserialize, Serialize};

use crate::{Real, Vec2};

pub(crate) use check::check_scenario;
pub(crate) use sample::{park, sample_scripted};

/// A point `[x, y]`, or a rectangle `{ min = [x, y], max = [x, y] }` sampled uniformly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Place {
    /// Exactly here.
    Point([Real; 2]),
    /// Anywhere in the axis-aligned rectangle.
    Region {
        /// Lower-left corner.
        min: [Real; 2],
        /// Upper-right corner.
        max: [Real; 2],
    },
}

impl Place {
    /// The lower-left and upper-right corners (the same point twice for a point).
    pub fn corners(&self) -> (Vec2, Vec2) {
        match *self {
            Place::Point(p) => (Vec2::from(p), Vec2::from(p)),
            Place::Region { min, max } => (Vec2::from(min), Vec2::from(max)),
        }
    }

    /// The centre.
    pub fn centre(&self) -> Vec2 {
        let (lo, hi) = self.corners();
        (lo + hi) / 2.0
    }

    /// Area in m² (0 for a point).
    pub fn area(&self) -> Real {
        let (lo, hi) = self.corners();
        ((hi.x - lo.x) * (hi.y - lo.y)).max(0.0)
    }

    /// Whether `p` lies in the place (within 1 µm of a point).
    pub fn contains(&self, p: Vec2) -> bool {
        let (lo, hi) = self.corners();
        p.x >= lo.x - 1e-6 && p.y >= lo.y - 1e-6 && p.x <= hi.x + 1e-6 && p.y <= hi.y + 1e-6
    }
}

/// The robot's start and goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotPlan {
    /// Where the robot starts.
    pub start: Place,
    /// Where its goal is.
    pub goal: Place,
}

/// One entry of pedestrians: `[[scenario.pedestrians]]`. Exactly one of `count`, `density`
/// and `groups` says how many.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PedestrianEntry {
    /// This many pedestrians, split into groups by `group_sizes` or `poisson_lambda`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// Pedestrians per m² of the spawn region's walkable area (the region less the closed
    /// walls inside it), rounded to the nearest count (at least 1), split as `count`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<Real>,
    /// This many groups, each of a size drawn uniformly from `group_sizes` (so the count
    /// varies between episodes: the unused slots stay empty).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub groups: Option<usize>,
    /// Group sizes to draw from uniformly (default: `[1]`, everyone alone).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub group_sizes: Vec<usize>,
    /// Instead of `group_sizes`: sizes Poisson(λ) + 1, as the paper's stochastic setting.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_lambda: Option<Real>,
    /// Where each group's centre starts.
    pub spawn: Place,
    /// Where each group's centre goes (members keep their offsets); absent with a route:
    /// the route's last point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<Place>,
    /// Waypoints walked in order before the goal (members share them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub route: Vec<[Real; 2]>,
    /// Preferred speed in m/s (default: `humans.v_pref`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<Real>,
    /// Seconds into the episode at which the entry appears (default: 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub start_time: Real,
    /// Standing still: each group an F-formation (members on a circle facing its centre),
    /// never moved by forces (default: false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub standing: bool,
    /// On reaching its goal a group starts again at its spawn point, for steady traffic
    /// (default: false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub reenter: bool,
}

fn one() -> Vec<usize> {
    vec![1]
}
fn is_one(v: &[usize]) -> bool {
    v == [1]
}
fn is_zero(v: &Real) -> bool {
    *v == 0.0
}

impl PedestrianEntry {
    /// Pedestrian slots the entry needs: its count, or groups × the largest size.
    pub fn slots(&self, walkable_area: Real) -> usize {
        if let Some(n) = self.count {
            n
        } else if let Some(d) = self.density {
            ((d * walkable_area).round() as usize).max(1)
        } else {
            self.groups
                .unwrap_or(0)
                .saturating_mul(self.group_sizes.iter().copied().max().unwrap_or(1))
        }
    }

    /// The goal of the group centres: `goal`, else the route's last point.
    pub fn final_goal(&self) -> Option<Place> {
        self.goal
            .or_else(|| self.route.last().map(|p| Place::Point(*p)))
    }
}

/// A scripted scene: `[scenario]` in an environment config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// The name (`configs/scenarios/NAME.toml`).
    pub name: String,
    /// What it tests, in a sentence.
    #[serde(default)]
    pub description: String,
    /// Where it comes from (e.g. "Francis et al. 2023, Fig. 7k").
    #[serde(default)]
    pub source: String,
    /// corridor, doorway, junction, room, crowd or open.
    #[serde(default)]
    pub family: String,
    /// The walkable area's bounding box: agents start, go and are checked for a free path
    /// inside it.
    pub bounds: Place,
    /// The robot's start and goal.
    pub robot: RobotPlan,
    /// The pedestrian entries, in order.
    #[serde(default)]
    pub pedestrians: Vec<PedestrianEntry>,
}

impl ScenarioSpec {
    /// Walkable area of a place: its area less the closed walls lying wholly inside it.
    pub fn walkable_area(place: &Place, walls: &[crate::WallConfig]) -> Real {
        let blocked: Real = walls
            .iter()
            .filter(|w| w.closed && w.vertices().iter().all(|v| place.contains(*v)))
            .map(|w| crowd_geom::area_polygon(&w.vertices()))
            .sum();
        (place.area() - blocked).max(0.0)
    }

    /// Pedestrian slots in all (saturating: a nonsense file cannot overflow it).
    pub fn total_slots(&self, walls: &[crate::WallConfig]) -> usize {
        self.slots(walls)
            .iter()
            .fold(0usize, |a, b| a.saturating_add(*b))
    }

    /// Pedestrian slots of every entry, in order.
    pub fn slots(&self, walls: &[crate::WallConfig]) -> Vec<usize> {
        self.pedestrians
            .iter()
            .map(|e| e.slots(Self::walkable_area(&e.spawn, walls)))
            .collect()
    }
}
