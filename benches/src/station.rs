//! The station-scale scene of `cargo xtask bench crowdnav`: a 40 m × 20 m concourse whose
//! outline is split into 0.5 m segments (240) with 72 octagonal pillars (576 segments), 816
//! wall segments in all, and 80 pedestrians in two flows of the paper's stochastic groups
//! crossing it end to end and starting again on arrival (robot-sf's largest case has 81
//! pedestrians and 862 segments). Built in code, so the figure is the same everywhere.

use crowdnav::{EnvConfig, PedestrianEntry, Place, Real, RobotPlan, ScenarioSpec, WallConfig};

/// Half the hall's length and width (m).
const HALF: [Real; 2] = [20.0, 10.0];

fn outline() -> WallConfig {
    let (hx, hy) = (HALF[0], HALF[1]);
    let mut points = Vec::new();
    let step = 0.5;
    let mut edge = |from: [Real; 2], to: [Real; 2]| {
        let n = (((to[0] - from[0]).abs() + (to[1] - from[1]).abs()) / step).round() as usize;
        for k in 0..n {
            let t = k as Real / n as Real;
            points.push([
                from[0] + t * (to[0] - from[0]),
                from[1] + t * (to[1] - from[1]),
            ]);
        }
    };
    edge([-hx, -hy], [hx, -hy]);
    edge([hx, -hy], [hx, hy]);
    edge([hx, hy], [-hx, hy]);
    edge([-hx, hy], [-hx, -hy]);
    WallConfig {
        points,
        closed: true,
    }
}

fn pillar(cx: Real, cy: Real) -> WallConfig {
    let r = 0.25;
    WallConfig {
        points: (0..8)
            .map(|k| {
                let a = std::f64::consts::TAU * (k as Real + 0.5) / 8.0;
                [cx + r * a.cos(), cy + r * a.sin()]
            })
            .collect(),
        closed: true,
    }
}

fn flow(from_x: [Real; 2], to_x: [Real; 2]) -> PedestrianEntry {
    let y = HALF[1] - 0.6;
    PedestrianEntry {
        count: Some(40),
        density: None,
        groups: None,
        group_sizes: vec![1],
        poisson_lambda: Some(1.2),
        spawn: Place::Region {
            min: [from_x[0], -y],
            max: [from_x[1], y],
        },
        goal: Some(Place::Region {
            min: [to_x[0], -y],
            max: [to_x[1], y],
        }),
        route: Vec::new(),
        speed: None,
        start_time: 0.0,
        standing: false,
        reenter: true,
    }
}

/// The station scene (corrected profile, the shipped defaults otherwise).
pub fn station_config() -> EnvConfig {
    let mut cfg = EnvConfig::default();
    cfg.scene.walls.push(outline());
    for i in 0..12 {
        for j in 0..6 {
            cfg.scene
                .walls
                .push(pillar(-16.5 + 3.0 * i as Real, -7.5 + 3.0 * j as Real));
        }
    }
    cfg.scene.time_limit = 60.0;
    cfg.scenario = Some(ScenarioSpec {
        name: "station".to_owned(),
        description: "A 40 m concourse with 72 pillars and two flows of 40 pedestrians".to_owned(),
        source: "groupnav (benchmark scene)".to_owned(),
        family: "crowd".to_owned(),
        bounds: Place::Region {
            min: [-HALF[0], -HALF[1]],
            max: [HALF[0], HALF[1]],
        },
        robot: RobotPlan {
            start: Place::Point([-18.5, 0.0]),
            goal: Place::Point([18.5, 0.0]),
        },
        pedestrians: vec![
            flow([-19.4, -11.0], [17.0, 19.4]),
            flow([11.0, 19.4], [-19.4, -17.0]),
        ],
    });
    cfg.resolve();
    cfg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_station_has_its_segments_and_pedestrians() {
        let cfg = station_config();
        cfg.validate().unwrap();
        let env = crowdnav::Env::new(cfg, 0).unwrap();
        assert_eq!(env.walls().segments().len(), 816);
        assert_eq!(env.config().humans.n_humans, 80);
    }
}
