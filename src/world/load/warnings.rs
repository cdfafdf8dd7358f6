//! Non-fatal findings about a world that loads: counts that can never or
//! always hold, obstacles over regions, cells too thin for the margin, starts
//! near an edge, and footprints larger than the margins. They are kept as
//! sentences on the [`World`] so that `plan` and `run` can print them
//! without refusing the file.

use super::ctx::TOL;
use crate::ltl::{AreaRef, Atom, Formula, Vocabulary};
use crate::world::World;
use std::collections::HashSet;

/// Non-fatal findings, as sentences.
pub(super) fn warnings(world: &World, vocabulary: &Vocabulary) -> Vec<String> {
    let mut out = Vec::new();
    // Count atoms that are constant for their number of robots.
    let mut atoms = Vec::new();
    collect_counts(&world.formula, &mut atoms);
    for p in &world.propositions {
        collect_counts(&p.formula, &mut atoms);
    }
    let mut seen = HashSet::new();
    for atom in atoms {
        let Atom::Count {
            robots,
            area,
            cmp,
            bound,
        } = atom
        else {
            continue;
        };
        if !seen.insert(atom.clone()) {
            continue;
        }
        // An obstacle is never occupied: the count is always 0.
        let max = match area {
            AreaRef::Region(_) => robots.len(),
            AreaRef::Obstacle(_) => 0,
        };
        let holds: Vec<bool> = (0..=max).map(|c| cmp.holds(c, *bound)).collect();
        let text = Formula::Atom(atom.clone()).to_text(vocabulary);
        let counted = match area {
            AreaRef::Region(_) => format!(
                "it counts {} robot{}",
                robots.len(),
                if robots.len() == 1 { "" } else { "s" }
            ),
            AreaRef::Obstacle(_) => "no robot is ever inside an obstacle".to_string(),
        };
        if holds.iter().all(|&h| !h) {
            out.push(format!(
                "`{text}` can never hold: {counted}, so the count is at most {max}; check the bound"
            ));
        } else if holds.iter().all(|&h| h) {
            out.push(format!(
                "`{text}` always holds: {counted}, so the count is at most {max}; check the bound"
            ));
        }
    }
    // Obstacles overlapping regions.
    for o in &world.obstacles {
        for r in &world.regions {
            let overlap = o.polygon.overlap_area(&r.polygon);
            if overlap > 1e-9 {
                out.push(format!(
                    "obstacle `{}` overlaps region `{}` ({overlap:.3} m² of it); robots cannot enter that part of `{}`",
                    o.name, r.name, r.name
                ));
            }
        }
    }
    for (k, r) in world.regions.iter().enumerate() {
        if !world.cells.iter().any(|c| c.labels.contains(&k)) {
            out.push(format!(
                "region `{}` lies entirely inside obstacles: `... in {}` can never hold",
                r.name, r.name
            ));
        }
    }
    // Cells too thin for the margin, and starts closer to an edge than it.
    for c in &world.cells {
        let inner = c.inner.iter().try_fold(c.polygon.clone(), |p, h| p.clip(h));
        if inner.is_none() {
            let b = c.polygon.bbox();
            out.push(format!(
                "cell {} (within [{:.3}, {:.3}, {:.3}, {:.3}]) is too narrow for planner.margin = {}: \
                 no planned position fits in it",
                c.id, b[0], b[1], b[2], b[3], world.planner.margin
            ));
        }
    }
    for (i, r) in world.robots.iter().enumerate() {
        let p = r.position(r.x0.as_slice());
        let cell = &world.cells[world.start_cell(i)];
        let depth = cell
            .inner
            .iter()
            .map(|h| -h.signed_distance(p))
            .fold(f64::INFINITY, f64::min);
        if depth < -TOL {
            out.push(format!(
                "robot `{}` starts {:.3} m closer to an edge of its cell than planner.margin = {}; \
                 the start lies outside the shrunk cell",
                r.name,
                -depth,
                world.planner.margin
            ));
        }
        if r.footprint > world.planner.margin + TOL && !world.obstacles.is_empty() {
            out.push(format!(
                "robot `{}` has footprint {} but planner.margin is {}: its body may touch obstacles \
                 when a plan passes them at the margin; raise planner.margin",
                r.name, r.footprint, world.planner.margin
            ));
        }
    }
    if world.robots.len() > 1 {
        let widest = world
            .robots
            .iter()
            .map(|r| r.footprint)
            .fold(0.0f64, f64::max);
        if 2.0 * widest > world.epsilon + TOL {
            out.push(format!(
                "robot footprints (half-extent up to {widest}) can overlap at the collision margin: \
                 2 × footprint > epsilon = {}; raise mission.epsilon or shrink the footprints",
                world.epsilon
            ));
        }
    }
    out
}

/// Every atom of `f`; the caller keeps the counts among them.
fn collect_counts<'f>(f: &'f Formula, out: &mut Vec<&'f Atom>) {
    match f {
        Formula::True | Formula::False => {}
        Formula::Atom(a) => out.push(a),
        Formula::Not(g) | Formula::Next(g) => collect_counts(g, out),
        Formula::And(a, b) | Formula::Or(a, b) | Formula::Until(a, b) | Formula::Release(a, b) => {
            collect_counts(a, out);
            collect_counts(b, out);
        }
    }
}
