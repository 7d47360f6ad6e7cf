//! Reading a directive's arguments from the token stream: fixed positional values, then a
//! parameter list that runs until the next directive (bare identifier).

use super::lexer::{Loc, Token, TokenKind};
use super::params::{Param, ParamSet, RawValue};
use crate::Result;

/// A position in one file's tokens.
pub struct Cursor<'a> {
    toks: &'a [Token],
    pos: usize,
    /// Location reported for "unexpected end of file".
    eof: Loc,
}

impl<'a> Cursor<'a> {
    pub fn new(toks: &'a [Token], eof: Loc) -> Self {
        Cursor { toks, pos: 0, eof }
    }

    pub fn peek(&self) -> Option<&'a Token> {
        self.toks.get(self.pos)
    }

    pub fn next(&mut self) -> Option<&'a Token> {
        let t = self.toks.get(self.pos)?;
        self.pos += 1;
        Some(t)
    }

    fn next_or_eof(&mut self, directive: &str, what: &str) -> Result<&'a Token> {
        match self.next() {
            Some(t) => Ok(t),
            None => Err(self
                .eof
                .error(format!("{directive}: expected {what}, found end of file"))),
        }
    }

    /// One number argument.
    pub fn num(&mut self, directive: &str) -> Result<f64> {
        let t = self.next_or_eof(directive, "a number")?;
        match t.kind {
            TokenKind::Num(v) => Ok(v),
            ref k => Err(t.loc.error(format!(
                "{directive}: expected a number, found {}",
                k.describe()
            ))),
        }
    }

    /// `n` numbers, optionally inside one pair of brackets.
    pub fn nums(&mut self, directive: &str, n: usize) -> Result<Vec<f64>> {
        let bracketed = matches!(self.peek().map(|t| &t.kind), Some(TokenKind::LBracket));
        if bracketed {
            self.pos += 1;
        }
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push(self.num(directive)?);
        }
        if bracketed {
            let t = self.next_or_eof(directive, "`]`")?;
            if t.kind != TokenKind::RBracket {
                return Err(t.loc.error(format!(
                    "{directive}: expected `]` after {n} numbers, found {}",
                    t.kind.describe()
                )));
            }
        }
        Ok(v)
    }

    /// One quoted-string argument.
    pub fn string(&mut self, directive: &str) -> Result<String> {
        let t = self.next_or_eof(directive, "a quoted string")?;
        match &t.kind {
            TokenKind::Str(s) => Ok(s.clone()),
            k => Err(t.loc.error(format!(
                "{directive}: expected a quoted string, found {}",
                k.describe()
            ))),
        }
    }

    /// A string argument if the next token is a string.
    pub fn string_opt(&mut self) -> Option<String> {
        match self.peek().map(|t| &t.kind) {
            Some(TokenKind::Str(s)) => {
                self.pos += 1;
                Some(s.clone())
            }
            _ => None,
        }
    }

    /// The parameter list up to the next directive.
    pub fn params(&mut self, owner: String, loc: Loc) -> Result<ParamSet> {
        let mut params = Vec::new();
        while let Some(t) = self.peek() {
            let decl = match &t.kind {
                TokenKind::Ident(_) => break,
                TokenKind::Str(s) => s.clone(),
                k => {
                    return Err(t.loc.error(format!(
                        "{owner}: expected a parameter declaration \"type name\", found {}",
                        k.describe()
                    )))
                }
            };
            self.pos += 1;
            let mut raw = Vec::new();
            let v = self.next_or_eof(&owner, "parameter values")?;
            match &v.kind {
                TokenKind::LBracket => loop {
                    let v = self.next_or_eof(&owner, "`]`")?;
                    match &v.kind {
                        TokenKind::RBracket => break,
                        TokenKind::Num(x) => raw.push(RawValue::Num(*x)),
                        TokenKind::Str(s) => raw.push(RawValue::Str(s.clone())),
                        TokenKind::Bool(b) => raw.push(RawValue::Bool(*b)),
                        k => {
                            return Err(v.loc.error(format!(
                                "{owner}: parameter \"{decl}\": unexpected {} inside `[ ]`",
                                k.describe()
                            )))
                        }
                    }
                },
                TokenKind::Num(x) => raw.push(RawValue::Num(*x)),
                TokenKind::Str(s) => raw.push(RawValue::Str(s.clone())),
                TokenKind::Bool(b) => raw.push(RawValue::Bool(*b)),
                k => {
                    return Err(v.loc.error(format!(
                        "{owner}: parameter \"{decl}\": expected a value, found {}",
                        k.describe()
                    )))
                }
            }
            params.push(Param::new(&decl, raw, t.loc.clone())?);
        }
        ParamSet::new(params, owner, loc)
    }

    /// Skip everything up to the next directive (for ignored directives in lenient mode).
    pub fn skip_args(&mut self) {
        while let Some(t) = self.peek() {
            if matches!(t.kind, TokenKind::Ident(_)) {
                break;
            }
            self.pos += 1;
        }
    }
}
