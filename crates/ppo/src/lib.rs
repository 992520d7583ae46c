//! `ppo`: the PPO trainer (placeholder while the crate is written).
