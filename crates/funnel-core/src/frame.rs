//! Where a system's reference lives in the workspace: which states are the position, which one
//! is the heading, and the heading's convention (docs/GUIDE.md §1, "Frames and heading
//! conventions").
//!
//! # Heading conventions
//! A heading `h` gives the direction of travel `t(h) = R(σh) d₀`: `d₀` is the direction at zero
//! heading (one of the axes `+x`, `+y`, `−x`, `−y`) and `σ = +1` when the heading grows
//! counter-clockwise, `−1` clockwise. The robotics convention is `+x`, counter-clockwise
//! (`t = (cos h, sin h)`); the paper's vehicle uses `+y`, clockwise (`t = (sin h, cos h)`).
//! The reference frame's second axis is `n = σ J t` (`J` the quarter turn counter-clockwise):
//! the side towards which the heading turns as it grows. Then `dt/dh = n` and `dn/dh = −t`
//! whatever the convention, which is why the `planar_vehicle` error dynamics have one form:
//!
//! `e_along = t·Δp`, `e_cross = n·Δp`, `ė_along = ω_r e_cross + t·Δṗ`,
//! `ė_cross = −ω_r e_along + n·Δṗ`, `ω_r = ḣ_r`.
//!
//! Both `t` and `n` are linear in `(sin h, cos h)` ([`HeadingConvention::axes_coefficients`]).
//!
//! # Recognition
//! A spec may state its frame (`[reference.frame]`); otherwise it is recognised from the
//! dynamics:
//! * **position**: the states that no dynamics (true or reference) depend on — translation
//!   invariance — ordered `x`, `y`, `z` by their names' last letter when the names say so,
//!   else in state order;
//! * **heading**: the state that enters the position's reference dynamics, and every dynamics
//!   only through `sin`/`cos`; the position states it drives are the plane;
//! * **convention**: the reference dynamics evaluated at zero heading (the other states and
//!   the inputs at probe values where the position moves) give `d₀`; the velocity at other
//!   headings must be `R(σh)` times it for one `σ`, which gives the sense.
//!
//! An ambiguous or unrecognisable spec gets an error that says what was recognised and which
//! key of `[reference.frame]` to add.

use serde::{Deserialize, Serialize};
use std::fmt;

/// The direction of travel at zero heading.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axis {
    /// `+x`.
    #[serde(rename = "+x")]
    PlusX,
    /// `+y`.
    #[serde(rename = "+y")]
    PlusY,
    /// `−x`.
    #[serde(rename = "-x")]
    MinusX,
    /// `−y`.
    #[serde(rename = "-y")]
    MinusY,
}

impl Axis {
    /// The unit vector.
    pub fn vector(self) -> [f64; 2] {
        match self {
            Axis::PlusX => [1.0, 0.0],
            Axis::PlusY => [0.0, 1.0],
            Axis::MinusX => [-1.0, 0.0],
            Axis::MinusY => [0.0, -1.0],
        }
    }

    /// `"+x"`, `"+y"`, `"-x"` or `"-y"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Axis::PlusX => "+x",
            Axis::PlusY => "+y",
            Axis::MinusX => "-x",
            Axis::MinusY => "-y",
        }
    }

    /// The axis along the unit vector `d`, if it is one (to `1e-9`).
    pub fn of_vector(d: [f64; 2]) -> Option<Axis> {
        [Axis::PlusX, Axis::PlusY, Axis::MinusX, Axis::MinusY].into_iter().find(|a| {
            let v = a.vector();
            (v[0] - d[0]).abs() < 1e-9 && (v[1] - d[1]).abs() < 1e-9
        })
    }
}

/// The sense in which the heading grows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Turn {
    /// Counter-clockwise (`σ = +1`).
    Ccw,
    /// Clockwise (`σ = −1`).
    Cw,
}

impl Turn {
    /// `σ`: `+1` counter-clockwise, `−1` clockwise.
    pub fn sigma(self) -> f64 {
        match self {
            Turn::Ccw => 1.0,
            Turn::Cw => -1.0,
        }
    }

    /// `"ccw"` or `"cw"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Turn::Ccw => "ccw",
            Turn::Cw => "cw",
        }
    }
}

