//! smcplan: LTL motion planning for teams of robots by satisfiability modulo
//! convex programming (Shoukry et al.), after the paper's Algorithm 1.
//!
//! The module list reads like the pipeline:
//! [`world`] (checked world file, cells, Adj) → [`ltl`] (missions and their
//! direct semantics) → [`search`] (the SAT/convex loop of the paper's
//! Algorithm 1 and the horizon search: encodings, convex programs and their
//! infeasibility certificates) → [`plan`](mod@plan) (the returned lasso and
//! its independent re-check). Execution and judgement follow: [`sim`] (the
//! plan executed in rigid-body physics, every physics step checked) →
//! [`verdict`](mod@verdict) (ψ and the safety facts on the executed run, with
//! its [`robustness`] ρ in metres) →
//! [`log`] (MCAP run logs, read back by [`Log`]) → [`render`] (figures of a
//! run, as in the paper's Figs. 1–3). Beside them: [`report`] (the JSON
//! answer of `plan --json`), [`output`] (the one atomic writer every output
//! goes through), [`palette`] (colours shared by the figures and the
//! Foxglove scene) and [`shard`] (a deterministic part of a campaign, a
//! test folder or a sweep, for running it on a cluster).
//!
//! # In a test suite
//!
//! Four steps — load, plan, execute, judge — make a regression test that an
//! executed trajectory satisfies the mission; the [`Verdict`]'s `Display` is
//! the report a person needs when the assertion fails (every violation with
//! its robot and time):
//!
//! ```
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     // A 3 m × 1 m strip; one velocity-driven robot must reach the far end.
//!     // (`World::from_file("worlds/cross-4.toml")` loads a file instead.)
//!     let world = smcplan::World::from_toml_str(
//!         r#"
//!         [workspace]
//!         bounds = [0, 3, 0, 1]
//!
//!         [[region]]
//!         name = "goal"
//!         box = [2, 3, 0, 1]
//!
//!         [[robot]]
//!         name = "r1"
//!         start = [0.5, 0.5]
//!         dynamics = { integrators = 1, dt = 0.5 }
//!         u_max = 1.0
//!         x_max = 1.0
//!
//!         [mission]
//!         epsilon = 0.2
//!         formula = "F (r1 in goal)"
//!         "#,
//!         "<strip>",
//!         "strip",
//!     )?;
//!     let plan = smcplan::plan(&world, &smcplan::PlanOptions::default())?.expect_sat()?;
//!     let run = smcplan::execute(&world, &plan, &smcplan::SimOptions::default())?;
//!     let verdict = smcplan::verdict(&world, &run);
//!     assert!(verdict.satisfied(), "{verdict}");
//!     Ok(())
//! }
//! ```
//!
//! Reading a run log back gives the same verdict as `smcplan check`:
//! `smcplan::Log::open(path)?.verdict()?`. The `smcplan test` command does
//! the four steps for a folder of world files, with expectations, in
//! parallel, and writes a JUnit report.
#![warn(missing_docs)]

pub mod campaign;
pub mod log;
pub mod ltl;
pub mod output;
pub mod palette;
pub mod plan;
pub mod render;
pub mod report;
pub mod robustness;
pub mod search;
pub mod shard;
pub mod sim;
pub mod verdict;
pub mod world;

pub use log::Log;
pub use plan::Plan;
pub use search::{plan, HorizonProgress, Learnt, Outcome, PlanError, PlanOptions, Solved, Stats};
pub use sim::{execute, Execution, SimError, SimOptions};
pub use verdict::{verdict, Verdict};
pub use world::{LoopEnd, World, WorldError};
