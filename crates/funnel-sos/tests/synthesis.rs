//! Funnel-generator synthesis (issue 4): known answers, failure paths, the pendulum.

use funnel_core::System;
use funnel_sos::synthesis::{synthesize, SynthesisOptions, SynthesisResult, SynthesisSpec};

fn examples(name: &str) -> String {
    format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn run(system: &System, spec: &SynthesisSpec) -> SynthesisResult {
    let r = synthesize(system, spec, &SynthesisOptions::default(), &mut |ev| println!("{ev}")).unwrap();
    println!(
        "bracket {:?}, {} SDPs, total {:.2} s (SDPs {:.2} s, setup {:.3} s)",
        r.bracket(),
        r.sdps.len(),
        r.total_time.as_secs_f64(),
        r.sdp_time().as_secs_f64(),
        r.setup_time.as_secs_f64()
    );
    r
}

#[test]
fn pendulum_theta_05() {
    let system = System::load(&examples("pendulum.toml")).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let r = run(&system, &spec);
    let g = r.generator.as_ref().expect("certified");
    println!("region {:?}\nV = {}\nK = {}", r.region, g.v, g.k[0]);
    println!("margins {:?}", r.margins);
}
