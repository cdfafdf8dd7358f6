//! How a rejected world is reported: [`Ctx`] builds a [`WorldError`] naming
//! the file, the place and the fix, and TOML parse errors are turned into the
//! same shape with a line and column. Every check of the loader goes through
//! here, so all messages share one form.

use crate::world::WorldError;

/// Tolerance (m) for "inside the workspace" and point-in-area tests.
pub(super) const TOL: f64 = 1e-9;

/// Builds errors for one file.
pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
}

impl Ctx<'_> {
    /// An error at `place` (a TOML key path, or a line and column).
    pub(super) fn err(&self, place: impl Into<String>, message: impl Into<String>) -> WorldError {
        WorldError {
            file: self.file.to_string(),
            place: place.into(),
            message: message.into(),
        }
    }

    /// `value` must be a positive finite number.
    pub(super) fn positive(&self, value: f64, place: &str, what: &str) -> Result<f64, WorldError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(self.err(
                place,
                format!("{what} must be a positive finite number, not {value}; give a value > 0"),
            ))
        }
    }

    /// Every one of `values` must be finite (TOML accepts `nan` and `inf`).
    pub(super) fn finite(&self, values: &[f64], place: &str) -> Result<(), WorldError> {
        match values.iter().find(|v| !v.is_finite()) {
            Some(v) => Err(self.err(
                place,
                format!("{v} is not a finite number; use finite numbers only"),
            )),
            None => Ok(()),
        }
    }
}

/// 1-based line and column (in characters) of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// Turns a TOML syntax, type or unknown-key error into a [`WorldError`].
pub(super) fn toml_error(ctx: &Ctx, text: &str, e: &toml::de::Error) -> WorldError {
    let place = match e.span() {
        Some(span) => {
            let (l, c) = line_col(text, span.start);
            format!("line {l}, column {c}")
        }
        None => "line 1, column 1".to_string(),
    };
    let message = e.message().trim().to_string();
    let hint = if message.starts_with("unknown field") {
        "; remove the key or fix its spelling (the format is in docs/world-format.md)"
    } else if message.starts_with("missing field") {
        "; add it (the format is in docs/world-format.md)"
    } else if message.starts_with("invalid type") || message.starts_with("invalid length") {
        "; write the value in the form given in docs/world-format.md"
    } else {
        "; fix the TOML syntax here"
    };
    ctx.err(place, format!("{message}{hint}"))
}

/// A point as the messages write it, `(x, y)`.
pub(super) fn fmt_point(p: [f64; 2]) -> String {
    format!("({}, {})", p[0], p[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column() {
        let text = "ab\ncdé\nf";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 3), (2, 1));
        assert_eq!(line_col(text, 7), (2, 4));
        assert_eq!(line_col(text, 8), (3, 1));
    }
}
