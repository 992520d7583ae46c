//! The environment's configuration: scenario, grouping, robot, actions and reward, one TOML
//! table each; `configs/crowdnav.toml` equals [`EnvConfig::default`] (tested).

use std::path::Path;

use serde::{Deserialize, Serialize};
use socialforce::SocialForceConfig;

use crate::scripted::ScenarioSpec;
use crate::walls::WallConfig;
use crate::{Error, Real, Result};

/// Where pedestrians start and go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioKind {
    /// Starts on a circle, goals at the antipode (the paper's setting).
    CircleCrossing,
    /// Starts on one side of a square, goals on the other.
    SquareCrossing,
}

/// How pedestrians are grouped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Grouping {
    /// One group holding every pedestrian (the paper's "single").
    Single,
    /// Group sizes drawn as Poisson(λ) + 1 until the pedestrians are used up (the paper's
    /// "stochastic").
    Stochastic,
    /// Every pedestrian alone (no group forces, no group space).
    None,
}

/// How pedestrians move from one environment step to the next (see `docs/environment.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dynamics {
    /// One persistent social force simulation stepped by `scene.time_step`: pedestrians keep
    /// their velocity from step to step and start at their preferred speed.
    Persistent,
    /// The authors' update (SocialGroupNav's `CentralizedSocialForce`): every step a fresh
    /// simulation of one `socialforce.scene.step_width` step (PySocialForce's 0.4 s) starts
    /// from each agent's preferred velocity (the vector to its goal, unit length beyond 1 m;
    /// the visible robot last, likewise); each pedestrian's new velocity moves it by
    /// `scene.time_step`. No velocity memory; pedestrians start at rest.
    #[serde(rename = "socialgroupnav")]
    SocialGroupNav,
}

/// Where group members start and go (see `docs/environment.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// A formation around each group's centre, at least `scene.min_separation` apart, kept
    /// at the goal: every member has its own goal at the antipode (circle) or on the other
    /// side (square).
    Formation,
    /// The authors' placement: members start one after another from the group's centre,
    /// each nudged by random steps of one pedestrian radius until it is
    /// `scene.min_separation` clear of the robot and of everyone placed (the nudged position
    /// carries over to the next member); all members share one goal, `-scene.far_goal_scale
    /// x centre` in circle crossing (far away, never reached), the drawn goal point in square
    /// crossing.
    #[serde(rename = "socialgroupnav")]
    SocialGroupNav,
}

/// When the robot and a pedestrian collide during a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionTest {
    /// Their discs overlap at some instant of the step, both moving as they really do
    /// (the default: the pedestrian's motion is its new velocity).
    Swept,
    /// CrowdNav's and SocialGroupNav's test: the same swept test, but with the pedestrian
    /// moving at its velocity from the start of the step (zero on the first step of the
    /// authors' world, where pedestrians start at rest), not the one it really moves with.
    StartVelocity,
}

/// How the five speeds of the discrete action space are spaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedSpacing {
    /// Evenly from `min_speed` to v_pref (the paper: 0.2 to 1.0 m/s).
    Linear,
    /// CrowdNav's `(exp((i+1)/n) − 1)/(e − 1) · v_pref` (0.129 … 1.0 m/s).
    Exponential,
}

/// Full environment configuration (default: `configs/crowdnav.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// Scenario and episode timing.
    pub scene: SceneConfig,
    /// Pedestrians and their grouping.
    pub humans: HumanConfig,
    /// The robot.
    pub robot: RobotConfig,
    /// The discrete action space.
    pub actions: ActionConfig,
    /// The reward of the paper's Eq. (1).
    pub reward: RewardConfig,
    /// The pedestrian simulator (its `scene.step_width` is replaced by `scene.time_step`).
    pub socialforce: SocialForceConfig,
    /// A scripted scene (`configs/scenarios/NAME.toml`): where the robot and the pedestrians
    /// start and go, replacing `scene.kind`'s crossing (default: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scenario: Option<ScenarioSpec>,
}

