//! What a wall-aware network reads (`wall-rows/1`): the same pedestrian rows as the paper's
//! input where there are no walls, wall pieces nearest first with hand-computed features,
//! the nearest pedestrians where there are more than rows, and the robot's own state in
//! every padding row.

use std::path::Path;

use crowdnav::{Env, EnvConfig, InputLayout, InputScratch, WALL_RANGE, WallFrame};

const W: usize = 14;

fn rows(env: &Env, layout: InputLayout) -> Vec<f32> {
    let mut out = vec![f32::NAN; layout.len()];
    layout.write(env, &mut InputScratch::default(), &mut out);
    out
}

#[test]
fn without_walls_the_pedestrian_rows_are_the_papers() {
    let mut cfg = EnvConfig::paper();
    cfg.humans.n_humans = 4;
    let env = Env::new(cfg.clone(), 3).unwrap();
    let paper = rows(&env, InputLayout::of_env(&cfg));
    let walls = rows(&env, InputLayout::wall_rows(10, 6));
    assert_eq!(&walls[..4 * W], &paper[..4 * W]);
    for (slot, row) in walls.chunks_exact(W).enumerate().skip(4) {
        // The robot's own six features, zeros, mask 0.
        assert_eq!(&row[..6], &paper[..6], "slot {slot}");
        assert!(row[6..].iter().all(|&x| x == 0.0), "slot {slot}: {row:?}");
    }
}

/// The paper's robot (at (0, −4), goal (0, 4)) beside a 6 m wall at x = 1, no pedestrians.
fn beside_a_wall() -> Env {
    let text = r#"
[humans]
n_humans = 1
[[scene.walls]]
points = [[1.0, -7.0], [1.0, -1.0]]
"#;
    let mut cfg = EnvConfig::paper();
    let extra = EnvConfig::from_toml_str(text, Path::new("wall.toml")).unwrap();
    cfg.scene.walls = extra.scene.walls;
    Env::new(cfg, 0).unwrap()
}

#[test]
fn wall_pieces_come_nearest_first_with_their_features() {
    let env = beside_a_wall();
    let r = env.robot();
    assert_eq!((r.position.x, r.position.y), (0.0, -4.0));
    let out = rows(&env, InputLayout::wall_rows(1, 5));
    // The goal is straight ahead (+y), so the frame turns world (x, y) into (y, −x) and the
    // wall is at frame y = −1. Its six 1 m pieces from y = −7; the two touching y = −4 are
    // nearest (1 m, ties by piece: [−5, −4] first), then [−6, −5] and [−4, −3] at √2, then
    // [−7, −6] and [−3, −2] at √5: five rows, the last one cut.
    let want: [([f32; 6], f32); 5] = [
        ([0.0, -1.0, -1.0, -1.0, 0.0, -1.0], 1.0),
        ([0.0, -1.0, 0.0, -1.0, 1.0, -1.0], 1.0),
        ([-1.0, -1.0, -2.0, -1.0, -1.0, -1.0], 2f32.sqrt()),
        ([1.0, -1.0, 1.0, -1.0, 2.0, -1.0], 2f32.sqrt()),
        ([-2.0, -1.0, -3.0, -1.0, -2.0, -1.0], 5f32.sqrt()),
    ];
    let walls = &out[W..];
    for (k, (row, (points, dist))) in walls.chunks_exact(W).zip(want).enumerate() {
        assert_eq!(&row[..6], &out[..6], "row {k}: the robot's own features");
        for (g, w) in row[6..12].iter().zip(points) {
            assert!((g - w).abs() < 1e-6, "row {k}: {row:?}");
        }
        assert!((row[12] - (dist - r.radius as f32)).abs() < 1e-6, "row {k}");
        assert_eq!(row[13], 1.0);
    }
    // Pieces beyond the range are never seen, however many rows there are.
    let out = rows(&env, InputLayout::wall_rows(1, 30));
    let seen = out[W..].chunks_exact(W).filter(|r| r[13] == 1.0).count();
    assert_eq!(seen, 6);
    let radius = r.radius as f32;
    assert!(
        out[W..]
            .chunks_exact(W)
            .filter(|r| r[13] == 1.0)
            .all(|r| r[12] + radius < WALL_RANGE as f32)
    );
}

