//! The lexer for mission formulas: text → tokens with 1-based character columns.
//!
//! What an identifier is, is decided in [`super::ident`], which the world
//! loader shares.

use super::ident::{ends_ident, is_ident_start};
use super::{Cmp, LtlError};

/// A token kind.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Tok {
    /// `true`
    True,
    /// `false`
    False,
    /// `!` or `~`
    Not,
    /// `X`
    Next,
    /// `F`
    Eventually,
    /// `G`
    Always,
    /// `&` or `&&`
    And,
    /// `|` or `||`
    Or,
    /// `->`
    Implies,
    /// `<->`
    Iff,
    /// `U`
    Until,
    /// `R`
    Release,
    /// `(`
    LParen,
    /// `)`
    RParen,
    /// `,`
    Comma,
    /// `in`
    In,
    /// `count`
    Count,
    /// `all`
    All,
    /// A comparison `>= <= == = > < !=`.
    Cmp(Cmp),
    /// A name.
    Ident(String),
    /// Something number-like (digits, possibly with a sign, a fraction or
    /// letters); the parser checks it is a non-negative integer.
    Number(String),
    /// End of input.
    Eof,
}

impl Tok {
    /// How the token is named in error messages.
    pub(crate) fn describe(&self) -> String {
        match self {
            Tok::Ident(name) => format!("name `{name}`"),
            Tok::Number(text) => format!("number `{text}`"),
            Tok::Eof => "end of input".to_string(),
            Tok::True
            | Tok::False
            | Tok::Next
            | Tok::Eventually
            | Tok::Always
            | Tok::Until
            | Tok::Release
            | Tok::In
            | Tok::Count
            | Tok::All => format!("keyword `{}`", self.spelling()),
            _ => format!("`{}`", self.spelling()),
        }
    }

    /// The canonical spelling of a fixed token.
    pub(crate) fn spelling(&self) -> &str {
        match self {
            Tok::True => "true",
            Tok::False => "false",
            Tok::Not => "!",
            Tok::Next => "X",
            Tok::Eventually => "F",
            Tok::Always => "G",
            Tok::And => "&",
            Tok::Or => "|",
            Tok::Implies => "->",
            Tok::Iff => "<->",
            Tok::Until => "U",
            Tok::Release => "R",
            Tok::LParen => "(",
            Tok::RParen => ")",
            Tok::Comma => ",",
            Tok::In => "in",
            Tok::Count => "count",
            Tok::All => "all",
            Tok::Cmp(cmp) => cmp.symbol(),
            Tok::Ident(name) => name,
            Tok::Number(text) => text,
            Tok::Eof => "",
        }
    }
}

/// A token with the 1-based column (in characters) of its first character.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Token {
    /// The kind.
    pub tok: Tok,
    /// 1-based column of the first character.
    pub column: usize,
}