/// Scenario and timing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneConfig {
    /// Scenario kind (default: `circle_crossing`).
    pub kind: ScenarioKind,
    /// Radius of the crossing circle in m (default: 4).
    pub circle_radius: Real,
    /// Side of the crossing square in m (default: 10).
    pub square_width: Real,
    /// Environment step in s (default: 0.25).
    pub time_step: Real,
    /// Episode length limit in s (default: 25).
    pub time_limit: Real,
    /// Smallest centre distance in m between any two agents' starts, and between any two
    /// goals, when a scene is sampled (default: 0.8 = two radii + 0.2 m discomfort, CrowdNav's
    /// bound).
    pub min_separation: Real,
    /// Where group members start and go (default: `formation`).
    pub layout: Layout,
    /// Circle crossing with the `socialgroupnav` layout: a group's goal is this many times its
    /// centre, through the origin (default: 100, the authors' value).
    pub far_goal_scale: Real,
    /// Walls, `[[scene.walls]]` polylines (default: none, the paper's open plane).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<WallConfig>,
}

impl Default for SceneConfig {
    fn default() -> Self {
        Self {
            kind: ScenarioKind::CircleCrossing,
            circle_radius: 4.0,
            square_width: 10.0,
            time_step: 0.25,
            time_limit: 25.0,
            min_separation: 0.8,
            layout: Layout::Formation,
            far_goal_scale: 100.0,
            walls: Vec::new(),
        }
    }
}

/// Pedestrians.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HumanConfig {
    /// Number of pedestrians (default: 5).
    pub n_humans: usize,
    /// Observation rows: pedestrians are padded to this many (default: 10).
    pub max_humans: usize,
    /// Grouping (default: `stochastic`).
    pub grouping: Grouping,
    /// λ of the Poisson group-size draw (default: 1.2).
    pub poisson_lambda: Real,
    /// Radius in m (default: 0.3).
    pub radius: Real,
    /// Preferred speed in m/s (default: 1.0; the `socialgroupnav` dynamics always use the
    /// authors' unit preferred velocity).
    pub v_pref: Real,
    /// How pedestrians move (default: `persistent`).
    pub dynamics: Dynamics,
}

impl Default for HumanConfig {
    fn default() -> Self {
        Self {
            n_humans: 5,
            max_humans: 10,
            grouping: Grouping::Stochastic,
            poisson_lambda: 1.2,
            radius: 0.3,
            v_pref: 1.0,
            dynamics: Dynamics::Persistent,
        }
    }
}

/// The robot: a holonomic disc.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Radius in m (default: 0.3).
    pub radius: Real,
    /// Preferred (and maximum) speed in m/s (default: 1.0).
    pub v_pref: Real,
    /// Whether pedestrians see the robot, i.e. whether it exerts social force on them
    /// (default: true, as in the authors' environment).
    pub visible: bool,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            radius: 0.3,
            v_pref: 1.0,
            visible: true,
        }
    }
}

/// The discrete action space: stop, plus headings × speeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActionConfig {
    /// Number of speeds (default: 5).
    pub speed_samples: usize,
    /// Number of headings evenly spaced over [0, 2π) (default: 16).
    pub rotation_samples: usize,
    /// Spacing of the speeds (default: `linear`).
    pub spacing: SpeedSpacing,
    /// Lowest speed in m/s of the linear spacing (default: 0.2).
    pub min_speed: Real,
}

impl Default for ActionConfig {
    fn default() -> Self {
        Self {
            speed_samples: 5,
            rotation_samples: 16,
            spacing: SpeedSpacing::Linear,
            min_speed: 0.2,
        }
    }
}

/// The paper's reward, Eq. (1); every constant is here.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// C_prog: per metre of progress towards the goal (default: 0.1).
    pub progress: Real,
    /// C_goal: on reaching the goal (default: 1.0).
    pub goal: Real,
    /// C_disc: per metre inside the discomfort distance, per pedestrian (default: 0.5).
    pub discomfort: Real,
    /// C_coll: per pedestrian closer than d_coll (default: 0.25).
    pub collision: Real,
    /// C_group: per group whose convex hull is closer than d_group (default: 0.25; 0 gives
    /// the group-unaware control).
    pub group: Real,
    /// d_coll: centre distance in m of a collision, and of reaching the goal (default: 0.6).
    pub d_coll: Real,
    /// d_disc: centre distance in m below which a pedestrian is uncomfortable (default: 0.8).
    pub d_disc: Real,
    /// d_group: distance in m from a group's convex hull (of its members' centres) below
    /// which C_group applies (default: 0.6, Eq. (1)'s d_coll; the authors' code penalises
    /// the hull of the members' discs, about 0.3, `docs/environment.md`).
    pub d_group: Real,
    /// The collision test (default: `swept`; `start_velocity` is the authors', see
    /// `docs/environment.md`).
    pub collision_test: CollisionTest,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            progress: 0.1,
            goal: 1.0,
            discomfort: 0.5,
            collision: 0.25,
            group: 0.25,
            d_coll: 0.6,
            d_disc: 0.8,
            d_group: 0.6,
            collision_test: CollisionTest::Swept,
        }
    }
}

