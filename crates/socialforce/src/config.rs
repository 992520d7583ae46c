//! The simulator's configuration: one TOML table per force, mirroring PySocialForce's
//! `default.toml`, plus the profile that decides how faithfully its quirks are copied.
//!
//! `configs/socialforce.toml` holds exactly [`SocialForceConfig::default`]; a test keeps
//! the two equal.
//! Omitted keys take their defaults, unknown keys are an error that names the key, its line
//! and column.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::{Error, Real, Result};

/// How the simulator treats PySocialForce 1.1.2's quirks (see `docs/socialforce.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// Reproduces the package step for step, bugs included: unwrapped social angle,
    /// coherence distance always 0, coherence and gaze factors fixed at 1.0, stop distance
    /// 0.5 m, desired speed = cap = 1.3 × initial speed, and the package's operation order.
    #[serde(rename = "pysocialforce")]
    PySocialForce,
    /// Every config value takes effect and the known bugs are fixed: the angle is wrapped
    /// into (−π, π], the coherence distance is computed, the configured factors and stop
    /// distance are used, and an agent walks at its preferred speed even when it starts at
    /// rest.
    /// Pairs whose social force is provably below `social_force.pair_force_epsilon` are
    /// skipped.
    #[default]
    Corrected,
}

/// Full configuration of a [`crate::Sim`] (default: `configs/socialforce.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SocialForceConfig {
    /// Quirk handling (default: `"corrected"`).
    pub profile: Profile,
    /// Time step, radii, speed cap and the like.
    pub scene: SceneConfig,
    /// Attraction to the goal.
    pub desired_force: DesiredForceConfig,
    /// Pedestrian–pedestrian repulsion (Moussaïd et al. 2009).
    pub social_force: SocialTermConfig,
    /// Repulsion from wall segments.
    pub obstacle_force: ObstacleForceConfig,
    /// Attraction to the group's centre (Moussaïd et al. 2010).
    pub group_coherence_force: FactorConfig,
    /// Repulsion between members of one group that stand too close.
    pub group_repulsive_force: GroupRepulsiveConfig,
    /// Keeping the other members in view while walking.
    pub group_gaze_force: GazeConfig,
}

/// Scene-wide parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneConfig {
    /// Whether the three group forces act (default: true).
    pub enable_group: bool,
    /// Agent radius in m, used by the obstacle force (default: 0.35).
    pub agent_radius: Real,
    /// Integration step Δt in s (default: 0.4, the value PySocialForce really runs; its
    /// `default.toml` writes 1.0 under `[scene]` but never reads it).
    pub step_width: Real,
    /// Speed cap as a multiple of the preferred speed (default: 1.3).
    pub max_speed_multiplier: Real,
    /// Wall sampling density in points per m (default: 10).
    pub resolution: Real,
    /// Distance to the goal in m below which an agent stops for good (default: 0.5;
    /// always 0.5 in the `pysocialforce` profile).
    pub goal_stop_distance: Real,
    /// Preferred speed in m/s of an agent that starts at rest and is given none
    /// (default: 1.0; `corrected` profile only, PySocialForce leaves such agents frozen).
    pub default_preferred_speed: Real,
}

impl Default for SceneConfig {
    fn default() -> Self {
        Self {
            enable_group: true,
            agent_radius: 0.35,
            step_width: 0.4,
            max_speed_multiplier: 1.3,
            resolution: 10.0,
            goal_stop_distance: 0.5,
            default_preferred_speed: 1.0,
        }
    }
}

/// Parameters of the desired (goal) force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DesiredForceConfig {
    /// Multiplier of the force (default: 1.0).
    pub factor: Real,
    /// Relaxation time τ in s (default: 0.5).
    pub relaxation_time: Real,
    /// Within this distance in m of the goal the force only brakes (default: 0.2).
    pub goal_threshold: Real,
}

impl Default for DesiredForceConfig {
    fn default() -> Self {
        Self {
            factor: 1.0,
            relaxation_time: 0.5,
            goal_threshold: 0.2,
        }
    }
}

