//! The searches over time that cut a certificate's problem down before it
//! is shrunk: the shortest infeasible prefix (infeasibility only grows with
//! the last step kept), the greatest infeasible window start, and the
//! shortest window from a free start; each guessed from the Farkas ray
//! where it can be, then bisected.

use super::shrink::largest_weight;
use crate::search::convex::Guard;

/// The shortest window that `infeasible` finds infeasible, with its Farkas
/// weights: sizes of 2, 4, 8, … steps up to `widest`, then a bisection
/// between the last feasible size and the first infeasible one, so that the
/// programs stay about as long as the answer. `window(s)` must grow with `s`
/// (and infeasibility with it); a size that adds no guard to the last
/// feasible one, or none to the smallest infeasible one so far, needs no
/// program.
pub(super) fn shortest_window(
    window: impl Fn(usize) -> Vec<usize>,
    widest: usize,
    mut infeasible: impl FnMut(&[usize]) -> Option<Vec<f64>>,
) -> Option<(Vec<usize>, Vec<f64>)> {
    let (mut feasible, mut found) = (0usize, None);
    // A window of one step is next to never infeasible, so the sizes
    // start at 2; a size of 1 is still tried by the bisection.
    let mut steps = 2.min(widest);
    loop {
        let w = window(steps);
        if w.len() > window(feasible).len() {
            if let Some(weights) = infeasible(&w) {
                found = Some((steps, weights));
                break;
            }
            feasible = steps;
        }
        if steps >= widest {
            break;
        }
        steps = (steps * 2).min(widest);
    }
    let (mut hi, mut weights) = found?;
    while feasible + 1 < hi {
        let mid = (feasible + hi) / 2;
        let w = window(mid);
        // The windows grow, so one as long as another is the same set: as
        // long as the last feasible one, it is feasible; as long as the
        // infeasible one, it is that program, with its weights.
        if w.len() == window(hi).len() {
            hi = mid;
            continue;
        }
        let result = (w.len() > window(feasible).len())
            .then(|| infeasible(&w))
            .flatten();
        match result {
            Some(found) => (hi, weights) = (mid, found),
            None => feasible = mid,
        }
    }
    Some((window(hi), weights))
}

/// The fraction of a Farkas ray's largest weight above which a guard is
/// taken to mark where the shortest infeasible prefix ends.
const PREFIX_HEAVY_FRACTION: f64 = 0.3;

/// The last step of the guards of `set` that carry at least
/// [`PREFIX_HEAVY_FRACTION`] of the ray's largest weight (`weights` in
/// `set`'s order); `None` without weights.
pub(super) fn last_heavy_step(guards: &[Guard], set: &[usize], weights: &[f64]) -> Option<usize> {
    heavy_steps(guards, set, weights, PREFIX_HEAVY_FRACTION)?.max()
}

/// The least step n ≤ `hi` at which `infeasible(n)` holds, given that it
/// holds at `hi` and, once it holds, at every later step (a prefix of the
/// guards only grows). `guess` (the last step the Farkas ray weighs
/// heavily) is tried first. Earlier steps have usually been learnt
/// already, so the cause is most often at or just before the end: all
/// but the last step is tried next, and with `gallop` the search goes on
/// down from the end, two steps, four, eight, and bisects only the last
/// gap, where without it the bisection starts from step 0. Galloping
/// spares programs for a lone robot and costs some in teams, so the
/// caller chooses it.
pub(super) fn least_infeasible_step(
    hi: usize,
    guess: Option<usize>,
    gallop: bool,
    mut infeasible: impl FnMut(usize) -> bool,
) -> usize {
    let (mut lo, mut hi) = (0usize, hi);
    if let Some(g) = guess.filter(|&g| g < hi) {
        if infeasible(g) {
            hi = g;
        } else {
            lo = g + 1;
        }
    }
    let mut stride = 1;
    while lo < hi {
        let probe = hi.saturating_sub(stride).max(lo);
        if infeasible(probe) {
            hi = probe;
            if !gallop {
                break;
            }
            stride *= 2;
        } else {
            lo = probe + 1;
            break;
        }
    }
    while lo < hi {
        let mid = (lo + hi) / 2;
        if infeasible(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    hi
}

/// The fraction of a Farkas ray's largest weight above which a guard is
/// taken to mark where the ray lies in time, for the guess of a window's
/// first step: of 0.01, 0.03, 0.1 and 0.3, the one that took the fewest
/// programs.
const HEAVY_FRACTION: f64 = 0.1;

/// The first step of the guards of `set` that carry at least
/// [`HEAVY_FRACTION`] of the ray's largest weight (`weights` in `set`'s
/// order); `None` without weights.
pub(super) fn first_heavy_step(guards: &[Guard], set: &[usize], weights: &[f64]) -> Option<usize> {
    heavy_steps(guards, set, weights, HEAVY_FRACTION)?.min()
}

/// The steps of the guards of `set` that carry at least `fraction` of the
/// ray's largest weight (`weights` in `set`'s order); `None` without
/// weights.
fn heavy_steps<'a>(
    guards: &'a [Guard],
    set: &'a [usize],
    weights: &'a [f64],
    fraction: f64,
) -> Option<impl Iterator<Item = usize> + 'a> {
    let max = largest_weight(set, weights)?;
    Some(
        set.iter()
            .zip(weights)
            .filter(move |(_, &w)| w >= fraction * max)
            .map(|(&g, _)| guards[g].time()),
    )
}

/// The greatest start n ≤ `last` at which `infeasible(n)` holds (the
/// window from n to `last`), given that it holds at 0 and, where it holds,
/// at every earlier start (a window only grows). `guess` is tried first,
/// then the start after it, which settles the answer when the guess is
/// right; a bisection finds the rest.
pub(super) fn greatest_infeasible_start(
    last: usize,
    guess: Option<usize>,
    mut infeasible: impl FnMut(usize) -> bool,
) -> usize {
    let (mut lo, mut hi) = (0usize, last);
    if let Some(g) = guess.filter(|&g| g > lo && g <= hi) {
        if infeasible(g) {
            lo = g;
            if lo < hi {
                if infeasible(g + 1) {
                    lo = g + 1;
                } else {
                    hi = g;
                }
            }
        } else {
            hi = g - 1;
        }
    }
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        if infeasible(mid) {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    lo
}
