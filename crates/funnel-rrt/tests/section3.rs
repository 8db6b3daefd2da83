//! The funnel's 3D cross-section, the 3D validity checker and the 3D goal on the two committed
//! flying robots (`tests/fixtures/robots/quadrotor.json`, a `difference` map; `airplane.json`, a
//! `planar_vehicle` map with heading `psi` from `+x`, counter-clockwise) and their 3D forests.
//!
//! The references the sections are compared with are built here from the generator's own
//! evaluator and the robots' error maps written out by hand (`p_r + e_p`; `p_r + R(ψ_r)(e_along,
//! e_cross)` with `R = [[cos ψ, −sin ψ], [sin ψ, cos ψ]]` and `z_r + e_pz`), not from the
//! section's code.

use funnel_core::{FunnelEvaluator, FunnelGenerator, System};
use funnel_rrt::collision::Ellipsoid;
use funnel_rrt::goal3::SpatialGoal;
use funnel_rrt::scene::{Obstacle3, Shape3, SpatialScene};
use funnel_rrt::section3::SpatialSection;
use funnel_rrt::validity::Validity;
use funnel_rrt::validity3::{substep_validity3, SpatialValidity};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

struct Robot {
    name: &'static str,
    g: FunnelGenerator,
    sys: System,
    sec: SpatialSection,
    ev: FunnelEvaluator,
}

fn robot(name: &'static str) -> Robot {
    let path = format!("{ROOT}/tests/fixtures/robots/{name}.json");
    let g = FunnelGenerator::load(std::path::Path::new(&path)).unwrap();
    let sys = g.system().unwrap();
    let sec = SpatialSection::new(&g, &sys).unwrap();
    let ev = g.evaluator().unwrap();
    Robot { name, g, sys, sec, ev }
}

fn robots() -> [Robot; 2] {
    [robot("quadrotor"), robot("airplane")]
}

fn forest(name: &str) -> SpatialScene {
    let path = format!("{ROOT}/examples/scenes/robots/{name}_forest3d.json");
    SpatialScene::from_json(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A random reference in the generator's region (positions anywhere, the heading over several
/// turns, the airplane's airspeed in `[3, 5]`, the quadrotor's velocities in its box).
fn reference(r: &Robot, rng: &mut ChaCha8Rng) -> Vec<f64> {
    match r.name {
        "quadrotor" => {
            let mut x: Vec<f64> = (0..3).map(|_| rng.gen_range(-20.0..20.0)).collect();
            x.extend([rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0), rng.gen_range(-1.0..1.0)]);
            x
        }
        _ => {
            let mut x: Vec<f64> = (0..3).map(|_| rng.gen_range(-20.0..20.0)).collect();
            x.extend([rng.gen_range(-20.0..20.0), rng.gen_range(3.0..5.0)]);
            x
        }
    }
}

/// The world position of the true state with error `e` about the reference `xr`, by the robot's
/// error map written out.
fn world(r: &Robot, xr: &[f64], e: &[f64]) -> [f64; 3] {
    match r.name {
        "quadrotor" => [xr[0] + e[0], xr[1] + e[1], xr[2] + e[2]],
        _ => {
            let (s, c) = xr[3].sin_cos();
            [xr[0] + c * e[0] - s * e[1], xr[1] + s * e[0] + c * e[1], xr[2] + e[2]]
        }
    }
}

/// A point on the funnel's boundary `V̂(e, x_r) = β` in the direction `u`: `V̂(s u)` is a
/// quadratic `a s² + b s + c` in `s` (read off three values), solved for `s > 0`; the level is
/// checked afterwards, so a `V̂` that is not quadratic along the ray fails here.
fn boundary(ev: &FunnelEvaluator, xr: &[f64], u: &[f64]) -> Vec<f64> {
    let v = |s: f64| ev.value(0.0, &u.iter().map(|x| s * x).collect::<Vec<_>>(), xr).unwrap();
    let (c, p, m) = (v(0.0), v(1.0), v(-1.0));
    let (a, b) = (0.5 * (p + m) - c, 0.5 * (p - m));
    let beta = ev.beta();
    assert!(a > 0.0 && c < beta);
    let s = (-b + (b * b + 4.0 * a * (beta - c)).sqrt()) / (2.0 * a);
    let e: Vec<f64> = u.iter().map(|x| s * x).collect();
    let level = ev.value(0.0, &e, xr).unwrap();
    assert!((level - beta).abs() < 1e-9 * beta, "V̂ = {level} on the boundary, β = {beta}");
    e
}

#[test]
fn the_fast_path_agrees_with_a_direct_projection_and_rotation() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for r in robots() {
        assert!(r.sec.is_fixed(), "{}", r.name);
        for _ in 0..300 {
            let xr = reference(&r, &mut rng);
            let got = r.sec.at(0.0, &xr).unwrap();
            // Direct: project onto the position errors, then the error map's rotation.
            let (coords, rot) = match r.name {
                "quadrotor" => ([0, 1, 2], nalgebra::Matrix3::identity()),
                _ => {
                    let (s, c) = xr[3].sin_cos();
                    ([0, 1, 2], nalgebra::Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0))
                }
            };
            let el = r.ev.project(0.0, &xr, &coords).unwrap();
            let c = nalgebra::Vector3::new(el.center[0], el.center[1], el.center[2]);
            let s = nalgebra::Matrix3::from_fn(|i, j| el.shape[(i, j)]);
            let center = nalgebra::Vector3::new(xr[0], xr[1], xr[2]) + rot * c;
            let shape = rot * s * rot.transpose();
            for i in 0..3 {
                assert!((got.center()[i] - center[i]).abs() < 1e-12, "{}: {xr:?}", r.name);
                for j in 0..3 {
                    assert!((got.shape()[i][j] - shape[(i, j)]).abs() < 1e-12, "{}: {xr:?}", r.name);
                }
            }
        }
    }
}

