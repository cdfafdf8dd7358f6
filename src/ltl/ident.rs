//! The one rule for what a name may be: robots, regions, obstacles and
//! propositions are all written in formulas, so the world loader checks its
//! names with the same functions the lexer reads them with.
//!
//! Identifiers are `[A-Za-z_][A-Za-z0-9_.-]*`, except that a `-` directly
//! followed by `>` ends the identifier, so that `a->b` reads as `a -> b`;
//! the [`KEYWORDS`] are reserved.

/// The reserved words; they cannot be used as names.
pub(crate) const KEYWORDS: [&str; 10] = [
    "true", "false", "X", "F", "G", "U", "R", "in", "count", "all",
];

/// Whether `name` can be written in a formula as it is: it has identifier
/// syntax and is not a keyword. Public so that tools writing world files can
/// pick names the loader will accept.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars().peekable();
    let Some(first) = chars.next() else {
        return false;
    };
    if !is_ident_start(first) {
        return false;
    }
    while let Some(c) = chars.next() {
        if c == '-' && chars.peek() == Some(&'>') {
            return false;
        }
        if !is_ident_continue(c) {
            return false;
        }
    }
    !KEYWORDS.contains(&name)
}

/// Whether an identifier may start with `c`.
pub(crate) fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

/// Whether `c` may follow the first character of an identifier (a `-` only
/// when the next character is not `>`, see [`ends_ident`]).
pub(crate) fn is_ident_continue(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '-')
}

/// Whether an identifier being read ends before `c`, given the character
/// after it: `c` cannot continue it, or it is the `-` of an `->`.
pub(crate) fn ends_ident(c: char, next: Option<char>) -> bool {
    !is_ident_continue(c) || (c == '-' && next == Some('>'))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifier_check() {
        assert!(is_identifier("r1"));
        assert!(is_identifier("goal.north-2"));
        assert!(is_identifier("goal_2.b-c"));
        assert!(!is_identifier("X"));
        assert!(!is_identifier("count"));
        assert!(!is_identifier("in"));
        assert!(!is_identifier("1a"));
        assert!(!is_identifier("2a"));
        assert!(!is_identifier(""));
        assert!(!is_identifier("a->b"));
        assert!(!is_identifier("a b"));
    }

    #[test]
    fn arrow_ends_an_identifier() {
        assert!(ends_ident('-', Some('>')));
        assert!(!ends_ident('-', Some('b')));
        assert!(!ends_ident('-', None));
        assert!(ends_ident(' ', None));
        assert!(!ends_ident('.', Some('>')));
    }
}
