//! One robot's checks: its positive numbers (dt, u_max, x_max, footprint),
//! its dynamics (an integrator chain, or explicit `A`, `B` and `position`)
//! and its start state against them.

use super::ctx::Ctx;
use super::raw::{RawDynamics, RawRobot};
use crate::world::dynamics::{integrator_chain, MAX_INTEGRATORS};
use crate::world::{Robot, WorldError};
use nalgebra::{DMatrix, DVector};

/// Default half-extent of a robot's square footprint, in metres.
pub const DEFAULT_FOOTPRINT: f64 = 0.05;

/// Checks one robot's numbers, dynamics and start state.
pub(super) fn robot(ctx: &Ctx, i: usize, r: &RawRobot) -> Result<Robot, WorldError> {
    let at = |key: &str| format!("robot[{i}].{key}");
    let name = &r.name;
    let dt = ctx.positive(r.dynamics.dt, &at("dynamics.dt"), "dt")?;
    let u_max = ctx.positive(r.u_max, &at("u_max"), "u_max")?;
    let x_max = ctx.positive(r.x_max, &at("x_max"), "x_max")?;
    let footprint = ctx.positive(
        r.footprint.unwrap_or(DEFAULT_FOOTPRINT),
        &at("footprint"),
        "footprint",
    )?;
    let (a, b, position_index, integrators) = dynamics(ctx, i, name, &r.dynamics, dt)?;
    let n = a.nrows();
    let x0 = match (&r.start, &r.start_state) {
        (Some(p), None) => {
            ctx.finite(p, &at("start"))?;
            let mut x0 = DVector::zeros(n);
            x0[position_index[0]] = p[0];
            x0[position_index[1]] = p[1];
            x0
        }
        (None, Some(s)) => {
            ctx.finite(s, &at("start_state"))?;
            if s.len() != n {
                let order = if integrators.is_some() {
                    " ordered [x, y, x', y', ...]"
                } else {
                    ""
                };
                return Err(ctx.err(
                    at("start_state"),
                    format!(
                        "robot `{name}`: start_state has {} entries but the state has dimension {n}; give {n} numbers{order}",
                        s.len()
                    ),
                ));
            }
            DVector::from_column_slice(s)
        }
        (Some(_), Some(_)) => {
            return Err(ctx.err(
                format!("robot[{i}]"),
                format!("robot `{name}` has both `start` and `start_state`; keep one of them"),
            ))
        }
        (None, None) => {
            return Err(ctx.err(
                format!("robot[{i}]"),
                format!(
                    "robot `{name}` has no start; add `start = [x, y]` or `start_state = [...]` (the full state)"
                ),
            ))
        }
    };
    if let Some(k) = (0..n).find(|&k| !position_index.contains(&k) && x0[k].abs() > x_max) {
        return Err(ctx.err(
            at("start_state"),
            format!(
                "robot `{name}`: start_state[{k}] = {} exceeds the state bound x_max = {x_max}; \
                 lower it or raise x_max",
                x0[k]
            ),
        ));
    }
    Ok(Robot {
        name: name.clone(),
        a,
        b,
        position_index,
        x0,
        u_max,
        x_max,
        dt,
        integrators,
        footprint,
    })
}

/// Checked dynamics: A, B, the position indices and, for an integrator
/// chain, its length.
type Dynamics = (DMatrix<f64>, DMatrix<f64>, [usize; 2], Option<usize>);