/// Parameters of the pedestrian–pedestrian social force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SocialTermConfig {
    /// Multiplier of the force (default: 5.1).
    pub factor: Real,
    /// Weight λ of the relative velocity in the interaction direction (default: 2.0).
    pub lambda_importance: Real,
    /// γ: interaction range per unit of interaction length (default: 0.35).
    pub gamma: Real,
    /// Angular sharpness n of the sideways term (default: 2).
    pub n: Real,
    /// Angular sharpness n′ of the velocity term (default: 3).
    pub n_prime: Real,
    /// A pair is skipped when its force magnitude is provably below this, in m/s²
    /// (default: 1e-9; `corrected` profile only; 0 computes every pair).
    /// With n agents each force differs from the all-pairs sum by less than (n − 1) × this.
    pub pair_force_epsilon: Real,
    /// Pairs farther apart than this, in m, are ignored (default: `inf`, i.e. none;
    /// `corrected` profile only).
    /// A finite value switches the pair search to a uniform grid of this cell size, for large
    /// crowds; it changes the model, because pairs approaching fast still interact at 10 m.
    pub cutoff_distance: Real,
    /// How the `corrected` profile finds the pairs to evaluate when there is no cut-off
    /// (default: `"sweep"`; `"cells"` for crowds). Both evaluate the same pairs (those not
    /// provably below `pair_force_epsilon`); only the summation order, and so the last
    /// bits, differ.
    pub search: NeighbourSearch,
    /// `pysocialforce` profile: evaluate the package's formula four pairs at a time with
    /// vector `atan2`, `exp` and square roots (within a few ulp of the C library), keeping
    /// its operation and summation order (default: false, the scalar C library functions).
    /// About 2.5× faster; the last bits differ, which matters only for two agents with
    /// exactly equal velocities, where the sign of the sideways push hangs on one bit.
    pub vector_math: bool,
    /// `corrected` profile with `search = "cells"`: evaluate each candidate pair's geometry
    /// and force in `f32` (from its `f64` differences, into `f64` sums), twice the lanes
    /// a vector (default: false). Forces within 10⁻⁵ relative of double precision
    /// (docs/socialforce.md, "Crowds"); still the same bits on every processor.
    pub single_precision: bool,
}

impl SocialTermConfig {
    /// `pair_force_epsilon` of [`SocialForceConfig::crowd`], in m/s²: a skipped pair
    /// pushes less than this, 0.04 % of the 2.6 m/s² with which a pedestrian at rest starts
    /// towards its goal (1.3 m/s over the 0.5 s relaxation time).
    pub const CROWD_PAIR_EPSILON: Real = 1e-3;
}

impl Default for SocialTermConfig {
    fn default() -> Self {
        Self {
            factor: 5.1,
            lambda_importance: 2.0,
            gamma: 0.35,
            n: 2.0,
            n_prime: 3.0,
            pair_force_epsilon: 1e-9,
            cutoff_distance: Real::INFINITY,
            search: NeighbourSearch::Sweep,
            vector_math: false,
            single_precision: false,
        }
    }
}

/// The pair search of the `corrected` social force (docs/socialforce.md, "Crowds").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NeighbourSearch {
    /// Agents sorted by x; a pair is a candidate when its x gap is within the widest
    /// reach any two agents can have: every pair of a crowd narrower than that, so
    /// quadratic in a wide crowd.
    #[default]
    Sweep,
    /// A cell list whose reach between two cells follows their agents' velocity spread:
    /// linear at a given density and speed spread (the crowd settings).
    Cells,
}

/// Parameters of the wall force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObstacleForceConfig {
    /// Multiplier of the force (default: 10.0).
    pub factor: Real,
    /// Decay length σ in m (default: 0.2).
    pub sigma: Real,
    /// Wall points farther than this from the agent's surface, in m, are ignored
    /// (default: 3.0).
    pub threshold: Real,
}

impl Default for ObstacleForceConfig {
    fn default() -> Self {
        Self {
            factor: 10.0,
            sigma: 0.2,
            threshold: 3.0,
        }
    }
}

/// A force whose only parameter is its multiplier: group coherence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FactorConfig {
    /// Multiplier of the force in the `corrected` profile (default: 3.0).
    pub factor: Real,
    /// Multiplier in the `pysocialforce` profile (default: 1.0): the package's
    /// `GroupCoherenceForceAlt` reads `[group_coherence_force_alt]`, a section its default
    /// config lacks, so a user file that adds it is the only way to change it.
    pub alt_factor: Real,
}

impl Default for FactorConfig {
    fn default() -> Self {
        Self {
            factor: 3.0,
            alt_factor: 1.0,
        }
    }
}