#[test]
fn boundary_points_of_the_funnel_lie_in_the_section_which_is_tight() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for r in robots() {
        let n = r.g.error_vars.len();
        for _ in 0..3 {
            let xr = reference(&r, &mut rng);
            let e3 = r.sec.at(0.0, &xr).unwrap();
            let (semi, axes) = e3.principal_axes();
            // A boundary point in the direction u, checked to lie in the section; returned as
            // its offset along each principal axis over that semi-axis.
            let mut top = 0.0f64;
            let mut probe = |u: &[f64]| -> [f64; 3] {
                let y = world(&r, &xr, &boundary(&r.ev, &xr, u));
                let level = e3.level(y);
                assert!(level <= 1.0 + 1e-9, "{}: a funnel point at level {level} of the section", r.name);
                top = top.max(level);
                let d = [0, 1, 2].map(|i| y[i] - e3.center()[i]);
                [0, 1, 2].map(|k| (d[0] * axes[k][0] + d[1] * axes[k][1] + d[2] * axes[k][2]) / semi[k])
            };
            // Random directions, then, along each principal axis both ways, a random search
            // from the best of them: the funnel's points reach the section's vertices, so a
            // section larger than the projection (by 5 % along some axis) fails.
            let random: Vec<(Vec<f64>, [f64; 3])> = (0..4000)
                .map(|_| {
                    let u: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
                    let a = probe(&u);
                    (u, a)
                })
                .collect();
            for k in 0..3 {
                for sign in [1.0, -1.0] {
                    let (mut u, mut best) = random
                        .iter()
                        .map(|(u, a)| (u.clone(), sign * a[k]))
                        .max_by(|a, b| a.1.total_cmp(&b.1))
                        .unwrap();
                    let mut step = 0.3;
                    for _ in 0..1500 {
                        let v: Vec<f64> = u.iter().map(|x| x + step * rng.gen_range(-1.0..1.0)).collect();
                        let got = sign * probe(&v)[k];
                        if got > best {
                            (u, best) = (v, got);
                            step *= 1.5;
                        } else {
                            step = (step * 0.95).max(1e-6);
                        }
                    }
                    assert!(best >= 0.95, "{}: along axis {k} ({sign}) the funnel reaches {best}", r.name);
                }
            }
            assert!(top >= 0.95, "{}: the highest level reached is {top}", r.name);
        }
    }
}

