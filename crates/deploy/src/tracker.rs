//! Pedestrian tracks from timestamped positions: velocities by finite differences (as the
//! paper estimates them from motion capture), optionally smoothed, with the rules for
//! pedestrians that appear, drop out and come back, and for repeated timestamps.

use std::collections::BTreeMap;

use crowdnav::Vec2;

use crate::error::{Error, Result};

/// How tracks are estimated (`docs/deploy.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerConfig {
    /// `α` of the moving average `v ← α·v + (1 − α)·v_fd`, in [0, 1); 0 (the default) is
    /// plain finite differences, which reproduce the simulator's velocities.
    pub smoothing: f64,
    /// Seconds a track that is out of view is kept, so that a short dropout continues its
    /// differences; a track older than this is forgotten (default 1 s).
    pub forget_after: f64,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self {
            smoothing: 0.0,
            forget_after: 1.0,
        }
    }
}

impl TrackerConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..1.0).contains(&self.smoothing) {
            return Err(Error::Parameter {
                name: "smoothing",
                value: self.smoothing,
                expected: "must be in [0, 1)",
            });
        }
        if !(self.forget_after >= 0.0 && self.forget_after.is_finite()) {
            return Err(Error::Parameter {
                name: "forget_after",
                value: self.forget_after,
                expected: "must be a finite number of seconds >= 0",
            });
        }
        Ok(())
    }
}

/// One pedestrian seen at one instant: a track id (stable across updates), a world-frame
/// position and, where the tracker gives one (`people_msgs/People`), a velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// The track's id.
    pub id: u64,
    /// Position (m, world frame).
    pub position: Vec2,
    /// Velocity (m/s) if the source measures it; `None`: by finite differences.
    pub velocity: Option<Vec2>,
}

/// A track's last estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    /// When it was last seen (s).
    pub t: f64,
    /// Where.
    pub position: Vec2,
    /// Its velocity estimate (m/s): zero until its second position.
    pub velocity: Vec2,
}

/// The tracks of every pedestrian seen within `forget_after`.
#[derive(Debug, Clone)]
pub struct Tracker {
    cfg: TrackerConfig,
    tracks: BTreeMap<u64, Track>,
    t: Option<f64>,
}

impl Tracker {
    /// An empty tracker.
    pub fn new(cfg: TrackerConfig) -> Result<Self> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            tracks: BTreeMap::new(),
            t: None,
        })
    }

    /// Its configuration.
    pub fn config(&self) -> &TrackerConfig {
        &self.cfg
    }

    /// The time of the last update that changed the estimates.
    pub fn time(&self) -> Option<f64> {
        self.t
    }

    /// Every kept track, by id.
    pub fn tracks(&self) -> impl Iterator<Item = (u64, &Track)> {
        self.tracks.iter().map(|(&id, t)| (id, t))
    }

    /// Takes the pedestrians seen at time `t` (s) and returns their tracks in the order
    /// given, or `None` when `t` is not later than the last update (a repeated or earlier
    /// timestamp changes no estimate). Input is checked before anything changes: a
    /// non-finite time or value, or an id twice, is an error and leaves the tracker as it
    /// was.
    ///
    /// A new track (or one not seen for more than `forget_after`) starts at rest; a known
    /// one gets `(p − p_prev)/(t − t_prev)`, smoothed, unless the detection carries its
    /// velocity. Tracks not seen for more than `forget_after` are then forgotten.
    pub fn update(&mut self, t: f64, seen: &[Detection]) -> Result<Option<Vec<Track>>> {
        check_finite("time", t)?;
        if self.t.is_some_and(|last| t <= last) {
            return Ok(None);
        }
        for (k, d) in seen.iter().enumerate() {
            check_finite(&format!("pedestrian {} position x", d.id), d.position.x)?;
            check_finite(&format!("pedestrian {} position y", d.id), d.position.y)?;
            if let Some(v) = d.velocity {
                check_finite(&format!("pedestrian {} velocity x", d.id), v.x)?;
                check_finite(&format!("pedestrian {} velocity y", d.id), v.y)?;
            }
            if seen[..k].iter().any(|e| e.id == d.id) {
                return Err(Error::DuplicateTrack { id: d.id });
            }
        }
        let (alpha, forget) = (self.cfg.smoothing, self.cfg.forget_after);
        for d in seen {
            let fresh = Track {
                t,
                position: d.position,
                velocity: d.velocity.unwrap_or(Vec2::ZERO),
            };
            let track = match self.tracks.get(&d.id) {
                Some(old) if t - old.t <= forget && d.velocity.is_none() => {
                    // t > old.t: earlier times returned above.
                    let dt = t - old.t;
                    let fd = Vec2::new(
                        (d.position.x - old.position.x) / dt,
                        (d.position.y - old.position.y) / dt,
                    );
                    Track {
                        velocity: Vec2::new(
                            alpha * old.velocity.x + (1.0 - alpha) * fd.x,
                            alpha * old.velocity.y + (1.0 - alpha) * fd.y,
                        ),
                        ..fresh
                    }
                }
                _ => fresh,
            };
            self.tracks.insert(d.id, track);
        }
        self.tracks.retain(|_, tr| t - tr.t <= forget);
        self.t = Some(t);
        Ok(Some(seen.iter().map(|d| self.tracks[&d.id]).collect()))
    }
}

