//! Typed errors for everything read from a file or a user: syntax errors carry
//! file:line:column, invalid values carry the field path and the rule broken.
//!
//! Every text an error shows (paths, fields, rules, tokens) is printed with
//! its non-printing characters escaped (`\u{202e}`), so a file cannot move the
//! terminal's cursor or reorder what the message says; a syntax error echoes
//! no more of the file than its offending token, cut to [`MAX_TOKEN_CHARS`].

use serde::de::DeserializeOwned;
use std::fmt;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum GraspError {
    /// Malformed RON (or text that is not UTF-8).
    #[error("{}:{line}:{column}: {}", Printable(.origin), Printable(.message))]
    Syntax {
        origin: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// A value that parses but breaks a rule.
    #[error("{}: {}: {}", Printable(.origin), Printable(.field), Printable(.rule))]
    Invalid {
        origin: String,
        field: String,
        rule: String,
    },
    #[error("{}: {}", Printable(.path), Printable(&.source.to_string()))]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{}", Printable(.0))]
    Output(String),
}

impl GraspError {
    pub fn invalid(origin: &str, field: impl Into<String>, rule: impl Into<String>) -> Self {
        GraspError::Invalid {
            origin: origin.to_string(),
            field: field.into(),
            rule: rule.into(),
        }
    }

    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        GraspError::Io {
            path: path.display().to_string(),
            source,
        }
    }
}

/// The most characters of a file's token (an identifier, a string) a syntax
/// error echoes; a longer one is cut, and the message says so.
pub(crate) const MAX_TOKEN_CHARS: usize = 64;

/// The most characters of a deserializer's free-form message a syntax error shows.
const MAX_MESSAGE_CHARS: usize = 240;

/// Text shown with its non-printing characters escaped as `\u{..}`.
pub(crate) struct Printable<'a>(pub(crate) &'a str);

impl fmt::Display for Printable<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in self.0.chars() {
            if is_non_printing(c) {
                write!(f, "\\u{{{:x}}}", c as u32)?;
            } else {
                fmt::Write::write_char(f, c)?;
            }
        }
        Ok(())
    }
}

/// Whether `c` shows nothing, or changes how the text around it shows:
/// control characters, format characters (bidirectional overrides and
/// isolates, zero-width characters, the byte-order mark, tags), line and
/// paragraph separators, spaces other than U+0020, variation selectors,
/// invisible fillers, private-use characters and noncharacters.
fn is_non_printing(c: char) -> bool {
    let u = c as u32;
    c.is_control()
        || (c.is_whitespace() && c != ' ')
        || matches!(
            u,
            0x00AD
                | 0x034F
                | 0x0600..=0x0605
                | 0x061C
                | 0x06DD
                | 0x070F
                | 0x0890..=0x0891
                | 0x08E2
                | 0x115F..=0x1160
                | 0x17B4..=0x17B5
                | 0x180B..=0x180F
                | 0x200B..=0x200F
                | 0x202A..=0x202E
                | 0x2060..=0x206F
                | 0x3164
                | 0xE000..=0xF8FF
                | 0xFDD0..=0xFDEF
                | 0xFE00..=0xFE0F
                | 0xFEFF
                | 0xFFA0
                | 0xFFF9..=0xFFFB
                | 0x110BD
                | 0x110CD
                | 0x13430..=0x1343F
                | 0x1BCA0..=0x1BCA3
                | 0x1D173..=0x1D17A
                | 0xE0000..=0xE0FFF
                | 0xF0000..
        )
        || u & 0xFFFE == 0xFFFE
}

/// `text` quoted as Rust would (`"name"`), cut to [`MAX_TOKEN_CHARS`]
/// characters (`"nnnn..." (300 characters)`): for echoing a name from a file.
pub(crate) fn quoted(text: &str) -> String {
    let n = text.chars().count();
    if n <= MAX_TOKEN_CHARS {
        format!("{text:?}")
    } else {
        let head: String = text.chars().take(MAX_TOKEN_CHARS).collect();
        format!("{:?} ({n} characters)", head + "...")
    }
}

/// RON options used for every human-written file: `Some(..)` may be omitted.
pub(crate) fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

/// Parses RON, mapping errors to file:line:column. A leading byte-order
/// mark is skipped; the message echoes at most the offending token, cut to
/// [`MAX_TOKEN_CHARS`] characters.
pub(crate) fn parse_ron<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, GraspError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    ron_options().from_str(text).map_err(|e| GraspError::Syntax {
        origin: origin.to_string(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: capped_message(e.code),
    })
}