#[test]
fn the_airplanes_section_turns_with_its_heading() {
    let r = robot("airplane");
    let el = r.ev.project(0.0, &[0.0, 0.0, 0.0, 0.0, 4.0], &[0, 1, 2]).unwrap();
    let s = |i: usize, j: usize| el.shape[(i, j)];
    // The along–cross block is nearly round (half-widths 0.667 and 0.665): the test needs the
    // difference to show, far above the 1e-12 it compares at.
    assert!((s(0, 0) - s(1, 1)).abs() + s(0, 1).abs() > 1e-4, "{}", el.shape);
    for turns in [-2.0, 0.0, 1.0, 3.0] {
        let psi = turns * std::f64::consts::TAU;
        let at = |h: f64| r.sec.at(0.0, &[1.0, 2.0, 3.0, psi + h, 4.0]).unwrap();
        // ψ_r = 0: e_along is +x, e_cross +y, so the world shape is the projection's.
        let w = at(0.0).shape();
        for (i, j) in [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)] {
            assert!((w[i][j] - s(i, j)).abs() < 1e-12, "ψ = {psi}: Σ[{i}][{j}] = {} vs {}", w[i][j], s(i, j));
        }
        // ψ_r = π/2: e_along is +y and e_cross −x: (x, y, z) = (−e_cross, e_along, e_z).
        let w = at(std::f64::consts::FRAC_PI_2).shape();
        let want = [[s(1, 1), -s(0, 1), -s(1, 2)], [-s(0, 1), s(0, 0), s(0, 2)], [-s(1, 2), s(0, 2), s(2, 2)]];
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (w[i][j] - want[i][j]).abs() < 1e-12,
                    "ψ = {psi} + π/2: Σ[{i}][{j}] = {} vs {}",
                    w[i][j],
                    want[i][j]
                );
            }
        }
        // ψ_r = π/4, which tells the sense of the turn apart (π/2 does not, for the xy block):
        // x = (e_along − e_cross)/√2, y = (e_along + e_cross)/√2.
        let w = at(std::f64::consts::FRAC_PI_4).shape();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let want = [
            (0, 0, 0.5 * (s(0, 0) - 2.0 * s(0, 1) + s(1, 1))),
            (1, 1, 0.5 * (s(0, 0) + 2.0 * s(0, 1) + s(1, 1))),
            (0, 1, 0.5 * (s(0, 0) - s(1, 1))),
            (0, 2, h * (s(0, 2) - s(1, 2))),
            (1, 2, h * (s(0, 2) + s(1, 2))),
        ];
        for (i, j, v) in want {
            assert!((w[i][j] - v).abs() < 1e-12, "ψ = {psi} + π/4: Σ[{i}][{j}] = {} vs {v}", w[i][j]);
        }
        assert_eq!(at(0.0).center(), [1.0, 2.0, 3.0], "the funnel is centred on its reference");
    }
    // The quadrotor's section does not turn: its velocities move nothing.
    let q = robot("quadrotor");
    let a = q.sec.at(0.0, &[1.0, 2.0, 3.0, 0.0, 0.0, 0.0]).unwrap();
    let b = q.sec.at(0.0, &[1.0, 2.0, 3.0, 1.5, -1.0, 0.5]).unwrap();
    assert_eq!(a.shape(), b.shape());
}