fn check_finite(what: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite {
            what: what.to_owned(),
            value,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(id: u64, x: f64, y: f64) -> Detection {
        Detection {
            id,
            position: Vec2::new(x, y),
            velocity: None,
        }
    }

    #[test]
    fn tracks_appear_drop_out_and_are_forgotten() {
        let mut tr = Tracker::new(TrackerConfig {
            forget_after: 0.5,
            ..TrackerConfig::default()
        })
        .unwrap();
        let first = tr.update(0.0, &[at(1, 1.0, 0.0)]).unwrap().unwrap();
        assert_eq!(first[0].velocity, Vec2::ZERO, "new: at rest");
        assert!(
            tr.update(0.0, &[at(1, 5.0, 5.0)]).unwrap().is_none(),
            "repeated"
        );
        assert!(
            tr.update(-1.0, &[at(1, 5.0, 5.0)]).unwrap().is_none(),
            "earlier"
        );
        let seen = tr
            .update(0.25, &[at(2, 2.0, 2.0), at(1, 1.25, 0.0)])
            .unwrap()
            .unwrap();
        assert_eq!(seen[1].velocity, Vec2::new(1.0, 0.0));
        assert_eq!(seen[0].velocity, Vec2::ZERO);
        tr.update(0.5, &[at(2, 2.0, 2.25)]).unwrap();
        assert!(tr.tracks().any(|(id, _)| id == 1), "kept for forget_after");
        tr.update(1.5, &[at(2, 2.0, 2.5)]).unwrap();
        assert!(tr.tracks().all(|(id, _)| id != 1), "forgotten");
        // Track 2 was last seen 1 s earlier (> forget_after): it starts again at rest.
        let back = tr.update(2.75, &[at(2, 3.0, 3.0)]).unwrap().unwrap();
        assert_eq!(back[0].velocity, Vec2::ZERO);
    }

    #[test]
    fn smoothing_and_given_velocities() {
        let mut tr = Tracker::new(TrackerConfig {
            smoothing: 0.5,
            ..TrackerConfig::default()
        })
        .unwrap();
        tr.update(0.0, &[at(7, 0.0, 0.0)]).unwrap();
        tr.update(1.0, &[at(7, 1.0, 0.0)]).unwrap();
        let s = tr.update(2.0, &[at(7, 3.0, 0.0)]).unwrap().unwrap();
        // 0.5·(0.5·0 + 0.5·1) + 0.5·2
        assert_eq!(s[0].velocity, Vec2::new(1.25, 0.0));
        let given = Detection {
            velocity: Some(Vec2::new(0.0, 0.7)),
            ..at(7, 3.5, 0.0)
        };
        let s = tr.update(3.0, &[given]).unwrap().unwrap();
        assert_eq!(s[0].velocity, Vec2::new(0.0, 0.7));
    }

    #[test]
    fn bad_input_changes_nothing() {
        let mut tr = Tracker::new(TrackerConfig::default()).unwrap();
        tr.update(0.0, &[at(1, 0.0, 0.0)]).unwrap();
        let e = tr.update(1.0, &[at(1, f64::NAN, 0.0)]).unwrap_err();
        assert!(
            e.to_string().contains("pedestrian 1 position x = NaN"),
            "{e}"
        );
        let e = tr
            .update(1.0, &[at(3, 0.0, 0.0), at(3, 1.0, 0.0)])
            .unwrap_err();
        assert!(matches!(e, Error::DuplicateTrack { id: 3 }));
        assert!(tr.update(f64::INFINITY, &[]).is_err());
        assert_eq!(tr.time(), Some(0.0));
        assert_eq!(tr.tracks().count(), 1);
        for (smoothing, forget_after) in [(1.0, 1.0), (-0.1, 1.0), (0.0, -1.0), (0.0, f64::NAN)] {
            assert!(
                Tracker::new(TrackerConfig {
                    smoothing,
                    forget_after
                })
                .is_err()
            );
        }
    }

    proptest::proptest! {
        /// Whatever the input, the tracker never panics and every velocity it gives is
        /// finite.
        #[test]
        fn estimates_stay_finite(
            steps in proptest::collection::vec(
                (-1.0f64..3.0, proptest::collection::vec((0u64..4, -1e3f64..1e3, -1e3f64..1e3), 0..5)),
                1..20,
            )
        ) {
            let mut tr = Tracker::new(TrackerConfig { smoothing: 0.3, forget_after: 0.5 }).unwrap();
            let mut t = 0.0;
            for (dt, seen) in steps {
                t += dt;
                let seen: Vec<Detection> = seen.iter().map(|&(id, x, y)| at(id, x, y)).collect();
                if let Ok(Some(tracks)) = tr.update(t, &seen) {
                    proptest::prop_assert!(tracks.iter().all(|k| k.velocity.is_finite()));
                }
            }
        }
    }
}
