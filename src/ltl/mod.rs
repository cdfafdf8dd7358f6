//! Missions: LTL formulas over the paper's grammar (§II-D) on region atoms and
//! pseudo-Boolean counts, their parser, and their direct semantics on lassos.
//!
//! [`semantics`] is deliberately independent of the SAT encoding in
//! [`crate::search::encode`]: it is the referee that plans are re-checked against.

pub mod conjuncts;
mod display;
mod ident;
mod lex;
pub mod parse;
pub mod random;
pub mod robustness;
pub mod semantics;

pub use conjuncts::{conjuncts, Conjunct};
pub use ident::is_identifier;
pub(crate) use ident::{ends_ident, is_ident_start, KEYWORDS};
pub use parse::{parse, Vocabulary};
pub use robustness::robustness_on_lasso;
pub use semantics::{holds_for_every_completion, holds_on_lasso};

/// A syntax or name error in a formula, with the 1-based column (in characters) where it was found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("column {column}: {message}")]
pub struct LtlError {
    /// 1-based column, counted in characters.
    pub column: usize,
    /// What is wrong and how to fix it.
    pub message: String,
}

/// What an atom speaks about: a labelled region or an obstacle (index into the
/// world's lists). Obstacle atoms are always false: obstacles are outside the
/// cell graph (paper §IV-A).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AreaRef {
    /// Index into `World::regions`.
    Region(usize),
    /// Index into `World::obstacles`.
    Obstacle(usize),
}

/// Comparison of a count against its bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Cmp {
    /// `>=`
    Ge,
    /// `<=`
    Le,
    /// `==`
    Eq,
    /// `>`
    Gt,
    /// `<`
    Lt,
    /// `!=`
    Ne,
}

impl Cmp {
    /// Whether `count cmp bound` holds.
    pub fn holds(self, count: usize, bound: usize) -> bool {
        match self {
            Cmp::Ge => count >= bound,
            Cmp::Le => count <= bound,
            Cmp::Eq => count == bound,
            Cmp::Gt => count > bound,
            Cmp::Lt => count < bound,
            Cmp::Ne => count != bound,
        }
    }
}

/// An atomic proposition σ(π) (paper §II-D).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Atom {
    /// `r in area`: robot (index into `World::robots`) is in the area.
    In {
        /// Robot index.
        robot: usize,
        /// The area.
        area: AreaRef,
    },
    /// `count(r1, r2 in area) >= k`: how many of the robots are in the area, compared with a bound.
    Count {
        /// Robot indices, sorted, without duplicates.
        robots: Vec<usize>,
        /// The area.
        area: AreaRef,
        /// The comparison.
        cmp: Cmp,
        /// The bound k.
        bound: usize,
    },
}

impl Atom {
    /// Whether the atom holds, given which robots are in which area at the
    /// step in question: the one place where `in` and `count` are given
    /// their meaning, for every caller (the re-check, the verdict, the log's
    /// plots, the relaxation).
    pub fn holds(&self, inside: impl Fn(usize, AreaRef) -> bool) -> bool {
        match self {
            Atom::In { robot, area } => inside(*robot, *area),
            Atom::Count {
                robots,
                area,
                cmp,
                bound,
            } => cmp.holds(robots.iter().filter(|&&i| inside(i, *area)).count(), *bound),
        }
    }
}

/// An LTL formula. Derived operators (`->`, `<->`, `F`, `G`) are expanded by
/// the parser into this core: F φ = true U φ, G φ = false R φ.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Formula {
    /// `true`
    True,
    /// `false`
    False,
    /// An atomic proposition.
    Atom(Atom),
    /// `! φ`
    Not(Box<Formula>),
    /// `φ & ψ`
    And(Box<Formula>, Box<Formula>),
    /// `φ | ψ`
    Or(Box<Formula>, Box<Formula>),
    /// `X φ`
    Next(Box<Formula>),
    /// `φ U ψ`
    Until(Box<Formula>, Box<Formula>),
    /// `φ R ψ`
    Release(Box<Formula>, Box<Formula>),
}

impl Formula {
    /// Whether X (next) occurs anywhere: only X-free formulas are insensitive
    /// to stuttering (holding each step for several samples).
    pub fn mentions_next(&self) -> bool {
        match self {
            Formula::True | Formula::False | Formula::Atom(_) => false,
            Formula::Next(_) => true,
            Formula::Not(a) => a.mentions_next(),
            Formula::And(a, b)
            | Formula::Or(a, b)
            | Formula::Until(a, b)
            | Formula::Release(a, b) => a.mentions_next() || b.mentions_next(),
        }
    }
}