/// `blind_corner`'s first scene: the robot's straight line to its goal runs into the corner.
fn blind_corner() -> Env {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/scenarios/blind_corner.toml");
    Env::new(EnvConfig::from_toml_file(&path).unwrap(), 0).unwrap()
}

/// The nearest wall point's coordinates in the frame whose x-axis is `axis` (a unit vector):
/// its offset from the robot along and across the axis.
fn nearest_wall_point_along(env: &Env, axis: crowdnav::Vec2) -> (f64, f64) {
    let r = env.robot().position;
    let mut pieces = Vec::new();
    env.walls().sensed(r, 1, &mut Vec::new(), &mut pieces);
    let rel = pieces[0].nearest - r;
    (rel.dot(axis), axis.x * rel.y - axis.y * rel.x)
}

#[test]
fn round_a_corner_the_frame_points_along_the_way() {
    let env = blind_corner();
    let r = *env.robot();
    let way = env.guided_direction().unwrap();
    let straight = (r.goal - r.position).normalize();
    assert!(
        way.dot(straight) < 0.99,
        "the corner blocks the straight line"
    );
    let out = rows(&env, InputLayout::wall_rows(2, 8));
    let row = &out[2 * W..3 * W];
    assert_eq!(row[13], 1.0, "a wall is in range");
    // Frame x along the way: the nearest point's frame coordinates are its offset's
    // components along and across it.
    let (x, y) = nearest_wall_point_along(&env, way);
    assert!(
        (row[6] as f64 - x).abs() < 1e-5 && (row[7] as f64 - y).abs() < 1e-5,
        "{row:?}"
    );
}

#[test]
fn in_the_goal_frame_the_rows_point_at_the_goal_round_a_corner_too() {
    // `wall-rows-goal/1`: the guided frame's ablation. Round the corner its x-axis is the
    // paper's, straight at the goal; the same pieces, the same distances, turned otherwise.
    let env = blind_corner();
    let r = *env.robot();
    let goal = rows(&env, InputLayout::wall_rows_in(WallFrame::Goal, 2, 8));
    let guided = rows(&env, InputLayout::wall_rows(2, 8));
    assert_ne!(goal, guided, "the corner turns the guided frame");
    let (x, y) = nearest_wall_point_along(&env, (r.goal - r.position).normalize());
    let row = &goal[2 * W..3 * W];
    assert!(
        (row[6] as f64 - x).abs() < 1e-5 && (row[7] as f64 - y).abs() < 1e-5,
        "{row:?}"
    );
    assert_eq!(row[12], guided[2 * W + 12], "the same clearance");
    // Without walls the two frames are one: the same rows bit for bit.
    let mut cfg = EnvConfig::paper();
    cfg.humans.n_humans = 4;
    let open = Env::new(cfg, 3).unwrap();
    assert_eq!(
        rows(&open, InputLayout::wall_rows_in(WallFrame::Goal, 10, 6)),
        rows(&open, InputLayout::wall_rows(10, 6))
    );
}

#[test]
fn the_nearest_pedestrians_fill_the_rows() {
    let mut cfg = EnvConfig::paper();
    cfg.humans.n_humans = 10;
    let env = Env::new(cfg, 1).unwrap();
    let out = rows(&env, InputLayout::wall_rows(4, 0));
    let robot = env.robot().position;
    let mut by_distance: Vec<(f64, usize)> = env
        .human_positions()
        .iter()
        .enumerate()
        .map(|(i, p)| ((*p - robot).length(), i))
        .collect();
    by_distance.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut nearest: Vec<usize> = by_distance[..4].iter().map(|x| x.1).collect();
    nearest.sort();
    // Feature 11 is the centre distance: the rows hold the four nearest, in index order.
    for (row, &i) in out.chunks_exact(W).zip(&nearest) {
        let d = (env.human_positions()[i] - robot).length() as f32;
        assert!((row[11] - d).abs() < 1e-5, "{row:?} vs pedestrian {i}");
        assert_eq!(row[13], 1.0);
    }
}
