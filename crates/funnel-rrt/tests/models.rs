//! The reference models against the spec's own reference dynamics: what each propagates is
//! the reference model's solution, its motion bounds hold along sampled references, its
//! steering stays admissible, and exact connections land where they say. The example robots'
//! generators of `tests/fixtures/robots/` give the systems and regions.

use funnel_core::{FunnelGenerator, System};
use funnel_rrt::model::{for_generators, SteerOptions, Target};
use funnel_rrt::section::FunnelSection;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn fixture(name: &str) -> (FunnelGenerator, System) {
    let path = format!("{}/../../tests/fixtures/robots/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let g = FunnelGenerator::load(std::path::Path::new(&path)).unwrap();
    let s = g.system().unwrap();
    (g, s)
}

/// Fine RK4 of the spec's reference dynamics under a held input.
fn rk4(system: &System, x: &[f64], u: &[f64], h: f64, n: usize) -> Vec<f64> {
    let dim = x.len();
    let mut y = x.to_vec();
    let dt = h / n as f64;
    let f = |y: &[f64]| {
        let mut out = vec![0.0; dim];
        system.f_ref(y, u, &mut out);
        out
    };
    for _ in 0..n {
        let k1 = f(&y);
        let k2 = f(&y.iter().zip(&k1).map(|(a, k)| a + 0.5 * dt * k).collect::<Vec<_>>());
        let k3 = f(&y.iter().zip(&k2).map(|(a, k)| a + 0.5 * dt * k).collect::<Vec<_>>());
        let k4 = f(&y.iter().zip(&k3).map(|(a, k)| a + dt * k).collect::<Vec<_>>());
        for i in 0..dim {
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    y
}

/// A reference state inside `g`'s region (unbounded states near 0).
fn admissible_state(g: &FunnelGenerator, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let hull = g.region.hull();
    g.ref_state_vars
        .iter()
        .map(|n| match hull.get(n) {
            Some(iv) => rng.gen_range(iv.lo..=iv.hi),
            None => rng.gen_range(-2.0..2.0),
        })
        .collect()
}

#[test]
fn each_robot_gets_the_model_its_dynamics_call_for() {
    for (name, kind) in [
        ("unicycle", "kinematic car"),
        ("unicycle_y", "kinematic car"),
        ("point_robot", "linear"),
        ("steering_car", "general"),
    ] {
        let (g, s) = fixture(name);
        let m = for_generators(&s, &[g]).unwrap();
        assert_eq!(m.kind(), kind, "{name}");
        assert_eq!(m.plane(), [0, 1], "{name}");
    }
}

#[test]
fn propagation_is_the_reference_models_solution() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for name in ["unicycle", "unicycle_y", "point_robot", "steering_car"] {
        let (g, s) = fixture(name);
        let m = for_generators(&s, std::slice::from_ref(&g)).unwrap();
        let mut u = vec![0.0; s.reference.inputs.len()];
        for _ in 0..20 {
            let x0 = admissible_state(&g, &mut rng);
            m.sample_input(0, &mut rng, &mut u);
            let h = rng.gen_range(0.01..0.4);
            let mut x = x0.clone();
            m.propagate(&mut x, &u, h);
            let want = rk4(&s, &x0, &u, h, 2000);
            let err = x.iter().zip(&want).fold(0.0f64, |e, (a, b)| e.max((a - b).abs()));
            // The checker accepts 1e-6; exact models agree to rounding, RK4 to far better.
            assert!(err < 1e-9, "{name}: {x:?} vs {want:?} ({err:e}) from {x0:?} under {u:?} for {h}");
        }
    }
}

#[test]
fn motion_bounds_hold_along_sampled_references() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for name in ["unicycle", "point_robot", "steering_car"] {
        let (g, s) = fixture(name);
        let m = for_generators(&s, std::slice::from_ref(&g)).unwrap();
        let top = m.top_motion(0);
        let mut u = vec![0.0; s.reference.inputs.len()];
        let mut f = vec![0.0; s.n_states()];
        let region = funnel_core::Region::constant(&g.region.hull());
        for _ in 0..200 {
            let x = admissible_state(&g, &mut rng);
            m.sample_input(0, &mut rng, &mut u);
            // Only where the reference is admissible do the bounds claim anything.
            let mut pt = Vec::new();
            for b in region.bounds() {
                let v = g
                    .ref_state_vars
                    .iter()
                    .position(|n| *n == b.name)
                    .map(|k| x[k])
                    .or_else(|| g.ref_input_vars.iter().position(|n| *n == b.name).map(|k| u[k]))
                    .unwrap();
                pt.push(v);
            }
            assert!(region.contains(0.0, &pt, 1e-12), "{name}: sampled outside the region");
            s.f_ref(&x, &u, &mut f);
            let speed = f[0].hypot(f[1]);
            assert!(speed <= top.speed * (1.0 + 1e-12), "{name}: speed {speed} > bound {}", top.speed);
            let step = m.motion_bound(0, &x, &u, 0.0);
            assert!(speed <= step.speed * (1.0 + 1e-12) + 1e-12, "{name}: speed {speed} > step bound {}", step.speed);
            if let Some(h) = m.heading() {
                assert!(f[h].abs() <= top.turn * (1.0 + 1e-12) + 1e-12, "{name}: turn {} > {}", f[h], top.turn);
            }
        }
    }
}

#[test]
fn steering_stays_in_the_region_and_exact_connections_land() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for name in ["unicycle", "point_robot", "steering_car"] {
        let (g, s) = fixture(name);
        let m = for_generators(&s, std::slice::from_ref(&g)).unwrap();
        let region = g.region.hull();
        let opts = SteerOptions { max_len: 2.5, max_dt: 0.02, cruise_speed: None };
        let mut from = admissible_state(&g, &mut rng);
        // Start moving for the vehicles (their speed is bounded away from 0 by the region).
        for (k, n) in g.ref_state_vars.iter().enumerate() {
            if let Some(iv) = region.get(n) {
                from[k] = 0.5 * (iv.lo + iv.hi);
            }
        }
        from[0] = 0.0;
        from[1] = 0.0;
        let mut steered = 0;
        for _ in 0..30 {
            let a = rng.gen_range(-3.0..3.0f64);
            let t = Target { position: [4.0 * a.cos(), 4.0 * a.sin()], direction: m.direction_at(a), height: None };
            let Some(phases) = m.steer(0, &from, &t, &opts, &mut rng) else { continue };
            steered += 1;
            for p in &phases {
                assert!(p.dt > 0.0 && p.dt <= opts.max_dt * (1.0 + 1e-12), "{name}: step {}", p.dt);
                for (j, n) in g.ref_input_vars.iter().enumerate() {
                    let iv = region.get(n).expect("reference inputs are bounded");
                    assert!(p.input[j] >= iv.lo - 1e-9 && p.input[j] <= iv.hi + 1e-9, "{name}: {n} = {}", p.input[j]);
                }
            }
        }
        assert!(steered >= 20, "{name}: steered only {steered} of 30 targets");
        // Exact connections land on the state they join (the kinematic car, linear models).
        let mut to = from.clone();
        to[0] = 2.0;
        to[1] = 1.0;
        if let Some(phases) = m.connect(0, &from, &to, 0.02, 1e6) {
            let mut x = from.clone();
            for p in &phases {
                for _ in 0..p.steps {
                    m.propagate(&mut x, &p.input, p.dt);
                }
            }
            assert!(m.state_distance(&x, &to) < 1e-6, "{name}: landed at {x:?}, not {to:?}");
        } else {
            assert_eq!(m.kind(), "general", "{name}: no exact connection");
        }
    }
}

