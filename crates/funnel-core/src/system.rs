//! Systems: true dynamics `ẋ = f(x, u, d)` with input and disturbance boxes, a reference model
//! `ẋ_r = f_r(x_r, u_r)`, and the error map between them (docs/GUIDE.md §1).
//!
//! Built-ins (`pendulum`, `bicycle`, `double_integrator`) are defined by the spec files in the
//! workspace's `examples/`, embedded at compile time: one source of truth.

use crate::error::{CoreError, Result};
use crate::expr::{CompiledExpr, Expr, Scope};
use crate::frame::{Dynamics as FrameDynamics, Frame, HeadingConvention};
use crate::interval::{Interval, NamedBox};
pub use crate::spec::{ErrorMapKind, Spec};
use std::f64::consts::PI;

/// The spec texts of the built-in systems, by name.
pub(crate) const BUILTIN_SPECS: [(&str, &str); 3] = [
    ("pendulum", include_str!("../../../examples/pendulum.toml")),
    ("bicycle", include_str!("../../../examples/bicycle.toml")),
    ("double_integrator", include_str!("../../../examples/double_integrator.toml")),
];

/// The reference model `ẋ_r = f_r(x_r, u_r)`.
#[derive(Clone, Debug)]
pub struct ReferenceModel {
    /// Reference state names (paired with the true states in order).
    pub states: Vec<String>,
    /// Reference input names.
    pub inputs: Vec<String>,
    /// `ẋ_r,i` as expressions in reference states, reference inputs and constants.
    pub dynamics: Vec<Expr>,
}

/// A system with its reference model and error map.
#[derive(Clone, Debug)]
pub struct System {
    /// Name.
    pub name: String,
    /// State names `x`.
    pub states: Vec<String>,
    /// Input names `u`.
    pub inputs: Vec<String>,
    /// Disturbance names `d`.
    pub disturbances: Vec<String>,
    /// Named constants.
    pub constants: Vec<(String, f64)>,
    /// `ẋ_i = f_i(x, u, d)`, one expression per state.
    pub dynamics: Vec<Expr>,
    /// The box `U`, one interval per input.
    pub input_bounds: Vec<Interval>,
    /// The box `D`, one interval per disturbance.
    pub disturbance_bounds: Vec<Interval>,
    /// The error map.
    pub error_map: ErrorMapKind,
    /// The reference model.
    pub reference: ReferenceModel,
    /// The spec the system was built from.
    pub spec: Spec,
    compiled: Vec<CompiledExpr>,
    compiled_ref: Vec<CompiledExpr>,
    /// The frame, or why none was found (a system without a workspace position, such as the
    /// pendulum, has none; a `planar_vehicle` always has one).
    frame: std::result::Result<Frame, String>,
    layout: ErrorLayout,
}

/// How the error vector is laid out over the states.
#[derive(Clone, Debug)]
struct ErrorLayout {
    /// `planar_vehicle`: the plane's two position states, the heading and its convention;
    /// their errors are `e_along`, `e_cross` (errors 0 and 1).
    rotated: Option<([usize; 2], usize, HeadingConvention)>,
    /// The states whose error is a difference (the heading's wrapped into `(−π, π]`), in error
    /// order after the rotated pair.
    additive: Vec<usize>,
}

impl ErrorLayout {
    fn new(map: ErrorMapKind, frame: Option<&Frame>, n: usize) -> Self {
        match (map, frame.and_then(|f| f.heading.map(|h| (f.plane(), h)))) {
            (ErrorMapKind::PlanarVehicle, Some((plane, h))) => Self {
                rotated: Some((plane, h.state, h.convention)),
                additive: (0..n).filter(|i| !plane.contains(i)).collect(),
            },
            _ => Self { rotated: None, additive: (0..n).collect() },
        }
    }
}

fn spec_err(msg: String) -> CoreError {
    CoreError::Spec(msg)
}

fn check_name(kind: &str, name: &str) -> Result<()> {
    let ok = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ok {
        return Err(spec_err(format!("{kind} name `{name}` is not an identifier (letters, digits, `_`)")));
    }
    if matches!(name, "sin" | "cos" | "pi" | "t") {
        return Err(spec_err(format!("{kind} name `{name}` is reserved")));
    }
    Ok(())
}

