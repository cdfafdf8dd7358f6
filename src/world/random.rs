//! Random small worlds with random missions, for `smcplan bench --random`
//! and the tests that look for missions the planner answers slowly or
//! wrongly.
//!
//! A world is a 3 m × 3 m workspace with one box obstacle and three or four
//! box regions (which may overlap each other) on a 0.2 m grid, so that the
//! cell decomposition has the narrow cells real worlds have; one to three
//! velocity- or acceleration-driven robots; and a mission drawn by
//! [`crate::ltl::random`] over the `ROBOT in REGION` atoms. Mission `index`
//! of `seed` is drawn from its own ChaCha stream, so it does not depend on
//! how many missions are drawn, and a seed gives the same worlds on any
//! machine. The text is a world file: `smcplan plan` reruns it and any tool
//! that reads the format can be given it.

use crate::ltl::random::{below, formula};
use crate::world::World;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::fmt::Write;

/// Side of the square workspace in metres.
const SIDE_M: f64 = 3.0;
/// The grid the boxes' corners lie on, in metres.
const GRID_M: f64 = 0.2;
/// Robot names, in order.
const ROBOTS: [&str; 3] = ["r1", "r2", "r3"];
/// Region names, in order.
const REGIONS: [&str; 4] = ["a", "b", "c", "d"];
/// Collision margin ε in metres.
const EPSILON_M: f64 = 0.2;
/// The largest horizon tried: a mission without a plan this long is unsat.
pub const MAX_HORIZON: usize = 10;

/// What to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Draw {
    /// Robots (1–3), or `None` to draw 1–3 per world.
    pub robots: Option<usize>,
    /// Operator depth of the mission (as [`crate::ltl::random::formula`]).
    pub depth: usize,
}

/// `n` grid steps in metres (exact decimal text for small `n`).
fn grid(n: usize) -> f64 {
    (n as f64 * GRID_M * 10.0).round() / 10.0
}

/// A box `[xmin, xmax, ymin, ymax]` inside the workspace with sides of
/// `min..=max` grid steps.
fn draw_box(rng: &mut ChaCha8Rng, min: usize, max: usize) -> [f64; 4] {
    let cells = (SIDE_M / GRID_M).round() as usize;
    let w = min + below(rng, max - min + 1);
    let h = min + below(rng, max - min + 1);
    let x = below(rng, cells - w + 1);
    let y = below(rng, cells - h + 1);
    [grid(x), grid(x + w), grid(y), grid(y + h)]
}

/// Whether two boxes' interiors overlap.
fn overlap(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[0] < b[1] && b[0] < a[1] && a[2] < b[3] && b[2] < a[3]
}

/// Whether a point is inside a box or on its edge.
fn within(p: [f64; 2], b: &[f64; 4]) -> bool {
    b[0] <= p[0] && p[0] <= b[1] && b[2] <= p[1] && p[1] <= b[3]
}

fn list(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| format!("{v:?}")).collect();
    format!("[{}]", parts.join(", "))
}

/// One draw of a world's text; `None` when the draw is unusable (a start
/// on the obstacle or too close to another), and the caller draws again.
fn attempt(rng: &mut ChaCha8Rng, label: &str, draw: Draw) -> Option<String> {
    let robots = draw.robots.unwrap_or_else(|| 1 + below(rng, 3));
    let integrators = 1 + below(rng, 2);
    let obstacle = draw_box(rng, 2, 5);
    let regions: Vec<[f64; 4]> = (0..3 + below(rng, 2))
        .map(|_| draw_box(rng, 3, 6))
        .collect();
    if regions.iter().any(|r| overlap(r, &obstacle)) {
        return None;
    }
    let mut starts: Vec<[f64; 2]> = vec![];
    for _ in 0..robots {
        // Starts at odd multiples of 0.1 m, strictly inside the workspace and
        // off every box edge (those lie on the 0.2 m grid): a start on a
        // region's edge tests the boundary rule, not the search.
        let odd = |rng: &mut ChaCha8Rng| (2 * below(rng, 15) + 1) as f64 / 10.0;
        let p = [odd(rng), odd(rng)];
        let far = starts
            .iter()
            .all(|q| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()) >= EPSILON_M + 0.1);
        if within(p, &obstacle) || !far {
            return None;
        }
        starts.push(p);
    }
    let atoms: Vec<String> = (0..robots)
        .flat_map(|r| (0..regions.len()).map(move |g| format!("{} in {}", ROBOTS[r], REGIONS[g])))
        .collect();
    let mission = formula(rng, &atoms, draw.depth);
    let mut s = String::new();
    // Writing to a String cannot fail, hence the ignored results below.
    let _ = writeln!(
        s,
        "# {label}: a random world and mission (smcplan::world::random)\n\n[workspace]\nbounds = {}",
        list(&[0.0, SIDE_M, 0.0, SIDE_M])
    );
    let _ = writeln!(s, "\n[[obstacle]]\nname = \"o\"\nbox = {}", list(&obstacle));
    for (name, b) in REGIONS.iter().zip(&regions) {
        let _ = writeln!(s, "\n[[region]]\nname = \"{name}\"\nbox = {}", list(b));
    }
    for (name, p) in ROBOTS.iter().zip(&starts) {
        let _ = writeln!(
            s,
            "\n[[robot]]\nname = \"{name}\"\nstart = {}\ndynamics = {{ integrators = {integrators}, dt = 0.5 }}\nu_max = 1.0\nx_max = 1.0",
            list(p)
        );
    }
    let _ = writeln!(
        s,
        "\n[mission]\nepsilon = {EPSILON_M:?}\nformula = \"{mission}\"\n\n[planner]\nmax_horizon = {MAX_HORIZON}"
    );
    Some(s)
}

/// The world file text of mission `index` of `seed`, named `label` in its
/// header comment. Draws until the world loads (almost always at once).
///
/// # Panics
///
/// If `draw.robots` is outside 1–3 (a caller's bug: the command line
/// checks the range).
pub fn world_text(seed: u64, index: u64, label: &str, draw: Draw) -> String {
    assert!(
        draw.robots.is_none_or(|r| (1..=ROBOTS.len()).contains(&r)),
        "1 to 3 robots"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    loop {
        if let Some(text) = attempt(&mut rng, label, draw) {
            if World::from_toml_str(&text, label, label).is_ok() {
                return text;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worlds_load_and_repeat_per_seed_and_index() {
        for index in 0..10 {
            for robots in [Some(1), Some(3), None] {
                let draw = Draw { robots, depth: 2 };
                let text = world_text(7, index, "t", draw);
                assert_eq!(text, world_text(7, index, "t", draw), "index {index}");
                let world = World::from_toml_str(&text, "t", "t").expect("it loaded once");
                if let Some(r) = robots {
                    assert_eq!(world.robots.len(), r);
                }
                assert_eq!(world.obstacles.len(), 1);
                assert!((3..=4).contains(&world.regions.len()));
            }
        }
        let other = world_text(
            8,
            0,
            "t",
            Draw {
                robots: None,
                depth: 2,
            },
        );
        assert_ne!(
            other,
            world_text(
                7,
                0,
                "t",
                Draw {
                    robots: None,
                    depth: 2
                }
            )
        );
    }
}
