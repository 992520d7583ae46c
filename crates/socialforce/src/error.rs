//! The crate's error type: everything that construction or configuration can reject.

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why a simulation could not be built or a configuration not be read.
///
/// Stepping never fails: every input is checked once, here.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An agent's field is NaN or infinite.
    #[error("agent {agent}: {field} is not finite ({value:?})")]
    NonFiniteAgent {
        /// Index of the agent.
        agent: usize,
        /// `position`, `velocity`, `goal` or `preferred_speed`.
        field: &'static str,
        /// The offending value, as written.
        value: String,
    },
    /// An agent's preferred speed is negative.
    #[error("agent {agent}: preferred_speed must be >= 0, got {value}")]
    NegativeSpeed {
        /// Index of the agent.
        agent: usize,
        /// The value given.
        value: crate::Real,
    },
    /// A group lists an agent index that does not exist.
    #[error("group {group}: agent index {agent} is out of range (there are {n_agents} agents)")]
    GroupIndexOutOfRange {
        /// Index of the group.
        group: usize,
        /// The index it lists.
        agent: usize,
        /// Number of agents in the scene.
        n_agents: usize,
    },
    /// A group lists the same agent twice.
    #[error("group {group}: agent {agent} is listed more than once")]
    GroupRepeatedAgent {
        /// Index of the group.
        group: usize,
        /// The repeated agent.
        agent: usize,
    },
    /// An agent index that does not exist.
    #[error("agent index {agent} is out of range (there are {n_agents} agents)")]
    AgentOutOfRange {
        /// The index given.
        agent: usize,
        /// Number of agents.
        n_agents: usize,
    },
    /// State arrays of the wrong length.
    #[error("{field}: {got} values for {n_agents} agents")]
    WrongLength {
        /// `positions` or `velocities`.
        field: &'static str,
        /// Values given.
        got: usize,
        /// Agents in the simulation.
        n_agents: usize,
    },
    /// A group has no member.
    #[error("group {group} is empty")]
    EmptyGroup {
        /// Index of the group.
        group: usize,
    },
    /// An obstacle segment has zero length or a non-finite end.
    #[error("obstacle {obstacle}: {reason}")]
    BadObstacle {
        /// Index of the obstacle.
        obstacle: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A configuration value is out of its range.
    #[error("config field `{field}` = {value}: {expected}")]
    InvalidConfig {
        /// Dotted path of the field, e.g. `scene.step_width`.
        field: &'static str,
        /// The value given.
        value: crate::Real,
        /// What it should be.
        expected: &'static str,
    },
    /// A configuration value that its other values rule out.
    #[error("config field `{field}`: {reason}")]
    ConfigConflict {
        /// Dotted path of the field, e.g. `social_force.single_precision`.
        field: &'static str,
        /// Why, and what it needs.
        reason: &'static str,
    },
    /// A replay scenario (PySocialForce golden format) is malformed.
    #[error("scenario field `{field}`: {reason}")]
    BadScenario {
        /// Where in the scenario, e.g. `inputs.initial_state[3]`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A configuration file could not be read, or is not valid TOML for this config (the
    /// message names the file, line, column and key).
    #[error(transparent)]
    Config(#[from] groupnav_files::ConfigError),
}