/// A heading convention: the direction of travel at zero heading and the sense of rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct HeadingConvention {
    /// `d₀`, the direction of travel at zero heading.
    pub zero: Axis,
    /// The sense in which the heading grows.
    pub turn: Turn,
}

impl HeadingConvention {
    /// The robotics convention: `+x`, counter-clockwise, `t = (cos h, sin h)`.
    pub const ROBOTICS: HeadingConvention = HeadingConvention { zero: Axis::PlusX, turn: Turn::Ccw };
    /// The paper's vehicle: `+y`, clockwise, `t = (sin h, cos h)`.
    pub const PAPER: HeadingConvention = HeadingConvention { zero: Axis::PlusY, turn: Turn::Cw };

    /// `t` and `n` as linear maps of `(sin h, cos h)`: `t = T (s, c)ᵀ`, `n = N (s, c)ᵀ`, with
    /// `t = (c d₀ₓ − σ s d₀ᵧ, σ s d₀ₓ + c d₀ᵧ)` and `n = σ J t = (−s d₀ₓ − σ c d₀ᵧ, −s d₀ᵧ + σ c d₀ₓ)`.
    pub fn axes_coefficients(&self) -> ([[f64; 2]; 2], [[f64; 2]; 2]) {
        let [dx, dy] = self.zero.vector();
        let sg = self.turn.sigma();
        ([[-sg * dy, dx], [sg * dx, dy]], [[-dx, -sg * dy], [-dy, sg * dx]])
    }

    /// The frame's axes `(t, n)` at a heading with `(sin h, cos h) = (s, c)`.
    #[inline]
    pub fn axes_sc(&self, s: f64, c: f64) -> ([f64; 2], [f64; 2]) {
        let [dx, dy] = self.zero.vector();
        let sg = self.turn.sigma();
        let t = [c * dx - sg * s * dy, sg * s * dx + c * dy];
        ([t[0], t[1]], [-sg * t[1], sg * t[0]])
    }

    /// The frame's axes `(t, n)` at heading `h`.
    #[inline]
    pub fn axes(&self, h: f64) -> ([f64; 2], [f64; 2]) {
        let (s, c) = h.sin_cos();
        self.axes_sc(s, c)
    }

    /// The heading whose direction of travel is `d` (any non-zero vector).
    pub fn heading_of(&self, d: [f64; 2]) -> f64 {
        let d0 = self.zero.vector();
        // The angle from d₀ to d, counter-clockwise, times σ.
        let cross = d0[0] * d[1] - d0[1] * d[0];
        let dot = d0[0] * d[0] + d0[1] * d[1];
        self.turn.sigma() * cross.atan2(dot)
    }

    /// E.g. "zero heading points along +x, the heading grows counter-clockwise".
    pub fn describe(&self) -> String {
        format!(
            "zero heading points along {}, the heading grows {}",
            self.zero.as_str(),
            match self.turn {
                Turn::Ccw => "counter-clockwise",
                Turn::Cw => "clockwise",
            }
        )
    }
}

/// The heading of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Heading {
    /// Index of the heading among the states.
    pub state: usize,
    /// Its convention.
    pub convention: HeadingConvention,
}

/// Where the frame came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameOrigin {
    /// Given by the spec's `[reference.frame]` table.
    Declared,
    /// Recognised from the dynamics.
    Recognised,
}

/// A system's frame: its position states and, for vehicles, its heading.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Frame {
    /// Indices of the position states among the states: `(x, y)` or `(x, y, z)`.
    pub position: Vec<usize>,
    /// The heading (it rotates the first two position states), if the system has one.
    pub heading: Option<Heading>,
    /// Declared or recognised.
    pub origin: FrameOrigin,
}

