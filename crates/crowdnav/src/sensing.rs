//! What a wall-aware robot senses, as `wall-rows/1` ([`crate::InputLayout`]) writes it: the
//! nearest pedestrians and the wall pieces within range, in the robot's frame.
//!
//! Only what a robot's sensors and its map give: the pedestrians' positions and velocities
//! (as the paper's rows, the nearest `humans` of them), the walls as a range sensor sees
//! them (every wall split into pieces of at most [`WALL_PIECE`] m, the `walls` nearest whose
//! nearest point is within [`WALL_RANGE`] m of the robot's centre), and the way to the goal
//! along the map ([`Env::guided_direction`], the built-in robots' own: the frame's x-axis
//! points along it; straight at the goal where nothing blocks the way). Never the map's
//! walls beyond the range, the pedestrians' goals or their groups. `docs/policy.md` says
//! why rows and not a scan.

use crowd_geom::{Segment, closest_point_segment};

use crate::obs::{JOINT_STATE_LEN, RobotFrame, SELF_STATE_LEN, rotate_in};
use crate::{Env, Real, Vec2, Walls};

/// Longest wall piece a row describes (m).
pub const WALL_PIECE: Real = 1.0;
/// How far the robot senses walls (m, from its centre to a piece's nearest point).
pub const WALL_RANGE: Real = 4.0;

/// The frame a wall-aware observation's rows are written in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum WallFrame {
    /// x-axis along [`Env::guided_direction`], the way round the walls (`wall-rows/1`).
    #[default]
    Guided,
    /// x-axis straight at the goal, the paper's frame, whatever the walls
    /// (`wall-rows-goal/1`; an ablation of the guided frame, issue #32).
    Goal,
}

/// One wall piece in range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensedPiece {
    /// Its ends (world frame).
    pub a: Vec2,
    /// Its other end.
    pub b: Vec2,
    /// Its point nearest the robot.
    pub nearest: Vec2,
    /// The robot's centre distance to it (m).
    pub distance: Real,
    /// Segment index and piece index along it (what ties are broken by).
    pub key: (usize, usize),
}

/// The pieces a segment is split into: `ceil(length / WALL_PIECE)` equal parts.
fn pieces(s: &Segment) -> impl Iterator<Item = (usize, Vec2, Vec2)> + '_ {
    let k = (s.length() / WALL_PIECE).ceil().max(1.0) as usize;
    let d = s.end - s.start;
    (0..k).map(move |j| {
        let a = s.start + d * (j as Real / k as Real);
        let b = if j + 1 == k {
            s.end
        } else {
            s.start + d * ((j + 1) as Real / k as Real)
        };
        (j, a, b)
    })
}

impl Walls {
    /// The wall pieces within [`WALL_RANGE`] of `p`, nearest first (ties by segment, then
    /// piece), at most `k` of them, into `out`.
    pub fn sensed(&self, p: Vec2, k: usize, scratch: &mut Vec<u32>, out: &mut Vec<SensedPiece>) {
        out.clear();
        if self.is_empty() || k == 0 {
            return;
        }
        self.grid().near_point(p, WALL_RANGE, scratch);
        scratch.sort_unstable();
        let segs = self.segments();
        for &i in scratch.iter() {
            let s = &segs[i as usize];
            if crowd_geom::distance_point_segment(p, s.start, s.end) >= WALL_RANGE {
                continue;
            }
            for (j, a, b) in pieces(s) {
                let nearest = closest_point_segment(p, a, b);
                let distance = (nearest - p).length();
                if distance < WALL_RANGE {
                    out.push(SensedPiece {
                        a,
                        b,
                        nearest,
                        distance,
                        key: (i as usize, j),
                    });
                }
            }
        }
        out.sort_by(|x, y| x.distance.total_cmp(&y.distance).then(x.key.cmp(&y.key)));
        out.truncate(k);
    }
}

/// Scratch space of [`Env::write_wall_rows`], kept between calls.
#[derive(Debug, Clone, Default)]
pub struct SensingScratch {
    candidates: Vec<u32>,
    pub(crate) pieces: Vec<SensedPiece>,
    pub(crate) people: Vec<usize>,
}

