//! A mission's top-level conjuncts with their text as written, so that an
//! explanation of an unsatisfiable mission can quote the parts of ψ that
//! conflict in the user's own words rather than the parser's expansion
//! (`F a` would print back as `(true U a)`).
//!
//! [`conjuncts`] splits at every `&` outside parentheses when no looser
//! operator (`|`, `->`, `<->`) stands there too (then the whole formula is
//! one conjunct), and splits a part wrapped in one pair of parentheses the
//! same way, so `(F a & G !a) & F b` has three conjuncts. A named
//! proposition stays one conjunct, by its name.

use super::lex::{lex, Tok, Token};
use super::parse::{parse, Vocabulary};
use super::{Formula, LtlError};

/// One top-level conjunct of a mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Conjunct {
    /// The conjunct as written (outer whitespace trimmed).
    pub text: String,
    /// Its formula, names resolved as in the whole mission.
    pub formula: Formula,
}

/// The top-level conjuncts of `text`, in the order written; their
/// conjunction is the mission. Errors as [`parse`] does, with columns of
/// `text`.
pub fn conjuncts(text: &str, vocabulary: &Vocabulary) -> Result<Vec<Conjunct>, LtlError> {
    // The whole text must parse: its errors are reported at its own columns.
    parse(text, vocabulary)?;
    let mut out = Vec::new();
    split_into(text, vocabulary, &mut out)?;
    Ok(out)
}

/// Appends the conjuncts of `text` (a formula that parses) to `out`.
fn split_into(
    text: &str,
    vocabulary: &Vocabulary,
    out: &mut Vec<Conjunct>,
) -> Result<(), LtlError> {
    let chars: Vec<char> = text.chars().collect();
    let tokens = lex(text)?;
    let slice = |from: usize, to: usize| -> String {
        chars[from.min(chars.len())..to.min(chars.len())]
            .iter()
            .collect::<String>()
            .trim()
            .to_string()
    };
    let pieces = top_level_pieces(&tokens);
    if pieces.len() == 1 {
        let (first, last) = pieces[0];
        if let Some(inner) = wrapped(&tokens, first, last) {
            // One pair of parentheses around the whole: split inside it.
            let inner_text = slice(tokens[inner.0].column - 1, tokens[inner.1 + 1].column - 1);
            return split_into(&inner_text, vocabulary, out);
        }
        out.push(Conjunct {
            text: text.trim().to_string(),
            formula: parse(text, vocabulary)?,
        });
        return Ok(());
    }
    for (first, last) in pieces {
        let piece = slice(tokens[first].column - 1, tokens[last + 1].column - 1);
        split_into(&piece, vocabulary, out)?;
    }
    Ok(())
}

/// The token ranges (first, last, inclusive) between the `&` at depth 0;
/// one range for everything when a looser operator stands at depth 0.
fn top_level_pieces(tokens: &[Token]) -> Vec<(usize, usize)> {
    // The last token is Eof.
    let end = tokens.len() - 1;
    let mut depth = 0usize;
    let mut cuts = vec![];
    for (i, t) in tokens[..end].iter().enumerate() {
        match t.tok {
            Tok::LParen => depth += 1,
            Tok::RParen => depth = depth.saturating_sub(1),
            Tok::Or | Tok::Implies | Tok::Iff if depth == 0 => return vec![(0, end - 1)],
            Tok::And if depth == 0 => cuts.push(i),
            _ => {}
        }
    }
    let mut pieces = vec![];
    let mut from = 0;
    for cut in cuts {
        pieces.push((from, cut - 1));
        from = cut + 1;
    }
    pieces.push((from, end - 1));
    pieces
}

/// When tokens `first..=last` are `( … )` with the two parentheses matching
/// each other, the range inside them.
fn wrapped(tokens: &[Token], first: usize, last: usize) -> Option<(usize, usize)> {
    if last <= first + 1 || tokens[first].tok != Tok::LParen || tokens[last].tok != Tok::RParen {
        return None;
    }
    // `count(` opens its own parenthesis, so a leading `(` is a group.
    let mut depth = 0usize;
    for (i, t) in tokens.iter().enumerate().take(last + 1).skip(first) {
        match t.tok {
            Tok::LParen => depth += 1,
            Tok::RParen => {
                depth -= 1;
                if depth == 0 && i != last {
                    return None;
                }
            }
            _ => {}
        }
    }
    Some((first + 1, last - 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vocabulary() -> Vocabulary {
        Vocabulary {
            robots: vec!["r1".into(), "r2".into()],
            regions: vec!["a".into(), "b".into()],
            obstacles: vec![],
            propositions: vec![],
        }
    }

    fn texts(text: &str) -> Vec<String> {
        conjuncts(text, &vocabulary())
            .expect("a valid formula")
            .into_iter()
            .map(|c| c.text)
            .collect()
    }

    #[test]
    fn splits_at_top_level_ands_and_inside_outer_parentheses() {
        assert_eq!(
            texts("F (r1 in a) & G !(r1 in a) && F (r1 in b)"),
            ["F (r1 in a)", "G !(r1 in a)", "F (r1 in b)"]
        );
        assert_eq!(
            texts(" ((F r1 in a & G !(r1 in a)) & count(r1, r2 in b) >= 1) "),
            ["F r1 in a", "G !(r1 in a)", "count(r1, r2 in b) >= 1"]
        );
    }

    #[test]
    fn looser_operators_and_inner_ands_stay_whole() {
        assert_eq!(
            texts("r1 in a & r1 in b | r2 in a"),
            ["r1 in a & r1 in b | r2 in a"]
        );
        assert_eq!(texts("G (r1 in a & r2 in b)"), ["G (r1 in a & r2 in b)"]);
        assert_eq!(texts("(r1 in a) | (r1 in b)"), ["(r1 in a) | (r1 in b)"]);
    }

    /// The conjunction of the parts, left to right, is the mission (`&`
    /// groups to the left).
    #[test]
    fn the_parts_make_the_mission() {
        let v = vocabulary();
        for text in [
            "F (r1 in a) & G !(r1 in a) & F (r1 in b)",
            "(r1 in a & X r2 in b) & (G F r1 in b)",
            "r1 in a U r2 in b & !r1 in b",
        ] {
            let parts = conjuncts(text, &v).unwrap();
            let whole = parse(text, &v).unwrap();
            let rebuilt = parts
                .iter()
                .map(|c| c.formula.clone())
                .reduce(|a, b| Formula::And(Box::new(a), Box::new(b)))
                .unwrap();
            assert!(parts.len() >= 2, "{text}");
            assert_eq!(rebuilt, whole, "{text}");
        }
    }
}