/// The `[reference.frame]` table of a spec: every key optional; what is left out is
/// recognised.
///
/// ```toml
/// [reference.frame]
/// position = ["px_r", "py_r"]   # reference (or true) state names: x, y (and z)
/// heading = "psi_r"
/// zero = "+x"                   # the direction of travel at zero heading: +x, +y, -x, -y
/// turn = "ccw"                  # the heading grows counter-clockwise (ccw) or clockwise (cw)
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSection {
    /// The position states, `x` first.
    #[serde(default)]
    pub position: Option<Vec<String>>,
    /// The heading state.
    #[serde(default)]
    pub heading: Option<String>,
    /// The direction of travel at zero heading.
    #[serde(default)]
    pub zero: Option<Axis>,
    /// The sense of rotation.
    #[serde(default)]
    pub turn: Option<Turn>,
}

impl Frame {
    /// The two position states of the plane (the first two).
    pub fn plane(&self) -> [usize; 2] {
        [self.position[0], self.position[1]]
    }

    /// The frame in words, with the spec's state names: e.g. "position (px, py); heading psi:
    /// zero heading points along +x, the heading grows counter-clockwise (recognised)".
    pub fn describe(&self, states: &[String]) -> String {
        let pos: Vec<&str> = self.position.iter().map(|&i| states[i].as_str()).collect();
        let head = match &self.heading {
            Some(h) => format!("; heading {}: {}", states[h.state], h.convention.describe()),
            None => "; no heading".into(),
        };
        let origin = match self.origin {
            FrameOrigin::Declared => "declared in [reference.frame]",
            FrameOrigin::Recognised => "recognised from the dynamics",
        };
        format!("position ({}){head} ({origin})", pos.join(", "))
    }
}

/// `out = f_r(x_r, u_r)`, the reference dynamics recognition probes.
pub(crate) type ReferenceRate<'a> = dyn Fn(&[f64], &[f64], &mut [f64]) + 'a;

/// What recognition needs to know of a system: names, which variables each dynamics uses, and
/// the reference dynamics to probe. Built by [`crate::System`].
pub(crate) struct Dynamics<'a> {
    /// The error map rotates the position by a heading (`planar_vehicle`): one must be found.
    pub needs_heading: bool,
    pub states: &'a [String],
    pub ref_states: &'a [String],
    pub ref_inputs: &'a [String],
    /// For each state, the first state whose true or reference dynamics use it, if any.
    pub used_by: Vec<Option<usize>>,
    /// For each state, the first state in whose dynamics it occurs outside `sin`/`cos`.
    pub outside_trig: Vec<Option<usize>>,
    /// For each state, whether it occurs inside a `sin`/`cos` argument in some dynamics.
    pub inside_trig: Vec<bool>,
    /// `uses[i][j]`: the reference dynamics of state `i` use reference state `j`.
    pub ref_uses: Vec<Vec<bool>>,
    /// `f_r(x_r, u_r)`.
    pub f_ref: &'a ReferenceRate<'a>,
}

/// Why a frame was not found; the message says what was recognised and what to add.
pub(crate) type FrameResult = std::result::Result<Frame, String>;

fn last_letter(name: &str) -> Option<char> {
    let base = name.strip_suffix("_r").unwrap_or(name);
    base.chars().last().map(|c| c.to_ascii_lowercase())
}

/// Orders position states `x`, `y`, `z` by their names' last letter when that is a permutation
/// of `x, y(, z)`; otherwise keeps state order.
fn order_position(mut idx: Vec<usize>, states: &[String]) -> Vec<usize> {
    let letters: Vec<Option<char>> = idx.iter().map(|&i| last_letter(&states[i])).collect();
    let want: &[char] = if idx.len() == 3 { &['x', 'y', 'z'] } else { &['x', 'y'] };
    let mut sorted: Vec<char> = letters.iter().flatten().copied().collect();
    sorted.sort_unstable();
    if sorted.len() == idx.len() && sorted == want {
        idx.sort_by_key(|&i| last_letter(&states[i]));
    }
    idx
}

