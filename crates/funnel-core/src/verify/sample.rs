//! The random draws and searches a trial builds on that need no plan: the corners of an input
//! box, a standard normal sample ([`gaussian`]), the starting error on the funnel boundary
//! ([`boundary_point`]) and the disturbance signal ([`DisturbanceSchedule`]). A file of its own:
//! all but the corners are public on their own, and they change apart from the simulation.

use crate::error::{CoreError, Result};
use crate::generator::FunnelEvaluator;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The corners of a box (`2^m` of them; the boxes here have one or two inputs).
pub(super) fn corners(bx: &[(f64, f64)]) -> Vec<Vec<f64>> {
    (0..1usize << bx.len().min(10))
        .map(|mask| bx.iter().enumerate().map(|(i, &(lo, hi))| if mask >> i & 1 == 1 { hi } else { lo }).collect())
        .collect()
}

/// A standard normal sample (Box–Muller).
pub fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.gen_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The point `s·dir` with `V̂(0, s·dir, x_r) = β` (just inside), by doubling then bisection.
/// The funnel is star-shaped about `e = 0` along the ray in the cases that matter; if `V̂`
/// exceeds `β` already at `e = 0` (condition 1 violated) the trial starts at `e = 0`, which
/// then counts as an escape.
pub fn boundary_point(ev: &FunnelEvaluator, xr: &[f64], dir: &[f64]) -> Result<Vec<f64>> {
    let beta = ev.beta();
    let at = |s: f64| -> Result<f64> {
        let e: Vec<f64> = dir.iter().map(|d| s * d).collect();
        ev.value(0.0, &e, xr)
    };
    if at(0.0)? > beta {
        return Ok(vec![0.0; dir.len()]);
    }
    let mut hi = 1e-3;
    while at(hi)? <= beta {
        hi *= 2.0;
        if hi > 1e6 {
            return Err(CoreError::Generator(
                "the funnel is unbounded along a direction; V̂ is not radially unbounded".into(),
            ));
        }
    }
    let mut lo = 0.0;
    for _ in 0..100 {
        let m = 0.5 * (lo + hi);
        if at(m)? <= beta {
            lo = m;
        } else {
            hi = m;
        }
    }
    Ok(dir.iter().map(|d| lo * d).collect())
}

/// A disturbance signal chosen per trial: constant at a vertex of `D`, bang-bang between
/// vertices, or random piecewise-constant inside `D`.
#[derive(Clone, Debug)]
pub struct DisturbanceSchedule {
    /// `(start time, value)` in increasing time.
    pieces: Vec<(f64, Vec<f64>)>,
}

impl DisturbanceSchedule {
    /// A schedule over `[0, duration]` with pieces of random length in `seg` (one of the three
    /// kinds, chosen at random).
    pub fn random(rng: &mut ChaCha8Rng, bounds: &[crate::interval::Interval], duration: f64, seg: (f64, f64)) -> Self {
        let vertex = |rng: &mut ChaCha8Rng| -> Vec<f64> {
            bounds.iter().map(|b| if rng.gen_bool(0.5) { b.hi } else { b.lo }).collect()
        };
        let mode = rng.gen_range(0..3);
        let mut pieces = vec![(0.0, vertex(rng))];
        if mode > 0 {
            let mut t = 0.0;
            while t < duration {
                t += rng.gen_range(seg.0..=seg.1);
                let v =
                    if mode == 1 { vertex(rng) } else { bounds.iter().map(|b| rng.gen_range(b.lo..=b.hi)).collect() };
                pieces.push((t, v));
            }
        }
        Self { pieces }
    }

    /// The disturbance `d(t)`.
    pub fn at(&self, t: f64, d: &mut [f64]) {
        let k = self.pieces.partition_point(|(s, _)| *s <= t).saturating_sub(1);
        d.copy_from_slice(&self.pieces[k].1);
    }
}
