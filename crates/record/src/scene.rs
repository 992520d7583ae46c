//! One instant of a trial as Foxglove messages: the `SceneUpdate` (people, robot, goal,
//! hulls, walls, attention), the robot's `PoseInFrame` and groupnav's per-step numbers.

use crowd_geom::ConvexHull;
use crowdnav::{StepRecord, Vec2};
use eval::Trial;
use serde_json::{Value, json};

/// The frame every message is in.
pub(crate) const FRAME: &str = "map";

/// Height (m) of the people's and the robot's cylinders.
const HEIGHT: f64 = 1.7;

/// The state at one instant: time, robot, pedestrians, and which of them are present.
pub(crate) struct Instant<'a> {
    pub(crate) time: f64,
    pub(crate) robot: Vec2,
    pub(crate) robot_velocity: Vec2,
    pub(crate) humans: &'a [Vec2],
    pub(crate) active: &'a [bool],
    /// The attention weight of each pedestrian behind the next action, if any.
    pub(crate) attention: Option<&'a [f32]>,
    /// A wall-aware network's wall pieces and their weights behind the next action.
    pub(crate) wall_attention: Option<&'a [eval::WallWeight]>,
}

impl Instant<'_> {
    fn present(&self, i: usize) -> bool {
        self.active.get(i).copied().unwrap_or(true)
    }
}