/// Checks `[robot.dynamics]`: an integrator chain or explicit matrices.
fn dynamics(
    ctx: &Ctx,
    i: usize,
    name: &str,
    d: &RawDynamics,
    dt: f64,
) -> Result<Dynamics, WorldError> {
    let at = |key: &str| format!("robot[{i}].{key}");
    let dynamics = match (d.integrators, &d.a, &d.b) {
        (Some(k), None, None) => {
            if d.position.is_some() {
                return Err(ctx.err(
                    at("dynamics.position"),
                    format!(
                        "robot `{name}`: `position` goes with explicit A and B; an integrator chain \
                         always has its positions at [0, 1]: remove `position`"
                    ),
                ));
            }
            if k < 1 {
                return Err(ctx.err(
                    at("dynamics.integrators"),
                    format!("robot `{name}`: integrators = {k}; a chain needs at least 1 integrator"),
                ));
            }
            let k = k as usize;
            if k > MAX_INTEGRATORS {
                return Err(ctx.err(
                    at("dynamics.integrators"),
                    format!(
                        "robot `{name}`: integrators = {k} is more than the {MAX_INTEGRATORS} supported; use fewer"
                    ),
                ));
            }
            let (a, b) = integrator_chain(k, dt);
            (a, b, [0, 1], Some(k))
        }
        (None, Some(a), Some(b)) => {
            let (a, b, pos) = explicit_dynamics(ctx, i, name, a, b, d.position)?;
            (a, b, pos, None)
        }
        (Some(_), _, _) => {
            return Err(ctx.err(
                at("dynamics"),
                format!(
                    "robot `{name}`: give either `integrators` or `A`, `B` and `position`, not both"
                ),
            ))
        }
        (None, None, None) => {
            return Err(ctx.err(
                at("dynamics"),
                format!(
                    "robot `{name}` has no dynamics; add `integrators = K` or `A = [[..]]`, `B = [[..]]` and `position = [ix, iy]`"
                ),
            ))
        }
        (None, _, None) => {
            return Err(ctx.err(
                at("dynamics"),
                format!("robot `{name}`: `A` is given without `B`; add the input matrix B"),
            ))
        }
        (None, None, _) => {
            return Err(ctx.err(
                at("dynamics"),
                format!("robot `{name}`: `B` is given without `A`; add the state matrix A"),
            ))
        }
    };
    Ok(dynamics)
}

/// Checked explicit dynamics: A, B and the position indices.
type Explicit = (DMatrix<f64>, DMatrix<f64>, [usize; 2]);

/// Checks explicit `A`, `B` and `position`.
fn explicit_dynamics(
    ctx: &Ctx,
    i: usize,
    name: &str,
    a: &[Vec<f64>],
    b: &[Vec<f64>],
    position: Option<[i64; 2]>,
) -> Result<Explicit, WorldError> {
    let at = |key: &str| format!("robot[{i}].dynamics.{key}");
    let n = a.len();
    if n < 2 {
        return Err(ctx.err(
            at("A"),
            format!("robot `{name}`: A has {n} rows; the state needs at least the 2 positions"),
        ));
    }
    for (row, entries) in a.iter().enumerate() {
        if entries.len() != n {
            return Err(ctx.err(
                at("A"),
                format!(
                    "robot `{name}`: A must be square, but it has {n} rows and row {row} has {} entries; give {n} entries per row",
                    entries.len()
                ),
            ));
        }
        ctx.finite(entries, &at("A"))?;
    }
    if b.len() != n {
        return Err(ctx.err(
            at("B"),
            format!(
                "robot `{name}`: B has {} rows but A is {n} × {n}; give B one row per state ({n} rows)",
                b.len()
            ),
        ));
    }
    let m = b[0].len();
    if m < 1 {
        return Err(ctx.err(
            at("B"),
            format!("robot `{name}`: B has no columns; give at least one input"),
        ));
    }
    for (row, entries) in b.iter().enumerate() {
        if entries.len() != m {
            return Err(ctx.err(
                at("B"),
                format!(
                    "robot `{name}`: B's rows differ in length (row 0 has {m} entries, row {row} has {}); give every row the same number of inputs",
                    entries.len()
                ),
            ));
        }
        ctx.finite(entries, &at("B"))?;
    }
    let Some(pos) = position else {
        return Err(ctx.err(
            at("position"),
            format!(
                "robot `{name}`: explicit dynamics need `position = [ix, iy]`, the indices of x and y in the state"
            ),
        ));
    };
    if pos.iter().any(|&p| p < 0 || p as usize >= n) || pos[0] == pos[1] {
        return Err(ctx.err(
            at("position"),
            format!(
                "robot `{name}`: position = [{}, {}] must be two different state indices in 0..{n}",
                pos[0], pos[1]
            ),
        ));
    }
    let a = DMatrix::from_fn(n, n, |r, c| a[r][c]);
    let b = DMatrix::from_fn(n, m, |r, c| b[r][c]);
    Ok((a, b, [pos[0] as usize, pos[1] as usize]))
}
