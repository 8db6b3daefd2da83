//! The input fuzzer: random mutations of every file format the project reads, and random
//! expression trees, through the same entry points the CLI and Python use. Every case must end
//! in a value or a typed error with a message — never a panic, never an abort (a stack
//! overflow would kill this test binary). Work is bounded by construction: planning runs get a
//! sample budget, plan checks one closed-loop run, synthesis is never solved here (only its
//! spec is parsed and checked).
//!
//! Budget: `FUNNELGEN_FUZZ_CASES` cases per target (default 1000, what the test command runs;
//! the long run in docs/RELIABILITY.md uses 20 000), seed `FUNNELGEN_FUZZ_SEED` (default 1).
//! Each target prints its figures (cases, outcomes, error classes, slowest case):
//! `cargo test --release --test fuzz -- --nocapture`.

use funnel_core::{Expr, FunnelGenerator, Scope, System};
use funnel_rrt::{check_plan, plan, CheckOptions, Plan, PlannerOptions, Problem, ProblemOptions, Scene};
use funnel_synth::SynthesisSpec;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

fn cases() -> usize {
    std::env::var("FUNNELGEN_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(1000)
}

fn seed() -> u64 {
    std::env::var("FUNNELGEN_FUZZ_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(1)
}

fn root(p: &str) -> String {
    std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(p)).unwrap()
}

/// What a target saw.
#[derive(Default)]
struct Tally {
    cases: usize,
    ok: usize,
    errors: BTreeMap<String, usize>,
    panics: Vec<String>,
    slowest_ms: f64,
}

impl Tally {
    /// Runs one case: `Ok(())`, or `Err(message)` of a typed error; a panic is recorded.
    fn run(&mut self, input: &str, f: impl FnOnce() -> Result<(), String>) {
        self.cases += 1;
        // `FUNNELGEN_FUZZ_TRACE=DIR` writes each case to DIR/last.json before running it, to
        // find a case that hangs or is killed.
        if let Ok(dir) = std::env::var("FUNNELGEN_FUZZ_TRACE") {
            let _ = std::fs::write(std::path::Path::new(&dir).join("last.json"), input);
        }
        let t = Instant::now();
        match catch_unwind(AssertUnwindSafe(f)) {
            Ok(Ok(())) => self.ok += 1,
            Ok(Err(m)) => {
                assert!(!m.trim().is_empty(), "an error without a message for input {input:.300}");
                *self.errors.entry(class(&m)).or_default() += 1;
            }
            Err(p) => {
                let what =
                    p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()));
                self.panics.push(format!("{what:?} on input {input:.500}"));
            }
        }
        self.slowest_ms = self.slowest_ms.max(t.elapsed().as_secs_f64() * 1e3);
    }

    fn report(&self, name: &str) {
        println!(
            "fuzz {name}: {} cases, {} accepted, {} errors, {} panics, slowest {:.1} ms",
            self.cases,
            self.ok,
            self.errors.values().sum::<usize>(),
            self.panics.len(),
            self.slowest_ms
        );
        for (c, n) in &self.errors {
            println!("    {n:6}  {c}");
        }
        assert!(self.panics.is_empty(), "{name}: {} panics, first: {}", self.panics.len(), self.panics[0]);
    }
}

/// An error's class: its message with numbers, quoted names and paths blanked, cut short, so
/// that the report groups the same kind of mistake.
fn class(m: &str) -> String {
    let mut out = String::new();
    let mut in_quote = false;
    for ch in m.chars() {
        match ch {
            '`' => {
                in_quote = !in_quote;
                if in_quote {
                    out.push_str("`…`");
                }
            }
            _ if in_quote => {}
            c if c.is_ascii_digit() => {
                if !out.ends_with('#') {
                    out.push('#');
                }
            }
            c => out.push(c),
        }
    }
    let words: Vec<&str> = out.split_whitespace().take(9).collect();
    words.join(" ")
}

