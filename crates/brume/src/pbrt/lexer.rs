//! Tokenizer for pbrt-v4's text scene format.
//!
//! Tokens: bare identifiers (directives such as `WorldBegin`), quoted strings (`"..."` with the
//! escapes `\b \f \n \r \t \\ \' \"`; a string may not span lines), numbers (anything starting
//! with a digit, `+`, `-` or `.`: integers, decimals, exponents, parsed as `f64` and required to
//! be finite), `[` and `]`, and the bare words `true` / `false` (booleans, as pbrt-v4 allows them
//! inside brackets). `#` starts a comment that runs to the end of the line. Every token carries
//! its file, 1-based line and 1-based column (in characters).

use crate::{Error, Result};
use std::path::Path;
use std::sync::Arc;

/// Where a token starts.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Loc {
    pub file: Arc<Path>,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub col: usize,
}

impl std::fmt::Display for Loc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.file.display(), self.line)
    }
}

impl Loc {
    /// A scene error located at this token (`file:line: message`).
    pub fn error(&self, message: impl Into<String>) -> Error {
        Error::Scene {
            file: self.file.to_path_buf(),
            line: Some(self.line),
            key: String::new(),
            message: message.into(),
        }
    }
}

/// What a token is.
#[derive(Clone, Debug, PartialEq)]
pub enum TokenKind {
    /// A bare word (a directive name).
    Ident(String),
    /// A quoted string, escapes resolved.
    Str(String),
    Num(f64),
    Bool(bool),
    LBracket,
    RBracket,
}

/// One token and where it starts.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    pub kind: TokenKind,
    pub loc: Loc,
}

impl TokenKind {
    /// A short description for error messages.
    pub fn describe(&self) -> String {
        match self {
            TokenKind::Ident(s) => format!("`{s}`"),
            TokenKind::Str(s) => format!("string \"{s}\""),
            TokenKind::Num(v) => format!("number {v}"),
            TokenKind::Bool(b) => format!("`{b}`"),
            TokenKind::LBracket => "`[`".into(),
            TokenKind::RBracket => "`]`".into(),
        }
    }
}

fn is_delim(c: char) -> bool {
    c.is_whitespace() || c == '[' || c == ']' || c == '"' || c == '#'
}

/// Split `text` (the contents of `file`) into tokens.
pub fn tokenize(text: &str, file: &Path) -> Result<Vec<Token>> {
    let file: Arc<Path> = Arc::from(file);
    let mut out = Vec::new();
    let chars: Vec<char> = text.chars().collect();
    let (mut i, mut line, mut col) = (0usize, 1usize, 1usize);
    while i < chars.len() {
        let c = chars[i];
        let loc = Loc {
            file: file.clone(),
            line,
            col,
        };
        if c == '\n' {
            i += 1;
            line += 1;
            col = 1;
            continue;
        }
        if c.is_whitespace() {
            i += 1;
            col += 1;
            continue;
        }
        if c == '#' {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
            continue;
        }
        if c == '[' || c == ']' {
            let kind = if c == '[' {
                TokenKind::LBracket
            } else {
                TokenKind::RBracket
            };
            out.push(Token { kind, loc });
            i += 1;
            col += 1;
            continue;
        }
        if c == '"' {
            let mut s = String::new();
            i += 1;
            col += 1;
            loop {
                let Some(&d) = chars.get(i) else {
                    return Err(loc.error(format!(
                        "unterminated string starting at column {}",
                        loc.col
                    )));
                };
                if d == '\n' {
                    return Err(loc.error(format!(
                        "unterminated string starting at column {} (strings may not span lines)",
                        loc.col
                    )));
                }
                i += 1;
                col += 1;
                if d == '"' {
                    break;
                }
                if d == '\\' {
                    let Some(&e) = chars.get(i) else {
                        return Err(loc.error("unterminated string (ends in `\\`)"));
                    };
                    let r = match e {
                        'b' => '\u{8}',
                        'f' => '\u{c}',
                        'n' => '\n',
                        'r' => '\r',
                        't' => '\t',
                        '\\' => '\\',
                        '\'' => '\'',
                        '"' => '"',
                        other => {
                            return Err(loc.error(format!(
                                "unknown escape `\\{other}` in string at column {col}"
                            )))
                        }
                    };
                    s.push(r);
                    i += 1;
                    col += 1;
                } else {
                    s.push(d);
                }
            }
            out.push(Token {
                kind: TokenKind::Str(s),
                loc,
            });
            continue;
        }
        // A bare word or a number: runs to the next delimiter.
        let start = i;
        while i < chars.len() && !is_delim(chars[i]) {
            i += 1;
        }
        col += i - start;
        let word: String = chars[start..i].iter().collect();
        let kind = if c.is_ascii_digit() || c == '-' || c == '+' || c == '.' {
            match word.parse::<f64>() {
                Ok(v) if v.is_finite() => TokenKind::Num(v),
                _ => {
                    return Err(
                        loc.error(format!("malformed number `{word}` at column {}", loc.col))
                    )
                }
            }
        } else if word == "true" {
            TokenKind::Bool(true)
        } else if word == "false" {
            TokenKind::Bool(false)
        } else if c.is_alphabetic() || c == '_' {
            TokenKind::Ident(word)
        } else {
            return Err(loc.error(format!("unexpected character `{c}` at column {}", loc.col)));
        };
        out.push(Token { kind, loc });
    }
    Ok(out)
}