/// Splits `text` into tokens, ending with [`Tok::Eof`] at column
/// `chars + 1`.
pub(crate) fn lex(text: &str) -> Result<Vec<Token>, LtlError> {
    let chars: Vec<char> = text.chars().collect();
    let mut tokens = Vec::new();
    let mut i = 0;
    let at = |j: usize| chars.get(j).copied();
    while i < chars.len() {
        let c = chars[i];
        let column = i + 1;
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let (tok, width) = match c {
            '(' => (Tok::LParen, 1),
            ')' => (Tok::RParen, 1),
            ',' => (Tok::Comma, 1),
            '~' => (Tok::Not, 1),
            '!' if at(i + 1) == Some('=') => (Tok::Cmp(Cmp::Ne), 2),
            '!' => (Tok::Not, 1),
            '&' if at(i + 1) == Some('&') => (Tok::And, 2),
            '&' => (Tok::And, 1),
            '|' if at(i + 1) == Some('|') => (Tok::Or, 2),
            '|' => (Tok::Or, 1),
            '-' if at(i + 1) == Some('>') => (Tok::Implies, 2),
            '<' if at(i + 1) == Some('-') && at(i + 2) == Some('>') => (Tok::Iff, 3),
            '<' if at(i + 1) == Some('=') => (Tok::Cmp(Cmp::Le), 2),
            '<' => (Tok::Cmp(Cmp::Lt), 1),
            '>' if at(i + 1) == Some('=') => (Tok::Cmp(Cmp::Ge), 2),
            '>' => (Tok::Cmp(Cmp::Gt), 1),
            '=' if at(i + 1) == Some('=') => (Tok::Cmp(Cmp::Eq), 2),
            '=' => (Tok::Cmp(Cmp::Eq), 1),
            c if c.is_ascii_digit()
                || (c == '-' && at(i + 1).is_some_and(|d| d.is_ascii_digit())) =>
            {
                let mut j = i + 1;
                while at(j).is_some_and(|d| d.is_ascii_alphanumeric() || matches!(d, '.' | '_')) {
                    j += 1;
                }
                (Tok::Number(chars[i..j].iter().collect()), j - i)
            }
            c if is_ident_start(c) => {
                let mut j = i + 1;
                while let Some(d) = at(j) {
                    if ends_ident(d, at(j + 1)) {
                        break;
                    }
                    j += 1;
                }
                let word: String = chars[i..j].iter().collect();
                let tok = match word.as_str() {
                    "true" => Tok::True,
                    "false" => Tok::False,
                    "X" => Tok::Next,
                    "F" => Tok::Eventually,
                    "G" => Tok::Always,
                    "U" => Tok::Until,
                    "R" => Tok::Release,
                    "in" => Tok::In,
                    "count" => Tok::Count,
                    "all" => Tok::All,
                    _ => Tok::Ident(word),
                };
                (tok, j - i)
            }
            '-' => {
                return Err(LtlError {
                    column,
                    message: "unexpected character `-`; implication is written `->`".to_string(),
                });
            }
            _ => {
                return Err(LtlError {
                    column,
                    message: format!(
                        "unexpected character `{c}`; a formula is made of names, numbers, \
                         `(`, `)`, `,`, the comparisons >= <= == != > < and the operators \
                         ! ~ & | -> <-> X F G U R"
                    ),
                });
            }
        };
        tokens.push(Token { tok, column });
        i += width;
    }
    tokens.push(Token {
        tok: Tok::Eof,
        column: chars.len() + 1,
    });
    Ok(tokens)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(text: &str) -> Vec<Tok> {
        lex(text)
            .expect("test input lexes")
            .into_iter()
            .map(|t| t.tok)
            .collect()
    }

    #[test]
    fn operators_and_their_alternative_spellings() {
        assert_eq!(
            kinds("! ~ & && | || -> <-> ( ) ,"),
            vec![
                Tok::Not,
                Tok::Not,
                Tok::And,
                Tok::And,
                Tok::Or,
                Tok::Or,
                Tok::Implies,
                Tok::Iff,
                Tok::LParen,
                Tok::RParen,
                Tok::Comma,
                Tok::Eof
            ]
        );
        assert_eq!(
            kinds(">= <= == = > < !="),
            vec![
                Tok::Cmp(Cmp::Ge),
                Tok::Cmp(Cmp::Le),
                Tok::Cmp(Cmp::Eq),
                Tok::Cmp(Cmp::Eq),
                Tok::Cmp(Cmp::Gt),
                Tok::Cmp(Cmp::Lt),
                Tok::Cmp(Cmp::Ne),
                Tok::Eof
            ]
        );
    }

    #[test]
    fn keywords_and_identifiers() {
        assert_eq!(
            kinds("true false X F G U R in count all x r1.a-b_c"),
            vec![
                Tok::True,
                Tok::False,
                Tok::Next,
                Tok::Eventually,
                Tok::Always,
                Tok::Until,
                Tok::Release,
                Tok::In,
                Tok::Count,
                Tok::All,
                Tok::Ident("x".into()),
                Tok::Ident("r1.a-b_c".into()),
                Tok::Eof
            ]
        );
        assert_eq!(
            kinds("a->b"),
            vec![
                Tok::Ident("a".into()),
                Tok::Implies,
                Tok::Ident("b".into()),
                Tok::Eof
            ]
        );
        assert_eq!(
            kinds("a-->b"),
            vec![
                Tok::Ident("a-".into()),
                Tok::Implies,
                Tok::Ident("b".into()),
                Tok::Eof
            ]
        );
        assert_eq!(kinds("Fx"), vec![Tok::Ident("Fx".into()), Tok::Eof]);
    }

    #[test]
    fn numbers_and_columns() {
        let tokens = lex("  12 -3 2.5").expect("lexes");
        assert_eq!(
            tokens,
            vec![
                Token {
                    tok: Tok::Number("12".into()),
                    column: 3
                },
                Token {
                    tok: Tok::Number("-3".into()),
                    column: 6
                },
                Token {
                    tok: Tok::Number("2.5".into()),
                    column: 9
                },
                Token {
                    tok: Tok::Eof,
                    column: 12
                },
            ]
        );
    }

    #[test]
    fn columns_count_characters_not_bytes() {
        let tokens = lex("é é a").expect_err("é is not allowed");
        assert_eq!(tokens.column, 1);
        let err = lex("(a) ∧ b").expect_err("∧ is not allowed");
        assert_eq!(err.column, 5);
        assert!(err.message.contains("`∧`"), "{}", err.message);
    }
}