impl Frame {
    /// The frame of a system from its declaration (if any) and its dynamics.
    pub(crate) fn find(d: &Dynamics, declared: Option<&FrameSection>) -> FrameResult {
        let names = |ix: &[usize]| ix.iter().map(|&i| format!("`{}`", d.ref_states[i])).collect::<Vec<_>>().join(", ");
        let lookup = |key: &str, name: &str| -> std::result::Result<usize, String> {
            d.ref_states.iter().position(|s| s == name).or_else(|| d.states.iter().position(|s| s == name)).ok_or_else(
                || {
                    format!(
                        "[reference.frame].{key}: `{name}` is not a state (reference states: {})",
                        d.ref_states.join(", ")
                    )
                },
            )
        };
        let declared = declared.cloned().unwrap_or_default();
        let any_declared = declared != FrameSection::default();
        // Position.
        let position: Vec<usize> = match &declared.position {
            Some(list) => {
                if !(2..=3).contains(&list.len()) {
                    return Err(format!(
                        "[reference.frame].position lists {} states; give two (x, y) or three (x, y, z)",
                        list.len()
                    ));
                }
                let ix = list.iter().map(|n| lookup("position", n)).collect::<std::result::Result<Vec<_>, _>>()?;
                for (k, &i) in ix.iter().enumerate() {
                    if ix[..k].contains(&i) {
                        return Err(format!("[reference.frame].position lists `{}` twice", d.ref_states[i]));
                    }
                    if let Some(k) = d.used_by[i] {
                        return Err(format!(
                            "[reference.frame].position: the dynamics of `{}` depend on the position `{}`; a position must not enter any dynamics (the error map needs translation invariance)",
                            d.states[k], d.states[i]
                        ));
                    }
                }
                ix
            }
            None => {
                let free: Vec<usize> = (0..d.states.len()).filter(|&i| d.used_by[i].is_none()).collect();
                free
            }
        };
        // Heading: declared, or the one state that drives the position through sin/cos only.
        let heading: Option<usize> = match &declared.heading {
            Some(name) => {
                let h = lookup("heading", name)?;
                if position.contains(&h) {
                    return Err(format!("[reference.frame].heading `{name}` is also a position state"));
                }
                if d.outside_trig[h].is_some() {
                    return Err(format!(
                        "[reference.frame].heading: `{name}` occurs outside sin/cos in the dynamics; a heading enters only through sin and cos"
                    ));
                }
                Some(h)
            }
            None => {
                let cands: Vec<usize> = (0..d.states.len())
                    .filter(|&j| !position.contains(&j) && d.outside_trig[j].is_none())
                    .filter(|&j| position.iter().any(|&i| d.ref_uses[i][j]))
                    .collect();
                match cands.as_slice() {
                    [] => None,
                    [h] => Some(*h),
                    many => {
                        return Err(format!(
                            "the position ({}) moves with several states through sin/cos ({}): which one is the heading is ambiguous; add [reference.frame] heading = \"…\"",
                            names(&position),
                            names(many)
                        ))
                    }
                }
            }
        };
        // The plane: the position states the heading drives (all of a declared position).
        let position = match (heading, &declared.position) {
            (Some(h), None) => {
                let driven: Vec<usize> = position.iter().copied().filter(|&i| d.ref_uses[i][h]).collect();
                if driven.len() != 2 {
                    // A state the heading moves that some dynamics use cannot be a position.
                    if let Some((i, k)) = (0..d.states.len())
                        .filter(|&i| i != h && d.ref_uses[i][h] && !driven.contains(&i))
                        .find_map(|i| d.used_by[i].map(|k| (i, k)))
                    {
                        return Err(format!(
                            "the dynamics of `{}` depend on the position `{}`: the error map needs translation-invariant dynamics",
                            d.states[k], d.states[i]
                        ));
                    }
                    return Err(format!(
                        "the heading `{}` drives {} of the position states ({}), not two: add [reference.frame] position = [\"x\", \"y\"]",
                        d.ref_states[h],
                        driven.len(),
                        names(&driven)
                    ));
                }
                let mut plane = order_position(driven.clone(), d.ref_states);
                // A third translation-free state named like z is the height.
                let rest: Vec<usize> = position.iter().copied().filter(|i| !driven.contains(i)).collect();
                if let [z] = rest.as_slice() {
                    if last_letter(&d.ref_states[*z]) == Some('z') {
                        plane.push(*z);
                    }
                }
                plane
            }
            (None, None) => {
                if position.is_empty() {
                    return Err(
                        "every state enters some dynamics, so none is a workspace position (a spec may declare [reference.frame] position = [\"x\", \"y\"])"
                            .into(),
                    );
                }
                if !(2..=3).contains(&position.len()) {
                    return Err(format!(
                        "{} states enter no dynamics ({}), where a position has two or three: add [reference.frame] position = [\"x\", \"y\"]",
                        position.len(),
                        names(&position)
                    ));
                }
                order_position(position, d.ref_states)
            }
            (_, Some(_)) => position,
        };
        let origin = if any_declared { FrameOrigin::Declared } else { FrameOrigin::Recognised };
        let Some(h) = heading else {
            if d.needs_heading {
                // A state that moves the position but also enters outside sin/cos.
                if let Some((j, k)) = (0..d.states.len())
                    .filter(|&j| {
                        !position.contains(&j) && d.inside_trig[j] && position.iter().any(|&i| d.ref_uses[i][j])
                    })
                    .find_map(|j| d.outside_trig[j].map(|k| (j, k)))
                {
                    return Err(format!(
                        "the heading `{}` appears outside sin/cos in the dynamics of `{}`; a heading enters only through sin and cos",
                        d.states[j], d.states[k]
                    ));
                }
                return Err(format!(
                    "error = \"planar_vehicle\" needs a heading: a state that moves the position ({}) through sin/cos; none was recognised: add [reference.frame] heading = \"…\"",
                    names(&position)
                ));
            }
            if declared.zero.is_some() || declared.turn.is_some() {
                return Err("[reference.frame] gives zero/turn but no heading: add heading = \"…\"".into());
            }
            return Ok(Frame { position, heading: None, origin });
        };
        let convention = match (declared.zero, declared.turn) {
            (Some(zero), Some(turn)) => {
                let c = HeadingConvention { zero, turn };
                // A declared convention must not contradict the dynamics where they tell.
                if let Ok(found) = recognise_convention(d, [position[0], position[1]], h) {
                    if found != c {
                        return Err(format!(
                            "[reference.frame] says {}, but the reference dynamics say {}",
                            c.describe(),
                            found.describe()
                        ));
                    }
                }
                c
            }
            (zero, turn) => {
                let found = recognise_convention(d, [position[0], position[1]], h).map_err(|e| {
                    format!("{e}; add [reference.frame] zero = \"+x\" (or +y, -x, -y) and turn = \"ccw\" (or \"cw\")")
                })?;
                if zero.is_some_and(|z| z != found.zero) || turn.is_some_and(|t| t != found.turn) {
                    return Err(format!(
                        "[reference.frame] contradicts the reference dynamics, which say {}",
                        found.describe()
                    ));
                }
                found
            }
        };
        Ok(Frame { position, heading: Some(Heading { state: h, convention }), origin })
    }
}

