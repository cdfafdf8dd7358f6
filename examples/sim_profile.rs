//! Plans lanes-8 (eight robots in walled lanes) once and executes its plan
//! many times: a steady load for a profiler of the executor and its checks.
//!
//! `cargo run --release --example sim_profile -- [RUNS]`
fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|r| r.parse().ok())
        .unwrap_or(20);
    let text = smcplan::world::variants::lanes(8);
    // The generated world is valid by construction (tests/world_files.rs loads it).
    let world = smcplan::World::from_toml_str(&text, "lanes-8", "lanes-8")
        .and_then(|w| w.with_dwell(4))
        .expect("lanes-8 loads");
    let solved = smcplan::plan(&world, &smcplan::PlanOptions::default()).expect("lanes-8 plans");
    let smcplan::Outcome::Sat(plan) = solved.outcome else {
        panic!("lanes-8 has a plan");
    };
    let options = smcplan::SimOptions::default();
    let start = std::time::Instant::now();
    let mut simulated = 0.0;
    for _ in 0..runs {
        let execution = smcplan::execute(&world, &plan, &options).expect("the plan executes");
        simulated += execution.duration();
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "{runs} executions: {simulated:.0} s simulated in {wall:.3} s ({:.0}x real time)",
        simulated / wall
    );
}
