//! A generator's funnel as a picture: its cross-sections over the admissible region, drawn in
//! two error coordinates as an SVG figure (`funnel show --svg`).
//!
//! Which sections: a time-varying generator is drawn at five times across `[0, T]` (the funnel
//! changes along its clock); a time-invariant one at five values of the first restricted
//! reference state `V̂` depends on (or, when it depends on none, of the first restricted one,
//! and the sections then coincide — the caption says so). The other reference states sit at the
//! centre of their range, or at 0 when the region leaves them free. Which plane: for
//! `planar_vehicle` errors, the position around the reference in world coordinates at heading
//! 0 (the system's frame says which way that points), the ellipse a collision checker uses;
//! for `difference` errors, the first two errors. The tracking box `E` is drawn dashed in the same plane.
//!
//! Each cross-section is the exact projection of `{e : V̂(t, e, x_r) ≤ β}` when `V̂` is quadratic
//! in `e` ([`funnel_core::FunnelEvaluator::project`]). For a quartic `V̂` it is the projection of
//! the funnel's proved outer ellipse, and the caption says so.

use anyhow::{bail, Result};
use funnel_core::{ErrorMapKind, FunnelGenerator, System};
use std::fmt::Write as _;
use std::path::Path;

/// Sections drawn.
const SECTIONS: usize = 5;
/// Image size, px (square plot area plus a caption band).
const SIZE_PX: f64 = 640.0;

/// One drawn cross-section.
pub(crate) struct Section {
    /// What it is drawn at (`v_r = 1.50`, `t = 0.25 s`).
    pub label: String,
    /// Centre in the drawn plane.
    pub centre: [f64; 2],
    /// Shape matrix `Σ`: the ellipse `{c + y : yᵀ Σ⁻¹ y ≤ 1}`.
    pub shape: [[f64; 2]; 2],
}

/// What `funnel show` prints and draws of a generator's funnel.
pub(crate) struct Sections {
    /// The drawn plane's axis names.
    pub axes: [String; 2],
    /// The sections, in the order of the varied quantity.
    pub sections: Vec<Section>,
    /// The tracking box in the drawn plane, `[x0, y0, x1, y1]`, when both bounds exist.
    pub tracking: Option<[f64; 4]>,
    /// Half-width of the funnel in every error coordinate at the region's centre (t = 0).
    pub half_widths: Vec<f64>,
    /// One line on what is drawn.
    pub caption: String,
}