#[test]
fn the_cross_section_turns_with_the_frames_heading() {
    // The unicycle from +x: at heading ψ the section is the world ellipse of the generator
    // (the general projection through the frame), for every ψ.
    for name in ["unicycle", "unicycle_y", "steering_car"] {
        let (g, s) = fixture(name);
        let sec = FunnelSection::new(&g, &s).unwrap();
        let ev = g.evaluator().unwrap();
        let n = s.n_states();
        for k in 0..40 {
            let mut xr = vec![1.0; n];
            xr[0] = 0.3 * k as f64;
            xr[1] = -1.0;
            xr[2] = -3.0 + 0.15 * k as f64;
            let fast = sec.at(0.0, &xr).unwrap();
            let slow = ev.world_ellipse(&s, 0.0, &xr, &[0, 1]).unwrap();
            for i in 0..2 {
                assert!((fast.center()[i] - slow.center[i]).abs() < 1e-12, "{name}");
                for j in 0..2 {
                    assert!((fast.shape()[i][j] - slow.shape[(i, j)]).abs() < 1e-12, "{name}");
                }
            }
        }
    }
}

#[test]
fn the_flying_robots_get_their_height_and_its_rate_bound() {
    // The quadrotor is linear (px, py, pz, vx, vy, vz), the airplane general (px, py, pz, psi, v):
    // both have the height pz as the third position state, and |ż_r| is bounded by the region
    // (the quadrotor's vz_r ≤ 1, the airplane's climb rate c_r ≤ 0.8).
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for (name, kind, climb) in [("quadrotor", "linear", 1.0), ("airplane", "general", 0.8)] {
        let (g, s) = fixture(name);
        let m = for_generators(&s, std::slice::from_ref(&g)).unwrap();
        assert_eq!((m.kind(), m.plane(), m.height()), (kind, [0, 1], Some(2)), "{name}");
        let top = m.top_motion(0);
        assert!((top.climb - climb).abs() < 1e-9, "{name}: climb bound {}", top.climb);
        assert!((top.speed3() - top.speed.hypot(top.climb)).abs() < 1e-12);
        // The bound holds along sampled admissible references (the quadrotor's region bounds
        // vz_r directly; the airplane's ż_r = c_r).
        let mut u = vec![0.0; s.reference.inputs.len()];
        let mut f = vec![0.0; s.n_states()];
        for _ in 0..200 {
            let x = admissible_state(&g, &mut rng);
            m.sample_input(0, &mut rng, &mut u);
            s.f_ref(&x, &u, &mut f);
            assert!(f[2].abs() <= top.climb * (1.0 + 1e-12) + 1e-12, "{name}: ż = {} > {}", f[2], top.climb);
            let p = m.position3(&x);
            assert_eq!(p, [x[0], x[1], x[2]]);
        }
    }
    // A planar robot has no height; its position in space sits at z = 0.
    let (g, s) = fixture("unicycle");
    let m = for_generators(&s, &[g]).unwrap();
    assert_eq!(m.height(), None);
    assert_eq!(m.position3(&[1.0, 2.0, 0.3, 1.0]), [1.0, 2.0, 0.0]);
}

