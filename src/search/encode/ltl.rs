//! The LTL half of the Boolean encoding: the formula's atoms at each step
//! and the bounded encoding of ψ on the lasso by Biere et al. (linear, with
//! eventualities), added once per horizon behind its activation literal.
//!
//! The formula is put in negation normal form with one-directional
//! definitions (`[[φ]]_t ⇒` its expansion), which is enough: the formula is
//! asserted positively, and every literal can take its true semantic value.

use super::Encoding;
use crate::ltl::{AreaRef, Atom, Cmp, Formula};
use std::collections::HashMap;
use varisat::Lit;

/// A formula in negation normal form, nodes hash-consed by index.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum Node {
    True,
    False,
    Atom(usize, bool), // atom index, positive?
    And(usize, usize),
    Or(usize, usize),
    Next(usize),
    Until(usize, usize),
    Release(usize, usize),
}

/// The formula, flattened in NNF; children come before parents.
pub(super) struct Nnf {
    nodes: Vec<Node>,
    index: HashMap<Node, usize>,
    atoms: Vec<Atom>,
    root: usize,
}

impl Nnf {
    pub(super) fn new(f: &Formula) -> Nnf {
        let mut nnf = Nnf {
            nodes: vec![],
            index: HashMap::new(),
            atoms: vec![],
            root: 0,
        };
        nnf.root = nnf.build(f, true);
        nnf
    }
    fn add(&mut self, node: Node) -> usize {
        if let Some(&i) = self.index.get(&node) {
            return i;
        }
        self.nodes.push(node.clone());
        self.index.insert(node, self.nodes.len() - 1);
        self.nodes.len() - 1
    }
    fn build(&mut self, f: &Formula, positive: bool) -> usize {
        let node = match (f, positive) {
            (Formula::True, true) | (Formula::False, false) => Node::True,
            (Formula::False, true) | (Formula::True, false) => Node::False,
            (Formula::Atom(a), p) => {
                let idx = match self.atoms.iter().position(|x| x == a) {
                    Some(i) => i,
                    None => {
                        self.atoms.push(a.clone());
                        self.atoms.len() - 1
                    }
                };
                Node::Atom(idx, p)
            }
            (Formula::Not(g), p) => return self.build(g, !p),
            (Formula::And(a, b), true) | (Formula::Or(a, b), false) => {
                Node::And(self.build(a, positive), self.build(b, positive))
            }
            (Formula::Or(a, b), true) | (Formula::And(a, b), false) => {
                Node::Or(self.build(a, positive), self.build(b, positive))
            }
            (Formula::Next(a), p) => Node::Next(self.build(a, p)),
            (Formula::Until(a, b), true) | (Formula::Release(a, b), false) => {
                Node::Until(self.build(a, positive), self.build(b, positive))
            }
            (Formula::Release(a, b), true) | (Formula::Until(a, b), false) => {
                Node::Release(self.build(a, positive), self.build(b, positive))
            }
        };
        self.add(node)
    }
}