#[test]
fn the_checker_on_the_3d_forests() {
    for r in robots() {
        let scene = forest(r.name);
        let checker = SpatialValidity::new(&scene);
        let mut checks = 0;
        // The start's funnel (the start state as the reference) is free.
        let start = r.sec.at(0.0, &scene.start).unwrap();
        assert_eq!(checker.check(&start, [0.0, 0.0], &mut checks), Validity::Free, "{}", r.name);
        // A funnel centred in a pole that meets no other obstacle's bounding box nearby.
        let reach = r.sec.reach().unwrap();
        let boxes: Vec<[f64; 6]> = scene.obstacles.iter().map(|o| o.shape.aabb()).collect();
        let lone = scene.obstacles.iter().enumerate().find_map(|(i, o)| match o.shape {
            Shape3::Cylinder { center, radius, z } => {
                let p = [center[0], center[1], 0.5 * (z[0] + z[1])];
                let clear = boxes.iter().enumerate().all(|(j, b)| {
                    j == i || (0..3).any(|k| b[k] > p[k] + reach + radius || b[k + 3] < p[k] - reach - radius)
                });
                clear.then_some((i, p))
            }
            _ => None,
        });
        let (pole, p) = lone.expect("a pole away from the others");
        let mut xr = scene.start.clone();
        xr[..3].copy_from_slice(&p);
        let e = r.sec.at(0.0, &xr).unwrap();
        assert_eq!(checker.check(&e, [0.0, 0.0], &mut checks), Validity::Obstacle(pole), "{}", r.name);
        // Outside the workspace: beyond x_max, and straddling the floor.
        let w = scene.workspace;
        xr[..3].copy_from_slice(&[w[3] + 1.0, 0.5 * (w[1] + w[4]), 0.5 * (w[2] + w[5])]);
        let e = r.sec.at(0.0, &xr).unwrap();
        assert_eq!(checker.check(&e, [0.0, 0.0], &mut checks), Validity::OutsideWorkspace, "{}", r.name);
        let mut low = scene.start.clone();
        low[2] = w[2];
        let e = r.sec.at(0.0, &low).unwrap();
        assert_eq!(checker.check(&e, [0.0, 0.0], &mut checks), Validity::OutsideWorkspace, "{}", r.name);
        assert!(checks > 0);
    }
}

/// A small scene: a wall `x ∈ [4, 5]` present only during `[2, 3]`, and a permanent ball.
fn gate() -> SpatialScene {
    SpatialScene {
        workspace: [-10.0, -10.0, 0.0, 10.0, 10.0, 10.0],
        obstacles: vec![
            Obstacle3 { shape: Shape3::Box([4.0, -10.0, 0.0, 5.0, 10.0, 10.0]), time_window: Some([2.0, 3.0]) },
            Obstacle3 { shape: Shape3::Sphere { center: [-5.0, 0.0, 5.0], radius: 1.0 }, time_window: None },
        ],
        start: vec![0.0, 0.0, 5.0, 0.0, 0.0, 0.0],
        goal: Shape3::Box([7.0, -2.0, 3.0, 9.0, 2.0, 7.0]),
        waypoints: vec![],
    }
}

#[test]
fn time_windows_are_honoured() {
    let r = robot("quadrotor");
    let scene = gate();
    scene.validate().unwrap();
    let checker = SpatialValidity::new(&scene);
    let mut checks = 0;
    let e = r.sec.at(0.0, &[4.5, 0.0, 5.0, 0.0, 0.0, 0.0]).unwrap();
    for (window, want) in [
        ([0.0, 1.9], Validity::Free),
        ([1.5, 2.0], Validity::Obstacle(0)),
        ([2.4, 2.6], Validity::Obstacle(0)),
        ([3.0, 4.0], Validity::Obstacle(0)),
        ([3.1, 9.0], Validity::Free),
    ] {
        assert_eq!(checker.check(&e, window, &mut checks), want, "window {window:?}");
    }
    let e = r.sec.at(0.0, &[-5.0, 0.5, 5.0, 0.0, 0.0, 0.0]).unwrap();
    assert_eq!(checker.check(&e, [100.0, 100.0], &mut checks), Validity::Obstacle(1));
}

