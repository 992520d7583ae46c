//! The network input: the observation a learned policy reads, as a named, versioned layout
//! ([`InputLayout`]) that model files record and every reader (the evaluation, the trainers,
//! the Python environments) writes through this one function.
//!
//! - `rotated-rows/1` (the paper's): `rows` rows of the 13 features of [`crate::rotate`]
//!   (SARL's robot-centric joint state), then a mask value (1 for a real pedestrian, 0 for
//!   a padding row of zeros). Real pedestrians come first, in index order.
//! - `wall-rows/1` (a wall-aware network's): `rows` pedestrian rows (the nearest
//!   pedestrians), then `walls` wall rows, each 13 features and a mask, in the frame along
//!   the way round the walls ([`Env::write_wall_rows`], `crate::sensing`).
//! - `wall-rows-goal/1`: the same rows in the paper's frame, x-axis straight at the goal
//!   whatever the walls (the guided frame's ablation, issue #32).

use std::fmt;

use crate::{Env, EnvConfig, JOINT_STATE_LEN, SensingScratch, WallFrame};

/// Width of one row of `rotated-rows/1`: the 13 rotated features, then the mask.
pub const ROTATED_ROW: usize = JOINT_STATE_LEN + 1;

/// The layouts an input can have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// One row per pedestrian slot: [`crate::rotate`]'s 13 features and a mask.
    RotatedRows,
    /// Pedestrian rows, then wall rows ([`Env::write_wall_rows`]), in the guided frame.
    WallRows,
    /// The same rows in the paper's frame, straight at the goal.
    WallRowsGoal,
}

impl InputKind {
    /// The name in a layout's [`InputLayout::name`].
    pub fn name(self) -> &'static str {
        match self {
            Self::RotatedRows => "rotated-rows",
            Self::WallRows => "wall-rows",
            Self::WallRowsGoal => "wall-rows-goal",
        }
    }

    /// The frame a wall-aware kind's rows are written in (`None`: no wall rows).
    pub fn wall_frame(self) -> Option<WallFrame> {
        match self {
            Self::RotatedRows => None,
            Self::WallRows => Some(WallFrame::Guided),
            Self::WallRowsGoal => Some(WallFrame::Goal),
        }
    }
}

/// A network input's layout: what it holds, its version and how many rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InputLayout {
    /// What each row holds.
    pub kind: InputKind,
    /// The version of `kind` (a change of features or their order is a new version).
    pub version: u32,
    /// Pedestrian rows, real ones first, the rest masked.
    pub rows: usize,
    /// Wall rows after them (0 for `rotated-rows`).
    pub walls: usize,
}

impl fmt::Display for InputLayout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.walls > 0 {
            write!(
                f,
                "{} × {} pedestrian and {} wall rows",
                self.name(),
                self.rows,
                self.walls
            )
        } else {
            write!(f, "{} × {} rows", self.name(), self.rows)
        }
    }
}

/// Scratch space of [`InputLayout::write`], kept between calls (or a fresh default).
#[derive(Debug, Clone, Default)]
pub struct InputScratch {
    rows: Vec<f32>,
    sensing: SensingScratch,
}

impl InputScratch {
    /// Whom the pedestrian rows of the last `wall-rows/1` write held (pedestrian indices,
    /// row by row; a `rotated-rows/1` write leaves it as it was).
    pub fn sensed_people(&self) -> &[usize] {
        &self.sensing.people
    }

    /// The wall pieces of the last `wall-rows/1` write's wall rows, row by row.
    pub fn sensed_pieces(&self) -> &[crate::SensedPiece] {
        &self.sensing.pieces
    }
}

impl InputLayout {
    /// The name a model file records for the paper's input (files that record none mean it).
    pub const ROTATED_ROWS_V1: &'static str = "rotated-rows/1";
    /// The name of a wall-aware network's input.
    pub const WALL_ROWS_V1: &'static str = "wall-rows/1";
    /// The name of a wall-aware input in the goal's frame.
    pub const WALL_ROWS_GOAL_V1: &'static str = "wall-rows-goal/1";

    /// The paper's input with `rows` pedestrian rows.
    pub fn rotated_rows(rows: usize) -> Self {
        Self {
            kind: InputKind::RotatedRows,
            version: 1,
            rows,
            walls: 0,
        }
    }

    /// A wall-aware input: `rows` pedestrian rows, then `walls` wall rows.
    pub fn wall_rows(rows: usize, walls: usize) -> Self {
        Self {
            kind: InputKind::WallRows,
            version: 1,
            rows,
            walls,
        }
    }

    /// A wall-aware input in `frame`: `wall_rows` or its goal-frame twin.
    pub fn wall_rows_in(frame: WallFrame, rows: usize, walls: usize) -> Self {
        let kind = match frame {
            WallFrame::Guided => InputKind::WallRows,
            WallFrame::Goal => InputKind::WallRowsGoal,
        };
        Self {
            kind,
            ..Self::wall_rows(rows, walls)
        }
    }

    /// The layout a model file names (`kind/version`), with `rows` pedestrian rows and
    /// `walls` wall rows; `None` for a name this version of groupnav does not know (or
    /// wall rows where the layout has none).
    pub fn parse(name: &str, rows: usize, walls: usize) -> Option<Self> {
        match name {
            Self::ROTATED_ROWS_V1 if walls == 0 => Some(Self::rotated_rows(rows)),
            Self::WALL_ROWS_V1 => Some(Self::wall_rows(rows, walls)),
            Self::WALL_ROWS_GOAL_V1 => Some(Self::wall_rows_in(WallFrame::Goal, rows, walls)),
            _ => None,
        }
    }

