//! The policies a user can name (`cargo xtask eval --policy`, `groupnav.evaluate`): a
//! built-in robot (`straight`, `orca`, `social-force`) or `learned=PATH`, a model file whose
//! metadata names its row and says how it acts: by its logits (PPO), by value lookahead
//! (SARL, by the rule its file records) or by its velocity output (SocialNCE's student).

use std::path::Path;
use std::sync::Arc;

use crowdnav::{Action, Env, EnvConfig};
use policy::AttentionNet;
use policy::sail::SailNet;

use crate::acting::shield::{ShieldConfig, Shielded};
use crate::{BuiltIn, Error, Learned, LookaheadRule, Policy, Result, SailPolicy, ValueLookahead};

fn model_error(path: &Path, message: impl std::fmt::Display) -> Error {
    Error::Model {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// A parsed policy name, ready to make one acting policy per trial.
#[derive(Clone)]
pub enum Choice {
    /// A built-in robot.
    BuiltIn(BuiltIn),
    /// An actor-critic acting by its logits (PPO).
    Learned {
        /// The model's row name.
        name: String,
        /// Its file.
        path: std::path::PathBuf,
        /// The network.
        net: Arc<AttentionNet>,
        /// Its parameters, shared by every trial.
        flat: Arc<Vec<f32>>,
    },
    /// A value network acting by lookahead (SARL).
    Lookahead {
        /// The model's row name.
        name: String,
        /// Its file.
        path: std::path::PathBuf,
        /// The network.
        net: Arc<AttentionNet>,
        /// Its parameters.
        flat: Arc<Vec<f32>>,
        /// How it acts (its file's record).
        rule: LookaheadRule,
    },
    /// SocialNCE's student, acting by its velocity output.
    Sail {
        /// The model's row name.
        name: String,
        /// Its file.
        path: std::path::PathBuf,
        /// The network.
        net: Arc<SailNet>,
    },
    /// Another choice behind the safety layer (`NAME+shield`).
    Shielded {
        /// The row name: the inner one's with `+shield`.
        name: String,
        /// The policy behind the shield.
        inner: Box<Choice>,
        /// The shield's parameters.
        shield: ShieldConfig,
    },
}

/// One acting policy made from a [`Choice`].
#[allow(missing_docs)]
pub enum Agent {
    BuiltIn(BuiltIn),
    Learned(Box<Learned>),
    Lookahead(Box<ValueLookahead>),
    Sail(Box<SailPolicy>),
    Shielded(Box<Shielded<Agent>>),
}

impl Policy for Agent {
    fn act(&mut self, env: &Env) -> Action {
        match self {
            Agent::BuiltIn(b) => b.act(env),
            Agent::Learned(l) => l.act(env),
            Agent::Lookahead(l) => l.act(env),
            Agent::Sail(l) => l.act(env),
            Agent::Shielded(l) => l.act(env),
        }
    }

    fn attention(&self) -> Option<&[f32]> {
        match self {
            Agent::BuiltIn(_) | Agent::Sail(_) => None,
            Agent::Learned(l) => l.attention(),
            Agent::Lookahead(l) => l.attention(),
            Agent::Shielded(l) => l.attention(),
        }
    }

    fn attention_rows(&self) -> Option<&crate::acting::AttentionRows> {
        match self {
            Agent::BuiltIn(_) | Agent::Sail(_) => None,
            Agent::Learned(l) => l.attention_rows(),
            Agent::Lookahead(l) => l.attention_rows(),
            Agent::Shielded(l) => l.attention_rows(),
        }
    }

    fn outputs(&self) -> Option<crate::Outputs<'_>> {
        match self {
            Agent::BuiltIn(_) | Agent::Sail(_) => None,
            Agent::Learned(l) => l.outputs(),
            Agent::Lookahead(l) => l.outputs(),
            Agent::Shielded(l) => l.outputs(),
        }
    }
}

impl Choice {
    /// Parses a name; a model must fit `env` (rows, features, actions).
    pub fn parse(name: &str, env: &EnvConfig) -> Result<Self> {
        if let Some((inner, shield)) = split_shield(name)? {
            let inner = Choice::parse(inner, env)?;
            return Ok(Choice::Shielded {
                name: format!("{}+shield", inner.name()),
                inner: Box::new(inner),
                shield,
            });
        }
        if let Some(path) = name.strip_prefix("learned=") {
            let path = Path::new(path);
            let format = policy::sail::file::format_of(path).map_err(|e| model_error(path, e))?;
            if format == policy::sail::file::FORMAT {
                let (net, info) =
                    policy::sail::file::load(path).map_err(|e| model_error(path, e))?;
                if net.config().max_humans < env.humans.n_humans {
                    return Err(model_error(
                        path,
                        format!(
                            "the student reads {} pedestrians, the environment has {}",
                            net.config().max_humans,
                            env.humans.n_humans
                        ),
                    ));
                }
                return Ok(Choice::Sail {
                    name: info.name,
                    path: path.to_path_buf(),
                    net: Arc::new(net),
                });
            }
            let (net, info) = policy::file::load(path).map_err(|e| model_error(path, e))?;
            let wants = crate::acting::learned::layout(net.config());
            if crowdnav::InputLayout::parse(
                &info.observation,
                net.config().max_humans,
                net.config().max_walls,
            ) != Some(wants)
            {
                return Err(model_error(
                    path,
                    format!(
                        "the model reads the input `{}`, which this evaluation cannot build for its network (it builds `{}`)",
                        info.observation,
                        wants.name()
                    ),
                ));
            }
            if let Err(why) = crate::acting::learned::check_fits(net.config(), env) {
                return Err(model_error(path, why));
            }
            let flat = Arc::new(net.flat().map_err(|e| model_error(path, e))?);
            let acting = &info.extra["acting"];
            if acting["kind"].as_str() == Some("value-lookahead") {
                // It acts by the rule it was trained with, never by `env`'s reward.
                let rule = LookaheadRule::from_metadata(&info.extra)
                    .map_err(|why| model_error(path, why))?;
                return Ok(Choice::Lookahead {
                    name: info.name,
                    path: path.to_path_buf(),
                    net: Arc::new(net),
                    flat,
                    rule,
                });
            }
            return Ok(Choice::Learned {
                name: info.name,
                path: path.to_path_buf(),
                net: Arc::new(net),
                flat,
            });
        }
        Ok(Choice::BuiltIn(BuiltIn::parse(name)?))
    }

    /// Whether this policy can see every pedestrian of `env` (a setting's config): a model
    /// must read as many rows as the setting writes, a student at least as many
    /// pedestrians as it has. The error names the model, the rows and the pedestrians.
    pub fn check_fits(&self, env: &EnvConfig) -> Result<()> {
        let misfit = |path: &Path, rows: usize| Error::Model {
            path: path.to_path_buf(),
            message: format!(
                "the model reads {rows} pedestrian rows; the setting has {} pedestrians ({} rows), so some would never be seen",
                env.humans.n_humans, env.humans.max_humans
            ),
        };
        if env.has_walls()
            && !self.sees_walls()
            && let Some(path) = self.model_path()
        {
            return Err(Error::Model {
                path: path.to_path_buf(),
                message: format!(
                    "the model cannot see walls (it reads one row per pedestrian and nothing else) and this scene has {} of them; run a built-in robot here, or a wall-aware model",
                    env.scene.walls.len()
                ),
            });
        }
        match self {
            Choice::BuiltIn(_) => Ok(()),
            Choice::Shielded { inner, .. } => inner.check_fits(env),
            Choice::Learned { net, path, .. } | Choice::Lookahead { net, path, .. } => {
                crate::acting::learned::check_fits(net.config(), env)
                    .map_err(|_| misfit(path, net.config().max_humans))
            }
            Choice::Sail { net, path, .. } => {
                if net.config().max_humans < env.humans.n_humans {
                    Err(misfit(path, net.config().max_humans))
                } else {
                    Ok(())
                }
            }
        }
    }

    /// Whether the policy sees walls: every built-in robot, and a wall-aware network.
    pub fn sees_walls(&self) -> bool {
        match self {
            Choice::BuiltIn(_) => true,
            Choice::Shielded { inner, .. } => inner.sees_walls(),
            Choice::Learned { net, .. } | Choice::Lookahead { net, .. } => {
                net.config().sees_walls()
            }
            Choice::Sail { .. } => false,
        }
    }

    /// The model file behind a learned choice (`None` for a built-in robot).
    pub fn model_path(&self) -> Option<&Path> {
        match self {
            Choice::BuiltIn(_) => None,
            Choice::Shielded { inner, .. } => inner.model_path(),
            Choice::Learned { path, .. }
            | Choice::Lookahead { path, .. }
            | Choice::Sail { path, .. } => Some(path),
        }
    }

    /// The row name: the built-in's, or the model's metadata name.
    pub fn name(&self) -> &str {
        match self {
            Choice::BuiltIn(b) => b.name(),
            Choice::Learned { name, .. }
            | Choice::Lookahead { name, .. }
            | Choice::Sail { name, .. }
            | Choice::Shielded { name, .. } => name,
        }
    }

    /// A fresh acting policy.
    pub fn make(&self) -> Agent {
        match self {
            Choice::BuiltIn(b) => Agent::BuiltIn(*b),
            Choice::Learned { net, flat, .. } => {
                Agent::Learned(Box::new(Learned::with_flat(net.clone(), flat.clone())))
            }
            Choice::Lookahead {
                net, flat, rule, ..
            } => Agent::Lookahead(Box::new(ValueLookahead::new(
                net.clone(),
                flat.clone(),
                rule.clone(),
            ))),
            Choice::Sail { net, .. } => Agent::Sail(Box::new(SailPolicy::new(net.clone()))),
            Choice::Shielded { inner, shield, .. } => {
                Agent::Shielded(Box::new(Shielded::new(inner.make(), *shield)))
            }
        }
    }

    /// The choice behind any shield.
    pub fn unshielded(&self) -> &Choice {
        match self {
            Choice::Shielded { inner, .. } => inner.unshielded(),
            other => other,
        }
    }
}

/// `NAME+shield` or `NAME+shield=HORIZON,MARGIN` (seconds, metres): the inner name and the
/// shield; `None` for a name without one.
fn split_shield(name: &str) -> Result<Option<(&str, ShieldConfig)>> {
    let Some(at) = name.rfind("+shield") else {
        return Ok(None);
    };
    let (inner, rest) = (&name[..at], &name[at + "+shield".len()..]);
    let bad = |why: String| Error::UnknownPolicy {
        name: format!("{name} ({why})"),
    };
    let shield = match rest {
        "" => ShieldConfig::default(),
        _ => {
            let params = rest
                .strip_prefix('=')
                .ok_or_else(|| bad("expected +shield or +shield=HORIZON,MARGIN".to_owned()))?;
            let (h, m) = params
                .split_once(',')
                .ok_or_else(|| bad("expected +shield=HORIZON,MARGIN".to_owned()))?;
            let num = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .map_err(|_| bad(format!("`{s}` is not a number")))
            };
            ShieldConfig {
                horizon: num(h)?,
                margin: num(m)?,
            }
        }
    };
    shield.validate().map_err(bad)?;
    Ok(Some((inner, shield)))
}
