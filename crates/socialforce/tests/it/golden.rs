//! Golden tests: the `pysocialforce` profile against trajectories and per-force vectors
//! recorded from the real package (`tests/golden/`).

use std::path::{Path, PathBuf};

use serde::Deserialize;
use socialforce::{Profile, ReplayScenario, Vec2};

/// `[x, y]` with `null` for NaN.
type Pair = [Option<f64>; 2];

#[derive(Deserialize)]
struct Golden {
    derived: Derived,
    trajectory: Trajectory,
    forces: GoldenForces,
}

#[derive(Deserialize)]
struct Derived {
    max_speeds: Vec<f64>,
    obstacle_points: Vec<Vec<[f64; 2]>>,
}

#[derive(Deserialize)]
struct Trajectory {
    positions: Vec<Vec<[f64; 2]>>,
    velocities: Vec<Vec<[f64; 2]>>,
}

#[derive(Deserialize)]
struct GoldenForces {
    desired: Vec<Vec<Pair>>,
    social: Vec<Vec<Pair>>,
    obstacle: Vec<Vec<Pair>>,
    group_coherence: Vec<Vec<Pair>>,
    group_repulsive: Vec<Vec<Pair>>,
    group_gaze: Vec<Vec<Pair>>,
    total: Vec<Vec<Pair>>,
}

const SCENARIOS: [&str; 10] = [
    "single_agent",
    "head_on",
    "crossing_90",
    "circle_5",
    "group_of_3",
    "wall_obstacle",
    "at_goal",
    "zero_velocity",
    "repo_group_crossing",
    "repo_gate",
];

pub(crate) fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn load(name: &str) -> (ReplayScenario, Golden) {
    let text = std::fs::read_to_string(golden_dir().join(format!("{name}.json"))).unwrap();
    (
        serde_json::from_str(&text).unwrap(),
        serde_json::from_str(&text).unwrap(),
    )
}

fn vecs(frame: &[[f64; 2]]) -> Vec<Vec2> {
    frame.iter().map(|p| Vec2::new(p[0], p[1])).collect()
}

/// `|a − b| ≤ tol · max(1, |b|)`, with NaN matching NaN (`null`) only.
fn close(got: f64, want: Option<f64>, tol: f64) -> bool {
    match want {
        None => got.is_nan(),
        Some(w) => !got.is_nan() && (got - w).abs() <= tol * w.abs().max(1.0),
    }
}

fn check_frame(what: &str, got: &[Vec2], want: &[Pair], tol: f64) -> Result<(), String> {
    for (agent, (g, w)) in got.iter().zip(want).enumerate() {
        for (axis, (gv, wv)) in [(g.x, w[0]), (g.y, w[1])].into_iter().enumerate() {
            if !close(gv, wv, tol) {
                return Err(format!(
                    "{what}: agent {agent} axis {axis}: got {gv:e}, want {wv:?}"
                ));
            }
        }
    }
    Ok(())
}

fn as_pairs(frame: &[[f64; 2]]) -> Vec<Pair> {
    frame.iter().map(|p| [Some(p[0]), Some(p[1])]).collect()
}

#[test]
fn derived_constants_match() {
    for name in SCENARIOS {
        let (scenario, golden) = load(name);
        let sim = scenario.build(Profile::PySocialForce).unwrap();
        for (i, (got, want)) in sim
            .max_speeds()
            .iter()
            .zip(&golden.derived.max_speeds)
            .enumerate()
        {
            assert!(
                close(*got, Some(*want), 1e-15),
                "{name}: max speed of agent {i}: {got} vs {want}"
            );
        }
        let want: Vec<Vec2> = golden
            .derived
            .obstacle_points
            .iter()
            .flat_map(|o| vecs(o))
            .collect();
        assert_eq!(
            sim.obstacle_points(),
            want.as_slice(),
            "{name}: obstacle sample points"
        );
    }
}