/// Extreme and malformed values a mutation may put anywhere in a JSON document.
fn wild_value(rng: &mut ChaCha8Rng, depth: usize) -> Value {
    match rng.gen_range(0..14) {
        0 => Value::Null,
        1 => Value::Bool(rng.gen()),
        2 => serde_json::json!(1e308),
        3 => serde_json::json!(-1e308),
        4 => serde_json::json!(1e-300),
        5 => serde_json::json!(0),
        6 => serde_json::json!(4294967296u64),
        7 => serde_json::json!(-1),
        8 => serde_json::json!(rng.gen_range(-10.0..10.0)),
        9 => {
            Value::String(["", "x", "funnelgen.generator/1", "difference", "t", "e_theta"][rng.gen_range(0..6)].into())
        }
        10 if depth < 3 => Value::Array((0..rng.gen_range(0..4)).map(|_| wild_value(rng, depth + 1)).collect()),
        11 if depth < 3 => {
            // A deep array, to probe recursive readers.
            let mut v = Value::Null;
            for _ in 0..rng.gen_range(1..200) {
                v = Value::Array(vec![v]);
            }
            v
        }
        12 => serde_json::json!(u64::MAX),
        _ => serde_json::json!([]),
    }
}

/// One structured mutation of a JSON document: replace, delete or duplicate a random node.
fn mutate_json(doc: &Value, rng: &mut ChaCha8Rng) -> Value {
    let mut v = doc.clone();
    // Mostly one mutation, so that many cases stay valid enough to reach the planner and the
    // checks; sometimes several.
    let n = if rng.gen_bool(0.7) { 1 } else { rng.gen_range(2..=4) };
    for _ in 0..n {
        // Walk to a random node, as a JSON pointer, preferring leaves.
        let mut pointer = String::new();
        {
            let mut at = &v;
            for _ in 0..16 {
                if rng.gen_bool(0.08) {
                    break;
                }
                let step = match at {
                    Value::Array(a) if !a.is_empty() => {
                        let k = rng.gen_range(0..a.len());
                        Some((k.to_string(), &a[k]))
                    }
                    Value::Object(o) if !o.is_empty() => {
                        let (key, val) = o.iter().nth(rng.gen_range(0..o.len())).unwrap();
                        Some((key.replace('~', "~0").replace('/', "~1"), val))
                    }
                    _ => None,
                };
                match step {
                    Some((key, next)) => {
                        pointer.push('/');
                        pointer.push_str(&key);
                        at = next;
                    }
                    None => break,
                }
            }
        }
        let wild = wild_value(rng, 0);
        // 0: replace by a wild value, 1: delete, 2: duplicate array items, 3: nudge a number,
        // 4: scale a number to an extreme.
        let choice = [0, 0, 1, 2, 3, 3, 3, 3, 4, 4][rng.gen_range(0..10)];
        let nudge = rng.gen_range(-1.0..1.0);
        let pick: usize = rng.gen();
        let copies = rng.gen_range(1..50);
        let factor = [1e6, -1.0, 1e-9, 0.0, 1.0 + 1e-12][rng.gen_range(0..5)];
        let node = v.pointer_mut(&pointer).expect("the pointer was just walked");
        match choice {
            0 => *node = wild,
            1 => match node {
                Value::Array(a) if !a.is_empty() => {
                    a.remove(pick % a.len());
                }
                Value::Object(o) if !o.is_empty() => {
                    let k = o.keys().nth(pick % o.len()).cloned().unwrap();
                    o.remove(&k);
                }
                _ => *node = Value::Null,
            },
            2 => {
                // Duplicate small items of short arrays only: repeated duplications of a large
                // subtree compound (×50 four times) into a document of gigabytes, which tests
                // the fuzzer's memory, not the reader.
                if let Value::Array(a) = node {
                    if let Some(x) = a.first().cloned() {
                        if a.len() < 200 && x.to_string().len() < 4096 {
                            for _ in 0..copies {
                                a.push(x.clone());
                            }
                        }
                    }
                }
            }
            3 => {
                if let Value::Number(x) = node {
                    let f = x.as_f64().unwrap_or(0.0);
                    *node = serde_json::json!(f + nudge * (0.5 + 0.5 * f.abs()));
                }
            }
            _ => {
                if let Value::Number(x) = node {
                    let f = x.as_f64().unwrap_or(0.0);
                    *node = serde_json::json!(f * factor);
                }
            }
        }
    }
    v
}

