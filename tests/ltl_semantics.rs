//! The mission language: parser (precedence, desugaring, errors, the paper's
//! formulas, printing round trip) and the direct LTL semantics on lassos,
//! checked against the tests' own oracle (`common::oracle`), which is
//! checked here by hand too.

mod common;

use common::oracle::{formula_holds, Ltl};
use proptest::prelude::*;
use smcplan::ltl::{
    holds_for_every_completion, holds_on_lasso, parse, AreaRef, Atom, Cmp, Formula, LtlError,
    Vocabulary,
};

// ---------------------------------------------------------------- helpers

fn names(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// The paper's vocabulary: four robots, a goal, three places, three obstacles.
fn paper() -> Vocabulary {
    Vocabulary {
        robots: names(&["r1", "r2", "r3", "r4"]),
        regions: names(&["goal", "p1", "p2", "p3"]),
        obstacles: names(&["o1", "o2", "o3"]),
        propositions: vec![(
            "sigma1".to_string(),
            or(
                inr(0, 1), // r1 in p1
                inr(1, 1), // r2 in p1
            ),
        )],
    }
}

/// The small vocabulary for the random tests: robots r1, r2; regions a, b, c;
/// obstacle o1.
fn small() -> Vocabulary {
    Vocabulary {
        robots: names(&["r1", "r2"]),
        regions: names(&["a", "b", "c"]),
        obstacles: names(&["o1"]),
        propositions: Vec::new(),
    }
}

fn b(f: Formula) -> Box<Formula> {
    Box::new(f)
}
fn inr(robot: usize, region: usize) -> Formula {
    Formula::Atom(Atom::In {
        robot,
        area: AreaRef::Region(region),
    })
}
fn ino(robot: usize, obstacle: usize) -> Formula {
    Formula::Atom(Atom::In {
        robot,
        area: AreaRef::Obstacle(obstacle),
    })
}
fn count(robots: &[usize], region: usize, cmp: Cmp, bound: usize) -> Formula {
    Formula::Atom(Atom::Count {
        robots: robots.to_vec(),
        area: AreaRef::Region(region),
        cmp,
        bound,
    })
}
fn not(a: Formula) -> Formula {
    Formula::Not(b(a))
}
fn and(x: Formula, y: Formula) -> Formula {
    Formula::And(b(x), b(y))
}
fn or(x: Formula, y: Formula) -> Formula {
    Formula::Or(b(x), b(y))
}
fn next(a: Formula) -> Formula {
    Formula::Next(b(a))
}
fn until(x: Formula, y: Formula) -> Formula {
    Formula::Until(b(x), b(y))
}
fn release(x: Formula, y: Formula) -> Formula {
    Formula::Release(b(x), b(y))
}
fn ev(a: Formula) -> Formula {
    until(Formula::True, a)
}
fn alw(a: Formula) -> Formula {
    release(Formula::False, a)
}

fn p(text: &str) -> Formula {
    parse(text, &paper()).unwrap_or_else(|e| panic!("`{text}` should parse: {e}"))
}

fn err(text: &str) -> LtlError {
    match parse(text, &paper()) {
        Ok(f) => panic!("`{text}` should not parse, got {f:?}"),
        Err(e) => e,
    }
}

/// The error for `text` is at `column` and its message mentions every word
/// of `mentions`.
fn assert_err(text: &str, column: usize, mentions: &[&str]) {
    let e = err(text);
    assert_eq!(e.column, column, "column for `{text}`: {}", e.message);
    for m in mentions {
        assert!(
            e.message.contains(m),
            "message for `{text}` should mention {m:?}: {}",
            e.message
        );
    }
}

// In the paper vocabulary: goal = 0, p1 = 1, p2 = 2, p3 = 3.
fn r1g() -> Formula {
    inr(0, 0)
}
fn r1p1() -> Formula {
    inr(0, 1)
}
fn r1p2() -> Formula {
    inr(0, 2)
}
fn r1p3() -> Formula {
    inr(0, 3)
}

// ---------------------------------------------------------------- parser

#[test]
fn precedence() {
    let (a, bb, c) = (r1p1(), r1p2(), r1p3());
    let (ta, tb, tc) = ("r1 in p1", "r1 in p2", "r1 in p3");
    let t = |s: &str| s.replace('A', ta).replace('B', tb).replace('C', tc);
    assert_eq!(
        p(&t("A & B U C")),
        and(a.clone(), until(bb.clone(), c.clone()))
    );
    assert_eq!(
        p(&t("A U B & C")),
        and(until(a.clone(), bb.clone()), c.clone())
    );
    assert_eq!(p(&t("F A & G B")), and(ev(a.clone()), alw(bb.clone())));
    assert_eq!(p("! r1 in p1"), not(a.clone()));
    assert_eq!(p(&t("!A U B")), until(not(a.clone()), bb.clone()));
    assert_eq!(p(&t("X A U B")), until(next(a.clone()), bb.clone()));
    assert_eq!(
        p(&t("A | B & C")),
        or(a.clone(), and(bb.clone(), c.clone()))
    );
    assert_eq!(
        p(&t("A & B | C")),
        or(and(a.clone(), bb.clone()), c.clone())
    );
    assert_eq!(
        p(&t("A -> B | C")),
        or(not(a.clone()), or(bb.clone(), c.clone()))
    );
    assert_eq!(p(&t("A <-> B -> C")), p(&t("A <-> (B -> C)")));
    assert_eq!(p(&t("A -> B <-> C")), p(&t("(A -> B) <-> C")));
    assert_eq!(p(&t("G F A")), alw(ev(a.clone())));
    assert_eq!(p(&t("!(A & B)")), not(and(a.clone(), bb.clone())));
    assert_eq!(p(&t("!!A")), not(not(a.clone())));
    assert_eq!(p(&t("X X A")), next(next(a.clone())));
    assert_eq!(p(&t("F !G A")), ev(not(alw(a.clone()))));
    assert_eq!(p(&t("true U A")), ev(a.clone()));
    assert_eq!(p(&t("((A))")), a.clone());
    assert_eq!(p("true & false"), and(Formula::True, Formula::False));
}

#[test]
fn associativity() {
    let (a, bb, c) = (r1p1(), r1p2(), r1p3());
    let t = |s: &str| {
        s.replace('A', "r1 in p1")
            .replace('B', "r1 in p2")
            .replace('C', "r1 in p3")
    };
    assert_eq!(
        p(&t("A & B & C")),
        and(and(a.clone(), bb.clone()), c.clone())
    );
    assert_eq!(p(&t("A | B | C")), or(or(a.clone(), bb.clone()), c.clone()));
    assert_eq!(
        p(&t("A -> B -> C")),
        or(not(a.clone()), or(not(bb.clone()), c.clone()))
    );
    assert_eq!(
        p(&t("A U B U C")),
        until(a.clone(), until(bb.clone(), c.clone()))
    );
    assert_eq!(
        p(&t("A R B R C")),
        release(a.clone(), release(bb.clone(), c.clone()))
    );
    assert_eq!(
        p(&t("A U B R C")),
        until(a.clone(), release(bb.clone(), c.clone()))
    );
    assert_eq!(p(&t("A <-> B <-> C")), p(&t("(A <-> B) <-> C")));
}

#[test]
fn desugaring_and_alternative_spellings() {
    let (a, bb) = (r1p1(), r1p2());
    assert_eq!(p("r1 in p1 -> r1 in p2"), or(not(a.clone()), bb.clone()));
    assert_eq!(
        p("r1 in p1 <-> r1 in p2"),
        and(
            or(not(a.clone()), bb.clone()),
            or(not(bb.clone()), a.clone())
        )
    );
    assert_eq!(p("F r1 in p1"), until(Formula::True, a.clone()));
    assert_eq!(p("G r1 in p1"), release(Formula::False, a.clone()));
    assert_eq!(p("~r1 in p1"), p("!r1 in p1"));
    assert_eq!(p("r1 in p1 && r1 in p2"), p("r1 in p1 & r1 in p2"));
    assert_eq!(p("r1 in p1 || r1 in p2"), p("r1 in p1 | r1 in p2"));
    assert_eq!(p("r1 in p1->r1 in p2"), p("r1 in p1 -> r1 in p2"));
    assert_eq!(p("r1 in p1<->r1 in p2"), p("r1 in p1 <-> r1 in p2"));
    assert_eq!(p("(r1 in p1)U(r1 in p2)"), until(a.clone(), bb.clone()));
    assert_eq!(p("\tr1  in\np1 "), a);
}

#[test]
fn atoms_counts_and_propositions() {
    assert_eq!(p("r3 in o2"), ino(2, 1));
    assert_eq!(p("r4 in goal"), inr(3, 0));
    assert_eq!(
        p("count(r3, r1, r3 in p2) >= 2"),
        count(&[0, 2], 2, Cmp::Ge, 2)
    );
    assert_eq!(
        p("count(all in p1) == 4"),
        count(&[0, 1, 2, 3], 1, Cmp::Eq, 4)
    );
    assert_eq!(p("count(r2 in p1) = 1"), count(&[1], 1, Cmp::Eq, 1));
    assert_eq!(p("count(r2 in p1) <= 0"), count(&[1], 1, Cmp::Le, 0));
    assert_eq!(p("count(r2 in p1) > 0"), count(&[1], 1, Cmp::Gt, 0));
    assert_eq!(p("count(r2 in p1) < 1"), count(&[1], 1, Cmp::Lt, 1));
    assert_eq!(p("count(r2 in p1) != 1"), count(&[1], 1, Cmp::Ne, 1));
    assert_eq!(p("count(r2,r1 in p1)>=1"), count(&[0, 1], 1, Cmp::Ge, 1));
    assert_eq!(
        p("count(r1 in o1) == 0"),
        Formula::Atom(Atom::Count {
            robots: vec![0],
            area: AreaRef::Obstacle(0),
            cmp: Cmp::Eq,
            bound: 0
        })
    );
    assert_eq!(
        p("!count(r1 in p1) >= 1 & r2 in p1"),
        and(not(count(&[0], 1, Cmp::Ge, 1)), inr(1, 1))
    );
    // Propositions are substituted.
    let sigma1 = or(inr(0, 1), inr(1, 1));
    assert_eq!(p("sigma1"), sigma1.clone());
    assert_eq!(
        p("G F sigma1 & !sigma1"),
        and(alw(ev(sigma1.clone())), not(sigma1))
    );
}

#[test]
fn the_papers_formulas() {
    // ψ1, reach-avoid (§V-A).
    let avoid = |o: usize| not(ino(0, o));
    assert_eq!(
        p("(!(r1 in o1) & !(r1 in o2) & !(r1 in o3)) U (r1 in goal)"),
        until(and(and(avoid(0), avoid(1)), avoid(2)), r1g())
    );
    // ψ2, visit in any order while avoiding obstacles (§V-B).
    assert_eq!(
        p("F (r1 in p1) & F (r1 in p2) & F (r1 in p3) & G !(r1 in o1 | r1 in o2 | r1 in o3)"),
        and(
            and(and(ev(r1p1()), ev(r1p2())), ev(r1p3())),
            alw(not(or(or(ino(0, 0), ino(0, 1)), ino(0, 2))))
        )
    );
    // ψ3, four robots meeting in p1 and pairs in p2, p3 forever (§V-C).
    assert_eq!(
        p(
            "G F (count(all in p1) == 4) & G F (count(r1, r2 in p2) == 2) \
           & G F (count(r3, r4 in p3) == 2)"
        ),
        and(
            and(
                alw(ev(count(&[0, 1, 2, 3], 1, Cmp::Eq, 4))),
                alw(ev(count(&[0, 1], 2, Cmp::Eq, 2)))
            ),
            alw(ev(count(&[2, 3], 3, Cmp::Eq, 2)))
        )
    );
}

#[test]
fn syntax_errors_point_at_the_token() {
    // Unbalanced parentheses.
    assert_err(
        "F (r1 in goal",
        14,
        &["unbalanced", "column 3", "add a `)`"],
    );
    assert_err("r1 in goal)", 11, &["unbalanced", "no matching `(`"]);
    assert_err("((r1 in goal)", 14, &["unbalanced", "column 1"]);
    assert_err(
        "(r1 in goal r2 in goal)",
        13,
        &["expected `)`", "name `r2`"],
    );
    // Unexpected characters.
    assert_err("r1 in goal $ r2", 12, &["unexpected character `$`"]);
    assert_err("r1 in goal ∧ r2 in goal", 12, &["`∧`"]);
    assert_err("r1 - r2", 4, &["`-`", "`->`"]);
    // Unexpected tokens and end of input.
    assert_err("", 1, &["empty formula"]);
    assert_err("   ", 4, &["empty formula"]);
    assert_err(
        "r1 in goal &",
        13,
        &["expected a formula after `&`", "ends here"],
    );
    assert_err(
        "r1 in goal & )",
        14,
        &["expected a formula after `&`", "`)`"],
    );
    assert_err("F", 2, &["expected a formula after `F`"]);
    assert_err("U r1 in goal", 1, &["expected a formula", "keyword `U`"]);
    assert_err(
        "r1 in goal r2 in goal",
        12,
        &["after a complete formula", "`&`"],
    );
    assert_err(
        "r1 in",
        6,
        &["expected a region or obstacle name after `in`", "goal"],
    );
    assert_err("r1 in F", 7, &["keyword `F`"]);
    assert_err("F r1", 5, &["expected `in` after robot `r1`", "r1 in AREA"]);
    assert_err("3", 1, &["expected a formula", "number `3`"]);
}

#[test]
fn name_errors_list_the_known_names() {
    assert_err("r9 in goal", 1, &["unknown robot `r9`", "r1, r2, r3, r4"]);
    assert_err(
        "F (r1 in goal) & G !(r5 in o1)",
        22,
        &["unknown robot `r5`", "r1"],
    );
    assert_err(
        "r1 in nowhere",
        7,
        &[
            "unknown region or obstacle `nowhere`",
            "goal, p1, p2, p3",
            "o1, o2, o3",
        ],
    );
    assert_err(
        "F wish",
        3,
        &["unknown proposition `wish`", "sigma1", "ROBOT in AREA"],
    );
    assert_err("G goal", 3, &["unknown proposition `goal`", "is a region"]);
    assert_err("G o2", 3, &["is an obstacle"]);
    let bare = Vocabulary {
        robots: names(&["r1"]),
        ..Vocabulary::default()
    };
    let e = parse("r1 in goal", &bare).expect_err("no regions");
    assert_eq!(e.column, 7);
    assert!(e.message.contains("(none)"), "{}", e.message);
}

#[test]
fn count_errors() {
    assert_err(
        "count(r1 in p1) >= -1",
        20,
        &["`-1`", "non-negative integer"],
    );
    assert_err(
        "count(r1 in p1) >= 2.5",
        20,
        &["`2.5`", "non-negative integer"],
    );
    assert_err(
        "count(r1 in p1) >= k",
        20,
        &["non-negative integer bound", "name `k`"],
    );
    assert_err("count(r1 in p1) >=", 19, &["non-negative integer bound"]);
    assert_err(
        "count(r1 in p1) >= 99999999999999999999999",
        20,
        &["too large"],
    );
    assert_err("count(r1 in p1) 2", 17, &["expected a comparison"]);
    assert_err("count(r1 r2 in p1) == 1", 10, &["expected `,` or `in`"]);
    assert_err("count(r9 in p1) == 1", 7, &["unknown robot `r9`", "r1, r2"]);
    assert_err(
        "count(r1, in p1) == 1",
        11,
        &["expected a robot name", "keyword `in`"],
    );
    assert_err("count(in p1) == 1", 7, &["a robot name or `all`"]);
    assert_err(
        "count(all, r1 in p1) == 1",
        10,
        &["expected `in` after `all`"],
    );
    assert_err("count(all in p1 == 1", 17, &["expected `)`", "column 6"]);
    assert_err("count(all in p1", 16, &["unbalanced", "add a `)`"]);
    assert_err(
        "count(all in nowhere) == 1",
        14,
        &["unknown region or obstacle"],
    );
    assert_err("count r1 in p1", 7, &["expected `(` after `count`"]);
    // A repeated robot is fine.
    assert_eq!(p("count(r1, r1 in p1) == 1"), count(&[0], 1, Cmp::Eq, 1));
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    let deep = format!("{}r1 in goal{}", "(".repeat(5000), ")".repeat(5000));
    assert!(err(&deep).message.contains("nested too deeply"));
    let fine = format!("{}r1 in goal{}", "(".repeat(100), ")".repeat(100));
    assert_eq!(p(&fine), r1g());
}

#[test]
fn printing_examples() {
    let v = paper();
    let f = p("F r1 in p1 -> G !count(r3, r2 in o1) != 1");
    let text = f.to_text(&v);
    assert_eq!(
        text,
        "(!(true U r1 in p1) | (false R !(count(r2, r3 in o1) != 1)))"
    );
    assert_eq!(parse(&text, &v), Ok(f));
    assert_eq!(
        p("X X count(all in p2) < 3").to_text(&v),
        "X X (count(all in p2) < 3)"
    );
    assert_eq!(Formula::True.to_text(&v), "true");
}

// ---------------------------------------------------------------- semantics, by hand

/// Position `t` of `word`: space-separated `<robot digit><region letters>`,
/// e.g. "1ab 2c" = r1 in a and b, r2 in c (small vocabulary). Obstacle atoms
/// are always false.
fn at(word: &[&str], t: usize, robot: usize, area: AreaRef) -> bool {
    let AreaRef::Region(region) = area else {
        return false;
    };
    let letter = (b'a' + region as u8) as char;
    word[t].split_whitespace().any(|item| {
        let mut chars = item.chars();
        chars.next() == char::from_digit(robot as u32 + 1, 10) && chars.any(|c| c == letter)
    })
}

fn holds(text: &str, word: &[&str], loop_start: Option<usize>) -> bool {
    let f = parse(text, &small()).unwrap_or_else(|e| panic!("`{text}`: {e}"));
    holds_on_lasso(&f, word.len(), loop_start, &mut |t, a| match a {
        Atom::In { robot, area } => at(word, t, *robot, *area),
        Atom::Count {
            robots,
            area,
            cmp,
            bound,
        } => {
            let n = robots.iter().filter(|r| at(word, t, **r, *area)).count();
            cmp.holds(n, *bound)
        }
    })
}

#[test]
fn eventually_by_hand() {
    assert!(holds("F r1 in b", &["1a", "", "1b"], None));
    assert!(!holds("F r1 in b", &["1a", "1a"], None));
    assert!(!holds("F r1 in b", &["1a", "1a"], Some(0)));
    assert!(holds("F r1 in b", &["1a", "1b"], Some(1)));
    assert!(
        holds("X F r1 in a", &["1a", "", ""], Some(0)),
        "seen after wrapping"
    );
    assert!(!holds("X F r1 in a", &["1a", "", ""], Some(1)));
    assert!(!holds("X F r1 in a", &["1a", "", ""], None));
}

#[test]
fn always_by_hand() {
    assert!(
        !holds("G r1 in a", &["1a", "1a", "1a"], None),
        "no G without a loop"
    );
    assert!(holds("G r1 in a", &["1a", "1a", "1a"], Some(1)));
    assert!(!holds("G r1 in a", &["1a", "", "1a"], Some(2)));
    assert!(!holds("G r1 in a", &["", "1a", "1a"], Some(2)));
    assert!(holds("X G r1 in a", &["", "1a", "1a"], Some(2)));
    assert!(
        holds("G !(r1 in o1)", &["1a"], Some(0)),
        "obstacle atoms are false"
    );
    assert!(
        !holds("!G r1 in a", &["1a"], None),
        "neither G nor !G without a loop"
    );
    assert!(
        holds("!G r1 in a", &["1a", ""], None),
        "a counterexample is final"
    );
}

#[test]
fn recurrence_and_persistence_by_hand() {
    assert!(!holds("G F r1 in a", &["1a", "", ""], Some(1)));
    assert!(holds("G F r1 in a", &["1a", "", ""], Some(0)));
    assert!(holds("G F r1 in a", &["", "", "1a"], Some(1)));
    assert!(holds("F G r1 in a", &["", "1a", "1a"], Some(1)));
    assert!(!holds("F G r1 in a", &["", "1a", ""], Some(1)));
    assert!(holds("F G r1 in a", &["", "1a", "1a"], Some(2)));
    assert!(!holds("F G r1 in a", &["1a", "1a", ""], Some(0)));
}

#[test]
fn until_by_hand() {
    let f = "r1 in a U r1 in b";
    assert!(holds(f, &["1a", "1a", "1b"], None));
    assert!(holds(f, &["1b"], None), "g at once");
    assert!(!holds(f, &["1a", "", "1b"], None), "f broken before g");
    assert!(!holds(f, &["1a", "1a"], None));
    assert!(!holds(f, &["1a", "1a"], Some(0)), "g never comes");
    assert!(holds(f, &["1a", "1a", "1b"], Some(2)));
    assert!(
        holds("X (r1 in a U r1 in b)", &["1b", "1a"], Some(0)),
        "g after wrapping"
    );
    assert!(!holds("X (r1 in a U r1 in b)", &["1b", ""], Some(0)));
}

#[test]
fn release_by_hand() {
    let f = "r1 in a R r1 in b";
    assert!(!holds(f, &["1b", "1b"], None), "no release within the word");
    assert!(
        holds(f, &["1b", "1ab"], None),
        "released at 1, g held up to it"
    );
    assert!(!holds(f, &["1b", "1a"], None), "g broke before the release");
    assert!(holds(f, &["1b", "1b"], Some(0)), "g forever");
    assert!(!holds(f, &["1b", ""], Some(0)));
    assert!(holds(f, &["1ab", ""], Some(0)), "released at once");
    assert!(
        holds("X (r1 in a R r1 in b)", &["1ab", "1b"], Some(0)),
        "released after wrapping"
    );
    assert!(!holds("X (r1 in a R r1 in b)", &["1a", "1b"], Some(0)));
}

#[test]
fn next_by_hand() {
    assert!(holds("X r1 in a", &["", "1a"], None));
    assert!(
        !holds("X r1 in a", &["1a"], None),
        "no successor without a loop"
    );
    assert!(!holds("!X r1 in a", &["1a"], None), "nor of the negation");
    assert!(holds("X r1 in a", &["1a"], Some(0)));
    assert!(holds("X X r1 in a", &["", "1a"], Some(1)));
    assert!(!holds("X X r1 in a", &["1a", ""], Some(1)));
    assert!(holds("X X X r1 in a", &["", "1a", ""], Some(1)));
}

#[test]
fn counts_by_hand() {
    let word = ["1a", "1a 2a", "2b"];
    assert!(holds("F count(r1, r2 in a) == 2", &word, None));
    assert!(holds(
        "count(all in a) >= 1 U count(all in b) > 0",
        &word,
        None
    ));
    assert!(!holds("F count(all in b) >= 2", &word, Some(0)));
    assert!(holds("G count(all in c) == 0", &word, Some(1)));
    assert!(holds("G F count(r2 in a) != 0", &word, Some(1)));
    assert!(!holds("G F count(r2 in a) != 0", &word, Some(2)));
}

#[test]
fn the_atom_callback_stays_in_range() {
    let f = p("G F (count(all in p1) == 4) & (r1 in goal U X r2 in p3) & !X X r4 in o1");
    for len in 1..6 {
        for loop_start in std::iter::once(None).chain((0..len).map(Some)) {
            let mut calls = 0;
            holds_on_lasso(&f, len, loop_start, &mut |t, _| {
                assert!(t < len);
                calls += 1;
                t % 2 == 0
            });
            // Five atom occurrences, each asked at most once per position.
            assert!(calls <= 5 * len, "{calls} calls for len {len}");
        }
    }
}

/// The oracle on words written by hand, with `F` and `G` as its own
/// operators.
#[test]
fn the_oracle_itself() {
    // This file's own `holds` reads words written as text.
    use common::oracle::holds;
    let a = || Box::new(Ltl::Atom(0));
    let word = |on: &[bool]| on.iter().map(|&x| vec![x]).collect::<Vec<_>>();
    let fa = Ltl::Eventually(a());
    let ga = Ltl::Always(a());
    let gfa = Ltl::Always(Box::new(Ltl::Eventually(a())));
    assert!(holds(&fa, &word(&[false, true]), None));
    assert!(!holds(&fa, &word(&[false, false]), Some(0)));
    assert!(!holds(&ga, &word(&[true, true]), None), "G needs a loop");
    assert!(holds(&ga, &word(&[true, true]), Some(1)));
    assert!(!holds(&ga, &word(&[false, true]), Some(1)));
    assert!(holds(&gfa, &word(&[false, true, false]), Some(1)));
    assert!(!holds(&gfa, &word(&[true, false, false]), Some(1)));
    let xa = Ltl::Next(a());
    assert!(!holds(&xa, &word(&[true]), None), "X fails at the end");
    assert!(!holds(
        &Ltl::Not(Box::new(xa.clone())),
        &word(&[true]),
        None
    ));
    assert!(holds(&xa, &word(&[true]), Some(0)));
    let not_f = Ltl::Not(Box::new(fa));
    assert!(holds(&not_f, &word(&[false, false]), Some(1)));
    assert!(!holds(&not_f, &word(&[false, false]), None));
    // a U b and !a R !b
    let b = || Box::new(Ltl::Atom(1));
    let u = Ltl::Until(a(), b());
    let two = |w: &[(bool, bool)]| w.iter().map(|&(x, y)| vec![x, y]).collect::<Vec<_>>();
    assert!(holds(&u, &two(&[(true, false), (false, true)]), None));
    assert!(!holds(&u, &two(&[(true, false), (false, false)]), Some(0)));
    assert!(!holds(&u, &two(&[(true, false), (true, false)]), Some(1)));
    let r = Ltl::Release(a(), b());
    assert!(holds(&r, &two(&[(false, true), (false, true)]), Some(1)));
    assert!(holds(&r, &two(&[(false, true), (true, true)]), None));
    assert!(!holds(&r, &two(&[(false, true), (false, true)]), None));
}

// ---------------------------------------------------------------- random formulas

fn arb_area() -> impl Strategy<Value = AreaRef> {
    prop_oneof![
        (0..3usize).prop_map(AreaRef::Region),
        Just(AreaRef::Obstacle(0)),
    ]
}

fn arb_cmp() -> impl Strategy<Value = Cmp> {
    prop_oneof![
        Just(Cmp::Ge),
        Just(Cmp::Le),
        Just(Cmp::Eq),
        Just(Cmp::Gt),
        Just(Cmp::Lt),
        Just(Cmp::Ne),
    ]
}

fn arb_atom() -> impl Strategy<Value = Atom> {
    prop_oneof![
        3 => (0..2usize, arb_area()).prop_map(|(robot, area)| Atom::In { robot, area }),
        1 => (
            prop_oneof![Just(vec![0]), Just(vec![1]), Just(vec![0, 1])],
            arb_area(),
            arb_cmp(),
            0..4usize
        )
            .prop_map(|(robots, area, cmp, bound)| Atom::Count {
                robots,
                area,
                cmp,
                bound
            }),
    ]
}

fn arb_formula() -> impl Strategy<Value = Formula> {
    let leaf = prop_oneof![
        1 => Just(Formula::True),
        1 => Just(Formula::False),
        6 => arb_atom().prop_map(Formula::Atom),
    ];
    leaf.prop_recursive(5, 32, 2, |inner| {
        prop_oneof![
            inner.clone().prop_map(not),
            inner.clone().prop_map(next),
            (inner.clone(), inner.clone()).prop_map(|(x, y)| and(x, y)),
            (inner.clone(), inner.clone()).prop_map(|(x, y)| or(x, y)),
            (inner.clone(), inner.clone()).prop_map(|(x, y)| until(x, y)),
            (inner.clone(), inner).prop_map(|(x, y)| release(x, y)),
        ]
    })
}

/// A lasso over the small vocabulary: `regions[t][robot][area]`, area 3 being
/// the obstacle (the semantics does not care what an atom means, so obstacle
/// atoms are random here too).
#[derive(Debug, Clone)]
struct Lasso {
    len: usize,
    loop_start: Option<usize>,
    inside: Vec<[[bool; 4]; 2]>,
}

fn arb_lasso() -> impl Strategy<Value = Lasso> {
    (1..=6usize)
        .prop_flat_map(|len| {
            (
                Just(len),
                prop::option::of(0..len),
                prop::collection::vec(any::<[[bool; 4]; 2]>(), len),
            )
        })
        .prop_map(|(len, loop_start, inside)| Lasso {
            len,
            loop_start,
            inside,
        })
}

impl Lasso {
    fn with_loop(&self, loop_start: Option<usize>) -> Lasso {
        Lasso {
            loop_start,
            ..self.clone()
        }
    }

    fn atom(&self, t: usize, atom: &Atom) -> bool {
        let slot = |area: &AreaRef| match area {
            AreaRef::Region(i) => *i,
            AreaRef::Obstacle(_) => 3,
        };
        match atom {
            Atom::In { robot, area } => self.inside[t][*robot][slot(area)],
            Atom::Count {
                robots,
                area,
                cmp,
                bound,
            } => {
                let n = robots
                    .iter()
                    .filter(|r| self.inside[t][**r][slot(area)])
                    .count();
                cmp.holds(n, *bound)
            }
        }
    }

    fn holds(&self, f: &Formula) -> bool {
        holds_on_lasso(f, self.len, self.loop_start, &mut |t, a| self.atom(t, a))
    }

    /// The tests' own oracle on this lasso.
    fn oracle(&self, f: &Formula) -> bool {
        let slot = |area: AreaRef| match area {
            AreaRef::Region(i) => i,
            AreaRef::Obstacle(_) => 3,
        };
        formula_holds(f, self.len, self.loop_start, |robot, t, area| {
            self.inside[t][robot][slot(area)]
        })
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn printing_round_trips(f in arb_formula()) {
        let v = small();
        let text = f.to_text(&v);
        prop_assert_eq!(parse(&text, &v), Ok(f), "text: {}", text);
    }

    #[test]
    fn parse_never_panics_and_columns_are_in_range(
        text in "[ ()!~&|<>=,.XFGURtruefalscoinal12b0-9\\-]{0,40}"
    ) {
        if let Err(e) = parse(&text, &small()) {
            prop_assert!(e.column >= 1 && e.column <= text.chars().count() + 1, "{:?}", e);
        }
    }

    #[test]
    fn semantics_matches_the_oracle(f in arb_formula(), w in arb_lasso()) {
        prop_assert_eq!(w.holds(&f), w.oracle(&f), "{:?} on {:?}", f, w);
    }

    #[test]
    fn with_a_loop_exactly_one_of_f_and_not_f_holds(
        f in arb_formula(), w in arb_lasso(), k in 0..6usize
    ) {
        let w = w.with_loop(Some(k % w.len));
        let not_f = not(f.clone());
        prop_assert_ne!(w.holds(&f), w.holds(&not_f));
    }

    #[test]
    fn without_a_loop_not_both_hold(f in arb_formula(), w in arb_lasso()) {
        let w = w.with_loop(None);
        let not_f = not(f.clone());
        prop_assert!(!(w.holds(&f) && w.holds(&not_f)));
    }

    #[test]
    fn bounded_semantics_is_sound(f in arb_formula(), w in arb_lasso()) {
        if w.with_loop(None).holds(&f) {
            for k in 0..w.len {
                prop_assert!(w.with_loop(Some(k)).holds(&f), "fails with loop at {}", k);
            }
        }
    }

    #[test]
    fn the_same_infinite_word_gives_the_same_answer(
        f in arb_formula(), w in arb_lasso(), k in 0..6usize
    ) {
        // w_0..w_{k-1} (w_k..w_{len-1})^ω written with the loop unrolled
        // once more, and with the loop rotated by one position.
        let w = w.with_loop(Some(k % w.len));
        let k = k % w.len;
        let mut unrolled = w.clone();
        unrolled.inside.extend_from_slice(&w.inside[k..]);
        unrolled.len = unrolled.inside.len();
        let mut rotated = w.clone();
        rotated.inside.push(w.inside[k]);
        rotated.len += 1;
        rotated.loop_start = Some(k + 1);
        let expected = w.holds(&f);
        prop_assert_eq!(unrolled.holds(&f), expected);
        prop_assert_eq!(rotated.holds(&f), expected);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// What holds with some positions' atoms unknown holds on every word
    /// that fills them in (here one drawn at random), and with none
    /// unknown it is the plain semantics: the planner relaxes the cells of
    /// the steps this says ψ does not need.
    #[test]
    fn what_holds_with_unknown_atoms_holds_for_every_completion(
        f in arb_formula(),
        w in arb_lasso(),
        fill in prop::collection::vec(any::<[[bool; 4]; 2]>(), 6),
        unknown in prop::collection::vec(any::<bool>(), 6),
    ) {
        let sure = holds_for_every_completion(&f, w.len, w.loop_start, &mut |t, a| {
            (!unknown[t]).then(|| w.atom(t, a))
        });
        let mut completed = w.clone();
        for t in 0..w.len {
            if unknown[t] {
                completed.inside[t] = fill[t];
            }
        }
        if sure {
            prop_assert!(completed.holds(&f), "{:?} on {:?} filled as {:?}", f, w, completed);
        }
        let plain = holds_for_every_completion(&f, w.len, w.loop_start, &mut |t, a| Some(w.atom(t, a)));
        prop_assert_eq!(plain, w.holds(&f));
    }
}
