//! The region's bounds as parameters of a program ([`RegionParams`]), so that one compiled
//! program serves every scale `p`, and the box constraints they give.

use super::formulation::{Formulation, TIME};
use crate::error::{Result, SynthError};
use crate::spec::SynthesisSpec;
use funnel_core::{Polynomial, TimePolynomial};
use funnel_sos::expr::Param;
use funnel_sos::poly::AffinePolynomial;
use funnel_sos::program::{box_polynomial, SosProgram};
use funnel_sos::SetParameters;

/// Region-bound parameters shared by the constraints of one program.
///
/// A bound that varies with time must be affine, `lo(t) = lo₀ + lo₁t`. Its box is then
/// imposed as the two products `(z − lo(t))(H − z) ≥ 0` and `(z − L)(hi(t) − z) ≥ 0`, with
/// `L = min_{[0,T]} lo`, `H = max_{[0,T]} hi` (parameters as well): both are valid on the
/// region and affine in `t`, where the product `(z − lo(t))(hi(t) − z)` would be quadratic.
#[derive(Clone, Debug)]
pub struct RegionParams {
    /// Per variable: the parameters of the coefficients of `lo(t)` and `hi(t)`.
    params: Vec<(String, Vec<Param>, Vec<Param>)>,
    /// Per time-varying variable (same order, `None` for constant bounds): `L` and `H`.
    hull: Vec<Option<(Param, Param)>>,
    horizon: Option<f64>,
}

impl RegionParams {
    pub(crate) fn new(prog: &mut SosProgram, f: &Formulation, spec: &SynthesisSpec) -> Result<Self> {
        let mut params = Vec::new();
        let mut hull = Vec::new();
        let shape = spec.region_at_t(spec.p_max);
        for v in f.ivars.iter().chain(&f.region_vars).chain(&f.rate_vars).filter(|v| !f.evars.contains(v)) {
            if params.iter().any(|(n, _, _): &(String, Vec<Param>, Vec<Param>)| n == v) {
                continue;
            }
            let (dl, dh) =
                shape.iter().find(|(n, _, _)| n == v).map_or((1, 1), |(_, lo, hi)| (lo.degree() + 1, hi.degree() + 1));
            if dl > 2 || dh > 2 {
                return Err(SynthError::Spec(format!(
                    "[synthesis] region bound of `{v}`: a time-varying bound must be affine in t \
                     (e.g. \"2.0*(1 - t)\"), this one has degree {}",
                    dl.max(dh) - 1
                )));
            }
            let lo = (0..dl)
                .map(|k| prog.new_parameter(&format!("{v}.lo[{k}]"), -1.0))
                .collect::<funnel_sos::Result<Vec<_>>>()?;
            let hi = (0..dh)
                .map(|k| prog.new_parameter(&format!("{v}.hi[{k}]"), 1.0))
                .collect::<funnel_sos::Result<Vec<_>>>()?;
            hull.push(if dl > 1 || dh > 1 {
                Some((prog.new_parameter(&format!("{v}.min"), -1.0)?, prog.new_parameter(&format!("{v}.max"), 1.0)?))
            } else {
                None
            });
            params.push((v.clone(), lo, hi));
        }
        Ok(RegionParams { params, hull, horizon: f.horizon })
    }

    fn time_poly(c: &[Param]) -> Result<AffinePolynomial> {
        Ok(AffinePolynomial::from_terms(
            vec![TIME.to_string()],
            c.iter().enumerate().map(|(k, p)| (vec![k as u32], funnel_sos::expr::AffineExpr::from(*p))),
        )?)
    }

    /// The box constraints `g_k` for the region and unit variables among `vars`.
    pub(crate) fn boxes(&self, f: &Formulation, vars: &[String]) -> Result<Vec<AffinePolynomial>> {
        let mut g = Vec::new();
        for ((v, lo, hi), hull) in self.params.iter().zip(&self.hull) {
            if vars.contains(v) {
                match hull {
                    None => g.push(box_polynomial(v, lo[0], hi[0])?),
                    Some((l, h)) => {
                        let z = AffinePolynomial::from(&Polynomial::var(v));
                        let above_lo = &z - &Self::time_poly(lo)?;
                        let below_hi = &Self::time_poly(hi)? - &z;
                        let above_min = &z - &AffinePolynomial::constant(*l);
                        let below_max = &AffinePolynomial::constant(*h) - &z;
                        g.push(above_lo.try_mul(&below_max)?);
                        g.push(above_min.try_mul(&below_hi)?);
                    }
                }
            }
        }
        for v in &f.unit_vars {
            if vars.contains(v) {
                g.push(box_polynomial(v, -1.0, 1.0)?);
            }
        }
        if let Some(ball) = &f.lumped_ball {
            if ball.terms.iter().all(|(n, _)| vars.contains(n)) {
                g.push(AffinePolynomial::from(&ball.polynomial()));
            }
        }
        Ok(g)
    }

    /// Sets the bounds to `R^s_p(t)` ([`SynthesisSpec::region_at_t`]).
    pub fn set(
        &self,
        solver: &mut impl SetParameters,
        region: &[(String, TimePolynomial, TimePolynomial)],
    ) -> Result<()> {
        for ((v, lo, hi), hull) in self.params.iter().zip(&self.hull) {
            let (_, l, h) = region
                .iter()
                .find(|(n, _, _)| n == v)
                .ok_or_else(|| SynthError::Spec(format!("region has no bound for `{v}`")))?;
            for (side, params, q) in [("lower", lo, l), ("upper", hi, h)] {
                if q.degree() + 1 > params.len() {
                    return Err(SynthError::Spec(format!(
                        "the {side} bound of `{v}` has degree {} in t, more than the program's {}",
                        q.degree(),
                        params.len() - 1
                    )));
                }
                for (k, p) in params.iter().enumerate() {
                    solver.set_parameter(*p, q.0.get(k).copied().unwrap_or(0.0))?;
                }
            }
            if let Some((pl, ph)) = hull {
                // Affine bounds: the extremes over [0, T] are at the ends.
                let t_end = self.horizon.unwrap_or(0.0);
                solver.set_parameter(*pl, l.eval(0.0).min(l.eval(t_end)))?;
                solver.set_parameter(*ph, h.eval(0.0).max(h.eval(t_end)))?;
            }
        }
        Ok(())
    }
}