#[test]
fn steering_towards_a_height_climbs_and_stays_admissible() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for (name, start) in
        [("quadrotor", vec![2.0, 0.0, 2.0, 0.0, 0.0, 0.0]), ("airplane", vec![6.0, 0.0, 6.0, 0.0, 4.0])]
    {
        let (g, s) = fixture(name);
        let m = for_generators(&s, std::slice::from_ref(&g)).unwrap();
        let region = funnel_core::Region::constant(&g.region.hull());
        let opts = SteerOptions { max_len: 6.0, max_dt: 0.05, cruise_speed: None };
        for (dz, sign) in [(4.0, 1.0), (-1.5, -1.0)] {
            // Ahead and above (or below): the edge ends higher (lower) than it starts.
            let t = Target {
                position: [start[0] + 8.0, start[1] + 1.0],
                direction: [0.0, 0.0],
                height: Some(start[2] + dz),
            };
            // The linear model steers exactly; the general one keeps the best of a few sampled
            // held inputs, so it is judged over several edges.
            let mut climbed = 0.0;
            let tries = 20;
            for _ in 0..tries {
                let phases = m.steer(0, &start, &t, &opts, &mut rng).expect("an edge");
                let mut x = start.clone();
                for p in &phases {
                    for _ in 0..p.steps {
                        m.propagate(&mut x, &p.input, p.dt);
                        // Every held input is the region's: only admissible references are planned.
                        let mut pt = Vec::new();
                        for b in region.bounds() {
                            let v = g.ref_state_vars.iter().position(|n| *n == b.name).map(|k| x[k]);
                            let v =
                                v.or_else(|| g.ref_input_vars.iter().position(|n| *n == b.name).map(|k| p.input[k]));
                            pt.push(v.unwrap());
                        }
                        assert!(region.contains(0.0, &pt, 1e-6), "{name}: left the region at {x:?}");
                    }
                }
                climbed += (x[2] - start[2]) / tries as f64;
            }
            assert!(
                climbed * sign > 0.2,
                "{name}: towards dz = {dz} the edges moved the height by {climbed} on average"
            );
            // Without a target height the linear model keeps the height's rate where it was.
            if name == "quadrotor" {
                let flat = Target { height: None, ..t };
                let phases = m.steer(0, &start, &flat, &opts, &mut rng).expect("an edge");
                let mut y = start.clone();
                for p in &phases {
                    for _ in 0..p.steps {
                        m.propagate(&mut y, &p.input, p.dt);
                    }
                }
                assert!((y[2] - start[2]).abs() < 1e-6, "a planar target moved the height to {}", y[2]);
            }
        }
    }
}
