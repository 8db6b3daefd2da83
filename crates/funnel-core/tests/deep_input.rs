//! Hostile inputs: nesting and chains 100 000 deep, huge exponents and degrees, malformed JSON
//! polynomials. Each either works (within the limits, with the right value) or is an `Err`
//! naming the limit — never a stack overflow, an arithmetic-overflow panic or a wrapped value.
//!
//! The tests run on the default test thread (2 MiB of stack, no `RUST_MIN_STACK`), and pass
//! in every profile: `cargo test` and `cargo test --profile ci` (overflow checks on), and
//! `cargo test --release` (a wrapped value still fails the value assertions).

use funnel_core::expr::{MAX_EXPR_DEPTH, MAX_EXPR_LEN};
use funnel_core::polynomial::{MAX_DEGREE, MAX_PRODUCT_TERMS};
use funnel_core::{
    CompiledPolynomial, CoreError, Expr, FunnelGenerator, Interval, Monomial, NamedBox, Polynomial, Scope, System,
    TaylorContext, TaylorModel,
};

const DEEP: usize = 100_000;

fn scope() -> Scope {
    Scope::new(&["x", "y"], &[("l".to_string(), 0.5)])
}

fn parse(text: &str) -> funnel_core::Result<Expr> {
    Expr::parse(text, "[system.dynamics] `x`, line 12", &scope())
}

fn at(e: &Expr, x: f64) -> f64 {
    e.eval(&|n| match n {
        "x" => Some(x),
        "y" => Some(0.25),
        _ => None,
    })
    .unwrap()
}

fn ctx(degree: u32) -> TaylorContext {
    TaylorContext::new(NamedBox::new().with("x", -1.0, 1.0).unwrap().with("y", -1.0, 1.0).unwrap(), degree)
}

/// `open` repeated `n` times, `inner`, `close` repeated `n` times.
fn nest(open: &str, inner: &str, close: &str, n: usize) -> String {
    let mut s = String::with_capacity(n * (open.len() + close.len()) + inner.len());
    for _ in 0..n {
        s.push_str(open);
    }
    s.push_str(inner);
    for _ in 0..n {
        s.push_str(close);
    }
    s
}

/// `term sep term sep … term`, `n` terms.
fn chain(term: &str, sep: &str, n: usize) -> String {
    vec![term; n].join(sep)
}

/// Asserts a parse error that names the depth limit, at byte `position`, with the context and
/// a short message even for a huge text.
fn assert_too_deep(text: &str, position: usize) {
    match parse(text) {
        Err(e @ CoreError::Parse { .. }) => {
            let CoreError::Parse { position: p, ref message, ref context, .. } = e else { unreachable!() };
            assert!(message.contains(&format!("MAX_EXPR_DEPTH = {MAX_EXPR_DEPTH}")), "{message}");
            assert_eq!(context, "[system.dynamics] `x`, line 12");
            assert_eq!(p, position, "{message}");
            let shown = e.to_string();
            assert!(shown.len() < 1000, "the message quotes an excerpt, not {} bytes", shown.len());
            assert!(shown.contains("line 12") && shown.contains("MAX_EXPR_DEPTH"), "{shown}");
        }
        other => panic!("expected a depth error, got {:?}", other.map(|_| "an expression")),
    }
}

#[test]
fn nesting_100_000_deep_is_refused_naming_the_limit() {
    // Refused at the (MAX_EXPR_DEPTH + 1)-th parenthesis, call or sign, on the way down.
    assert_too_deep(&nest("(", "x", ")", DEEP), MAX_EXPR_DEPTH);
    assert_too_deep(&nest("-(", "x", ")", DEEP), 2 * MAX_EXPR_DEPTH + 1);
    assert_too_deep(&nest("sin(", "x", ")", DEEP), 4 * MAX_EXPR_DEPTH);
    assert_too_deep(&nest("cos(1+x*", "y", ")", DEEP), 8 * MAX_EXPR_DEPTH);
    assert_too_deep(&format!("{}x", "-".repeat(DEEP)), MAX_EXPR_DEPTH);
    assert_too_deep(&format!("{}x", "+-".repeat(DEEP)), 2 * MAX_EXPR_DEPTH + 1);
    // Unclosed deep input too: the limit is hit before the missing `)` would be noticed.
    assert_too_deep(&"(".repeat(DEEP), MAX_EXPR_DEPTH);
    // Operations nested inside one another count even without parentheses to recurse on.
    assert_too_deep(&format!("{}x", "-".repeat(MAX_EXPR_DEPTH + 1)), MAX_EXPR_DEPTH);
}

