//! Random programs built through the public API never panic: they solve or return a typed
//! error.

use funnel_core::{Monomial, NamedBox, Polynomial};
use funnel_sos::{AffinePolynomial, SosProgram, SosSettings};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_poly(rng: &mut ChaCha8Rng, vars: &[&str], max_deg: u32) -> Polynomial {
    let mut p = Polynomial::zero();
    for _ in 0..rng.gen_range(0..6) {
        let mut t = Polynomial::constant(rng.gen_range(-2.0..2.0));
        for v in vars {
            t = &t * &Polynomial::var(v).pow(rng.gen_range(0..=max_deg / vars.len() as u32 + 1));
        }
        p += &t;
    }
    p
}

#[test]
fn random_programs_do_not_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let vars = ["x", "y"];
    let settings = SosSettings::default();
    let (mut ok, mut err) = (0, 0);
    for _ in 0..60 {
        let mut prog = SosProgram::new();
        let g = prog.new_variable("g");
        let t = prog.new_parameter("t", rng.gen_range(-1.0..1.0)).unwrap();
        let mut built = || -> funnel_sos::Result<()> {
            let f = prog.new_free_polynomial(&vars, rng.gen_range(0..3))?;
            let p = random_poly(&mut rng, &vars, 4);
            let mut a = AffinePolynomial::from(&p) - g;
            match rng.gen_range(0..5) {
                0 => a = a + f.clone(),
                1 => a = a.try_mul(&AffinePolynomial::from(t))?,
                2 => a = a.try_mul(&f)?,
                _ => {}
            }
            match rng.gen_range(0..4) {
                0 => {
                    prog.add_sos(&a)?;
                }
                1 => {
                    let bx = NamedBox::new().with("x", -1.0, 1.0).unwrap();
                    prog.add_sos_on_box(&a, &bx, rng.gen_range(0..3) * 2)?;
                }
                2 => {
                    prog.add_equal(&a, &f)?;
                }
                _ => {
                    let b = [Monomial::new(vec![0, 0]), Monomial::new(vec![1, 0])];
                    let s = prog.new_sos_polynomial_with_basis(&vars, &b[..rng.gen_range(0..3)])?;
                    prog.add_sos(&(&a + s.polynomial()))?;
                }
            }
            if rng.gen_bool(0.5) {
                prog.maximize(g)?;
            }
            if rng.gen_bool(0.3) {
                prog.add_le(g, 1.0)?;
            }
            Ok(())
        };
        if built().is_err() {
            err += 1;
            continue;
        }
        match prog.solve(&settings) {
            Ok(s) => {
                let _ = s.certificate().passed();
                ok += 1
            }
            Err(e) => {
                let _ = e.to_string();
                err += 1
            }
        }
    }
    println!("{ok} solved, {err} typed errors");
    assert!(ok > 0 && err > 0);
}
