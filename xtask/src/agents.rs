//! The policies a command line can name: a built-in robot (`straight`, `orca`,
//! `social-force`) or `learned=PATH`, a model file whose metadata names its row.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use crowdnav::{Action, Env, EnvConfig};
use eval::{BuiltIn, Learned, Policy};
use policy::Network;

/// A parsed `--policy` value.
#[derive(Clone)]
pub(crate) enum Choice {
    BuiltIn(BuiltIn),
    Learned {
        name: String,
        net: Arc<Network>,
        flat: Arc<Vec<f32>>,
    },
}

/// One acting policy made from a [`Choice`].
pub(crate) enum Agent {
    BuiltIn(BuiltIn),
    Learned(Box<Learned>),
}

impl Policy for Agent {
    fn act(&mut self, env: &Env) -> Action {
        match self {
            Agent::BuiltIn(b) => b.act(env),
            Agent::Learned(l) => l.act(env),
        }
    }

    fn attention(&self) -> Option<&[f32]> {
        match self {
            Agent::BuiltIn(_) => None,
            Agent::Learned(l) => l.attention(),
        }
    }
}

impl Choice {
    /// Parses a name; a model must fit `env` (rows, features, actions).
    pub(crate) fn parse(name: &str, env: &EnvConfig) -> Result<Self> {
        if let Some(path) = name.strip_prefix("learned=") {
            let path = Path::new(path);
            let (net, info) = policy::file::load(path)?;
            if let Err(why) = eval::learned::check_fits(net.config(), env) {
                bail!("model file {}: {why}", path.display());
            }
            let flat = Arc::new(net.flat()?);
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
            Choice::Learned { name, .. } => name,
        }
    }

    /// A fresh acting policy.
    pub(crate) fn make(&self) -> Agent {
        match self {
            Choice::BuiltIn(b) => Agent::BuiltIn(*b),
            Choice::Learned { net, flat, .. } => {
                Agent::Learned(Box::new(Learned::with_flat(net.clone(), flat.clone())))
            }
        }
    }
}