pub(crate) fn stamp(t: f64) -> Value {
    let ns = nanos(t);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// Simulated seconds as whole nanoseconds (MCAP's log time).
pub(crate) fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

fn point(p: Vec2, z: f64) -> Value {
    json!({"x": p.x, "y": p.y, "z": z})
}

fn pose_at(p: Vec2, z: f64) -> Value {
    json!({"position": point(p, z), "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}})
}

fn rgba(rgb: [f64; 3], a: f64) -> Value {
    json!({"r": rgb[0], "g": rgb[1], "b": rgb[2], "a": a})
}

/// A distinct colour per group (hues a golden angle apart); individuals are grey.
fn group_colour(group: usize, size: usize) -> [f64; 3] {
    if size < 2 {
        return [0.55, 0.55, 0.55];
    }
    let h = (group as f64 * 0.618_033_988_75).fract() * 6.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    // Value 0.85, saturation 0.7: readable on Foxglove's light and dark grids.
    let s = |c: f64| 0.85 * (1.0 - 0.7 * (1.0 - c));
    [s(r), s(g), s(b)]
}

fn cylinder(p: Vec2, radius: f64, colour: Value) -> Value {
    json!({
        "pose": pose_at(p, HEIGHT / 2.0),
        "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": HEIGHT},
        "bottom_scale": 1.0, "top_scale": 1.0, "color": colour,
    })
}

/// A line strip (`loop_`: closed) at ground level.
fn line(points: &[Vec2], loop_: bool, thickness: f64, colour: Value) -> Value {
    let pts: Vec<Value> = points.iter().map(|p| point(*p, 0.02)).collect();
    json!({
        "type": if loop_ { 1 } else { 0 }, "pose": pose_at(Vec2::ZERO, 0.0),
        "thickness": thickness, "scale_invariant": false, "points": pts,
        "color": colour, "colors": [], "indices": [],
    })
}

fn entity(id: &str, t: f64, fields: Value) -> Value {
    let mut e = json!({
        "timestamp": stamp(t), "frame_id": FRAME, "id": id,
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false, "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": [],
        "triangles": [], "texts": [], "models": [],
    });
    if let (Some(e), Some(f)) = (e.as_object_mut(), fields.as_object()) {
        for (k, v) in f {
            e.insert(k.clone(), v.clone());
        }
    }
    e
}

/// The `SceneUpdate` of one instant.
pub(crate) fn scene_update(trial: &Trial, at: &Instant<'_>) -> Value {
    let mut colour_of = vec![[0.55; 3]; at.humans.len()];
    for (g, members) in trial.groups.iter().enumerate() {
        for &m in members {
            if let Some(c) = colour_of.get_mut(m) {
                *c = group_colour(g, members.len());
            }
        }
    }
    let people: Vec<Value> = (0..at.humans.len())
        .filter(|&i| at.present(i))
        .map(|i| cylinder(at.humans[i], trial.human_radius, rgba(colour_of[i], 0.9)))
        .collect();
    let mut hull = ConvexHull::default();
    let hulls: Vec<Value> = trial
        .groups
        .iter()
        .enumerate()
        .filter(|(_, m)| m.len() >= 2)
        .filter_map(|(g, members)| {
            let pts: Vec<Vec2> = members
                .iter()
                .filter(|&&m| at.present(m))
                .map(|&m| at.humans[m])
                .collect();
            if pts.len() < 2 {
                return None;
            }
            hull.recompute(&pts);
            Some(line(
                hull.vertices(),
                true,
                0.05,
                rgba(group_colour(g, members.len()), 1.0),
            ))
        })
        .collect();
    let walls: Vec<Value> = trial
        .walls
        .iter()
        .map(|w| line(&w.vertices(), w.closed, 0.1, rgba([0.2, 0.2, 0.2], 1.0)))
        .collect();
    let texts: Vec<Value> = at
        .attention
        .map(|w| {
            (0..at.humans.len().min(w.len()))
                .filter(|&i| at.present(i))
                .map(|i| {
                    json!({
                        "pose": pose_at(at.humans[i], HEIGHT + 0.3), "billboard": true,
                        "font_size": 14.0, "scale_invariant": true,
                        "color": rgba([0.1, 0.1, 0.1], 1.0), "text": format!("{:.2}", w[i]),
                    })
                })
                .collect()
        })
        .unwrap_or_default();
    let goal = json!({
        "pose": pose_at(trial.robot_goal, 0.05),
        "size": {"x": 2.0 * trial.goal_radius.max(0.1), "y": 2.0 * trial.goal_radius.max(0.1), "z": 0.1},
        "color": rgba([0.1, 0.7, 0.2], 0.8),
    });
    let t = at.time;
    let mut entities = vec![
        entity("people", t, json!({"cylinders": people})),
        entity(
            "robot",
            t,
            json!({"cylinders": [cylinder(at.robot, trial.robot_radius, rgba([0.9, 0.75, 0.1], 1.0))]}),
        ),
        entity("goal", t, json!({"spheres": [goal]})),
        entity("group_hulls", t, json!({"lines": hulls})),
        entity("attention", t, json!({"texts": texts})),
    ];
    if !walls.is_empty() {
        entities.push(entity("walls", t, json!({"lines": walls})));
    }
    if let Some(pieces) = at.wall_attention {
        entities.push(wall_attention(pieces, t));
    }
    json!({"deletions": [], "entities": entities})
}

/// A wall-aware network's wall rows: each sensed piece in orange, as opaque as its weight,
/// with the weight above it.
fn wall_attention(pieces: &[eval::WallWeight], t: f64) -> Value {
    let lines: Vec<Value> = pieces
        .iter()
        .map(|p| {
            let alpha = 0.2 + 0.8 * f64::from(p.weight);
            line(&[p.a, p.b], false, 0.15, rgba([0.9, 0.47, 0.0], alpha))
        })
        .collect();
    let labels: Vec<Value> = pieces
        .iter()
        .map(|p| {
            json!({
                "pose": pose_at((p.a + p.b) * 0.5, 0.4), "billboard": true,
                "font_size": 12.0, "scale_invariant": true,
                "color": rgba([0.6, 0.3, 0.0], 1.0), "text": format!("{:.2}", p.weight),
            })
        })
        .collect();
    entity(
        "wall_attention",
        t,
        json!({"lines": lines, "texts": labels}),
    )
}

/// The robot's pose, heading along its velocity.
pub(crate) fn robot_pose(at: &Instant<'_>) -> Value {
    let yaw = at.robot_velocity.y.atan2(at.robot_velocity.x);
    let (s, c) = (yaw / 2.0).sin_cos();
    json!({
        "timestamp": stamp(at.time), "frame_id": FRAME,
        "pose": {"position": point(at.robot, 0.0), "orientation": {"x": 0.0, "y": 0.0, "z": s, "w": c}},
    })
}

/// groupnav's numbers of one step.
pub(crate) fn step_numbers(step: &StepRecord) -> Value {
    let nearest = |xs: &[f64]| xs.iter().copied().fold(f64::INFINITY, f64::min);
    let finite = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
    json!({
        "time": step.time,
        "robot_speed": step.robot_velocity.length(),
        "nearest_pedestrian": finite(nearest(&step.human_distances)),
        "nearest_group": finite(nearest(&step.group_distances)),
        "reward": step.terms.total(),
        "discomfort_events": step.discomfort_events,
        "in_group_space": step.group_entries.iter().filter(|&&e| e).count(),
        "outcome": serde_json::to_value(step.outcome).unwrap_or(Value::Null),
    })
}
