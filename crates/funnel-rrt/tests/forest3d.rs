//! The flying robots' 3D forests (examples/scenes/robots/*_forest3d.json, written by
//! scripts/make_forest3d.py): each reads as a valid 3D scene, has the layout the script
//! promises (at least 100 poles from floor to ceiling, a wall across the workspace with one
//! window, floating spheres), and leaves the start, the window and the goal clear.
//!
//! Run: `cargo test --profile ci -p funnel-rrt --test forest3d`

use funnel_rrt::collision::{intersects_shape3, Ellipsoid};
use funnel_rrt::scene::{AnyScene, Shape3, SpatialScene};

fn forest(name: &str) -> SpatialScene {
    let path = format!("{}/../../examples/scenes/robots/{name}_forest3d.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    match AnyScene::from_json(&text).unwrap_or_else(|e| panic!("{path}: {e}")) {
        AnyScene::Spatial(s) => s,
        AnyScene::Planar(_) => panic!("{path}: a planar scene"),
    }
}

/// True if a ball of radius `r` at `c` meets no obstacle.
fn clear(scene: &SpatialScene, c: [f64; 3], r: f64) -> bool {
    let ball = Ellipsoid::ball(c, r).unwrap();
    scene.obstacles.iter().all(|o| !intersects_shape3(&ball, &o.shape))
}

#[test]
fn the_forests_have_poles_a_wall_with_a_window_and_spheres() {
    // (robot, scale of the layout, the start's position states)
    for (name, scale) in [("quadrotor", 1.0), ("airplane", 3.0)] {
        let s = forest(name);
        let ws = s.workspace;
        let poles: Vec<_> = s
            .obstacles
            .iter()
            .filter_map(|o| match &o.shape {
                Shape3::Cylinder { center, radius, z } => Some((*center, *radius, *z)),
                _ => None,
            })
            .collect();
        assert!(poles.len() >= 100, "{name}: {} poles", poles.len());
        assert!(poles.iter().all(|(_, _, z)| z[0] <= ws[2] && z[1] >= ws[5]), "{name}: poles span the height");
        let spheres = s.obstacles.iter().filter(|o| matches!(o.shape, Shape3::Sphere { .. })).count();
        assert!(spheres >= 5, "{name}: {spheres} spheres");
        // The wall at x = 25 (scaled): solid but for its window round (y, z) = (0, 2.5).
        let x = 25.15 * scale;
        let window = [x, 0.0, 2.5 * scale];
        assert!(clear(&s, window, 0.9 * scale), "{name}: the window is open");
        for (y, z) in [(-5.0, 2.5), (5.0, 2.5), (0.0, 0.5), (0.0, 6.0), (-9.0, 7.0)] {
            let p = [x, y * scale, z * scale];
            assert!(!clear(&s, p, 0.01), "{name}: the wall stands at {p:?}");
        }
        // Start and goal are clear and inside the workspace.
        let start = [s.start[0], s.start[1], s.start[2]];
        assert!(clear(&s, start, 2.5 * scale), "{name}: the start is clear");
        let Shape3::Box(g) = s.goal else { panic!("{name}: a box goal") };
        let centre = [(g[0] + g[3]) / 2.0, (g[1] + g[4]) / 2.0, (g[2] + g[5]) / 2.0];
        assert!(clear(&s, centre, 1.5 * scale), "{name}: the goal is clear");
        for i in 0..3 {
            assert!(ws[i] < start[i] && start[i] < ws[i + 3] && ws[i] <= g[i] && g[i + 3] <= ws[i + 3]);
        }
    }
}

#[test]
fn each_forest_starts_from_its_robots_full_state() {
    // The quadrotor (px, py, pz, vx, vy, vz) hovers; the airplane (px, py, pz, psi, v) flies
    // east at 4 m/s, inside its certified speed range [3, 5].
    assert_eq!(forest("quadrotor").start, [2.0, 0.0, 2.0, 0.0, 0.0, 0.0]);
    let a = forest("airplane").start;
    assert_eq!(a.len(), 5);
    assert!(a[3] == 0.0 && (3.0..=5.0).contains(&a[4]), "{a:?}");
}
