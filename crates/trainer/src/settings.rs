//! The training settings of a config (`world.settings`, e.g. `single/5`) as environment
//! configs, checked once for every trainer.

use crowdnav::EnvConfig;
use policy::NetConfig;

use crate::{Error, Result};

/// One environment config per setting name: `base` (the world with the trainer's reward
/// and actions already set) with `net.max_humans` observation rows. Every name is parsed,
/// every config validated, and the network must read exactly the rows and actions of each
/// (errors name `world.settings`, `net.max_humans` or `net`).
pub fn setting_configs(
    settings: &[String],
    net: &NetConfig,
    base: &EnvConfig,
) -> Result<Vec<EnvConfig>> {
    let field = |path: &str, message: String| Error::Config {
        path: path.into(),
        message,
    };
    let mut base = base.clone();
    base.humans.max_humans = net.max_humans;
    settings
        .iter()
        .map(|s| {
            let setting = eval::Setting::parse(s).map_err(|why| field("world.settings", why))?;
            let c = setting.config(&base);
            if c.humans.max_humans != net.max_humans && !net.sees_walls() {
                return Err(field(
                    "net.max_humans",
                    format!(
                        "= {} rows, but setting {s} has {} pedestrians",
                        net.max_humans, setting.n_humans
                    ),
                ));
            }
            c.validate()?;
            eval::acting::learned::layout(net)
                .check_fits(net.row_features, net.n_actions, &c)
                .map_err(|why| field("net", why))?;
            Ok(c)
        })
        .collect()
}

/// Checks that a network can train on scenario `name` (config `c`): a wall-aware network
/// whose rows and actions fit, in a config that validates (errors name
/// `world.scenarios`).
pub fn scenario_fits(name: &str, net: &NetConfig, c: &EnvConfig) -> Result<()> {
    let field = |message: String| Error::Config {
        path: "world.scenarios".into(),
        message,
    };
    if !net.sees_walls() && c.has_walls() {
        return Err(field(format!(
            "`{name}` has walls, and the network sees none (set net.max_walls and net.mlp_walls)"
        )));
    }
    c.validate().map_err(|e| field(format!("`{name}`: {e}")))?;
    eval::acting::learned::layout(net)
        .check_fits(net.row_features, net.n_actions, c)
        .map_err(|why| field(format!("`{name}`: {why}")))
}