/// ron's message for `code`, with every token it quotes from the file cut
/// to [`MAX_TOKEN_CHARS`] characters (and a note saying how long the
/// longest was); a message without a long token is ron's own.
fn capped_message(code: ron::Error) -> String {
    use ron::Error as E;
    let mut longest = 0;
    let mut cap = |s: String| {
        let n = s.chars().count();
        if n <= MAX_TOKEN_CHARS {
            return s;
        }
        longest = longest.max(n);
        s.chars().take(MAX_TOKEN_CHARS).collect()
    };
    let code = match code {
        E::ExpectedDifferentStructName { expected, found } => E::ExpectedDifferentStructName {
            expected,
            found: cap(found),
        },
        E::NoSuchExtension(name) => E::NoSuchExtension(cap(name)),
        E::InvalidValueForType { expected, found } => E::InvalidValueForType {
            expected,
            found: cap(found),
        },
        E::NoSuchEnumVariant { expected, found, outer } => E::NoSuchEnumVariant {
            expected,
            found: cap(found),
            outer: outer.map(&mut cap),
        },
        E::NoSuchStructField { expected, found, outer } => E::NoSuchStructField {
            expected,
            found: cap(found),
            outer: outer.map(&mut cap),
        },
        E::MissingStructField { field, outer } => E::MissingStructField {
            field,
            outer: outer.map(&mut cap),
        },
        E::DuplicateStructField { field, outer } => E::DuplicateStructField {
            field,
            outer: outer.map(&mut cap),
        },
        E::InvalidIdentifier(s) => E::InvalidIdentifier(cap(s)),
        E::SuggestRawIdentifier(s) => E::SuggestRawIdentifier(cap(s)),
        E::ExpectedStructName(s) => E::ExpectedStructName(cap(s)),
        E::Message(s) if s.chars().count() > MAX_MESSAGE_CHARS => {
            E::Message(s.chars().take(MAX_MESSAGE_CHARS).collect::<String>() + "...")
        }
        other => other,
    };
    if longest > 0 {
        format!("{code} (a token of {longest} characters, cut to its first {MAX_TOKEN_CHARS})")
    } else {
        code.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_printing_characters_are_escaped_and_the_rest_kept() {
        let shown = Printable("a\u{202e}b\tc\u{1b}[2Jd\u{200b}e\u{feff}f\u{2028}g\u{a0}h").to_string();
        assert_eq!(
            shown,
            "a\\u{202e}b\\u{9}c\\u{1b}[2Jd\\u{200b}e\\u{feff}f\\u{2028}g\\u{a0}h"
        );
        let kept = "steel_cylinder \"x\" caf\u{e9} \u{5f62} `r#x` [0, 100] \u{2026}";
        assert_eq!(Printable(kept).to_string(), kept);
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Named {
        a: f32,
        #[serde(default)]
        k: Option<Kind>,
    }

    #[derive(Debug, serde::Deserialize)]
    enum Kind {
        Low,
    }

    #[test]
    fn a_long_token_is_cut_and_a_short_one_kept() {
        let long = "x".repeat(500);
        for text in [
            format!("{long}(a: 1.0)"),
            format!("(a: 1.0, {long}: 2.0)"),
            format!("(a: 1.0, k: {long})"),
        ] {
            let e = parse_ron::<Named>(&text, "t.ron").unwrap_err().to_string();
            assert!(e.starts_with("t.ron:1:"), "{e}");
            assert!(e.contains("a token of 500 characters"), "{e}");
            assert!(e.contains(&"x".repeat(MAX_TOKEN_CHARS)), "{e}");
            assert!(!e.contains(&"x".repeat(MAX_TOKEN_CHARS + 1)), "{e}");
        }
        let e = parse_ron::<Named>("(a: 1.0, colour: 2.0)", "t.ron")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "t.ron:1:10: Unexpected field named `colour` in `Named`, expected either `a` or `k` instead"
        );
    }

    #[test]
    fn a_byte_order_mark_is_skipped() {
        assert_eq!(parse_ron::<Named>("\u{feff}(a: 2.5)", "t.ron").unwrap().a, 2.5);
    }

    #[test]
    fn quoted_cuts_long_names() {
        assert_eq!(quoted("right"), "\"right\"");
        let q = quoted(&"r".repeat(300));
        assert_eq!(q, format!("\"{}...\" (300 characters)", "r".repeat(MAX_TOKEN_CHARS)));
    }
}