#[test]
fn unary_plus_adds_no_level() {
    let e = parse(&format!("{}x", "+".repeat(DEEP))).unwrap();
    assert_eq!(e, Expr::Var("x".into()));
}

/// Trees exactly `MAX_EXPR_DEPTH` deep with every kind of node — a power over `sin` over a sum
/// over a product at every level — go through every pass; one level more is refused.
#[test]
fn the_worst_shape_at_the_limit_works_through_every_pass() {
    let inner = |levels: usize| nest("sin(0.5 + 0.5*", "x", ")^1", levels);
    // Four operations per level: Pow(Fn(Sum(0.5, Product(0.5, …)))).
    let levels = MAX_EXPR_DEPTH / 4;
    let e = parse(&inner(levels)).unwrap();
    let mut want = 0.3f64;
    for _ in 0..levels {
        want = (0.5 + 0.5 * want).sin().powi(1);
    }
    assert_eq!(at(&e, 0.3), want);
    let c = e.compile(&[&["x", "y"][..]]).unwrap();
    assert_eq!(c.eval(&[&[0.3, 0.25]]), want);
    let again = parse(&e.to_string()).unwrap();
    assert_eq!(again, e);
    assert!(e.to_polynomial().is_err());
    let tm = e.to_taylor(&ctx(3), &[]).unwrap();
    for k in 0..=20 {
        let x = -1.0 + 0.1 * k as f64;
        let err = at(&e, x) - tm.poly.eval_named(&[("x", x)]).unwrap();
        assert!(tm.remainder.contains(err), "{err} at {x} outside {:?}", tm.remainder);
    }
    assert!(e.variables().contains("x") && e.has_trig() && !e.occurs_outside_trig("x"));
    drop(e);
    // The 201st operation from the leaf is the outermost product, `0.5*…` at byte 10.
    assert_too_deep(&inner(levels + 1), "sin(0.5 + ".len());

    // The same without trig, with signs: Sum(1, Product(0.5, Neg(Pow(…)))) per level, and the
    // polynomial pass too.
    let text = nest("1 - 0.5*-(", "x", ")^1", levels);
    let e = parse(&text).unwrap();
    let mut want = 0.3f64;
    for _ in 0..levels {
        want = 1.0 - 0.5 * -want;
    }
    assert_eq!(at(&e, 0.3), want);
    let p = e.to_polynomial().unwrap();
    assert!(p.degree() == 1 && (p.eval_named(&[("x", 0.3)]).unwrap() - want).abs() < 1e-12);
    let tm = e.to_taylor(&ctx(3), &[]).unwrap();
    assert!(tm.is_exact() && tm.poly.approx_eq(&p, 1e-12));
    assert_eq!(parse(&e.to_string()).unwrap(), e);
    // The 201st operation from the leaf is the outermost power, whose base starts at byte 9.
    assert_too_deep(&nest("1 - 0.5*-(", "x", ")^1", levels + 1), "1 - 0.5*-".len());

    // At the parser's nesting limit: 200 calls (200 Fn nodes) and 200 parentheses.
    let e = parse(&nest("sin(", "x", ")", MAX_EXPR_DEPTH)).unwrap();
    let mut want = 0.3f64;
    for _ in 0..MAX_EXPR_DEPTH {
        want = want.sin();
    }
    assert_eq!(at(&e, 0.3), want);
    assert_eq!(e.compile(&[&["x"][..]]).unwrap().eval(&[&[0.3]]), want);
    assert_eq!(parse(&e.to_string()).unwrap(), e);
    let tm = e.to_taylor(&ctx(3), &[]).unwrap();
    assert!(tm.remainder.contains(want - tm.poly.eval_named(&[("x", 0.3)]).unwrap()));
    let e = parse(&nest("(", "x*y + 1", ")", MAX_EXPR_DEPTH)).unwrap();
    assert_eq!(at(&e, 2.0), 1.5);
    let e = parse(&format!("{}x", "-".repeat(MAX_EXPR_DEPTH))).unwrap();
    assert_eq!(at(&e, 2.0), 2.0);
    assert_eq!(e.to_polynomial().unwrap(), Polynomial::var("x"));
}