/// One text mutation: delete, duplicate or insert a span of characters.
fn mutate_text(text: &str, rng: &mut ChaCha8Rng) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = chars.clone();
    for _ in 0..rng.gen_range(1..=4) {
        if out.is_empty() {
            break;
        }
        let i = rng.gen_range(0..out.len());
        let len = rng.gen_range(1..=20).min(out.len() - i);
        match rng.gen_range(0..4) {
            0 => {
                out.drain(i..i + len);
            }
            1 => {
                let span: Vec<char> = out[i..i + len].to_vec();
                for (k, c) in span.into_iter().enumerate() {
                    out.insert(i + len + k, c);
                }
            }
            2 => {
                let token = [
                    "(",
                    ")",
                    "^",
                    "9999999999",
                    "1e308",
                    "-",
                    "*",
                    "sin(",
                    "=",
                    "[",
                    "]",
                    "\"",
                    "nan",
                    "inf",
                    "x",
                    "\n",
                ][rng.gen_range(0..16)];
                for (k, c) in token.chars().enumerate() {
                    out.insert(i + k, c);
                }
            }
            _ => out[i] = (b' ' + rng.gen_range(0..95u8)) as char,
        }
    }
    out.into_iter().collect()
}

#[test]
fn specs_and_systems() {
    let mut rng = ChaCha8Rng::seed_from_u64(seed());
    let texts: Vec<String> = [
        "examples/pendulum.toml",
        "examples/bicycle.toml",
        "examples/bicycle_stopping.toml",
        "examples/pendulum_theta09.toml",
    ]
    .iter()
    .map(|p| root(p))
    .collect();
    let mut t = Tally::default();
    for _ in 0..cases() {
        let text = mutate_text(&texts[rng.gen_range(0..texts.len())], &mut rng);
        t.run(&text, || {
            let sys = System::from_toml_str(&text).map_err(|e| e.to_string())?;
            SynthesisSpec::from_system(&sys).map_err(|e| e.to_string())?;
            Ok(())
        });
    }
    t.report("specs");
}

/// A random expression over `vars`, `depth` levels deep at most.
fn expression(rng: &mut ChaCha8Rng, vars: &[&str], depth: usize) -> String {
    if depth == 0 || rng.gen_bool(0.25) {
        return match rng.gen_range(0..4) {
            0 => format!("{}", rng.gen_range(-5.0..5.0)),
            1 => ["0", "1e308", "1e-300", "0.0", "2"][rng.gen_range(0..5)].to_string(),
            _ => vars[rng.gen_range(0..vars.len())].to_string(),
        };
    }
    let a = expression(rng, vars, depth - 1);
    match rng.gen_range(0..9) {
        0 => format!("({a} + {})", expression(rng, vars, depth - 1)),
        1 => format!("({a} - {})", expression(rng, vars, depth - 1)),
        2 => format!("({a} * {})", expression(rng, vars, depth - 1)),
        3 => format!("({a} / {})", expression(rng, vars, depth - 1)),
        4 => format!("({a})^{}", [0, 1, 2, 3, 7, 40, 1000, 4294967296u64][rng.gen_range(0..8)]),
        5 => format!("sin({a})"),
        6 => format!("cos({a})"),
        7 => format!("-({a})"),
        _ => a,
    }
}

#[test]
fn expressions() {
    let mut rng = ChaCha8Rng::seed_from_u64(seed() + 1);
    let vars = ["theta", "omega", "u"];
    let scope = Scope::new(&vars, &[("l".to_string(), 0.3)]);
    let mut t = Tally::default();
    let mut inputs: Vec<String> = (0..cases())
        .map(|_| {
            let depth = rng.gen_range(1..9);
            expression(&mut rng, &vars, depth)
        })
        .collect();
    // Chained and nested 100 000 deep.
    let n = 100_000;
    inputs.push(format!("{}theta{}", "(".repeat(n), ")".repeat(n)));
    inputs.push(format!("{}theta", "-".repeat(n)));
    inputs.push(vec!["theta"; n].join(" + "));
    inputs.push(vec!["theta"; n].join(" * "));
    inputs.push(format!("theta{}", "^2".repeat(n)));
    inputs.push(format!("{}theta{}", "sin(".repeat(n), ")".repeat(n)));
    for text in inputs {
        t.run(&text, || {
            let e = Expr::parse(&text, "fuzz", &scope).map_err(|e| e.to_string())?;
            let _ = e.eval(&|name| match name {
                "theta" => Some(0.3),
                "omega" => Some(-0.2),
                "u" => Some(0.5),
                _ => None,
            });
            if !e.has_trig() {
                e.to_polynomial().map_err(|e| e.to_string())?;
            }
            let _ = e.to_string();
            Ok(())
        });
    }
    t.report("expressions");
}