impl EnvConfig {
    /// The paper's world (`configs/paper.toml`): the authors' pedestrian update and
    /// placement on PySocialForce 1.1.2's formulas (evaluated with vector math, which the
    /// golden test bounds), everything else the default.
    pub fn paper() -> Self {
        let mut cfg = Self::default();
        cfg.humans.dynamics = Dynamics::SocialGroupNav;
        cfg.scene.layout = Layout::SocialGroupNav;
        cfg.socialforce.profile = socialforce::Profile::PySocialForce;
        cfg.socialforce.social_force.vector_math = true;
        cfg
    }

    /// Parses, [`resolve`](Self::resolve)s and validates a TOML document; `origin` names it
    /// in errors.
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<Self> {
        let cfg: Self =
            groupnav_files::parse_config(text, origin, |_: &Self, _| Ok::<_, Error>(()))?;
        cfg.resolved_in(origin)
    }

    /// Reads, [`resolve`](Self::resolve)s and validates a TOML file.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let cfg: Self = groupnav_files::load_config(path, |_: &Self, _| Ok::<_, Error>(()))?;
        cfg.resolved_in(path)
    }

    fn resolved_in(mut self, origin: &Path) -> Result<Self> {
        let in_file = |e: Error| Error::InFile {
            path: origin.to_path_buf(),
            source: Box::new(e),
        };
        self.resolve();
        self.validate().map_err(in_file)?;
        Ok(self)
    }

    /// With a `[scenario]`: sets `humans.n_humans` to its pedestrian slots (the sum of its
    /// entries' counts) and raises `humans.max_humans` to at least that. Loading a file does
    /// this; a config built in code calls it before use.
    pub fn resolve(&mut self) {
        if let Some(spec) = &self.scenario {
            let n = spec.total_slots(&self.scene.walls);
            self.humans.n_humans = n.max(1);
            self.humans.max_humans = self.humans.max_humans.max(n);
        }
    }

    /// Whether the scene has walls.
    pub fn has_walls(&self) -> bool {
        !self.scene.walls.is_empty()
    }

    /// The simulator configuration the environment runs: `socialforce` with its step set to
    /// the environment's time step (`persistent` dynamics), or as given (`socialgroupnav`
    /// dynamics, whose one-step simulations run PySocialForce's own step width).
    pub fn sim_config(&self) -> SocialForceConfig {
        let mut cfg = self.socialforce.clone();
        if self.humans.dynamics == Dynamics::Persistent {
            cfg.scene.step_width = self.scene.time_step;
        }
        cfg
    }

    /// Checks every value, naming the first field out of range.
    pub fn validate(&self) -> Result<()> {
        let s = &self.scene;
        positive("scene.circle_radius", s.circle_radius)?;
        positive("scene.square_width", s.square_width)?;
        positive("scene.time_step", s.time_step)?;
        positive("scene.time_limit", s.time_limit)?;
        non_negative("scene.min_separation", s.min_separation)?;
        positive("scene.far_goal_scale", s.far_goal_scale)?;
        let h = &self.humans;
        if h.n_humans == 0 {
            return Err(invalid("humans.n_humans", 0.0, "must be at least 1"));
        }
        if h.max_humans < h.n_humans {
            return Err(invalid(
                "humans.max_humans",
                h.max_humans as Real,
                &format!("must be >= humans.n_humans ({})", h.n_humans),
            ));
        }
        positive("humans.poisson_lambda", h.poisson_lambda)?;
        positive("humans.radius", h.radius)?;
        non_negative("humans.v_pref", h.v_pref)?;
        positive("robot.radius", self.robot.radius)?;
        positive("robot.v_pref", self.robot.v_pref)?;
        let a = &self.actions;
        if a.speed_samples == 0 || a.rotation_samples == 0 {
            return Err(invalid(
                "actions.speed_samples",
                a.speed_samples as Real,
                "speeds and rotations must be >= 1",
            ));
        }
        non_negative("actions.min_speed", a.min_speed)?;
        let r = &self.reward;
        for (field, v) in [
            ("reward.progress", r.progress),
            ("reward.goal", r.goal),
            ("reward.discomfort", r.discomfort),
            ("reward.collision", r.collision),
            ("reward.group", r.group),
        ] {
            if !v.is_finite() {
                return Err(invalid(field, v, "must be finite"));
            }
        }
        positive("reward.d_coll", r.d_coll)?;
        positive("reward.d_group", r.d_group)?;
        if r.d_disc.is_nan() || r.d_disc < r.d_coll {
            return Err(invalid(
                "reward.d_disc",
                r.d_disc,
                "must be >= reward.d_coll",
            ));
        }
        for (w, wall) in s.walls.iter().enumerate() {
            if let Some(problem) = wall.problem() {
                return Err(Error::Scenario {
                    field: format!("scene.walls[{w}]"),
                    message: problem,
                });
            }
        }
        if !s.walls.is_empty() {
            let segments: Vec<_> = s.walls.iter().flat_map(|w| w.segments()).collect();
            let resolution = self.sim_config().scene.resolution;
            if let Err(e) = socialforce::check_obstacles(&segments, resolution) {
                return Err(Error::Scenario {
                    field: "scene.walls".to_owned(),
                    message: e.to_string(),
                });
            }
        }
        if let Some(spec) = &self.scenario {
            self.sim_config().validate()?;
            return crate::scripted::check_scenario(self, spec);
        }
        // Room on the start circle: every agent needs min_separation of arc.
        if s.kind == ScenarioKind::CircleCrossing {
            let room =
                (std::f64::consts::TAU * s.circle_radius / s.min_separation.max(1e-9)).floor();
            if (h.n_humans + 1) as Real > room {
                return Err(invalid(
                    "humans.n_humans",
                    h.n_humans as Real,
                    &format!(
                        "more pedestrians than fit on a circle of radius {} m at {} m apart",
                        s.circle_radius, s.min_separation
                    ),
                ));
            }
        }
        self.sim_config().validate()?;
        Ok(())
    }
}

