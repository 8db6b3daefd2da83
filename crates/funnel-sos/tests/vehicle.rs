//! Vehicle (bicycle, planar_vehicle) synthesis.

use funnel_core::System;
use funnel_sos::synthesis::{problem, Formulation, SynthesisSpec};
use funnel_sos::SosSettings;

#[test]
#[ignore]
fn vehicle_sizes() {
    let system = System::builtin("bicycle").unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let f = Formulation::new(&system, &spec).unwrap();
    println!("mvars {:?}\nkvars {:?}\nivars {:?}\nsym {:?}\nlumped {:?}", f.mvars, f.kvars, f.ivars, f.symmetry, f.lumped);
    for (i, e) in f.evars.iter().enumerate() {
        println!("d/dt {e} = {} + Σ [{}]", f.f0[i], f.fu[i].iter().map(|q| q.to_string()).collect::<Vec<_>>().join(", "));
    }
    let mut k = problem::KStep::new(&f, &spec, &SosSettings::default()).unwrap();
    k.set(&f.lqr_v, &spec.region_at(0.5), -1e3).unwrap();
    let (sol, r) = k.solve().unwrap();
    println!("K-step γ = {} sizes {} time {:?}", r.gamma, sol.info().sizes, sol.info().solve_time);
}