/// Parameters of the group gaze force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GazeConfig {
    /// Multiplier of the force in the `corrected` profile (default: 4.0).
    pub factor: Real,
    /// Multiplier in the `pysocialforce` profile (default: 1.0): the package's
    /// `GroupGazeForceAlt` reads `[group_gaze_force_alt]`, a section its default config lacks.
    pub alt_factor: Real,
}

impl Default for GazeConfig {
    fn default() -> Self {
        Self {
            factor: 4.0,
            alt_factor: 1.0,
        }
    }
}

/// Parameters of the intra-group repulsion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GroupRepulsiveConfig {
    /// Multiplier of the force (default: 1.0).
    pub factor: Real,
    /// Members closer than this, in m, push each other apart (default: 0.55).
    pub threshold: Real,
}

impl Default for GroupRepulsiveConfig {
    fn default() -> Self {
        Self {
            factor: 1.0,
            threshold: 0.55,
        }
    }
}

impl SocialForceConfig {
    /// The defaults with the `pysocialforce` profile: what a default PySocialForce 1.1.2
    /// `Simulator` computes.
    pub fn pysocialforce() -> Self {
        Self {
            profile: Profile::PySocialForce,
            ..Self::default()
        }
    }

    /// Parses and validates a TOML document; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<Self> {
        groupnav_files::parse_config(text, origin, |c: &Self, _| c.validate())
    }

    /// Reads and validates a TOML file.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        groupnav_files::load_config(path, |c: &Self, _| c.validate())
    }

    /// The defaults for crowds (`configs/socialforce_crowd.toml`): the `corrected` profile
    /// with the cell list and a pair skipped when it is provably below
    /// [`SocialTermConfig::CROWD_PAIR_EPSILON`] (docs/socialforce.md, "Crowds").
    pub fn crowd() -> Self {
        let mut cfg = Self::default();
        cfg.social_force.pair_force_epsilon = SocialTermConfig::CROWD_PAIR_EPSILON;
        cfg.social_force.search = NeighbourSearch::Cells;
        cfg.social_force.single_precision = true;
        cfg
    }

    /// The TOML text of this configuration.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("every field of the config serialises to TOML")
    }

    /// Checks every value's range, naming the first field that is out of it.
    pub fn validate(&self) -> Result<()> {
        let s = &self.scene;
        positive("scene.step_width", s.step_width)?;
        non_negative("scene.agent_radius", s.agent_radius)?;
        positive("scene.max_speed_multiplier", s.max_speed_multiplier)?;
        positive("scene.resolution", s.resolution)?;
        non_negative("scene.goal_stop_distance", s.goal_stop_distance)?;
        non_negative("scene.default_preferred_speed", s.default_preferred_speed)?;
        finite("desired_force.factor", self.desired_force.factor)?;
        positive(
            "desired_force.relaxation_time",
            self.desired_force.relaxation_time,
        )?;
        non_negative(
            "desired_force.goal_threshold",
            self.desired_force.goal_threshold,
        )?;
        let so = &self.social_force;
        finite("social_force.factor", so.factor)?;
        non_negative("social_force.lambda_importance", so.lambda_importance)?;
        positive("social_force.gamma", so.gamma)?;
        non_negative("social_force.n", so.n)?;
        non_negative("social_force.n_prime", so.n_prime)?;
        non_negative("social_force.pair_force_epsilon", so.pair_force_epsilon)?;
        if so.cutoff_distance.is_nan() || so.cutoff_distance <= 0.0 {
            return Err(Error::InvalidConfig {
                field: "social_force.cutoff_distance",
                value: so.cutoff_distance,
                expected: "must be > 0 (inf for no cut-off)",
            });
        }
        let cells_path = self.profile == Profile::Corrected
            && so.search == NeighbourSearch::Cells
            && so.pair_force_epsilon > 0.0
            && so.cutoff_distance == Real::INFINITY;
        if so.single_precision && !cells_path {
            return Err(Error::ConfigConflict {
                field: "social_force.single_precision",
                reason: "true needs profile = \"corrected\", social_force.search = \"cells\", \
                         social_force.pair_force_epsilon > 0 and no cutoff_distance",
            });
        }
        finite("obstacle_force.factor", self.obstacle_force.factor)?;
        positive("obstacle_force.sigma", self.obstacle_force.sigma)?;
        finite("obstacle_force.threshold", self.obstacle_force.threshold)?;
        finite(
            "group_coherence_force.factor",
            self.group_coherence_force.factor,
        )?;
        finite(
            "group_repulsive_force.factor",
            self.group_repulsive_force.factor,
        )?;
        non_negative(
            "group_repulsive_force.threshold",
            self.group_repulsive_force.threshold,
        )?;
        finite("group_gaze_force.factor", self.group_gaze_force.factor)?;
        finite(
            "group_coherence_force.alt_factor",
            self.group_coherence_force.alt_factor,
        )?;
        finite(
            "group_gaze_force.alt_factor",
            self.group_gaze_force.alt_factor,
        )?;
        Ok(())
    }
}

