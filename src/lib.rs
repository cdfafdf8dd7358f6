//! smcplan: LTL motion planning for teams of robots by satisfiability modulo
//! convex programming (Shoukry et al.), after the paper's Algorithm 1.
//!
//! The module list reads like the pipeline:
//! [`world`] (checked world file, cells, Adj) → [`ltl`] (missions and their
//! direct semantics) → [`encode`] (the Boolean part |[P,L]|_D and the guarded
//! convex constraints |[P,L]|_C) → [`convex`] (clarabel programs and
//! infeasibility certificates) → [`smc`] (the SAT/convex loop and the horizon
//! search) → [`plan`] (the returned lasso and its independent re-check).
#![warn(missing_docs)]

pub mod convex;
pub mod encode;
pub mod log;
pub mod ltl;
pub mod plan;
pub mod report;
pub mod sim;
pub mod smc;
pub mod verdict;
pub mod world;

pub use plan::Plan;
pub use sim::{execute, Execution, SimError, SimOptions};
pub use smc::{plan, Learnt, Outcome, PlanError, PlanOptions, Solved, Stats};
pub use verdict::{verdict, Verdict};
pub use world::{World, WorldError};