impl Env {
    /// The frame of a wall-aware observation: x-axis along [`Env::guided_direction`] (at the
    /// goal where nothing blocks it, or without walls), the goal distance as the paper's.
    pub fn guided_frame(&self) -> RobotFrame {
        let robot = self.robot();
        match self.guided_direction() {
            Some(d) if d.length_squared() > 0.0 => RobotFrame::along(robot, d),
            _ => RobotFrame::new(robot),
        }
    }

    /// The nearest `k` present pedestrians (ties by index), in index order: whom a
    /// wall-aware observation's pedestrian rows hold, row by row.
    fn nearest_present(&self, k: usize, out: &mut Vec<usize>) {
        let robot = self.robot().position;
        let pos = self.sim().positions();
        out.clear();
        out.extend(self.present());
        if out.len() > k {
            // (distance, index) is a total order: the k first are the same set however found.
            let d = |i: usize| (pos[i] - robot).length_squared();
            let by_distance = |a: &usize, b: &usize| d(*a).total_cmp(&d(*b)).then(a.cmp(b));
            if k > 0 {
                out.select_nth_unstable_by(k - 1, by_distance);
            }
            out.truncate(k);
            out.sort_unstable();
        }
    }

    /// Writes `humans + walls` rows of 14 values (13 features, then a mask) into `out`, in
    /// `frame` ([`Env::guided_frame`] or the paper's, straight at the goal):
    /// the nearest `humans` present pedestrians (in index order) as [`rotate_in`]'s rows,
    /// then the nearest `walls` wall pieces ([`Walls::sensed`], nearest first) as
    /// `[the robot's 6 own features, nearest point x y, one end x y, the other end x y,
    /// clearance]` (points relative to the robot, turned into the frame; clearance = centre
    /// distance − robot radius). Padding rows hold the robot's own features, zeros and mask
    /// 0, so the first row always carries the robot's state.
    pub fn write_wall_rows(
        &self,
        humans: usize,
        walls: usize,
        frame: WallFrame,
        scratch: &mut SensingScratch,
        out: &mut [f32],
    ) {
        const W: usize = JOINT_STATE_LEN + 1;
        let robot = self.robot();
        let frame = match frame {
            WallFrame::Guided => self.guided_frame(),
            WallFrame::Goal => RobotFrame::new(robot),
        };
        let (pos, vel) = (self.sim().positions(), self.sim().velocities());
        self.nearest_present(humans, &mut scratch.people);
        let people = &scratch.people;
        let mut own = [0f32; JOINT_STATE_LEN];
        rotate_in(&frame, robot, robot.position, Vec2::ZERO, 0.0, &mut own);
        let pad = |row: &mut [f32]| {
            row.fill(0.0);
            row[..SELF_STATE_LEN].copy_from_slice(&own[..SELF_STATE_LEN]);
        };
        let (people_rows, wall_rows) = out[..(humans + walls) * W].split_at_mut(humans * W);
        for (slot, row) in people_rows.chunks_exact_mut(W).enumerate() {
            match people.get(slot) {
                Some(&i) => {
                    rotate_in(
                        &frame,
                        robot,
                        pos[i],
                        vel[i],
                        self.config().humans.radius,
                        row,
                    );
                    row[JOINT_STATE_LEN] = 1.0;
                }
                None => pad(row),
            }
        }
        self.walls().sensed(
            robot.position,
            walls,
            &mut scratch.candidates,
            &mut scratch.pieces,
        );
        for (slot, row) in wall_rows.chunks_exact_mut(W).enumerate() {
            pad(row);
            if let Some(piece) = scratch.pieces.get(slot) {
                let rel = |q: Vec2| frame.turn(q - robot.position);
                let (n, a, b) = (rel(piece.nearest), rel(piece.a), rel(piece.b));
                let values = [n.x, n.y, a.x, a.y, b.x, b.y, piece.distance - robot.radius];
                for (o, v) in row[SELF_STATE_LEN..JOINT_STATE_LEN].iter_mut().zip(values) {
                    *o = v as f32;
                }
                row[JOINT_STATE_LEN] = 1.0;
            }
        }
    }
}