fn finite(field: &'static str, value: Real) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidConfig {
            field,
            value,
            expected: "must be finite",
        })
    }
}

fn positive(field: &'static str, value: Real) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidConfig {
            field,
            value,
            expected: "must be finite and > 0",
        })
    }
}

fn non_negative(field: &'static str, value: Real) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidConfig {
            field,
            value,
            expected: "must be finite and >= 0",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_config_file_equals_default() {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../configs/socialforce.toml"
        ));
        let cfg = SocialForceConfig::from_toml_file(path).expect("configs/socialforce.toml parses");
        assert_eq!(cfg, SocialForceConfig::default());
    }

    #[test]
    fn crowd_config_file_equals_crowd() {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../configs/socialforce_crowd.toml"
        ));
        let cfg =
            SocialForceConfig::from_toml_file(path).expect("configs/socialforce_crowd.toml parses");
        assert_eq!(cfg, SocialForceConfig::crowd());
        let search = SocialForceConfig::from_toml_str(
            "[social_force]\nsearch = \"grid\"\n",
            Path::new("<test>"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            search.contains("search") && search.contains("cells"),
            "{search}"
        );
    }

    #[test]
    fn single_precision_needs_the_cell_list() {
        for toml in [
            "[social_force]\nsingle_precision = true\n",
            "[social_force]\nsingle_precision = true\nsearch = \"cells\"\ncutoff_distance = 5.0\n",
            "[social_force]\nsingle_precision = true\nsearch = \"cells\"\npair_force_epsilon = 0.0\n",
            "profile = \"pysocialforce\"\n[social_force]\nsingle_precision = true\nsearch = \"cells\"\n",
        ] {
            let err = SocialForceConfig::from_toml_str(toml, Path::new("<test>"))
                .unwrap_err()
                .to_string();
            assert!(
                err.contains("social_force.single_precision") && err.contains("cells"),
                "{toml}: {err}"
            );
        }
        let ok = "[social_force]\nsingle_precision = true\nsearch = \"cells\"\npair_force_epsilon = 1e-3\n";
        assert!(SocialForceConfig::from_toml_str(ok, Path::new("<test>")).is_ok());
    }

    #[test]
    fn omitted_keys_take_defaults() {
        let cfg = SocialForceConfig::from_toml_str(
            "profile = \"pysocialforce\"\n[scene]\nstep_width = 0.25\n",
            Path::new("<test>"),
        )
        .unwrap();
        assert_eq!(cfg.profile, Profile::PySocialForce);
        assert_eq!(cfg.scene.step_width, 0.25);
        assert_eq!(cfg.scene.agent_radius, 0.35);
        assert_eq!(cfg.social_force, SocialTermConfig::default());
    }

    #[test]
    fn unknown_key_names_key_line_and_file() {
        let err = SocialForceConfig::from_toml_str(
            "[scene]\nstep_width = 0.4\nstep_widht = 0.3\n",
            Path::new("my.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("my.toml"), "{err}");
        assert!(err.contains("step_widht"), "{err}");
        assert!(err.contains("line 3"), "{err}");
    }

    #[test]
    fn out_of_range_value_names_the_field() {
        let err = SocialForceConfig::from_toml_str("[scene]\nstep_width = -1.0\n", Path::new("x"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("scene.step_width"), "{err}");
        assert!(err.contains("-1"), "{err}");
    }

    #[test]
    fn toml_round_trip() {
        let cfg = SocialForceConfig::pysocialforce();
        let back = SocialForceConfig::from_toml_str(&cfg.to_toml_string(), Path::new("x")).unwrap();
        assert_eq!(back, cfg);
    }
}