impl Encoding<'_> {
    /// The formula's atoms at step t, one literal each.
    pub(super) fn add_atoms(&mut self, t: usize) {
        let atoms: Vec<Atom> = self.nnf.atoms.clone();
        let lits: Vec<Lit> = atoms.iter().map(|a| self.atom_literal(a, t)).collect();
        self.atom_lits.push(lits);
    }

    /// A literal equivalent to "robot i is in area" at step t.
    fn in_area(&mut self, i: usize, area: AreaRef, t: usize) -> Lit {
        // A cell's atoms are the boundary rule's for every point of its
        // planning polygon (`Cell::in_area`); no cell is in an obstacle.
        let cells: Vec<Lit> = (0..self.world.cells.len())
            .filter(|&j| self.world.cells[j].in_area(area))
            .map(|j| self.pi[i][t][j])
            .collect();
        self.or_equiv(&cells)
    }

    /// A fresh literal o with o ⇔ OR(lits).
    fn or_equiv(&mut self, lits: &[Lit]) -> Lit {
        match lits {
            [] => !self.true_lit,
            [one] => *one,
            _ => {
                let o = self.new_lit();
                let mut c = vec![!o];
                c.extend_from_slice(lits);
                self.clause(&c);
                for &l in lits {
                    self.clause(&[!l, o]);
                }
                o
            }
        }
    }

    /// A fresh literal o with o ⇔ AND(lits).
    fn and_equiv(&mut self, lits: &[Lit]) -> Lit {
        let negated: Vec<Lit> = lits.iter().map(|&l| !l).collect();
        !self.or_equiv(&negated)
    }

    /// A literal equivalent to the atom at step t.
    fn atom_literal(&mut self, atom: &Atom, t: usize) -> Lit {
        match atom {
            Atom::In { robot, area } => self.in_area(*robot, *area, t),
            Atom::Count {
                robots,
                area,
                cmp,
                bound,
            } => {
                let xs: Vec<Lit> = robots.iter().map(|&i| self.in_area(i, *area, t)).collect();
                let at_least = self.sequential_counter(&xs);
                // at_least[m] ⇔ count ≥ m, for m = 0..=n+1.
                let ge = |m: usize| at_least[m.min(xs.len() + 1)];
                let k = *bound;
                match cmp {
                    Cmp::Ge => ge(k),
                    Cmp::Gt => ge(k + 1),
                    Cmp::Le => !ge(k + 1),
                    Cmp::Lt => {
                        if k == 0 {
                            !self.true_lit
                        } else {
                            !ge(k)
                        }
                    }
                    Cmp::Eq => {
                        let (a, b) = (ge(k), !ge(k + 1));
                        self.and_equiv(&[a, b])
                    }
                    Cmp::Ne => {
                        let (a, b) = (ge(k), !ge(k + 1));
                        !self.and_equiv(&[a, b])
                    }
                }
            }
        }
    }

    /// Sequential counter (Sinz), both directions: returns o[0..=n+1] with
    /// o[m] ⇔ at least m of `xs` are true.
    fn sequential_counter(&mut self, xs: &[Lit]) -> Vec<Lit> {
        let n = xs.len();
        let (t, f) = (self.true_lit, !self.true_lit);
        // prev[m] for m in 0..=n+1: at least m among the first i inputs.
        let mut prev: Vec<Lit> = (0..=n + 1).map(|m| if m == 0 { t } else { f }).collect();
        for (i, &x) in xs.iter().enumerate() {
            let mut next = vec![t];
            for m in 1..=n + 1 {
                if m > i + 1 {
                    next.push(f);
                    continue;
                }
                // s ⇔ prev[m] ∨ (x ∧ prev[m−1])
                let both = self.and_equiv(&[x, prev[m - 1]]);
                let s = self.or_equiv(&[prev[m], both]);
                next.push(s);
            }
            prev = next;
        }
        prev
    }

    /// The LTL encoding at horizon L behind `off` (the negated activation
    /// literal), over the loop selectors `loops` and `in_loop` of that
    /// horizon: every node's value at steps 0..=L+1, its definition, and the
    /// root asserted at step 0.
    pub(super) fn add_ltl(&mut self, off: Lit, l: usize, loops: &[Option<Lit>], in_loop: &[Lit]) {
        let loop_exists = in_loop[l];
        let v = self.node_values(off, l, loops, loop_exists);
        let n_nodes = self.nnf.nodes.len();
        for node in 0..n_nodes {
            let me = v[node].clone();
            match self.nnf.nodes[node].clone() {
                Node::True | Node::False | Node::Atom(..) => {}
                Node::And(a, b) => {
                    for t in 0..=l {
                        self.clause(&[off, !me[t], v[a][t]]);
                        self.clause(&[off, !me[t], v[b][t]]);
                    }
                }
                Node::Or(a, b) => {
                    for t in 0..=l {
                        self.clause(&[off, !me[t], v[a][t], v[b][t]]);
                    }
                }
                Node::Next(a) => {
                    for t in 0..=l {
                        self.clause(&[off, !me[t], v[a][t + 1]]);
                    }
                }
                Node::Until(a, b) => {
                    // [[aUb]]_t ⇒ [[b]]_t ∨ ([[a]]_t ∧ [[aUb]]_{t+1})
                    for t in 0..=l {
                        self.clause(&[off, !me[t], v[b][t], v[a][t]]);
                        self.clause(&[off, !me[t], v[b][t], me[t + 1]]);
                    }
                    // Eventuality: claimed at the loop successor ⇒ b somewhere in the loop.
                    let mut ev = !self.true_lit; // ⟨⟨F b⟩⟩_0
                    for t in 1..=l {
                        let here = self.new_lit();
                        self.clause(&[off, !here, in_loop[t]]);
                        self.clause(&[off, !here, v[b][t]]);
                        let next = self.new_lit();
                        self.clause(&[off, !next, ev, here]);
                        ev = next;
                    }
                    self.clause(&[off, !me[l + 1], ev]);
                }
                Node::Release(a, b) => {
                    // [[aRb]]_t ⇒ [[b]]_t ∧ ([[a]]_t ∨ [[aRb]]_{t+1})
                    for t in 0..=l {
                        self.clause(&[off, !me[t], v[b][t]]);
                        self.clause(&[off, !me[t], v[a][t], me[t + 1]]);
                    }
                }
            }
        }
        let root = v[self.nnf.root][0];
        self.clause(&[off, root]);
    }

    /// [[φ]]_t of every node for t in 0..=L+1 (L+1 stands for the loop successor).
    fn node_values(
        &mut self,
        off: Lit,
        l: usize,
        loops: &[Option<Lit>],
        loop_exists: Lit,
    ) -> Vec<Vec<Lit>> {
        let n_nodes = self.nnf.nodes.len();
        let mut v: Vec<Vec<Lit>> = Vec::with_capacity(n_nodes);
        for node in 0..n_nodes {
            let mut lits: Vec<Lit> = match self.nnf.nodes[node] {
                Node::True => vec![self.true_lit; l + 1],
                Node::False => vec![!self.true_lit; l + 1],
                Node::Atom(a, p) => (0..=l)
                    .map(|t| {
                        let lit = self.atom_lits[t][a];
                        if p {
                            lit
                        } else {
                            !lit
                        }
                    })
                    .collect(),
                _ => (0..=l).map(|_| self.new_lit()).collect(),
            };
            // The successor copy: true only with a loop, and then it implies
            // the value at the loop start.
            let succ = self.new_lit();
            self.clause(&[off, !succ, loop_exists]);
            for (k, lk) in loops.iter().enumerate().skip(1) {
                let lk = lk.expect("loop literal exists for 1..=L");
                self.clause(&[off, !lk, !succ, lits[k]]);
            }
            lits.push(succ);
            v.push(lits);
        }
        v
    }
}