#[test]
fn depth_150_evaluates_correctly() {
    let e = parse(&nest("(", "x + 1", ")", 150)).unwrap();
    assert_eq!(at(&e, 2.0), 3.0);
    let e = parse(&nest("(1 + ", "x", ")", 150)).unwrap();
    assert_eq!(at(&e, 2.0), 152.0);
    assert_eq!(e.to_polynomial().unwrap(), Polynomial::var("x") + 150.0);
    let e = parse(&nest("cos(", "x", ")", 150)).unwrap();
    let mut want = 0.7f64;
    for _ in 0..150 {
        want = want.cos();
    }
    assert_eq!(at(&e, 0.7), want);
    let e = parse(&nest("-(", "x", ")", 75)).unwrap();
    assert_eq!(at(&e, 2.0), -2.0);
    let e = parse(&nest("-(", "x", ")", 150)).unwrap();
    assert_eq!(at(&e, 2.0), 2.0);
    assert_eq!(e.to_polynomial().unwrap(), Polynomial::var("x"));
}

#[test]
fn chains_100_000_long_are_flat_and_evaluate() {
    let sum = parse(&chain("x", "+", DEEP)).unwrap();
    assert_eq!(at(&sum, 0.5), DEEP as f64 * 0.5);
    assert_eq!(sum.to_polynomial().unwrap(), Polynomial::var("x") * DEEP as f64);
    let tm = sum.to_taylor(&ctx(3), &[]).unwrap();
    assert!(tm.is_exact() && tm.poly == Polynomial::var("x") * DEEP as f64);
    assert_eq!(sum.compile(&[&["x"][..]]).unwrap().eval(&[&[0.5]]), DEEP as f64 * 0.5);
    let shown = sum.to_string();
    assert_eq!(parse(&shown).unwrap(), sum);

    let diff = parse(&chain("x", " - ", DEEP)).unwrap();
    assert_eq!(at(&diff, 1.0), 2.0 - DEEP as f64);
    let mixed = parse(&chain("sin(x)", "+", DEEP)).unwrap();
    assert!((at(&mixed, 0.5) - DEEP as f64 * 0.5f64.sin()).abs() < 1e-6);

    // Constant chains: exact, through every pass.
    let consts = parse(&chain("l", "*", 1000)).unwrap();
    assert_eq!(at(&consts, 0.0), 0.5f64.powi(1000));
    let quotient = parse(&format!("x{}", "/2".repeat(DEEP))).unwrap();
    assert_eq!(at(&quotient, 1.0), 0.0);
    assert_eq!(
        parse(&format!("x{}", "/2".repeat(10))).unwrap().to_polynomial().unwrap(),
        Polynomial::var("x") * 2f64.powi(-10)
    );
}

#[test]
fn long_products_are_refused_at_the_degree_limit() {
    let prod = parse(&chain("x", "*", DEEP)).unwrap();
    assert_eq!(at(&prod, 1.0), 1.0);
    assert_eq!(at(&prod, -1.0), 1.0);
    assert_eq!(prod.compile(&[&["x"][..]]).unwrap().eval(&[&[1.0]]), 1.0);
    for e in [prod.to_polynomial().unwrap_err(), prod.to_taylor(&ctx(3), &[]).unwrap_err()] {
        match &e {
            CoreError::DegreeLimit { degree, limit, .. } => {
                assert_eq!((*degree, *limit), (u64::from(MAX_DEGREE) + 1, MAX_DEGREE));
            }
            other => panic!("expected a degree error, got {other}"),
        }
        let msg = e.to_string();
        assert!(msg.contains("MAX_DEGREE = 64") && msg.contains("`x*x*x") && msg.len() < 400, "{msg}");
    }
    // At the limit it works.
    let p = parse(&chain("x", "*", MAX_DEGREE as usize)).unwrap().to_polynomial().unwrap();
    assert_eq!(p, Polynomial::var("x").pow(MAX_DEGREE));
}

