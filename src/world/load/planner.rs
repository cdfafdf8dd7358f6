//! The `[planner]` table: every setting is optional, and each given one is
//! checked against its range before it replaces the default.

use super::ctx::Ctx;
use super::raw::RawPlanner;
use crate::world::{LoopEnd, PlannerConfig, WorldError};

/// Checks `[planner]`, filling in defaults.
pub(super) fn planner(ctx: &Ctx, raw: &RawPlanner) -> Result<PlannerConfig, WorldError> {
    let mut config = PlannerConfig::default();
    if let Some(h) = raw.max_horizon {
        if h < 1 {
            return Err(ctx.err(
                "planner.max_horizon",
                format!("max_horizon = {h}; the horizon must be at least 1"),
            ));
        }
        config.max_horizon = h as usize;
    }
    if let Some(t) = raw.timeout_s {
        config.timeout_s = ctx.positive(t, "planner.timeout_s", "timeout_s")?;
    }
    if let Some(m) = raw.margin {
        if !(m.is_finite() && m >= 0.0) {
            return Err(ctx.err(
                "planner.margin",
                format!("margin = {m}; the planning margin must be a finite number ≥ 0 (metres)"),
            ));
        }
        config.margin = m;
    }
    if let Some(d) = raw.dwell {
        if !(1..=50).contains(&d) {
            return Err(ctx.err(
                "planner.dwell",
                format!("dwell = {d}; give a whole number of dynamics steps per plan step, from 1 to 50"),
            ));
        }
        config.dwell = d as usize;
    }
    if let Some(name) = &raw.loop_end {
        config.loop_end = LoopEnd::from_name(name).ok_or_else(|| {
            ctx.err(
                "planner.loop",
                format!(
                    "loop = \"{name}\"; write \"any\" (the lasso may loop back to any step) or \"last\" (only its last step repeats: the robots end at rest)"
                ),
            )
        })?;
    }
    Ok(config)
}