/// Teacher-forced: every force on every recorded frame, then one step to the next frame.
#[test]
fn one_step_every_force_every_frame() {
    const TOL: f64 = 1e-12;
    for name in SCENARIOS {
        let (scenario, golden) = load(name);
        let mut sim = scenario.build(Profile::PySocialForce).unwrap();
        let g = &golden.forces;
        let frames = golden.trajectory.positions.len() - 1;
        assert_eq!(frames, scenario.inputs.steps, "{name}");
        for k in 0..frames {
            let pos = vecs(&golden.trajectory.positions[k]);
            let vel = vecs(&golden.trajectory.velocities[k]);
            sim.set_state(&pos, &vel).unwrap();
            sim.compute_forces();
            let f = sim.forces();
            let checks = [
                ("desired", &f.desired, &g.desired[k]),
                ("social", &f.social, &g.social[k]),
                ("obstacle", &f.obstacle, &g.obstacle[k]),
                ("group_coherence", &f.group_coherence, &g.group_coherence[k]),
                ("group_repulsive", &f.group_repulsive, &g.group_repulsive[k]),
                ("group_gaze", &f.group_gaze, &g.group_gaze[k]),
                ("total", &f.total, &g.total[k]),
            ];
            for (force, got, want) in checks {
                if let Err(e) = check_frame(force, got, want, TOL) {
                    panic!("{name} frame {k}: {e}");
                }
            }
            sim.step();
            let next_p = as_pairs(&golden.trajectory.positions[k + 1]);
            let next_v = as_pairs(&golden.trajectory.velocities[k + 1]);
            for (what, got, want) in [
                ("position", sim.positions(), &next_p),
                ("velocity", sim.velocities(), &next_v),
            ] {
                if let Err(e) = check_frame(what, got, want, TOL) {
                    panic!("{name} step {k} -> {}: {e}", k + 1);
                }
            }
        }
    }
}

/// Free rollout from frame 0: positions within 1e-9 m at every frame (1e-7 m for the chaotic
/// `repo_gate`).
#[test]
fn free_rollout_matches_trajectory() {
    let mut worst_overall = Vec::new();
    for name in SCENARIOS {
        let tol = if name == "repo_gate" { 1e-7 } else { 1e-9 };
        let (scenario, golden) = load(name);
        let mut sim = scenario.build(Profile::PySocialForce).unwrap();
        let mut worst: f64 = 0.0;
        for (k, frame) in golden.trajectory.positions.iter().enumerate() {
            if k > 0 {
                sim.step();
            }
            for (agent, (got, want)) in sim.positions().iter().zip(frame).enumerate() {
                let err = (got.x - want[0]).abs().max((got.y - want[1]).abs());
                worst = worst.max(err);
                assert!(
                    err <= tol,
                    "{name} frame {k} agent {agent}: |Δ| = {err:e} > {tol:e}"
                );
            }
        }
        worst_overall.push((name, worst));
    }
    eprintln!("worst position error per scenario: {worst_overall:?}");
}

#[test]
fn manifest_hashes_match_the_copied_files() {
    use sha2::Digest;
    #[derive(Deserialize)]
    struct Manifest {
        files: Vec<Entry>,
    }
    #[derive(Deserialize)]
    struct Entry {
        file: String,
        sha256: String,
    }
    let text = std::fs::read_to_string(golden_dir().join("manifest.json")).unwrap();
    let manifest: Manifest = serde_json::from_str(&text).unwrap();
    let mut checked = 0;
    for e in &manifest.files {
        let path = golden_dir().join(&e.file);
        if !path.exists() {
            continue; // the manifest also lists held-out scenarios that are not shipped
        }
        let bytes = std::fs::read(&path).unwrap();
        let digest: String = sha2::Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        assert_eq!(digest, e.sha256, "{}", e.file);
        checked += 1;
    }
    assert_eq!(checked, SCENARIOS.len());
}