/// The heading convention the reference dynamics follow: the planar velocity at zero heading
/// gives `d₀`, and at other headings it must be `R(σh)` times that for one `σ`.
fn recognise_convention(d: &Dynamics, plane: [usize; 2], h: usize) -> std::result::Result<HeadingConvention, String> {
    let n = d.ref_states.len();
    let m = d.ref_inputs.len();
    let mut f = vec![0.0; n];
    let velocity = |x: &[f64], u: &[f64], f: &mut Vec<f64>| {
        (d.f_ref)(x, u, f);
        [f[plane[0]], f[plane[1]]]
    };
    // Probe values of the other states and the inputs where the position moves.
    let probes = [1.0, 0.7, 1.9, -1.0, 0.3];
    for &v in &probes {
        let mut x = vec![v; n];
        let u = vec![0.37 * v; m];
        for &i in &plane {
            x[i] = 0.0;
        }
        x[h] = 0.0;
        let v0 = velocity(&x, &u, &mut f);
        let speed = v0[0].hypot(v0[1]);
        if !(speed.is_finite() && speed > 1e-9) {
            continue;
        }
        let d0 = [v0[0] / speed, v0[1] / speed];
        let Some(zero) = Axis::of_vector(d0) else {
            return Err(format!(
                "at zero heading `{}` the position ({}, {}) moves along ({:.4}, {:.4}), which is not an axis",
                d.ref_states[h], d.ref_states[plane[0]], d.ref_states[plane[1]], d0[0], d0[1]
            ));
        };
        let fits = |turn: Turn, f: &mut Vec<f64>| {
            let c = HeadingConvention { zero, turn };
            [0.5, 1.7, -2.4, 3.0].iter().all(|&a| {
                let mut xa = x.clone();
                xa[h] = a;
                let va = velocity(&xa, &u, f);
                let (t, _) = c.axes(a);
                (va[0] - speed * t[0]).abs() <= 1e-9 * (1.0 + speed)
                    && (va[1] - speed * t[1]).abs() <= 1e-9 * (1.0 + speed)
            })
        };
        for turn in [Turn::Ccw, Turn::Cw] {
            if fits(turn, &mut f) {
                return Ok(HeadingConvention { zero, turn });
            }
        }
        return Err(format!(
            "the velocity of ({}, {}) does not turn with `{}` the way a heading's direction of travel does",
            d.ref_states[plane[0]], d.ref_states[plane[1]], d.ref_states[h]
        ));
    }
    Err(format!(
        "the position ({}, {}) does not move at the probe values of the other states and inputs, so the direction of travel at zero heading is not known",
        d.ref_states[plane[0]], d.ref_states[plane[1]]
    ))
}