/// The cross-sections of `g` (see the module documentation).
pub(crate) fn cross_sections(g: &FunnelGenerator, system: &System) -> Result<Sections> {
    if g.error_vars.len() < 2 {
        bail!("the picture needs two error coordinates; `{}` has {}", g.name, g.error_vars.len());
    }
    let ev = g.evaluator()?;
    let base = g.reference_centre(0.0, &funnel_core::NamedBox::new());
    let half_widths = (0..g.error_vars.len())
        .map(|i| ev.project(0.0, &base, &[i]).map(|e| e.shape[(0, 0)].max(0.0).sqrt()))
        .collect::<funnel_core::Result<Vec<_>>>()?;

    // The points (t, x_r) to draw at, with their labels.
    let mut points: Vec<(String, f64, Vec<f64>)> = Vec::new();
    let caption;
    if let Some(h) = g.horizon {
        for k in 0..SECTIONS {
            let t = h * k as f64 / (SECTIONS - 1) as f64;
            points.push((format!("t = {t:.2} s"), t, g.reference_centre(t, &funnel_core::NamedBox::new())));
        }
        caption = format!("cross-sections at {SECTIONS} times over the horizon T = {h} s");
    } else {
        let hull = g.region.hull();
        let restricted: Vec<usize> =
            (0..g.ref_state_vars.len()).filter(|&i| hull.get(&g.ref_state_vars[i]).is_some()).collect();
        let depends = restricted.iter().copied().find(|&i| g.v.depends_on(&g.ref_state_vars[i]));
        match depends.or(restricted.first().copied()) {
            Some(i) => {
                let name = &g.ref_state_vars[i];
                let iv = hull.get(name).expect("restricted");
                for k in 0..SECTIONS {
                    let v = iv.lo + (iv.hi - iv.lo) * k as f64 / (SECTIONS - 1) as f64;
                    let mut xr = base.clone();
                    xr[i] = v;
                    points.push((format!("{name} = {v:.3}"), 0.0, xr));
                }
                caption = if depends.is_some() {
                    format!("cross-sections at {SECTIONS} values of {name} over [{:.3}, {:.3}]", iv.lo, iv.hi)
                } else {
                    format!(
                        "V̂ does not depend on {name} (nor on any restricted reference state): the {SECTIONS} sections over [{:.3}, {:.3}] coincide",
                        iv.lo, iv.hi
                    )
                };
            }
            None => {
                points.push(("x_r = 0".into(), 0.0, base.clone()));
                caption = "the cross-section at x_r = 0 (no restricted reference state)".into();
            }
        }
    }

    let caption = if ev.projection_is_exact() {
        caption
    } else {
        format!("{caption}; V̂ is quartic in the errors: each section is the projection of its proved outer ellipse")
    };
    // A vehicle is drawn in the world around its reference position at zero heading; its
    // frame says which states are the position and which way zero heading points.
    let vehicle = match system.error_map {
        ErrorMapKind::PlanarVehicle => system.frame().and_then(|f| f.heading.map(|h| (f.plane(), h))),
        ErrorMapKind::Difference => None,
    };
    let mut sections = Vec::new();
    for (label, t, mut xr) in points {
        let el = match vehicle {
            Some((plane, h)) => {
                xr[plane[0]] = 0.0;
                xr[plane[1]] = 0.0;
                xr[h.state] = 0.0;
                ev.world_ellipse(system, t, &xr, &plane)?
            }
            None => ev.project(t, &xr, &[0, 1])?,
        };
        let s = &el.shape;
        sections.push(Section {
            label,
            centre: [el.center[0], el.center[1]],
            shape: [[s[(0, 0)], s[(0, 1)]], [s[(1, 0)], s[(1, 1)]]],
        });
    }
    let (axes, tracking) = match vehicle {
        Some((plane, h)) => {
            // At zero heading Δp = e_along·t + e_cross·n with t = d₀ and n = σJd₀, each along an
            // axis: the tracking box's image is the box of its corners' images.
            let (t, n) = h.convention.axes(0.0);
            let bounds = g.tracking_bounds.first().copied().flatten().zip(g.tracking_bounds.get(1).copied().flatten());
            let tracking = bounds.map(|(a, c)| {
                let mut out = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
                for ea in [a.lo, a.hi] {
                    for ec in [c.lo, c.hi] {
                        for k in 0..2 {
                            let p = ea * t[k] + ec * n[k];
                            out[k] = out[k].min(p);
                            out[k + 2] = out[k + 2].max(p);
                        }
                    }
                }
                out
            });
            let name = |k: usize| {
                let st = &system.states[plane[k]];
                let fwd = if t[k] > 0.5 {
                    " (forward)"
                } else if t[k] < -0.5 {
                    " (backward)"
                } else {
                    ""
                };
                format!("{st} − {} [m]{fwd}", system.reference.states[plane[k]])
            };
            ([name(0), name(1)], tracking)
        }
        None => {
            let t = g.tracking_bounds.first().copied().flatten().zip(g.tracking_bounds.get(1).copied().flatten());
            ([g.error_vars[0].clone(), g.error_vars[1].clone()], t.map(|(x, y)| [x.lo, y.lo, x.hi, y.hi]))
        }
    };
    Ok(Sections { axes, sections, tracking, half_widths, caption })
}