fn invalid(field: &'static str, value: Real, expected: &str) -> Error {
    Error::InvalidConfig {
        field,
        value,
        expected: expected.to_owned(),
    }
}

fn positive(field: &'static str, value: Real) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, value, "must be finite and > 0"))
    }
}

fn non_negative(field: &'static str, value: Real) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, value, "must be finite and >= 0"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_config_equals_default() {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../configs/crowdnav.toml"
        ));
        assert_eq!(
            EnvConfig::from_toml_file(path).unwrap(),
            EnvConfig::default()
        );
    }

    #[test]
    fn paper_config_selects_the_authors_world() {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../configs/paper.toml"
        ));
        let cfg = EnvConfig::from_toml_file(path).unwrap();
        let mut want = EnvConfig::paper();
        assert_eq!(cfg, want);
        // Everything but the pedestrians' world is the default's.
        want.humans.dynamics = Dynamics::Persistent;
        want.scene.layout = Layout::Formation;
        want.socialforce.profile = socialforce::Profile::Corrected;
        want.socialforce.social_force.vector_math = false;
        assert_eq!(want, EnvConfig::default());
        assert_eq!(cfg.sim_config().scene.step_width, 0.4);
    }

    #[test]
    fn bad_values_name_their_field() {
        let check = |text: &str, field: &str| {
            let err = EnvConfig::from_toml_str(text, Path::new("env.toml"))
                .unwrap_err()
                .to_string();
            assert!(err.contains(field), "{err}");
        };
        check("[robot]\nradius = -0.3\n", "robot.radius");
        check("[humans]\nn_humans = 0\n", "humans.n_humans");
        check(
            "[humans]\nn_humans = 60\nmax_humans = 60\n",
            "more pedestrians than fit",
        );
        check("[reward]\nd_disc = 0.5\n", "reward.d_disc");
        check("[reward]\nd_group = 0.0\n", "reward.d_group");
        check("[reward]\nprogres = 0.1\n", "progres");
        check("[scene]\nfar_goal_scale = -1.0\n", "scene.far_goal_scale");
        check("[humans]\ndynamics = \"fresh\"\n", "dynamics");
    }
}