#[test]
fn chained_powers_are_refused() {
    let text = format!("x{}", "^2".repeat(DEEP));
    match parse(&text) {
        Err(CoreError::Parse { message, position, .. }) => {
            assert!(message.contains("chained"), "{message}");
            assert_eq!(position, 3);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn huge_exponents_are_refused_naming_the_limit() {
    for text in ["x^99999999999", "x^4294967296", "x^4294967295", "x^65", "(x^60000)^60000", "y^18446744073709551617"] {
        match parse(text) {
            Err(CoreError::Parse { message, .. }) => {
                assert!(message.contains("MAX_DEGREE = 64"), "{text}: {message}");
            }
            other => panic!("{text}: {other:?}"),
        }
    }
    // Exponents within the limit parse; degrees beyond it are refused when the polynomial or
    // Taylor model is built, before any multiplication (so this is fast).
    for (text, degree) in [
        ("(x^64)^64", 4096u64),
        ("x^64*x", 65),
        ("((((((x^64)^64)^64)^64)^64)^64)", 4096),
        ("(x*y)^33", 66),
        ("sin(x)^64", 192),
    ] {
        let e = parse(text).unwrap();
        let errs = if e.has_trig() {
            vec![e.to_taylor(&ctx(3), &[]).unwrap_err()]
        } else {
            vec![e.to_polynomial().unwrap_err(), e.to_taylor(&ctx(3), &[]).unwrap_err()]
        };
        for err in errs {
            match &err {
                CoreError::DegreeLimit { degree: d, limit, .. } => {
                    assert_eq!((*d, *limit), (degree, MAX_DEGREE), "{text}: {err}");
                }
                other => panic!("{text}: {other}"),
            }
            assert!(err.to_string().contains("MAX_DEGREE = 64"), "{err}");
        }
        // Evaluation needs no polynomial: it works (and overflows to inf in f64, not u32).
        let _ = at(&e, 1.5);
    }
    assert_eq!(parse("x^32*x^32").unwrap().to_polynomial().unwrap().degree(), 64);
    assert_eq!(parse("(x^8)^8").unwrap().to_polynomial().unwrap().degree(), 64);
}

#[test]
fn products_with_too_many_term_pairs_are_refused() {
    // 8 terms to the 64th: C(71, 7) ≈ 1.1·10⁹ result terms; refused after a few squarings.
    let scope = Scope::new(&["a", "b", "c", "d", "e", "f", "g"], &[]);
    let e = Expr::parse("(a + b + c + d + e + f + g + 1)^64", "test", &scope).unwrap();
    let err = e.to_polynomial().unwrap_err();
    assert!(matches!(err, CoreError::ProductLimit { limit: MAX_PRODUCT_TERMS, .. }), "{err}");
    assert!(err.to_string().contains("MAX_PRODUCT_TERMS"), "{err}");
    // Small powers of the same are fine.
    assert_eq!(
        Expr::parse("(a + b + c + d + e + f + g + 1)^3", "test", &scope).unwrap().to_polynomial().unwrap().num_terms(),
        120
    );
}

#[test]
fn overlong_text_is_refused() {
    let text = chain("x", "+", MAX_EXPR_LEN / 2 + 1);
    match parse(&text) {
        Err(CoreError::Parse { message, .. }) => assert!(message.contains("MAX_EXPR_LEN"), "{message}"),
        other => panic!("{:?}", other.map(|_| ())),
    }
}

#[test]
fn checked_polynomial_arithmetic_names_the_limit() {
    let x = Polynomial::var("x");
    let y = Polynomial::var("y");
    assert_eq!(x.try_pow(MAX_DEGREE).unwrap(), x.pow(MAX_DEGREE));
    for n in [MAX_DEGREE + 1, 4_294_967_295] {
        let e = x.try_pow(n).unwrap_err();
        assert!(matches!(e, CoreError::DegreeLimit { degree, .. } if degree == u64::from(n)), "{e}");
        assert!(e.to_string().contains("MAX_DEGREE = 64"), "{e}");
    }
    // Powers of constants have degree 0 whatever the exponent.
    assert_eq!(Polynomial::constant(1.0).try_pow(u32::MAX).unwrap(), Polynomial::constant(1.0));
    let big = x.pow(40);
    assert!(big.try_mul(&y.pow(24)).is_ok());
    let e = big.try_mul(&y.pow(25)).unwrap_err();
    assert!(matches!(e, CoreError::DegreeLimit { degree: 65, limit: 64, .. }), "{e}");
    assert_eq!(big.try_mul(&Polynomial::zero()).unwrap(), Polynomial::zero());
}

/// The unchecked operators are for internal algebra within the limits; past `u32` they panic
/// with a message instead of wrapping around (in release builds too).
#[test]
fn unchecked_exponent_overflow_panics_instead_of_wrapping() {
    let x = Polynomial::var("x");
    let top = x.pow(u32::MAX); // 1 + 2 + … + 2³¹ = 2³² − 1: fits
    assert_eq!(top.degree(), u32::MAX);
    let r = std::panic::catch_unwind(|| top.pow(2));
    let msg = r.unwrap_err();
    let msg = msg.downcast_ref::<String>().unwrap();
    assert!(msg.contains("overflows the u32 exponents") && msg.contains("MAX_DEGREE"), "{msg}");
    assert!(std::panic::catch_unwind(|| &top * &x).is_err());
    assert_eq!(Monomial::new(vec![u32::MAX, 0]).checked_mul(&Monomial::new(vec![1, 0])), None);
}

#[test]
fn degree_arithmetic_saturates_instead_of_overflowing() {
    let p = Polynomial::term(&["x", "y"], &[u32::MAX, u32::MAX], 1.0).unwrap();
    assert_eq!(p.degree(), u32::MAX);
    assert_eq!(p.degree_in_set(&["x", "y"]), u32::MAX);
    assert_eq!(Monomial::new(vec![u32::MAX, u32::MAX]).degree_u64(), 2 * u64::from(u32::MAX));
    assert_eq!(p.coefficient_of(&[("x", u32::MAX), ("x", 1)]), 0.0);
    assert_eq!(p.coefficient_of(&[("x", u32::MAX), ("y", u32::MAX)]), 1.0);
    // Evaluation of hand-built huge exponents: no negative i32 exponent.
    let q = Polynomial::term(&["x"], &[u32::MAX], 1.0).unwrap();
    assert_eq!(q.eval(&[-1.0]).unwrap(), -1.0);
    assert_eq!(q.eval(&[1.0]).unwrap(), 1.0);
    let c = CompiledPolynomial::new(&q, &["x"]).unwrap();
    assert_eq!(c.eval(&[-1.0]), -1.0);
    assert_eq!(c.eval(&[0.5]), 0.0);
    let odd = Interval::new(-1.0, -1.0).powi(u32::MAX);
    assert!(odd.contains(-1.0) && odd.width() < 1e-12, "{odd:?}");
}

#[test]
fn taylor_models_check_orders_and_powers() {
    let x = TaylorModel::var("x");
    let e = ctx(u32::MAX).sin(&x).unwrap_err();
    assert!(matches!(e, CoreError::DegreeLimit { .. }) && e.to_string().contains("MAX_DEGREE = 64"), "{e}");
    assert!(ctx(MAX_DEGREE).sin(&x).is_ok());
    assert!(ctx(3).pow(&x, MAX_DEGREE).is_ok());
    assert!(ctx(3).pow(&x, MAX_DEGREE + 1).is_err());
    // A degree-0 model with a remainder: the exponent itself is bounded (it counts products).
    let blur = TaylorModel { poly: Polynomial::zero(), remainder: Interval::new(-1.0, 1.0) };
    let e = ctx(3).pow(&blur, u32::MAX).unwrap_err();
    assert!(e.to_string().contains("MAX_DEGREE = 64"), "{e}");
    let e = ctx(3)
        .mul(&TaylorModel::exact(Polynomial::var("x").pow(40)), &TaylorModel::exact(Polynomial::var("y").pow(30)));
    assert!(matches!(e, Err(CoreError::DegreeLimit { degree: 70, .. })));
}

fn poly_json(text: &str) -> Result<Polynomial, String> {
    serde_json::from_str::<Polynomial>(text).map_err(|e| e.to_string())
}

#[test]
fn json_polynomials_are_checked() {
    assert_eq!(poly_json(r#"{"vars":["x"],"terms":[[[64],1.5]]}"#).unwrap().degree(), 64);
    for (text, want) in [
        (r#"{"vars":["x"],"terms":[[[65],1.0]]}"#, "MAX_DEGREE = 64"),
        (r#"{"vars":["x"],"terms":[[[4294967295],1.0]]}"#, "MAX_DEGREE = 64"),
        (r#"{"vars":["x","y"],"terms":[[[4294967295,4294967295],1.0]]}"#, "degree 8589934590"),
        (r#"{"vars":["x"],"terms":[[[4294967296],1.0]]}"#, "u32"),
        (r#"{"vars":["x"],"terms":[[[-1],1.0]]}"#, "invalid value"),
        (r#"{"vars":["x","y"],"terms":[[[1],1.0]]}"#, "has 1 entries but there are 2 variables"),
        (r#"{"vars":["x"],"terms":[[[1,0,0],1.0]]}"#, "has 3 entries but there are 1 variables"),
        (r#"{"vars":["x","x"],"terms":[]}"#, "listed twice"),
    ] {
        let e = poly_json(text).unwrap_err();
        assert!(e.contains(want), "{text}: {e}");
    }
    // Nested 100 000 deep: an error (the typed reader stops at the first unexpected `[`;
    // untyped reading stops at serde_json's recursion limit), not a stack overflow.
    let deep = format!(r#"{{"vars":["x"],"terms":{}{}}}"#, "[".repeat(DEEP), "]".repeat(DEEP));
    assert!(poly_json(&deep).is_err());
    let e = serde_json::from_str::<serde_json::Value>(&deep).unwrap_err().to_string();
    assert!(e.contains("recursion limit"), "{e}");
}

fn fixture() -> serde_json::Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/double_integrator_lqr.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn generator_files_with_hostile_polynomials_are_clean_errors() {
    assert!(FunnelGenerator::from_json(&fixture().to_string()).is_ok());
    let with_terms = |terms: serde_json::Value| {
        let mut g = fixture();
        g["V"]["terms"] = terms;
        FunnelGenerator::from_json(&g.to_string()).map(|_| ()).unwrap_err().to_string()
    };
    let e = with_terms(serde_json::json!([[[4294967295u32, 0], 1.0]]));
    assert!(e.contains("MAX_DEGREE = 64"), "{e}");
    let e = with_terms(serde_json::json!([[[2], 1.0]]));
    assert!(e.contains("has 1 entries but there are 2 variables"), "{e}");
    let e = with_terms(serde_json::json!([[[2, 0, 0], 1.0]]));
    assert!(e.contains("has 3 entries"), "{e}");
    let deep = format!(r#"{{"format":"funnelgen.generator/1","V":{}{}}}"#, "[".repeat(DEEP), "]".repeat(DEEP));
    assert!(FunnelGenerator::from_json(&deep).unwrap_err().to_string().contains("recursion limit"));
}

fn spec_with(theta: &str) -> String {
    format!(
        r#"[system]
name = "deep"
states = ["theta", "omega"]
inputs = ["u"]
disturbances = []
error = "difference"

[system.dynamics]
theta = "omega"
omega = "{theta}"

[system.bounds]
u = [-1, 1]

[reference]
states = ["theta_r", "omega_r"]
inputs = ["u_r"]

[reference.dynamics]
theta_r = "omega_r"
omega_r = "u_r"
"#
    )
}

#[test]
fn system_specs_with_deep_or_huge_dynamics_are_clean_errors() {
    System::from_toml_str(&spec_with("sin(theta) + u")).unwrap();
    let e = System::from_toml_str(&spec_with(&nest("sin(", "theta", ")", DEEP))).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("MAX_EXPR_DEPTH = 200") && e.contains("`omega`"), "{}", &e[..e.len().min(500)]);
    assert!(e.len() < 1000, "{} bytes", e.len());
    let e = System::from_toml_str(&spec_with("theta^4294967296 + u")).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("MAX_DEGREE = 64") && e.contains("`omega`"), "{e}");
    let flat = System::from_toml_str(&spec_with(&format!("{} + u", chain("theta", " + ", DEEP)))).unwrap();
    assert_eq!(
        flat.dynamics[1].eval(&|n| Some(if n == "theta" { 0.5 } else { 1.0 })).unwrap(),
        0.5 * DEEP as f64 + 1.0
    );
}

/// The test suite (`scripts/test.sh`) promises overflow checks in our crates: it builds in the
/// `ci` profile and sets `FUNNELGEN_EXPECT_OVERFLOW_CHECKS=1`. This holds it to that promise, so
/// that a suite quietly back on a wrapping build fails here. Without the variable (a developer's
/// `cargo test --release`) there is nothing to check. (The two caught panics print a line each.)
#[test]
fn the_test_suite_runs_with_the_overflow_checks_it_promises() {
    if std::env::var_os("FUNNELGEN_EXPECT_OVERFLOW_CHECKS").is_none() {
        return;
    }
    let max = std::hint::black_box(u32::MAX);
    let wrapped = std::panic::catch_unwind(|| max + std::hint::black_box(1));
    assert!(
        wrapped.is_err(),
        "u32::MAX + 1 did not panic: this build has no overflow checks (scripts/test.sh builds in the ci profile)"
    );
    let debug = std::panic::catch_unwind(|| debug_assert!(std::hint::black_box(false)));
    assert!(
        debug.is_err(),
        "debug_assert! did not fire: this build has no debug assertions (scripts/test.sh builds in the ci profile)"
    );
}