impl fmt::Display for HeadingConvention {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.zero.as_str(), self.turn.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ErrorDynamics, NamedBox, System};

    /// A unicycle with speed `s` and curvature input `k`, written with the given velocity
    /// expressions of `(px, py)` (in the reference's names), the states in the given order.
    fn unicycle(states: &[&str], vx: &str, vy: &str, extra: &str) -> String {
        let list = |suffix: &str| states.iter().map(|s| format!("\"{s}{suffix}\"")).collect::<Vec<_>>().join(", ");
        let strip = |e: &str| e.replace("_r", "");
        format!(
            r#"[system]
name = "uni"
states = [{}]
inputs = ["a", "k"]
error = "planar_vehicle"
[system.dynamics]
px = "{}"
py = "{}"
psi = "s*k"
s = "a"
[system.bounds]
a = [-4, 4]
k = [-3, 3]
[reference]
states = [{}]
inputs = ["a_r", "k_r"]
[reference.dynamics]
px_r = "{vx}"
py_r = "{vy}"
psi_r = "s_r*k_r"
s_r = "a_r"
{extra}"#,
            list(""),
            strip(vx),
            strip(vy),
            list("_r"),
        )
    }

    fn frame_of(text: &str) -> Frame {
        System::from_toml_str(text).unwrap().frame().unwrap().clone()
    }

    fn spec_error(text: &str) -> String {
        System::from_toml_str(text).err().map(|e| e.to_string()).unwrap_or_default()
    }

    const ORDER: [&str; 4] = ["px", "py", "psi", "s"];

    #[test]
    fn both_conventions_are_recognised_in_any_state_order() {
        let b = frame_of(include_str!("../../../examples/bicycle.toml"));
        assert_eq!((b.position.clone(), b.origin), (vec![0, 1], FrameOrigin::Recognised));
        assert_eq!(b.heading, Some(Heading { state: 2, convention: HeadingConvention::PAPER }));
        let x = frame_of(&unicycle(&ORDER, "s_r*cos(psi_r)", "s_r*sin(psi_r)", ""));
        assert_eq!(x.heading.unwrap().convention, HeadingConvention::ROBOTICS);
        let y = frame_of(&unicycle(&ORDER, "s_r*sin(psi_r)", "s_r*cos(psi_r)", ""));
        assert_eq!(y.heading.unwrap().convention, HeadingConvention::PAPER);
        // -y, counter-clockwise: t = (sin h, −cos h).
        let m = frame_of(&unicycle(&ORDER, "s_r*sin(psi_r)", "-s_r*cos(psi_r)", ""));
        assert_eq!(m.heading.unwrap().convention, HeadingConvention { zero: Axis::MinusY, turn: Turn::Ccw });
        // Reordered: x first by name, wherever the states stand.
        let r = frame_of(&unicycle(&["psi", "s", "py", "px"], "s_r*cos(psi_r)", "s_r*sin(psi_r)", ""));
        assert_eq!(r.position, vec![3, 2]);
        assert_eq!(r.heading, Some(Heading { state: 0, convention: HeadingConvention::ROBOTICS }));
    }

    #[test]
    fn the_error_dynamics_do_not_depend_on_the_convention_or_the_order() {
        let domain = NamedBox::new()
            .with("s_r", 1.0, 2.0)
            .unwrap()
            .with("k_r", -1.0, 1.0)
            .unwrap()
            .with("a_r", -0.5, 0.5)
            .unwrap()
            .with("e_psi", -0.3, 0.3)
            .unwrap();
        let dynamics = |text: &str| ErrorDynamics::build(&System::from_toml_str(text).unwrap(), &domain, 3).unwrap();
        let x = dynamics(&unicycle(&ORDER, "s_r*cos(psi_r)", "s_r*sin(psi_r)", ""));
        let y = dynamics(&unicycle(&ORDER, "s_r*sin(psi_r)", "s_r*cos(psi_r)", ""));
        let r = dynamics(&unicycle(&["s", "psi", "py", "px"], "s_r*cos(psi_r)", "s_r*sin(psi_r)", ""));
        assert_eq!(x.error_vars, ["e_along", "e_cross", "e_psi", "e_s"]);
        assert_eq!(r.error_vars, ["e_along", "e_cross", "e_s", "e_psi"]);
        for (i, e) in x.error_vars.iter().enumerate() {
            let j = r.error_vars.iter().position(|v| v == e).unwrap();
            // The same polynomial over the same named variables (up to rounding of the
            // coefficients, which come through different (s, c) expansions).
            for (p, q) in [(&x.dynamics[i], &y.dynamics[i]), (&x.dynamics[i], &r.dynamics[j])] {
                let d = (p - q).prune(1e-12);
                assert!(d.is_zero(), "d/dt {e}: {p} vs {q}");
            }
        }
        assert_eq!(x.remainders.len(), y.remainders.len());
        for (a, b) in x.remainders.iter().zip(&y.remainders) {
            assert!((a.bounds.lo - b.bounds.lo).abs() < 1e-12 && (a.bounds.hi - b.bounds.hi).abs() < 1e-12);
        }
    }

    #[test]
    fn the_exact_error_map_agrees_with_the_convention() {
        let sys = System::from_toml_str(&unicycle(&["s", "psi", "py", "px"], "s_r*cos(psi_r)", "s_r*sin(psi_r)", ""))
            .unwrap();
        // The reference at (px, py) = (1, 2) heading +y (ψ = π/2); the true state 0.1 ahead, 0.2
        // to its left, heading 0.05 more.
        let xr = [1.5, std::f64::consts::FRAC_PI_2, 2.0, 1.0];
        let x = [1.7, std::f64::consts::FRAC_PI_2 + 0.05, 2.1, 0.8];
        let mut e = [0.0; 4];
        sys.error(&x, &xr, &mut e);
        for (got, want) in e.iter().zip([0.1, 0.2, 0.2, 0.05]) {
            assert!((got - want).abs() < 1e-12, "{e:?}");
        }
        let mut back = [0.0; 4];
        sys.state_from_error(&e, &xr, &mut back);
        for (a, b) in back.iter().zip(&x) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn declared_frames_are_used_and_checked() {
        let ok =
            "[reference.frame]\nposition = [\"px_r\", \"py_r\"]\nheading = \"psi_r\"\nzero = \"+x\"\nturn = \"ccw\"\n";
        let f = frame_of(&unicycle(&ORDER, "s_r*cos(psi_r)", "s_r*sin(psi_r)", ok));
        assert_eq!(f.origin, FrameOrigin::Declared);
        assert_eq!(f.heading.unwrap().convention, HeadingConvention::ROBOTICS);
        let wrong = ok.replace("+x", "+y");
        let e = spec_error(&unicycle(&ORDER, "s_r*cos(psi_r)", "s_r*sin(psi_r)", &wrong));
        assert!(e.contains("[reference.frame] says") && e.contains("+x"), "{e}");
        let e =
            spec_error(&unicycle(&ORDER, "s_r*cos(psi_r)", "s_r*sin(psi_r)", "[reference.frame]\nheading = \"s_r\"\n"));
        assert!(e.contains("outside sin/cos"), "{e}");
        let e =
            spec_error(&unicycle(&ORDER, "s_r*cos(psi_r)", "s_r*sin(psi_r)", "[reference.frame]\nheading = \"q\"\n"));
        assert!(e.contains("`q` is not a state"), "{e}");
        let e = spec_error(&unicycle(&ORDER, "s_r*cos(psi_r)", "s_r*sin(psi_r)", "[reference.frame]\nspin = 1\n"));
        assert!(e.contains("spin"), "{e}");
    }

    #[test]
    fn unrecognisable_frames_say_what_was_found_and_which_key_to_add() {
        // The direction at zero heading is no axis.
        let e = spec_error(&unicycle(&ORDER, "s_r*cos(psi_r + 0.5)", "s_r*sin(psi_r + 0.5)", ""));
        assert!(e.contains("not an axis") && e.contains("zero = "), "{e}");
        // The velocity does not rotate with the heading.
        let e = spec_error(&unicycle(&ORDER, "s_r*cos(psi_r)", "s_r*sin(2*psi_r)", ""));
        assert!(e.contains("does not turn") && e.contains("turn = "), "{e}");
        // No heading at all.
        let e = spec_error(&unicycle(&ORDER, "s_r", "a_r", ""));
        assert!(e.contains("needs a heading") && e.contains("heading = "), "{e}");
        // A difference map without a position has no frame, and says why.
        let p = System::builtin("pendulum").unwrap();
        assert!(p.frame().is_none() && p.frame_error().unwrap().contains("every state enters"));
        let d = System::builtin("double_integrator").unwrap();
        assert!(d.frame_error().unwrap().contains("1 states enter no dynamics"), "{:?}", d.frame_error());
    }

    #[test]
    fn the_axes_of_both_conventions_are_the_closed_forms() {
        for h in [-2.0, -0.3, 0.0, 0.4, 1.3, 3.0] {
            let (s, c) = f64::sin_cos(h);
            let (t, n) = HeadingConvention::PAPER.axes(h);
            assert!((t[0] - s).abs() < 1e-15 && (t[1] - c).abs() < 1e-15);
            assert!((n[0] - c).abs() < 1e-15 && (n[1] + s).abs() < 1e-15);
            let (t, n) = HeadingConvention::ROBOTICS.axes(h);
            assert!((t[0] - c).abs() < 1e-15 && (t[1] - s).abs() < 1e-15);
            assert!((n[0] + s).abs() < 1e-15 && (n[1] - c).abs() < 1e-15);
        }
    }

    #[test]
    fn dt_dh_is_n_and_dn_dh_is_minus_t_in_every_convention() {
        for zero in [Axis::PlusX, Axis::PlusY, Axis::MinusX, Axis::MinusY] {
            for turn in [Turn::Ccw, Turn::Cw] {
                let c = HeadingConvention { zero, turn };
                let (tc, nc) = c.axes_coefficients();
                for h in [-1.1, 0.0, 0.8, 2.9] {
                    let eps = 1e-6;
                    let (t0, n0) = c.axes(h - eps);
                    let (t1, n1) = c.axes(h + eps);
                    let (t, n) = c.axes(h);
                    for k in 0..2 {
                        assert!(((t1[k] - t0[k]) / (2.0 * eps) - n[k]).abs() < 1e-8, "{c}");
                        assert!(((n1[k] - n0[k]) / (2.0 * eps) + t[k]).abs() < 1e-8, "{c}");
                        // The coefficient form agrees.
                        let (s, co) = f64::sin_cos(h);
                        assert!((tc[k][0] * s + tc[k][1] * co - t[k]).abs() < 1e-15);
                        assert!((nc[k][0] * s + nc[k][1] * co - n[k]).abs() < 1e-15);
                    }
                    assert!((c.heading_of(t) - h).abs() < 1e-12 || (c.heading_of(t) - h).abs() > 6.0);
                    assert_eq!(Axis::of_vector(c.axes(0.0).0), Some(zero));
                }
            }
        }
    }
}