impl System {
    /// The names of the built-in systems.
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTIN_SPECS.iter().map(|(n, _)| *n).collect()
    }

    /// A built-in system: `"pendulum"`, `"bicycle"` or `"double_integrator"` (the specs
    /// `examples/pendulum.toml`, `examples/bicycle.toml`, `examples/double_integrator.toml`).
    pub fn builtin(name: &str) -> Result<System> {
        let (_, text) = BUILTIN_SPECS.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            spec_err(format!("no built-in system `{name}` (built-ins: {})", Self::builtin_names().join(", ")))
        })?;
        System::from_toml_str(text)
    }

    /// A built-in name, or else the path of a spec file.
    pub fn load(name_or_path: &str) -> Result<System> {
        if BUILTIN_SPECS.iter().any(|(n, _)| *n == name_or_path) {
            return Self::builtin(name_or_path);
        }
        System::from_spec(Spec::from_file(std::path::Path::new(name_or_path))?)
    }

    /// Parses and validates a spec from TOML text.
    pub fn from_toml_str(text: &str) -> Result<System> {
        System::from_spec(Spec::from_toml_str(text)?)
    }

    /// Validates a spec and builds the system: names unique identifiers, one dynamics entry per
    /// state (and no other), a finite non-empty bound for every input and disturbance, every
    /// expression parsed against the names it may use.
    pub fn from_spec(spec: Spec) -> Result<System> {
        let s = &spec.system;
        let r = &spec.reference;
        if s.states.is_empty() {
            return Err(spec_err("[system].states is empty".into()));
        }
        let mut all: Vec<(&str, &str)> = Vec::new();
        for (kind, names) in [
            ("state", &s.states),
            ("input", &s.inputs),
            ("disturbance", &s.disturbances),
            ("reference state", &r.states),
            ("reference input", &r.inputs),
        ] {
            for n in names {
                all.push((kind, n));
            }
        }
        for (n, v) in &s.constants {
            all.push(("constant", n));
            crate::error::ensure_finite(format!("constant `{n}`"), *v)?;
        }
        for (i, (kind, n)) in all.iter().enumerate() {
            check_name(kind, n)?;
            if let Some((k2, _)) = all[..i].iter().find(|(_, m)| m == n) {
                return Err(spec_err(format!("name `{n}` is used twice (as {k2} and as {kind})")));
            }
        }
        if r.states.len() != s.states.len() {
            return Err(spec_err(format!(
                "[reference].states has {} names but [system].states has {}; they pair up in order",
                r.states.len(),
                s.states.len()
            )));
        }
        if s.error == ErrorMapKind::PlanarVehicle && s.states.len() < 3 {
            return Err(spec_err("error = \"planar_vehicle\" needs states (x, y, heading, …): at least three".into()));
        }
        let constants: Vec<(String, f64)> = s.constants.iter().map(|(k, v)| (k.clone(), *v)).collect();
        let mut true_vars = s.states.clone();
        true_vars.extend(s.inputs.iter().cloned());
        true_vars.extend(s.disturbances.iter().cloned());
        let scope = Scope::new(&true_vars, &constants);
        let dynamics = parse_dynamics(&spec, "system.dynamics", &s.states, &s.dynamics, &scope, "state")?;
        let mut ref_vars = r.states.clone();
        ref_vars.extend(r.inputs.iter().cloned());
        let ref_scope = Scope::new(&ref_vars, &constants);
        let ref_dynamics =
            parse_dynamics(&spec, "reference.dynamics", &r.states, &r.dynamics, &ref_scope, "reference state")?;
        // Bounds.
        for k in s.bounds.keys() {
            if !s.inputs.contains(k) && !s.disturbances.contains(k) {
                return Err(spec_err(format!(
                    "[system.bounds] has an entry for `{k}`, which is not an input or disturbance"
                )));
            }
        }
        let bound = |n: &String, kind: &str| -> Result<Interval> {
            let b = s.bounds.get(n).ok_or_else(|| {
                spec_err(format!("[system.bounds] has no entry for the {kind} `{n}` (give `{n} = [lo, hi]`)"))
            })?;
            Interval::checked(n, b[0], b[1])
        };
        let input_bounds = s.inputs.iter().map(|n| bound(n, "input")).collect::<Result<Vec<_>>>()?;
        let disturbance_bounds = s.disturbances.iter().map(|n| bound(n, "disturbance")).collect::<Result<Vec<_>>>()?;
        let slots: [&[String]; 3] = [&s.states, &s.inputs, &s.disturbances];
        let compiled = dynamics.iter().map(|e| e.compile(&slots)).collect::<Result<Vec<_>>>()?;
        let ref_slots: [&[String]; 2] = [&r.states, &r.inputs];
        let compiled_ref = ref_dynamics.iter().map(|e| e.compile(&ref_slots)).collect::<Result<Vec<_>>>()?;
        let frame = {
            let n = s.states.len();
            let uses = |e: &Expr, name: &str| e.variables().contains(name);
            let used_by = (0..n)
                .map(|i| (0..n).find(|&k| uses(&dynamics[k], &s.states[i]) || uses(&ref_dynamics[k], &r.states[i])))
                .collect();
            let outside_trig = (0..n)
                .map(|i| {
                    (0..n).find(|&k| {
                        dynamics[k].occurs_outside_trig(&s.states[i])
                            || ref_dynamics[k].occurs_outside_trig(&r.states[i])
                    })
                })
                .collect();
            let inside_trig = (0..n)
                .map(|i| {
                    dynamics.iter().any(|e| e.occurs_inside_trig(&s.states[i]))
                        || ref_dynamics.iter().any(|e| e.occurs_inside_trig(&r.states[i]))
                })
                .collect();
            let ref_uses = (0..n).map(|i| (0..n).map(|j| uses(&ref_dynamics[i], &r.states[j])).collect()).collect();
            let f_ref = |x: &[f64], u: &[f64], out: &mut [f64]| {
                let args: [&[f64]; 2] = [x, u];
                for (o, c) in out.iter_mut().zip(&compiled_ref) {
                    *o = c.eval(&args);
                }
            };
            let d = FrameDynamics {
                needs_heading: s.error == ErrorMapKind::PlanarVehicle,
                states: &s.states,
                ref_states: &r.states,
                ref_inputs: &r.inputs,
                used_by,
                outside_trig,
                inside_trig,
                ref_uses,
                f_ref: &f_ref,
            };
            Frame::find(&d, r.frame.as_ref())
        };
        if s.error == ErrorMapKind::PlanarVehicle {
            if let Err(why) = &frame {
                return Err(spec_err(format!("planar_vehicle: {why}")));
            }
        } else if r.frame.is_some() {
            // A declared frame must hold whatever the error map.
            if let Err(why) = &frame {
                return Err(spec_err(why.clone()));
            }
        }
        let layout = ErrorLayout::new(s.error, frame.as_ref().ok(), s.states.len());
        let sys = System {
            name: s.name.clone(),
            states: s.states.clone(),
            inputs: s.inputs.clone(),
            disturbances: s.disturbances.clone(),
            constants,
            dynamics,
            input_bounds,
            disturbance_bounds,
            error_map: s.error,
            reference: ReferenceModel { states: r.states.clone(), inputs: r.inputs.clone(), dynamics: ref_dynamics },
            compiled,
            compiled_ref,
            frame,
            layout,
            spec: spec.clone(),
        };
        for e in sys.error_vars() {
            if let Some((kind, _)) = all.iter().find(|(_, n)| *n == e) {
                return Err(spec_err(format!("the error variable `{e}` clashes with the {kind} of that name")));
            }
        }
        Ok(sys)
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.states.len()
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }

    /// Number of disturbances.
    pub fn n_disturbances(&self) -> usize {
        self.disturbances.len()
    }

    /// True dynamics `out = f(x, u, d)`, exact (real trig). No heap allocation.
    ///
    /// # Panics
    /// If a slice is shorter than the system's variable lists.
    #[inline]
    pub fn f(&self, x: &[f64], u: &[f64], d: &[f64], out: &mut [f64]) {
        let args: [&[f64]; 3] = [x, u, d];
        for (o, c) in out.iter_mut().zip(&self.compiled) {
            *o = c.eval(&args);
        }
    }

    /// Reference dynamics `out = f_r(x_r, u_r)`, exact. No heap allocation.
    #[inline]
    pub fn f_ref(&self, x_r: &[f64], u_r: &[f64], out: &mut [f64]) {
        let args: [&[f64]; 2] = [x_r, u_r];
        for (o, c) in out.iter_mut().zip(&self.compiled_ref) {
            *o = c.eval(&args);
        }
    }

    /// Clips `u` into the input box `U` (NaN becomes the lower bound).
    #[inline]
    pub fn clip_input(&self, u: &mut [f64]) {
        for (ui, b) in u.iter_mut().zip(&self.input_bounds) {
            *ui = if ui.is_nan() { b.lo } else { ui.clamp(b.lo, b.hi) };
        }
    }

    /// The input box as a [`NamedBox`].
    pub fn input_box(&self) -> NamedBox {
        let mut b = NamedBox::new();
        for (n, i) in self.inputs.iter().zip(&self.input_bounds) {
            b.set(n, *i);
        }
        b
    }

    /// The disturbance box as a [`NamedBox`].
    pub fn disturbance_box(&self) -> NamedBox {
        let mut b = NamedBox::new();
        for (n, i) in self.disturbances.iter().zip(&self.disturbance_bounds) {
            b.set(n, *i);
        }
        b
    }

    /// The system's frame: its position states and, for vehicles, its heading with its
    /// convention; `None` for a system without a workspace position (see [`Self::frame_error`]).
    pub fn frame(&self) -> Option<&Frame> {
        self.frame.as_ref().ok()
    }

    /// The position states of the plane the system is planned and drawn in: its frame's plane,
    /// or the first two states when it has no frame.
    pub fn position_plane(&self) -> [usize; 2] {
        self.frame().map_or([0, 1], |f| f.plane())
    }

    /// Why the system has no frame, if it has none (what was recognised, which key to add).
    pub fn frame_error(&self) -> Option<&str> {
        self.frame.as_ref().err().map(String::as_str)
    }

    /// Error variable names (docs/GUIDE.md §1): `e_<state>` for `difference`; for `planar_vehicle`
    /// `e_along, e_cross`, then `e_<state>` for every state but the plane's position, in state
    /// order (`e_along, e_cross, e_theta, e_v` for the paper's vehicle).
    pub fn error_vars(&self) -> Vec<String> {
        let mut v = Vec::with_capacity(self.states.len());
        if self.layout.rotated.is_some() {
            v.push("e_along".to_string());
            v.push("e_cross".to_string());
        }
        v.extend(self.layout.additive.iter().map(|&i| format!("e_{}", self.states[i])));
        v
    }

    /// The error variable of state `i` when `x_i = x_r,i + e_j` under the error map (every
    /// state of a difference map; the states but the position of a vehicle's, the heading
    /// up to wrapping): `j`.
    pub fn state_error(&self, i: usize) -> Option<usize> {
        let off = if self.layout.rotated.is_some() { 2 } else { 0 };
        self.layout.additive.iter().position(|&k| k == i).map(|k| k + off)
    }

    /// The state whose difference error variable `j` is (see [`Self::state_error`]); `None` for
    /// `e_along`, `e_cross`.
    pub fn error_state(&self, j: usize) -> Option<usize> {
        let off = if self.layout.rotated.is_some() { 2 } else { 0 };
        j.checked_sub(off).and_then(|k| self.layout.additive.get(k).copied())
    }

    /// The heading state of a `planar_vehicle` error map, whose error is wrapped.
    pub fn heading_state(&self) -> Option<usize> {
        self.layout.rotated.map(|(_, h, _)| h)
    }

    /// Resolves a name for an error bound: an error variable, or for `difference` a state name.
    pub fn error_var_index(&self, name: &str) -> Option<usize> {
        let vars = self.error_vars();
        vars.iter().position(|v| v == name).or_else(|| match self.error_map {
            ErrorMapKind::Difference => self.states.iter().position(|s| s == name),
            ErrorMapKind::PlanarVehicle => None,
        })
    }

    /// The exact error map `e = φ(x, x_r)`:
    /// `difference`: `e = x − x_r`;
    /// `planar_vehicle`: `e_along = t(θ_r)·Δp`, `e_cross = n(θ_r)·Δp` with the frame's axes
    /// ([`crate::frame`]; `sin θ_r Δx + cos θ_r Δy` and `cos θ_r Δx − sin θ_r Δy` in the paper's
    /// convention), `e_θ = wrap(θ − θ_r) ∈ (−π, π]`, `e_i = x_i − x_r,i` for the rest.
    pub fn error(&self, x: &[f64], x_r: &[f64], e: &mut [f64]) {
        let off = match self.layout.rotated {
            Some(([px, py], h, conv)) => {
                let (t, n) = conv.axes(x_r[h]);
                let (dx, dy) = (x[px] - x_r[px], x[py] - x_r[py]);
                e[0] = t[0] * dx + t[1] * dy;
                e[1] = n[0] * dx + n[1] * dy;
                2
            }
            None => 0,
        };
        let heading = self.heading_state();
        for (k, &i) in self.layout.additive.iter().enumerate() {
            let d = x[i] - x_r[i];
            e[off + k] = if Some(i) == heading { wrap_angle(d) } else { d };
        }
    }

    /// The inverse of [`System::error`]: `x = φ⁻¹(e, x_r)`. For `planar_vehicle`
    /// `Δp = e_along t(θ_r) + e_cross n(θ_r)` (`t`, `n` orthonormal), `θ = θ_r + e_θ`.
    pub fn state_from_error(&self, e: &[f64], x_r: &[f64], x: &mut [f64]) {
        let off = match self.layout.rotated {
            Some(([px, py], h, conv)) => {
                let (t, n) = conv.axes(x_r[h]);
                x[px] = x_r[px] + e[0] * t[0] + e[1] * n[0];
                x[py] = x_r[py] + e[0] * t[1] + e[1] * n[1];
                2
            }
            None => 0,
        };
        for (k, &i) in self.layout.additive.iter().enumerate() {
            x[i] = x_r[i] + e[off + k];
        }
    }

    /// Exact error dynamics `ė` (real trig) at a true state, reference state, true input,
    /// disturbance and reference input:
    /// `difference`: `ė = f(x, u, d) − f_r(x_r, u_r)`;
    /// `planar_vehicle` (`ω_r = θ̇_r`): `ė_along = ω_r e_cross + t(θ_r)·Δṗ`,
    /// `ė_cross = −ω_r e_along + n(θ_r)·Δṗ`, `ė_i = ẋ_i − ẋ_r,i` for the other states.
    /// No heap allocation for up to 16 states.
    pub fn error_derivative(&self, x: &[f64], x_r: &[f64], u: &[f64], d: &[f64], u_r: &[f64], out: &mut [f64]) {
        let n = self.states.len();
        let mut stack = [0.0; 32];
        let mut heap = Vec::new();
        let buf: &mut [f64] = if n <= 16 {
            &mut stack[..2 * n]
        } else {
            heap.resize(2 * n, 0.0);
            &mut heap
        };
        let (fx, fr) = buf.split_at_mut(n);
        self.f(x, u, d, fx);
        self.f_ref(x_r, u_r, fr);
        let off = match self.layout.rotated {
            Some(([px, py], h, conv)) => {
                let (t, nn) = conv.axes(x_r[h]);
                let (dx, dy) = (x[px] - x_r[px], x[py] - x_r[py]);
                let (ea, ec) = (t[0] * dx + t[1] * dy, nn[0] * dx + nn[1] * dy);
                let w = fr[h];
                let (dvx, dvy) = (fx[px] - fr[px], fx[py] - fr[py]);
                out[0] = w * ec + t[0] * dvx + t[1] * dvy;
                out[1] = -w * ea + nn[0] * dvx + nn[1] * dvy;
                2
            }
            None => 0,
        };
        for (k, &i) in self.layout.additive.iter().enumerate() {
            out[off + k] = fx[i] - fr[i];
        }
    }
}

/// `a` wrapped into `(−π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    let r = a.rem_euclid(2.0 * PI);
    if r > PI {
        r - 2.0 * PI
    } else {
        r
    }
}

fn parse_dynamics(
    spec: &Spec,
    section: &str,
    states: &[String],
    table: &std::collections::BTreeMap<String, String>,
    scope: &Scope,
    kind: &str,
) -> Result<Vec<Expr>> {
    for k in table.keys() {
        if !states.contains(k) {
            return Err(spec_err(format!("[{section}] has an entry for `{k}`, which is not a {kind}")));
        }
    }
    states
        .iter()
        .map(|st| {
            let text = table.get(st).ok_or_else(|| {
                spec_err(format!("[{section}] has no entry for the {kind} `{st}` (missing dynamics)"))
            })?;
            let line = spec.locate(section, st).map(|l| format!(", line {l}")).unwrap_or_default();
            Expr::parse(text, &format!("[{section}] `{st}`{line}"), scope)
        })
        .collect()
}

#[cfg(test)]
mod tests;
