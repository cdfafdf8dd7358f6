//! Unit tests of the certificate searches' monotone bisections and ranked runs.

use super::shrink::{ranked_support, SUPPORT_THRESHOLDS};
use super::windows::{greatest_infeasible_start, least_infeasible_step, shortest_window};

proptest::proptest! {
    /// The ranked support is the shortest run of the guards, heaviest
    /// weight first (`keep` before all), that holds every guard the
    /// test needs, whatever their weights; the whole set without
    /// weights; and it costs at most about 2 log₂ n programs, two
    /// when the heavy guards are the run.
    #[test]
    fn the_ranked_support_is_the_shortest_infeasible_run(
        weights in proptest::collection::vec(0.0f64..1.0, 1..40),
        needed_mask in proptest::collection::vec(proptest::bool::ANY, 40),
        keep_first in proptest::bool::ANY,
    ) {
        let n = weights.len();
        // Guard indices 10.. so that indices and positions differ.
        let set: Vec<usize> = (10..10 + n).collect();
        let keep = keep_first.then_some(10);
        let needed: Vec<usize> =
            set.iter().copied().filter(|&g| needed_mask[g - 10]).collect();
        let mut programs = 0;
        let found = ranked_support(&set, &weights, keep, |trial| {
            programs += 1;
            needed.iter().all(|g| trial.contains(g))
        });
        // The expected run: guards by weight, `keep` first, up to the
        // last needed one (or the first guard, when none is needed).
        let mut order: Vec<usize> = (0..n).collect();
        let rank = |i: usize| if Some(set[i]) == keep { f64::INFINITY } else { weights[i] };
        order.sort_by(|&a, &b| rank(b).total_cmp(&rank(a)));
        let max = weights.iter().cloned().fold(0.0, f64::max);
        let last_needed = order.iter().rposition(|&i| needed.contains(&set[i]));
        let expected_len = if max <= 0.0 {
            n
        } else {
            last_needed.map_or(1, |p| p + 1)
        };
        let mut expected: Vec<usize> = order[..expected_len].iter().map(|&i| set[i]).collect();
        expected.sort_unstable();
        proptest::prop_assert_eq!(&found, &expected);
        proptest::prop_assert!(needed.iter().all(|g| found.contains(g)));
        if let Some(k) = keep {
            proptest::prop_assert!(found.contains(&k));
        }
        let bound = 2 * (usize::BITS - n.leading_zeros()) as usize + 2;
        proptest::prop_assert!(programs <= bound, "{programs} programs for {n} guards");
        // When the guards of at least 1 % of the largest weight are
        // the run, two programs find it (one when it is one guard).
        let heavy = order
            .iter()
            .filter(|&&i| rank(i) >= SUPPORT_THRESHOLDS[0] * max)
            .count();
        if max > 0.0 && heavy == expected_len {
            proptest::prop_assert!(programs <= 2, "{programs} programs for the heavy run");
        }
    }
}

proptest::proptest! {
    /// The searches of a window's last and first step find the step
    /// where a monotone test turns, whatever the guess (right, wrong,
    /// out of range or none), in about log₂ n programs; a right guess
    /// of either step takes at most two, and without a guess a prefix
    /// infeasible only at its end takes one.
    #[test]
    fn the_window_searches_find_the_turning_step(
        hi in 0usize..60,
        turn in 0usize..60,
        // The guess's distance from the turning step: near it, it is
        // right or off by a few, and so out of range at the ends.
        offset in proptest::option::of(-3i64..=3),
    ) {
        let turn = turn.min(hi);
        let guess = offset.map(|d| (turn as i64 + d).max(0) as usize);
        let bound = 2 * (usize::BITS - hi.leading_zeros()) as usize + 3;
        // Prefixes up to n: infeasible from `turn` on.
        for (prefix_guess, gallop) in [(None, false), (None, true), (guess, false), (guess, true)] {
            let mut programs = 0;
            let last = least_infeasible_step(hi, prefix_guess, gallop, |n| {
                programs += 1;
                n >= turn
            });
            proptest::prop_assert_eq!(last, turn);
            proptest::prop_assert!(programs <= bound, "{programs} programs up to {hi}");
            if prefix_guess.is_some_and(|g| g == turn) && turn < hi {
                proptest::prop_assert!(programs <= 2, "{programs} programs for a right guess");
            }
            if prefix_guess.is_none() && turn == hi && hi > 0 {
                proptest::prop_assert_eq!(programs, 1);
            }
        }
        // Windows from n to `hi`: infeasible up to `turn`.
        let mut programs = 0;
        let first = greatest_infeasible_start(hi, guess, |n| {
            programs += 1;
            n <= turn
        });
        proptest::prop_assert_eq!(first, turn);
        proptest::prop_assert!(programs <= bound, "{programs} programs up to {hi}");
        if guess == Some(turn) && turn > 0 {
            proptest::prop_assert!(programs <= 2, "{programs} programs for a right guess");
        }
    }
}

proptest::proptest! {
    /// The window search finds the shortest infeasible size, whatever
    /// it is (1 included, though the doubling starts at 2), with the
    /// weights of that size's own program, and never runs one set of
    /// guards twice.
    #[test]
    fn the_shortest_window_is_the_smallest_infeasible_size(
        widest in 1usize..40,
        threshold in 1usize..45,
        // Steps without a guard: windows over them add nothing.
        empty in proptest::collection::vec(proptest::bool::ANY, 40),
    ) {
        // Guard g sits at step g + 1 unless that step is empty; a window
        // of s steps holds the guards at steps 1..=s.
        let window = |s: usize| -> Vec<usize> {
            (0..s).filter(|&g| !empty[g]).collect()
        };
        let mut sizes_run = vec![];
        let found = shortest_window(window, widest, |w| {
            let size = w.last().map_or(0, |&g| g + 1);
            sizes_run.push(w.len());
            (size >= threshold).then(|| vec![size as f64])
        });
        // Infeasible exactly when the window reaches the first guard at or after the threshold.
        let first_infeasible = (threshold..=widest).find(|&s| !empty[s - 1]);
        match first_infeasible {
            Some(s) => {
                let (w, weights) = found.expect("an infeasible size exists");
                proptest::prop_assert_eq!(&w, &window(s));
                proptest::prop_assert_eq!(weights, vec![s as f64]);
            }
            None => proptest::prop_assert!(found.is_none()),
        }
        // No program twice for the same set of guards.
        let mut distinct = sizes_run.clone();
        distinct.sort_unstable();
        distinct.dedup();
        proptest::prop_assert_eq!(distinct.len(), sizes_run.len());
    }
}
