//! Unit tests of the expression module, all driven through [`Expr::parse`] on one scope:
//! evaluation (exact, compiled, and of the printed form), polynomials and Taylor models, and
//! the parser's errors and robustness.

use super::*;
use crate::error::{CoreError, Result};
use crate::interval::NamedBox;
use crate::polynomial::Polynomial;
use crate::taylor::{TaylorContext, TaylorModel};

fn scope() -> Scope {
    Scope::new(&["theta", "omega", "u", "v", "d"], &[("l".to_string(), 0.3)])
}

fn parse(s: &str) -> Result<Expr> {
    Expr::parse(s, "test", &scope())
}

fn at(e: &Expr, theta: f64, omega: f64) -> f64 {
    e.eval(&|n| match n {
        "theta" => Some(theta),
        "omega" => Some(omega),
        "u" => Some(0.5),
        "v" => Some(2.0),
        "d" => Some(-0.01),
        _ => None,
    })
    .unwrap()
}

#[test]
fn parses_and_evaluates() {
    let cases: [(&str, f64); 10] = [
        ("omega - 0.2*sin(theta)", 0.7 - 0.2 * 0.3f64.sin()),
        ("sin(theta) + u", 0.3f64.sin() + 0.5),
        ("-theta^2", -0.09),
        ("2^3*theta", 2.4),
        ("1e-3*omega + .5 - 2.5E+1", 0.0007 + 0.5 - 25.0),
        ("v/l*u", 2.0 / 0.3 * 0.5),
        ("theta / (2*l)", 0.3 / 0.6),
        ("cos(theta + omega)^2 - -1", 1.0f64.cos().powi(2) + 1.0),
        ("v*sin(theta) + v*cos(theta)*d", 2.0 * 0.3f64.sin() - 0.02 * 0.3f64.cos()),
        ("pi*(theta - omega)", std::f64::consts::PI * -0.4),
    ];
    for (s, want) in cases {
        let e = parse(s).unwrap();
        assert!((at(&e, 0.3, 0.7) - want).abs() < 1e-12, "{s}: {} vs {want}", at(&e, 0.3, 0.7));
        // Display re-parses to the same value.
        let again = parse(&e.to_string()).unwrap();
        assert!((at(&again, 0.3, 0.7) - want).abs() < 1e-12, "{s} -> {e}");
        // Compiled evaluation agrees.
        let c = e.compile(&[&["theta", "omega"][..], &["u", "v", "d"][..]]).unwrap();
        assert!((c.eval(&[&[0.3, 0.7], &[0.5, 2.0, -0.01]]) - want).abs() < 1e-12);
    }
    let e = parse("omega - 0.2*sin(theta)").unwrap();
    assert_eq!(e.variables().into_iter().collect::<Vec<_>>(), vec!["omega", "theta"]);
}

#[test]
fn polynomials_and_taylor_models() {
    let e = parse("(theta + 2*omega)^2/4 - l*u").unwrap();
    let p = e.to_polynomial().unwrap();
    assert!((p.eval_named(&[("theta", 0.3), ("omega", 0.7), ("u", 0.5)]).unwrap() - at(&e, 0.3, 0.7)).abs() < 1e-12);
    let trig = parse("sin(theta)*omega").unwrap();
    assert!(trig.to_polynomial().is_err());
    let dom = NamedBox::new().with("theta", -0.5, 0.5).unwrap().with("omega", -1.0, 1.0).unwrap();
    let ctx = TaylorContext::new(dom, 3);
    let tm = trig.to_taylor(&ctx, &[]).unwrap();
    for i in 0..=40 {
        for j in 0..=40 {
            let (t, w) = (-0.5 + i as f64 / 40.0, -1.0 + 2.0 * j as f64 / 40.0);
            let err = at(&trig, t, w) - tm.poly.eval_named(&[("theta", t), ("omega", w)]).unwrap();
            assert!(tm.remainder.contains(err));
        }
    }
    // Substitution theta -> theta_r + e.
    let sub = TaylorModel::exact(Polynomial::var("theta_r") + Polynomial::var("e"));
    let dom = NamedBox::new().with("theta_r", -0.3, 0.3).unwrap().with("e", -0.2, 0.2).unwrap();
    let tm = parse("sin(theta)").unwrap().to_taylor(&TaylorContext::new(dom, 3), &[("theta", sub)]).unwrap();
    let err = 0.4f64.sin() - tm.poly.eval_named(&[("theta_r", 0.25), ("e", 0.15)]).unwrap();
    assert!(tm.remainder.contains(err));
}

#[test]
fn errors_name_the_text_and_position() {
    let cases = [
        ("omega - 0.2*sin(theta", "unclosed", 15),
        ("omega + foo", "unknown variable `foo`", 8),
        ("omega / theta", "variable `theta`", 8),
        ("omega / (2*u + 1)", "variable `u`", 8),
        ("theta^-1", "non-negative integer", 6),
        ("theta^1.5", "non-negative integer", 6),
        ("tan(theta)", "unknown function `tan`", 0),
        ("2theta", "write `*`", 1),
        ("omega +", "end of expression", 7),
        ("", "empty", 0),
        ("omega ) ", "unexpected `)`", 6),
        ("theta / 0", "which is 0", 8),
        ("1e999", "not finite", 0),
        ("theta^2^2", "chained", 7),
        ("sin theta", "needs an argument", 0),
    ];
    for (text, msg, pos) in cases {
        match parse(text) {
            Err(CoreError::Parse { position, message, text: t, context }) => {
                assert!(message.contains(msg), "{text}: {message}");
                assert_eq!(position, pos, "{text}: {message}");
                assert_eq!(t, text);
                assert_eq!(context, "test");
            }
            other => panic!("{text}: expected a parse error, got {other:?}"),
        }
    }
}

#[test]
fn garbage_never_panics() {
    let garbage = [
        "((((",
        "))))",
        "*",
        "^",
        "sin(",
        "cos()",
        "1..2",
        "1e",
        "e1",
        "θ + 1",
        "x@y",
        "--",
        "+-+-1",
        "sin(sin(sin(",
        "\u{0}",
        "1/",
        "1/(",
        "é",
        "omega*",
        "(omega))",
        "9999999999999999999999^2",
        "theta^99999999999",
    ];
    for g in garbage {
        let _ = parse(g);
    }
    assert!(parse("--omega").is_ok());
}
