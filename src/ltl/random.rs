//! Random mission formulas, for `smcplan bench --random` and the tests that
//! look for missions the planner answers slowly or wrongly.
//!
//! Hand-written benchmark families exercise a few shapes of mission (reach,
//! avoid, visit); users write every operator nested in every way. A formula
//! here is drawn from a seeded ChaCha generator, using only its raw 64-bit
//! outputs (no distribution code whose values could change between crate
//! versions), so a seed gives the same formula on any machine.

use rand_chacha::rand_core::Rng;
use rand_chacha::ChaCha8Rng;

/// The operators drawn, every one the parser accepts (derived ones as
/// written: the planner sees them as the parser expands them).
const UNARY: [&str; 4] = ["!", "X ", "F ", "G "];
const BINARY: [&str; 6] = ["&", "|", "U", "R", "->", "<->"];

/// A number in `0..n` from `rng` (`n ≥ 1`); the modulo bias is below 2⁻⁵⁰
/// for the small `n` used here.
pub fn below(rng: &mut ChaCha8Rng, n: usize) -> usize {
    (rng.next_u64() % n as u64) as usize
}

/// A formula of operator depth exactly `depth` over `atoms` (texts such as
/// `r1 in a`, at least one), fully parenthesised, so that the parser reads it
/// as drawn.
///
/// Depth 0 is an atom; otherwise the root is an operator drawn uniformly
/// from `! X F G & | U R -> <->`, with one operand of depth `depth − 1` and,
/// for a binary operator, the other of a depth drawn from `0..depth`, on
/// either side.
///
/// # Panics
///
/// If `atoms` is empty.
pub fn formula(rng: &mut ChaCha8Rng, atoms: &[String], depth: usize) -> String {
    assert!(!atoms.is_empty(), "a random formula needs an atom");
    if depth == 0 {
        return atoms[below(rng, atoms.len())].clone();
    }
    let op = below(rng, UNARY.len() + BINARY.len());
    if op < UNARY.len() {
        let operand = formula(rng, atoms, depth - 1);
        return format!("{}({operand})", UNARY[op]);
    }
    let deep = formula(rng, atoms, depth - 1);
    let shallow_depth = below(rng, depth);
    let shallow = formula(rng, atoms, shallow_depth);
    let (left, right) = if below(rng, 2) == 0 {
        (deep, shallow)
    } else {
        (shallow, deep)
    };
    format!("({left}) {} ({right})", BINARY[op - UNARY.len()])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::{parse, Formula, Vocabulary};
    use rand_chacha::rand_core::SeedableRng;

    /// The operator depth of a parsed formula, derived operators expanded
    /// (so `F a` = `true U a` counts one, `a <-> b` counts two).
    fn depth(f: &Formula) -> usize {
        match f {
            Formula::True | Formula::False | Formula::Atom(_) => 0,
            Formula::Not(a) | Formula::Next(a) => 1 + depth(a),
            Formula::And(a, b)
            | Formula::Or(a, b)
            | Formula::Until(a, b)
            | Formula::Release(a, b) => 1 + depth(a).max(depth(b)),
        }
    }

    #[test]
    fn formulas_parse_with_the_depth_drawn_and_repeat_per_seed() {
        let vocabulary = Vocabulary {
            robots: vec!["r1".into(), "r2".into()],
            regions: vec!["a".into(), "b".into()],
            ..Vocabulary::default()
        };
        let atoms: Vec<String> = ["r1 in a", "r2 in b", "r1 in b"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut seen = std::collections::BTreeSet::new();
        for seed in 0..200 {
            let draw = |seed| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                formula(&mut rng, &atoms, 3)
            };
            let text = draw(seed);
            assert_eq!(text, draw(seed), "seed {seed} repeats");
            let parsed = parse(&text, &vocabulary).unwrap_or_else(|e| panic!("{text}: {e}"));
            // Derived operators expand to at most two core levels each
            // (`<->` is an `&` of `|`s, `!` of a derived one adds one).
            let d = depth(&parsed);
            assert!((3..=9).contains(&d), "{text}: depth {d}");
            seen.insert(text);
        }
        assert!(seen.len() > 190, "{} distinct formulas", seen.len());
    }
}
