//! Acting: every kind of policy behind one [`Policy`] trait, in one room. The built-in
//! robots ([`BuiltIn`]: `straight`, ORCA and the social-force robot of `crowdnav::policies`),
//! the actor-critic acting by the argmax of its logits ([`learned`]), SARL's one-step value
//! lookahead by the rule its model file records ([`lookahead`]) and SocialNCE's student
//! acting by its velocity output ([`sail`]), any of them behind the safety layer
//! ([`shield`], `NAME+shield`); [`Choice`] parses a policy's name or model file and makes
//! one [`Agent`] per trial. The harness (`runner`), the trainers'
//! validations and the Python policy all act through here.

pub mod choice;
pub mod learned;
pub mod lookahead;
pub mod sail;
pub mod shield;

use crowdnav::{Action, Env};

use crate::{Error, Result};

pub use choice::{Agent, Choice};

/// A robot controller.
pub trait Policy: Send {
    /// The action for the environment's current state.
    fn act(&mut self, env: &Env) -> Action;

    /// The attention weight of each pedestrian slot behind the last action, for policies
    /// that have one (recorded in [`crate::Trial::attention`]).
    fn attention(&self) -> Option<&[f32]> {
        None
    }

    /// Whom the attention's rows hold, for policies whose rows are not the present
    /// pedestrians in index order (a wall-aware network: the nearest pedestrians, then
    /// wall pieces); `None`: the present pedestrians in order.
    fn attention_rows(&self) -> Option<&AttentionRows> {
        None
    }

    /// What the policy computed for the last action (recorded in [`crate::Trial::logits`] or
    /// [`crate::Trial::action_values`] when asked for).
    fn outputs(&self) -> Option<Outputs<'_>> {
        None
    }
}

/// Whom a network's attention rows held behind one action: the pedestrian of each
/// pedestrian row (by index), then the wall piece of each wall row (its two ends).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AttentionRows {
    /// Pedestrian index per real pedestrian row.
    pub people: Vec<usize>,
    /// The index of the first wall row (the network's pedestrian rows come first).
    pub first_wall_row: usize,
    /// The wall piece per real wall row (world frame).
    pub walls: Vec<[crowdnav::Vec2; 2]>,
}

/// A policy's outputs behind one action.
#[derive(Debug, Clone, Copy)]
pub enum Outputs<'a> {
    /// An actor-critic's logits.
    Logits(&'a [f32]),
    /// A value lookahead's value of every action.
    Values(&'a [f64]),
}

/// The non-learned policies of `crowdnav::policies`, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum BuiltIn {
    /// Straight to the goal at the preferred speed.
    Straight,
    /// ORCA (RVO2).
    Orca,
    /// The robot walks like a social-force pedestrian.
    SocialForce,
}

impl BuiltIn {
    /// Parses `straight`, `orca` or `social-force`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "straight" => Ok(Self::Straight),
            "orca" => Ok(Self::Orca),
            "social-force" | "social_force" | "sf" => Ok(Self::SocialForce),
            _ => Err(Error::UnknownPolicy {
                name: name.to_owned(),
            }),
        }
    }

    /// The name used in tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Straight => "straight",
            Self::Orca => "orca",
            Self::SocialForce => "social-force",
        }
    }
}

impl Policy for BuiltIn {
    fn act(&mut self, env: &Env) -> Action {
        match self {
            Self::Straight => crowdnav::policies::straight(env),
            Self::Orca => crowdnav::policies::orca(env),
            Self::SocialForce => crowdnav::policies::social_force(env),
        }
    }
}
