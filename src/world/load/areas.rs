//! Where things are: the workspace bounds, the obstacle and region shapes
//! (each a box or a convex polygon inside the workspace) and, once the cells
//! exist, the robots' start positions against that geometry.

use super::ctx::{fmt_point, Ctx, TOL};
use super::raw::{RawArea, RawRobot};
use crate::world::geometry::{norm_inf, Polygon};
use crate::world::{Area, World, WorldError};

/// Checks `workspace.bounds`: finite, and a non-empty box.
pub(super) fn workspace(ctx: &Ctx, ws: [f64; 4]) -> Result<[f64; 4], WorldError> {
    ctx.finite(&ws, "workspace.bounds")?;
    if ws[0] >= ws[1] || ws[2] >= ws[3] {
        return Err(ctx.err(
            "workspace.bounds",
            format!(
                "bounds [{}, {}, {}, {}] are empty: write [xmin, xmax, ymin, ymax] with xmin < xmax and ymin < ymax",
                ws[0], ws[1], ws[2], ws[3]
            ),
        ));
    }
    Ok(ws)
}

/// Checks the obstacle or region list `kind` and returns it as areas.
pub(super) fn areas(
    ctx: &Ctx,
    raw: &[RawArea],
    kind: &str,
    ws: [f64; 4],
) -> Result<Vec<Area>, WorldError> {
    let mut out = Vec::with_capacity(raw.len());
    for (i, a) in raw.iter().enumerate() {
        let name = &a.name;
        let polygon = match (&a.rect, &a.polygon) {
            (Some(b), None) => {
                let place = format!("{kind}[{i}].box");
                ctx.finite(b, &place)?;
                if b[0] >= b[1] || b[2] >= b[3] {
                    return Err(ctx.err(
                        place,
                        format!(
                            "{kind} `{name}`: box [{}, {}, {}, {}] is empty; write [xmin, xmax, ymin, ymax] with xmin < xmax and ymin < ymax",
                            b[0], b[1], b[2], b[3]
                        ),
                    ));
                }
                Polygon::from_box(*b)
            }
            (None, Some(points)) => {
                let place = format!("{kind}[{i}].polygon");
                ctx.finite(&points.iter().flatten().copied().collect::<Vec<_>>(), &place)?;
                Polygon::convex(points)
                    .map_err(|e| ctx.err(place, format!("{kind} `{name}`: the polygon {e}")))?
            }
            (Some(_), Some(_)) => {
                return Err(ctx.err(
                    format!("{kind}[{i}]"),
                    format!("{kind} `{name}` has both `box` and `polygon`; keep exactly one of them"),
                ))
            }
            (None, None) => {
                return Err(ctx.err(
                    format!("{kind}[{i}]"),
                    format!(
                        "{kind} `{name}` has no shape; add `box = [xmin, xmax, ymin, ymax]` or `polygon = [[x, y], ...]`"
                    ),
                ))
            }
        };
        let key = if a.rect.is_some() { "box" } else { "polygon" };
        if let Some(v) = polygon.vertices.iter().find(|v| {
            v[0] < ws[0] - TOL || v[0] > ws[1] + TOL || v[1] < ws[2] - TOL || v[1] > ws[3] + TOL
        }) {
            return Err(ctx.err(
                format!("{kind}[{i}].{key}"),
                format!(
                    "{kind} `{name}` reaches outside the workspace [{}, {}, {}, {}] at {}; \
                     move it inside or enlarge workspace.bounds",
                    ws[0],
                    ws[1],
                    ws[2],
                    ws[3],
                    fmt_point(*v)
                ),
            ));
        }
        out.push(Area {
            name: name.clone(),
            polygon,
        });
    }
    Ok(out)
}

/// Start positions: inside the workspace, in free space, ε apart.
pub(super) fn check_starts(ctx: &Ctx, world: &World, raw: &[RawRobot]) -> Result<(), WorldError> {
    let ws = world.workspace;
    let mut starts: Vec<[f64; 2]> = Vec::with_capacity(world.robots.len());
    for (i, r) in world.robots.iter().enumerate() {
        let key = if raw[i].start.is_some() {
            "start"
        } else {
            "start_state"
        };
        let place = format!("robot[{i}].{key}");
        let p = r.position(r.x0.as_slice());
        let name = &r.name;
        if p[0] < ws[0] - TOL || p[0] > ws[1] + TOL || p[1] < ws[2] - TOL || p[1] > ws[3] + TOL {
            return Err(ctx.err(
                place,
                format!(
                    "robot `{name}` starts at {} outside the workspace [{}, {}, {}, {}]; move the start inside",
                    fmt_point(p),
                    ws[0],
                    ws[1],
                    ws[2],
                    ws[3]
                ),
            ));
        }
        if let Some(o) = world.in_obstacle(p) {
            return Err(ctx.err(
                place,
                format!(
                    "robot `{name}` starts at {} inside obstacle `{}`; move the start into free space",
                    fmt_point(p),
                    world.obstacles[o].name
                ),
            ));
        }
        if !world.cells.iter().any(|c| c.polygon.contains(p, TOL)) {
            return Err(ctx.err(
                place,
                format!(
                    "robot `{name}` starts at {}, which is not free space (it lies where obstacles meet); move the start into free space",
                    fmt_point(p)
                ),
            ));
        }
        if world.labelled_cell_at(p).is_none() {
            return Err(ctx.err(
                place,
                format!(
                    "robot `{name}` starts at {}, on the edge of a region whose free part does not reach that point \
                     (a start on a region's edge is in the region); move the start off the region's edge",
                    fmt_point(p)
                ),
            ));
        }
        for (j, q) in starts.iter().enumerate() {
            let d = norm_inf([p[0] - q[0], p[1] - q[1]]);
            if d < world.epsilon {
                return Err(ctx.err(
                    place,
                    format!(
                        "robot `{name}` starts {d:.3} (∞-norm) from robot `{}`, closer than epsilon = {}; \
                         move the starts at least epsilon apart or lower mission.epsilon",
                        world.robots[j].name, world.epsilon
                    ),
                ));
            }
        }
        starts.push(p);
    }
    Ok(())
}
