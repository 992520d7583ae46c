//! The scenario suite's names: `configs/scenarios/NAME.toml` for each (the files are read
//! from the checkout, or from the copies `groupnav-py` embeds). See `docs/scenarios.md`.

/// Francis et al. 2023's scenarios (Fig. 7), in its order.
pub const FRANCIS: [&str; 18] = [
    "frontal_approach",
    "pedestrian_obstruction",
    "pedestrian_overtaking",
    "robot_overtaking",
    "down_path",
    "intersection",
    "blind_corner",
    "narrow_hallway",
    "narrow_doorway",
    "entering_room",
    "exiting_room",
    "join_group",
    "leave_group",
    "crowd_navigation",
    "parallel_traffic",
    "perpendicular_traffic",
    "circular_crossing",
    "robot_crowding",
];

/// groupnav's group stressors.
pub const GROUP_STRESSORS: [&str; 5] = [
    "group_in_corridor",
    "group_at_doorway",
    "standing_group_hallway",
    "group_t_junction",
    "groups_in_plaza",
];

/// Every scenario of the suite: Francis et al.'s, then the group stressors.
pub fn names() -> impl Iterator<Item = &'static str> {
    FRANCIS.iter().chain(&GROUP_STRESSORS).copied()
}

/// The file of scenario `name` under a checkout's `configs/` directory.
pub fn path(configs: &std::path::Path, name: &str) -> std::path::PathBuf {
    configs.join("scenarios").join(format!("{name}.toml"))
}
