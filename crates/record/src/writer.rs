//! Writing trials: one MCAP file per trial, made in memory and written atomically (a run
//! that is interrupted leaves every finished file whole and no partial one).

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use eval::Trial;
use mcap::records::MessageHeader;

use crate::scene::{self, Instant, nanos};
use crate::schemas;

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The MCAP writer refused.
    #[error("writing MCAP for {what}: {source}")]
    Mcap {
        /// Which trial.
        what: String,
        /// The writer's error.
        source: mcap::McapError,
    },
    /// The file could not be written.
    #[error("writing {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// A trial's file name: `POLICY_SETTING_trialN.mcap`, with characters other than letters,
/// digits, `-` and `.` as `_` (`single/5` → `single_5`).
pub fn file_name(trial: &Trial) -> String {
    let clean = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    format!(
        "{}_{}_trial{}.mcap",
        clean(&trial.policy),
        clean(&trial.setting),
        trial.trial
    )
}

/// The MCAP bytes of one trial.
fn encode(trial: &Trial) -> Result<Vec<u8>, mcap::McapError> {
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .library(concat!("groupnav-record ", env!("CARGO_PKG_VERSION")))
        .create(Cursor::new(Vec::new()))?;
    let none = BTreeMap::new();
    let channel = |w: &mut mcap::Writer<_>, name: &str, schema: serde_json::Value, topic: &str| {
        let bytes = serde_json::to_vec(&schema).expect("a JSON value serialises");
        let id = w.add_schema(name, "jsonschema", &bytes)?;
        w.add_channel(id, topic, "json", &none)
    };
    let scene_ch = channel(
        &mut w,
        "foxglove.SceneUpdate",
        schemas::scene_update(),
        "/scene",
    )?;
    let robot_ch = channel(
        &mut w,
        "foxglove.PoseInFrame",
        schemas::pose_in_frame(),
        "/robot",
    )?;
    let step_ch = channel(&mut w, "groupnav.Step", schemas::step(), "/step")?;
    let mut sequence = 0;
    let mut write = |w: &mut mcap::Writer<_>, ch: u16, t: f64, v: &serde_json::Value| {
        sequence += 1;
        let header = MessageHeader {
            channel_id: ch,
            sequence,
            log_time: nanos(t),
            publish_time: nanos(t),
        };
        w.write_to_known_channel(
            &header,
            &serde_json::to_vec(v).expect("a JSON value serialises"),
        )
    };
    // The start, then the state at the end of every step; the attention shown at an
    // instant is the one behind the action taken from it.
    let start = Instant {
        time: 0.0,
        robot: trial.robot_start,
        robot_velocity: trial.robot_start_velocity,
        humans: &trial.human_starts,
        active: trial.steps.first().map_or(&[][..], |s| &s.human_active[..]),
        attention: trial.attention.first().map(|a| &a[..]),
        wall_attention: trial.wall_attention.first().map(|a| &a[..]),
    };
    write(&mut w, scene_ch, 0.0, &scene::scene_update(trial, &start))?;
    write(&mut w, robot_ch, 0.0, &scene::robot_pose(&start))?;
    for (k, step) in trial.steps.iter().enumerate() {
        let at = Instant {
            time: step.time,
            robot: step.robot_position,
            robot_velocity: step.robot_velocity,
            humans: &step.human_positions,
            active: &step.human_active,
            attention: trial.attention.get(k + 1).map(|a| &a[..]),
            wall_attention: trial.wall_attention.get(k + 1).map(|a| &a[..]),
        };
        write(
            &mut w,
            scene_ch,
            step.time,
            &scene::scene_update(trial, &at),
        )?;
        write(&mut w, robot_ch, step.time, &scene::robot_pose(&at))?;
        write(&mut w, step_ch, step.time, &scene::step_numbers(step))?;
    }
    w.finish()?;
    Ok(w.into_inner().into_inner())
}

/// Writes `trial` to `path`.
pub fn write_trial(path: &Path, trial: &Trial) -> Result<(), Error> {
    let bytes = encode(trial).map_err(|source| Error::Mcap {
        what: file_name(trial),
        source,
    })?;
    groupnav_files::write_atomic(path, &bytes).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })
}

/// Writes every trial into `dir` (created if missing), one file each ([`file_name`]);
/// returns the files in the trials' order.
pub fn write_trials<'a>(
    dir: &Path,
    trials: impl IntoIterator<Item = &'a Trial>,
) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_owned(),
        source,
    })?;
    trials
        .into_iter()
        .map(|t| {
            let path = dir.join(file_name(t));
            write_trial(&path, t).map(|()| path)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial() -> Trial {
        let mut cfg = crowdnav::EnvConfig::default();
        cfg.humans.n_humans = 5;
        cfg.humans.grouping = crowdnav::Grouping::Single;
        let choice = eval::Choice::parse("orca", &cfg).unwrap();
        eval::run_trial(&cfg, "single/5", 3, 1, "orca", &mut choice.make()).unwrap()
    }

    #[test]
    fn a_trial_reads_back_with_every_channel() {
        let trial = trial();
        let bytes = encode(&trial).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let topics: Vec<&str> = summary
            .channels
            .values()
            .map(|c| c.topic.as_str())
            .collect();
        for t in ["/scene", "/robot", "/step"] {
            assert!(topics.contains(&t), "{topics:?}");
        }
        let stats = summary.stats.unwrap();
        assert_eq!(stats.message_count as usize, 2 + 3 * trial.steps.len());
        let mut last = 0;
        let mut scenes = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            assert!(m.log_time >= last, "time order");
            last = m.log_time;
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            if m.channel.topic == "/scene" {
                scenes += 1;
                let people = &v["entities"][0];
                assert_eq!(people["id"], "people");
                assert_eq!(people["cylinders"].as_array().unwrap().len(), 5);
                let hulls = v["entities"][3]["lines"].as_array().unwrap();
                assert_eq!(hulls.len(), 1, "one group of five");
            }
        }
        assert_eq!(scenes, trial.steps.len() + 1);
        assert_eq!(file_name(&trial), "orca_single_5_trial1.mcap");
    }

    #[test]
    fn wall_attention_is_drawn_piece_by_piece() {
        let mut trial = trial();
        let piece = |x: f64, weight: f32| eval::WallWeight {
            a: crowdnav::Vec2::new(x, 1.0),
            b: crowdnav::Vec2::new(x + 1.0, 1.0),
            weight,
        };
        trial.wall_attention = (0..=trial.steps.len())
            .map(|k| (0..k % 3).map(|j| piece(j as f64, 0.1)).collect())
            .collect();
        let bytes = encode(&trial).unwrap();
        let mut seen = Vec::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            if m.channel.topic != "/scene" {
                continue;
            }
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            let walls = v["entities"]
                .as_array()
                .unwrap()
                .iter()
                .find(|e| e["id"] == "wall_attention")
                .expect("a wall_attention entity");
            let lines = walls["lines"].as_array().unwrap();
            assert_eq!(lines.len(), walls["texts"].as_array().unwrap().len());
            assert!(
                lines
                    .iter()
                    .all(|l| l["points"].as_array().unwrap().len() == 2)
            );
            seen.push(lines.len());
        }
        // The instant at step k shows the pieces behind the next action (k + 1).
        let expected: Vec<usize> = (0..=trial.steps.len()).map(|k| k % 3).collect();
        assert_eq!(seen, expected);
    }
}
