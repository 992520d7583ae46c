//! The policies a command line can name: a built-in robot (`straight`, `orca`,
//! `social-force`) or `learned=PATH`, a model file whose metadata names its row and says how
//! it acts: by its logits (PPO), by value lookahead (SARL) or by its velocity output
//! (SocialNCE's student).

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use crowdnav::{Action, Env, EnvConfig};
use eval::{BuiltIn, Learned, Policy, SailPolicy, ValueLookahead};
use policy::Network;
use policy::sail::SailNet;

/// A parsed `--policy` value.
#[derive(Clone)]
pub(crate) enum Choice {
    BuiltIn(BuiltIn),
    Learned {
        name: String,
        net: Arc<Network>,
        flat: Arc<Vec<f32>>,
    },
    Lookahead {
        name: String,
        net: Arc<Network>,
        flat: Arc<Vec<f32>>,
        rule: eval::LookaheadRule,
    },
    Sail {
        name: String,
        net: Arc<SailNet>,
    },
}

/// One acting policy made from a [`Choice`].
pub(crate) enum Agent {
    BuiltIn(BuiltIn),
    Learned(Box<Learned>),
    Lookahead(Box<ValueLookahead>),
    Sail(Box<SailPolicy>),
}

impl Policy for Agent {
    fn act(&mut self, env: &Env) -> Action {
        match self {
            Agent::BuiltIn(b) => b.act(env),
            Agent::Learned(l) => l.act(env),
            Agent::Lookahead(l) => l.act(env),
            Agent::Sail(l) => l.act(env),
        }
    }

    fn attention(&self) -> Option<&[f32]> {
        match self {
            Agent::BuiltIn(_) | Agent::Sail(_) => None,
            Agent::Learned(l) => l.attention(),
            Agent::Lookahead(l) => l.attention(),
        }
    }
}

impl Choice {
    /// Parses a name; a model must fit `env` (rows, features, actions).
    pub(crate) fn parse(name: &str, env: &EnvConfig) -> Result<Self> {
        if let Some(path) = name.strip_prefix("learned=") {
            let path = Path::new(path);
            if policy::sail_file::format_of(path)? == policy::sail_file::FORMAT {
                let (net, info) = policy::sail_file::load(path)?;
                if net.config().max_humans < env.humans.n_humans {
                    bail!(
                        "model file {}: the student reads {} pedestrians, the environment has {}",
                        path.display(),
                        net.config().max_humans,
                        env.humans.n_humans
                    );
                }
                return Ok(Choice::Sail {
                    name: info.name,
                    net: Arc::new(net),
                });
            }
            let (net, info) = policy::file::load(path)?;
            if let Err(why) = eval::learned::check_fits(net.config(), env) {
                bail!("model file {}: {why}", path.display());
            }
            let flat = Arc::new(net.flat()?);
            let acting = &info.extra["acting"];
            if acting["kind"].as_str() == Some("value-lookahead") {
                // It acts by the rule it was trained with, never by `env`'s reward.
                let rule = eval::LookaheadRule::from_metadata(&info.extra)
                    .map_err(|why| anyhow::anyhow!("model file {}: {why}", path.display()))?;
                return Ok(Choice::Lookahead {
                    name: info.name,
                    net: Arc::new(net),
                    flat,
                    rule,
                });
            }
            return Ok(Choice::Learned {
                name: info.name,
                net: Arc::new(net),
                flat,
            });
        }
        Ok(Choice::BuiltIn(
            BuiltIn::parse(name).with_context(|| format!("--policy {name}"))?,
        ))
    }

    /// The row name: the built-in's, or the model's metadata name.
    pub(crate) fn name(&self) -> &str {
        match self {
            Choice::BuiltIn(b) => b.name(),
            Choice::Learned { name, .. }
            | Choice::Lookahead { name, .. }
            | Choice::Sail { name, .. } => name,
        }
    }

    /// A fresh acting policy.
    pub(crate) fn make(&self) -> Agent {
        match self {
            Choice::BuiltIn(b) => Agent::BuiltIn(*b),
            Choice::Learned { net, flat, .. } => {
                Agent::Learned(Box::new(Learned::with_flat(net.clone(), flat.clone())))
            }
            Choice::Lookahead { net, flat, rule, .. } => Agent::Lookahead(Box::new(
                ValueLookahead::new(net.clone(), flat.clone(), rule.clone()),
            )),
            Choice::Sail { net, .. } => Agent::Sail(Box::new(SailPolicy::new(net.clone()))),
        }
    }
}