/// Semi-axes `(a ≥ b)` and the major axis's angle (radians from the x axis) of `Σ`.
fn geometry(s: &[[f64; 2]; 2]) -> Option<(f64, f64, f64)> {
    let (p, q, r) = (s[0][0], s[0][1], s[1][1]);
    let mean = 0.5 * (p + r);
    let d = (0.25 * (p - r) * (p - r) + q * q).sqrt();
    let (l1, l2) = (mean + d, mean - d);
    let angle = 0.5 * (2.0 * q).atan2(p - r);
    (l1.is_finite() && l2 > 0.0 && angle.is_finite()).then(|| (l1.sqrt(), l2.sqrt(), angle))
}

/// Colour of section `k` of `n`: blue to orange, through a grey-free path.
fn colour(k: usize, n: usize) -> String {
    let f = if n <= 1 { 0.0 } else { k as f64 / (n - 1) as f64 };
    let (a, b) = ([30.0, 136.0, 229.0], [251.0, 140.0, 0.0]);
    let c: Vec<u8> = (0..3).map(|i| (a[i] + (b[i] - a[i]) * f).round() as u8).collect();
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

fn num(x: f64) -> String {
    let s = format!("{x:.5}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// The figure as SVG text, in pixel coordinates (fonts stay legible whatever the data's scale).
pub(crate) fn funnel_svg(g: &FunnelGenerator, s: &Sections) -> String {
    // Data bounds: every ellipse's bounding box and the tracking box.
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    let mut grow = |x0: f64, y0: f64, x1: f64, y1: f64| {
        b = [b[0].min(x0), b[1].min(y0), b[2].max(x1), b[3].max(y1)];
    };
    for sec in &s.sections {
        let (hx, hy) = (sec.shape[0][0].max(0.0).sqrt(), sec.shape[1][1].max(0.0).sqrt());
        grow(sec.centre[0] - hx, sec.centre[1] - hy, sec.centre[0] + hx, sec.centre[1] + hy);
    }
    if let Some(t) = s.tracking {
        grow(t[0], t[1], t[2], t[3]);
    }
    if !b.iter().all(|v| v.is_finite()) || b[2] <= b[0] || b[3] <= b[1] {
        b = [-1.0, -1.0, 1.0, 1.0];
    }
    // A square data window (equal scales: the ellipses' shapes are true) with a margin.
    let (cx, cy) = (0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]));
    let half = 0.5 * (b[2] - b[0]).max(b[3] - b[1]) * 1.15;
    let (x0, y0, side) = (cx - half, cy - half, 2.0 * half);
    // Pixel layout: the plot square, axis labels left and below, the legend and the caption.
    let (left, top, plot) = (80.0, 20.0, SIZE_PX - 100.0);
    let scale = plot / side;
    let px = |x: f64| left + (x - x0) * scale;
    let py = |y: f64| top + plot - (y - y0) * scale;
    let n = s.sections.len();
    let legend_rows = n.div_ceil(3) as f64;
    let height = top + plot + 60.0 + 20.0 * legend_rows + 40.0;
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#,
        w = num(SIZE_PX),
        h = num(height)
    );
    let _ = writeln!(o, r#"<title>funnel of {}: {}</title>"#, esc(&g.name), esc(&s.caption));
    let _ = writeln!(
        o,
        r##"<rect x="{}" y="{}" width="{p}" height="{p}" fill="none" stroke="#555"/>"##,
        num(left),
        num(top),
        p = num(plot)
    );
    if x0 < 0.0 && x0 + side > 0.0 {
        let _ = writeln!(
            o,
            r##"<line x1="{x}" y1="{}" x2="{x}" y2="{}" stroke="#ccc"/>"##,
            num(top),
            num(top + plot),
            x = num(px(0.0))
        );
    }
    if y0 < 0.0 && y0 + side > 0.0 {
        let _ = writeln!(
            o,
            r##"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#ccc"/>"##,
            num(left),
            num(left + plot),
            y = num(py(0.0))
        );
    }
    // Ticks at the ends and the centre of each axis.
    for k in 0..3 {
        let v = x0 + side * k as f64 / 2.0;
        let _ = writeln!(
            o,
            r##"<text x="{}" y="{}" text-anchor="middle" fill="#333">{}</text>"##,
            num(px(v)),
            num(top + plot + 16.0),
            tick(v)
        );
        let w = y0 + side * k as f64 / 2.0;
        let _ = writeln!(
            o,
            r##"<text x="{}" y="{}" text-anchor="end" fill="#333">{}</text>"##,
            num(left - 6.0),
            num(py(w) + 4.0),
            tick(w)
        );
    }
    let _ = writeln!(
        o,
        r##"<text x="{}" y="{}" text-anchor="middle" fill="#333">{}</text>"##,
        num(left + plot / 2.0),
        num(top + plot + 34.0),
        esc(&s.axes[0])
    );
    let (lx, ly) = (left - 60.0, top + plot / 2.0);
    let _ = writeln!(
        o,
        r##"<text x="{x}" y="{y}" text-anchor="middle" fill="#333" transform="rotate(-90 {x} {y})">{}</text>"##,
        esc(&s.axes[1]),
        x = num(lx),
        y = num(ly)
    );
    if let Some(t) = s.tracking {
        let _ = writeln!(
            o,
            r##"<rect id="tracking" x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#2e7d32" stroke-width="1.5" stroke-dasharray="6 4"/>"##,
            num(px(t[0])),
            num(py(t[3])),
            num((t[2] - t[0]) * scale),
            num((t[3] - t[1]) * scale)
        );
    }
    let _ = writeln!(o, r#"<g id="sections">"#);
    for (k, sec) in s.sections.iter().enumerate() {
        if let Some((a, bb, angle)) = geometry(&sec.shape) {
            let c = colour(k, n);
            let (ex, ey) = (px(sec.centre[0]), py(sec.centre[1]));
            let _ = writeln!(
                o,
                r#"<ellipse cx="{x}" cy="{y}" rx="{}" ry="{}" transform="rotate({} {x} {y})" fill="{c}" fill-opacity="0.06" stroke="{c}" stroke-width="1.5"><title>{}</title></ellipse>"#,
                num(a * scale),
                num(bb * scale),
                num(-angle.to_degrees()),
                esc(&sec.label),
                x = num(ex),
                y = num(ey)
            );
        }
    }
    let _ = writeln!(o, "</g>");
    // The legend, three entries a row, then the caption.
    let legend_top = top + plot + 58.0;
    for (k, sec) in s.sections.iter().enumerate() {
        let x = left + (k % 3) as f64 * plot / 3.0;
        let y = legend_top + (k / 3) as f64 * 20.0;
        let _ = writeln!(
            o,
            r#"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="{}" stroke-width="3"/>"#,
            num(x),
            num(x + 20.0),
            colour(k, n),
            y = num(y - 4.0)
        );
        let _ = writeln!(o, r##"<text x="{}" y="{}" fill="#333">{}</text>"##, num(x + 26.0), num(y), esc(&sec.label));
    }
    let tracking = if s.tracking.is_some() { "; dashed: the tracking box" } else { "" };
    let caption = format!("{}: {}{tracking}", g.name, s.caption);
    for (k, line) in wrap(&caption, 90).iter().enumerate() {
        let _ = writeln!(
            o,
            r##"<text x="{}" y="{}" font-size="11" fill="#333">{}</text>"##,
            num(left),
            num(legend_top + 20.0 * legend_rows + 4.0 + 14.0 * k as f64),
            esc(line)
        );
    }
    o.push_str("</svg>\n");
    o
}

/// `text` in lines of at most about `width` characters, broken at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = vec![String::new()];
    for word in text.split(' ') {
        let last = lines.last_mut().expect("one line");
        if !last.is_empty() && last.chars().count() + 1 + word.chars().count() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

/// A tick label: three decimals.
fn tick(v: f64) -> String {
    if v.abs() < 1e-12 {
        "0".into()
    } else {
        format!("{v:.3}")
    }
}

/// Writes the figure atomically.
pub(crate) fn write_funnel_svg(g: &FunnelGenerator, s: &Sections, path: &Path) -> Result<()> {
    funnel_core::atomic::write_atomic(path, funnel_svg(g, s).as_bytes())?;
    Ok(())
}

fn esc(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}