#[test]
fn generator_files() {
    let mut rng = ChaCha8Rng::seed_from_u64(seed() + 2);
    let docs: Vec<Value> = ["tests/fixtures/bicycle.json", "tests/fixtures/double_integrator_lqr.json"]
        .iter()
        .map(|p| serde_json::from_str(&root(p)).unwrap())
        .collect();
    let mut t = Tally::default();
    for _ in 0..cases() {
        let doc = mutate_json(&docs[rng.gen_range(0..docs.len())], &mut rng);
        let text = doc.to_string();
        t.run(&text, || {
            let g = FunnelGenerator::from_json(&text).map_err(|e| e.to_string())?;
            let ev = g.evaluator().map_err(|e| e.to_string())?;
            let e = vec![0.01; g.error_vars.len()];
            let xr = vec![0.2; g.ref_state_vars.len()];
            let ur = vec![0.1; g.ref_input_vars.len()];
            let mut u = vec![0.0; g.input_vars.len()];
            ev.value(0.0, &e, &xr).map_err(|e| e.to_string())?;
            ev.feedback(0.0, &e, &xr, &ur, &mut u).map_err(|e| e.to_string())?;
            ev.project(0.0, &xr, &[0, 1.min(g.error_vars.len().saturating_sub(1))]).map_err(|e| e.to_string())?;
            g.system().map_err(|e| e.to_string())?;
            Ok(())
        });
    }
    t.report("generators");
}

#[test]
fn scenes_and_planning() {
    let mut rng = ChaCha8Rng::seed_from_u64(seed() + 3);
    let scene: Value = serde_json::from_str(&root("examples/scenes/reach_avoid.json")).unwrap();
    let g = FunnelGenerator::from_json(&root("tests/fixtures/bicycle.json")).unwrap();
    let mut t = Tally::default();
    for k in 0..cases() {
        let text = if k % 2 == 0 {
            mutate_json(&scene, &mut rng).to_string()
        } else {
            mutate_text(&scene.to_string(), &mut rng)
        };
        let g = g.clone();
        t.run(&text, || {
            let s = Scene::from_json(&text).map_err(|e| e.to_string())?;
            let p = Problem::new(s, vec![g], ProblemOptions::default()).map_err(|e| e.to_string())?;
            // The planner ran to its sample budget or found a plan: both are answers.
            let o = plan(&p, &PlannerOptions { max_iterations: 300, time_limit: 5.0, ..PlannerOptions::default() })
                .map_err(|e| e.to_string())?;
            assert!(o.plan.is_some() || o.failure.is_some(), "no plan and no reason");
            Ok(())
        });
    }
    t.report("scenes");
}

#[test]
fn plan_files() {
    let mut rng = ChaCha8Rng::seed_from_u64(seed() + 4);
    let scene = Scene::from_json(&root("examples/scenes/reach_avoid.json")).unwrap();
    let g = FunnelGenerator::from_json(&root("tests/fixtures/bicycle.json")).unwrap();
    let problem = Problem::new(scene, vec![g], ProblemOptions::default()).unwrap();
    let p = plan(&problem, &PlannerOptions::default()).unwrap().plan.unwrap();
    let doc: Value = serde_json::from_str(&p.to_json()).unwrap();
    let mut t = Tally::default();
    for _ in 0..cases() {
        let text = mutate_json(&doc, &mut rng).to_string();
        t.run(&text, || {
            let p = Plan::from_json(&text).map_err(|e| e.to_string())?;
            let r = check_plan(&p, &CheckOptions { trials: 1, threads: 1, ..CheckOptions::default() })
                .map_err(|e| e.to_string())?;
            if r.passed() {
                Ok(())
            } else {
                Err(format!(
                    "check failed: {}",
                    r.problems.first().cloned().unwrap_or_else(|| "a closed-loop run failed".into())
                ))
            }
        });
    }
    t.report("plans");
}