    /// Whether the input shows walls.
    pub fn sees_walls(&self) -> bool {
        self.kind.wall_frame().is_some()
    }

    /// The environment's own observation: `humans.max_humans` rows.
    pub fn of_env(cfg: &EnvConfig) -> Self {
        Self::rotated_rows(cfg.humans.max_humans)
    }

    /// `kind/version`, what model files record.
    pub fn name(&self) -> String {
        format!("{}/{}", self.kind.name(), self.version)
    }

    /// Features of a row the network reads (the mask excluded).
    pub fn row_features(&self) -> usize {
        JOINT_STATE_LEN
    }

    /// Values per row (features and the mask).
    pub fn row_width(&self) -> usize {
        ROTATED_ROW
    }

    /// Rows in one input (pedestrian and wall rows).
    pub fn total_rows(&self) -> usize {
        self.rows + self.walls
    }

    /// Values in one input.
    pub fn len(&self) -> usize {
        self.total_rows() * self.row_width()
    }

    /// Whether the input holds nothing (no rows).
    pub fn is_empty(&self) -> bool {
        self.total_rows() == 0
    }

    /// Writes the input of `env` into `out` ([`Self::len`] values); `scratch` is reused
    /// between calls.
    pub fn write(&self, env: &Env, scratch: &mut InputScratch, out: &mut [f32]) {
        if let Some(frame) = self.kind.wall_frame() {
            env.write_wall_rows(self.rows, self.walls, frame, &mut scratch.sensing, out);
            return;
        }
        let n = self.rows;
        let scratch = &mut scratch.rows;
        scratch.resize(n * JOINT_STATE_LEN + n, 0.0);
        let (rows, mask) = scratch.split_at_mut(n * JOINT_STATE_LEN);
        env.write_joint_state(rows, mask);
        let w = self.row_width();
        for (slot, o) in out[..n * w].chunks_exact_mut(w).enumerate() {
            o[..JOINT_STATE_LEN]
                .copy_from_slice(&rows[slot * JOINT_STATE_LEN..(slot + 1) * JOINT_STATE_LEN]);
            o[JOINT_STATE_LEN] = mask[slot];
        }
    }

    /// Whether a network reading this layout with `row_features` features per row and
    /// `n_actions` actions fits an environment configuration: as many rows as it writes, as
    /// many actions as it has. The error says both sides.
    pub fn check_fits(
        &self,
        row_features: usize,
        n_actions: usize,
        env: &EnvConfig,
    ) -> Result<(), String> {
        let actions = 1 + env.actions.speed_samples * env.actions.rotation_samples;
        // Wall rows hold the nearest pedestrians: any number of them fits.
        let rows_fit = self.sees_walls() || self.rows == env.humans.max_humans;
        if row_features != self.row_features() || !rows_fit || n_actions != actions {
            return Err(format!(
                "the network reads {} rows of {} features and has {} actions; the environment writes {} rows of {} and has {} actions",
                self.rows,
                row_features,
                n_actions,
                env.humans.max_humans,
                self.row_features(),
                actions
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_the_rotated_state_then_the_mask() {
        let mut cfg = EnvConfig::paper();
        cfg.humans.n_humans = 3;
        let env = Env::new(cfg.clone(), 0).unwrap();
        let layout = InputLayout::of_env(&cfg);
        let mut out = vec![0f32; layout.len()];
        layout.write(&env, &mut InputScratch::default(), &mut out);
        let masks: Vec<f32> = out.chunks_exact(ROTATED_ROW).map(|r| r[13]).collect();
        assert_eq!(masks, [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        // Feature 0 is the robot's distance to its goal (8 m at the start), in every real row.
        assert!(
            out.chunks_exact(ROTATED_ROW)
                .take(3)
                .all(|r| (r[0] - 8.0).abs() < 1e-5)
        );
        assert!(out[3 * ROTATED_ROW..].iter().all(|&x| x == 0.0));
    }

    #[test]
    fn a_layout_round_trips_through_its_name_and_unknown_names_are_refused() {
        let l = InputLayout::rotated_rows(10);
        assert_eq!(l.name(), InputLayout::ROTATED_ROWS_V1);
        assert_eq!(InputLayout::parse(&l.name(), 10, 0), Some(l));
        assert_eq!(InputLayout::parse("rotated-rows/2", 10, 0), None);
        assert_eq!(InputLayout::parse("walls/1", 10, 0), None);
        assert_eq!(InputLayout::parse(&l.name(), 10, 4), None);
        let w = InputLayout::wall_rows(10, 16);
        assert_eq!(w.name(), InputLayout::WALL_ROWS_V1);
        assert_eq!(InputLayout::parse(&w.name(), 10, 16), Some(w));
        assert_eq!(w.len(), 26 * ROTATED_ROW);
        let g = InputLayout::wall_rows_in(WallFrame::Goal, 10, 16);
        assert_eq!(g.name(), InputLayout::WALL_ROWS_GOAL_V1);
        assert_eq!(InputLayout::parse(&g.name(), 10, 16), Some(g));
        assert!(g.sees_walls() && g != w);
    }

    #[test]
    fn a_network_must_fit_the_environment() {
        let env = EnvConfig::paper();
        assert!(
            InputLayout::rotated_rows(10)
                .check_fits(13, 81, &env)
                .is_ok()
        );
        let err = InputLayout::rotated_rows(5)
            .check_fits(13, 81, &env)
            .unwrap_err();
        assert!(
            err.contains("5 rows") && err.contains("writes 10 rows"),
            "{err}"
        );
        assert!(
            InputLayout::rotated_rows(10)
                .check_fits(13, 9, &env)
                .is_err()
        );
    }
}