#[test]
fn the_substep_check_covers_the_motion_between_samples() {
    let r = robot("quadrotor");
    let scene = gate();
    let checker = SpatialValidity::new(&scene);
    let mut checks = 0;
    let reach = r.sec.reach().unwrap();
    // Two samples 0.2 m apart either side of the permanent ball's surface at x = −4, both clear
    // of it by more than the section's reach but not by the reach plus the swept margin.
    let (h, speed) = (1.0, 2.0);
    let margin = 0.5 * h * speed;
    let x0 = -4.0 + reach + 0.5 * margin;
    let a = [x0, 0.0, 5.0, 2.0, 0.0, 0.0];
    let b = [x0 + 2.0, 0.0, 5.0, 2.0, 0.0, 0.0];
    assert_eq!(checker.check(&r.sec.at(0.0, &a).unwrap(), [0.0, 1.0], &mut checks), Validity::Free);
    let ends: [(f64, &[f64]); 2] = [(0.0, &a), (0.0, &b)];
    assert_eq!(substep_validity3(&r.sec, &checker, 10.0, h, ends, speed, 0.0, &mut checks), Validity::Obstacle(1));
    // Far enough away both ends are free.
    let a = [x0 + margin, 0.0, 5.0, 2.0, 0.0, 0.0];
    let b = [x0 + margin + 2.0, 0.0, 5.0, 2.0, 0.0, 0.0];
    let ends: [(f64, &[f64]); 2] = [(0.0, &a), (0.0, &b)];
    assert_eq!(substep_validity3(&r.sec, &checker, 10.0, h, ends, speed, 0.0, &mut checks), Validity::Free);
    // The wall exists only during [2, 3]: a step at t = 3.4 with h = 1 sees it (its first end's
    // window reaches back to 2.9), one at t = 3.6 does not.
    let a = [3.0, 0.0, 5.0, 2.0, 0.0, 0.0];
    let b = [3.1, 0.0, 5.0, 2.0, 0.0, 0.0];
    let ends: [(f64, &[f64]); 2] = [(0.0, &a), (0.0, &b)];
    assert_eq!(substep_validity3(&r.sec, &checker, 3.4, 1.0, ends, 2.0, 0.0, &mut checks), Validity::Obstacle(0));
    assert_eq!(substep_validity3(&r.sec, &checker, 3.6, 1.0, ends, 2.0, 0.0, &mut checks), Validity::Free);
    // Non-finite input never panics: it is not free.
    let nan = [f64::NAN, 0.0, 5.0, 0.0, 0.0, 0.0];
    let ends: [(f64, &[f64]); 2] = [(0.0, &a), (0.0, &nan)];
    assert_eq!(substep_validity3(&r.sec, &checker, 0.0, 0.1, ends, 1.0, 0.0, &mut checks), Validity::OutsideWorkspace);
    let ends: [(f64, &[f64]); 2] = [(0.0, &a), (0.0, &b)];
    for (h, speed) in [(f64::NAN, 1.0), (0.1, f64::INFINITY), (-1.0, 1.0)] {
        assert_eq!(
            substep_validity3(&r.sec, &checker, 0.0, h, ends, speed, 0.0, &mut checks),
            Validity::OutsideWorkspace
        );
    }
}

#[test]
fn the_goal_holds_the_funnel_at_its_centre_and_not_across_its_face() {
    for r in robots() {
        let scene = forest(r.name);
        let goal = SpatialGoal::new(scene.goal.clone());
        let c = goal.center();
        let mut xr = scene.start.clone();
        xr[..3].copy_from_slice(&c);
        let e = r.sec.at(0.0, &xr).unwrap();
        assert!(goal.may_hold(c) && goal.reached(&e), "{}", r.name);
        assert!(goal.can_hold([e]));
        // Straddling the goal box's upper x face.
        let Shape3::Box(b) = scene.goal else { panic!("the forests' goals are boxes") };
        xr[0] = b[3];
        let e = r.sec.at(0.0, &xr).unwrap();
        assert!(goal.may_hold([xr[0], xr[1], xr[2]]) && !goal.reached(&e), "{}", r.name);
        // A funnel far bigger than the goal does not fit anywhere.
        let huge = Ellipsoid::ball([0.0; 3], b[3] - b[0]).unwrap();
        assert!(!goal.can_hold([huge]));
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..100 {
            assert!(scene.goal.contains(goal.sample(&mut rng)));
        }
    }
}

#[test]
fn no_panic_on_non_finite_references() {
    let scene = gate();
    let checker = SpatialValidity::new(&scene);
    let goal = SpatialGoal::new(scene.goal.clone());
    for r in robots() {
        let n = r.sys.n_states();
        for i in 0..n {
            for bad in [f64::NAN, f64::INFINITY, -f64::INFINITY] {
                let mut xr = vec![1.0; n];
                xr[i] = bad;
                assert!(r.sec.at(0.0, &xr).is_none(), "{}: state {i} = {bad}", r.name);
                let ends: [(f64, &[f64]); 2] = [(0.0, &xr), (0.0, &xr)];
                let mut checks = 0;
                assert_eq!(
                    substep_validity3(&r.sec, &checker, 0.0, 0.1, ends, 1.0, 1.0, &mut checks),
                    Validity::OutsideWorkspace
                );
                assert!(!goal.may_hold([bad, 0.0, 5.0]));
            }
        }
    }
}
