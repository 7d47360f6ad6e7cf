//! Turning parse and validation problems into errors that name the file, the line and the key.

use crate::Error;
use std::path::Path;

/// A key path such as `medium[1].sigma_a`, parsed into segments.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Seg {
    Key(String),
    Index(usize),
}

pub(super) fn parse_path(path: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let mut rest = part;
        if let Some(b) = rest.find('[') {
            if b > 0 {
                out.push(Seg::Key(rest[..b].to_string()));
            }
            rest = &rest[b..];
            while let Some(stripped) = rest.strip_prefix('[') {
                let Some(e) = stripped.find(']') else { break };
                if let Ok(i) = stripped[..e].parse() {
                    out.push(Seg::Index(i));
                }
                rest = &stripped[e + 1..];
            }
        } else if !rest.is_empty() && rest != "?" {
            out.push(Seg::Key(rest.to_string()));
        }
    }
    out
}

/// 1-based line of byte offset `offset` in `text`.
pub fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The line where `key_path` is written in the TOML `text`, as precisely as the path allows (the
/// deepest existing key; its key span when the path ends in a key).
pub fn line_of_key(text: &str, key_path: &str) -> Option<usize> {
    let doc = toml_edit::ImDocument::parse(text).ok()?;
    let mut item = doc.as_item();
    let mut best: Option<usize> = None;
    for seg in parse_path(key_path) {
        let next = match &seg {
            Seg::Key(k) => {
                // Prefer the span of the key itself.
                let key_span = match item {
                    toml_edit::Item::Table(t) => t.key(k).and_then(|k| k.span()),
                    toml_edit::Item::Value(toml_edit::Value::InlineTable(t)) => {
                        t.key(k).and_then(|k| k.span())
                    }
                    _ => None,
                };
                if let Some(s) = key_span {
                    best = Some(s.start);
                }
                item.get(k.as_str())
            }
            Seg::Index(i) => item.get(*i),
        };
        match next {
            Some(n) => {
                if let Some(s) = n.span() {
                    if !matches!(seg, Seg::Key(_)) || best.is_none() {
                        best = Some(s.start);
                    }
                } else if let toml_edit::Item::Table(t) = n {
                    if let Some(s) = t.span() {
                        best = Some(s.start);
                    }
                }
                item = n;
            }
            None => break,
        }
    }
    best.map(|o| line_of(text, o))
}

/// Levenshtein distance (small strings).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The candidate nearest to `word`, if it is plausibly a typo of it.
pub fn nearest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let (best, d) = candidates
        .into_iter()
        .map(|c| (c, edit_distance(word, c)))
        .min_by_key(|&(_, d)| d)?;
    (d <= (word.len().max(best.len()) / 2).max(2)).then_some(best)
}

/// Add "did you mean" to serde's unknown-field and unknown-variant messages:
/// "unknown field `fov_y`, expected one of `a`, `b`".
fn with_suggestion(message: &str) -> String {
    let unknown = ["unknown field `", "unknown variant `"];
    for u in unknown {
        if let Some(start) = message.find(u) {
            let rest = &message[start + u.len()..];
            let Some(end) = rest.find('`') else { continue };
            let word = &rest[..end];
            let expected: Vec<&str> = rest[end..]
                .split('`')
                .enumerate()
                .filter(|(i, _)| i % 2 == 0 && *i > 0)
                .map(|(_, s)| s)
                .collect();
            if let Some(s) = nearest(word, expected) {
                return format!("{message}; did you mean `{s}`?");
            }
        }
    }
    message.to_string()
}

/// What kind of value a serde "invalid type/value/length" message complains about.
fn value_matches(message: &str, v: &toml_edit::Value) -> Option<bool> {
    use toml_edit::Value as V;
    if let Some(rest) = message.strip_prefix("unknown variant `") {
        let lit = &rest[..rest.find('`')?];
        return Some(matches!(v, V::String(s) if s.value() == lit));
    }
    if let Some(rest) = message.strip_prefix("invalid length ") {
        let n: usize = rest
            .split(|c: char| !c.is_ascii_digit())
            .next()?
            .parse()
            .ok()?;
        return Some(matches!(v, V::Array(a) if a.len() == n));
    }
    let rest = message
        .strip_prefix("invalid type: ")
        .or_else(|| message.strip_prefix("invalid value: "))?;
    let literal = |open: char, close: char| -> Option<&str> {
        let a = rest.find(open)?;
        let b = rest[a + 1..].find(close)?;
        Some(&rest[a + 1..a + 1 + b])
    };
    Some(if rest.starts_with("string") {
        let lit = literal('"', '"')?;
        matches!(v, V::String(s) if s.value() == lit)
    } else if rest.starts_with("integer") {
        let lit: i64 = literal('`', '`')?.parse().ok()?;
        matches!(v, V::Integer(i) if *i.value() == lit)
    } else if rest.starts_with("floating point") {
        let lit: f64 = literal('`', '`')?.parse().ok()?;
        matches!(v, V::Float(f) if *f.value() == lit)
    } else if rest.starts_with("boolean") {
        let lit: bool = literal('`', '`')?.parse().ok()?;
        matches!(v, V::Boolean(b) if *b.value() == lit)
    } else if rest.starts_with("sequence") {
        matches!(v, V::Array(_))
    } else if rest.starts_with("map") {
        matches!(v, V::InlineTable(_))
    } else {
        return None;
    })
}

/// All `(relative key path, key offset, value)` below `item` (inline tables and arrays included).
fn leaves<'a>(item: &'a toml_edit::Item, prefix: &str, out: &mut Vec<Leaf<'a>>) {
    match item {
        toml_edit::Item::Table(t) => {
            for (k, v) in t.iter() {
                let off = t.key(k).and_then(|k| k.span()).map(|s| s.start);
                let path = if prefix.is_empty() {
                    k.to_string()
                } else {
                    format!("{prefix}.{k}")
                };
                match v {
                    toml_edit::Item::Value(v) => leaves_value(v, &path, off, out),
                    toml_edit::Item::Table(_) => leaves(v, &path, out),
                    _ => {}
                }
            }
        }
        toml_edit::Item::Value(v) => leaves_value(v, prefix, item.span().map(|s| s.start), out),
        _ => {}
    }
}

type Leaf<'a> = (String, Option<usize>, &'a toml_edit::Value);

fn leaves_value<'a>(
    v: &'a toml_edit::Value,
    path: &str,
    off: Option<usize>,
    out: &mut Vec<Leaf<'a>>,
) {
    out.push((path.to_string(), off, v));
    match v {
        toml_edit::Value::InlineTable(t) => {
            for (ck, cv) in t.iter() {
                let o = t.key(ck).and_then(|k| k.span()).map(|s| s.start);
                let sub = if path.is_empty() {
                    ck.to_string()
                } else {
                    format!("{path}.{ck}")
                };
                leaves_value(cv, &sub, o, out);
            }
        }
        toml_edit::Value::Array(a) => {
            for (i, cv) in a.iter().enumerate() {
                leaves_value(
                    cv,
                    &format!("{path}[{i}]"),
                    cv.span().map(|s| s.start).or(off),
                    out,
                );
            }
        }
        _ => {}
    }
}

/// The item at `key_path` in the parsed document, if it exists.
fn item_at<'a>(
    doc: &'a toml_edit::ImDocument<&'a str>,
    key_path: &str,
) -> Option<&'a toml_edit::Item> {
    let mut item = doc.as_item();
    for seg in parse_path(key_path) {
        item = match seg {
            Seg::Key(k) => item.get(k.as_str())?,
            Seg::Index(i) => item.get(i)?,
        };
    }
    Some(item)
}

/// Refine a serde error reported at a table (serde's tagged enums buffer their content and lose
/// the inner key): find the one key below the table that the message is about.
fn refine(text: &str, key_path: &str, message: &str) -> Option<(String, usize)> {
    let doc = toml_edit::ImDocument::parse(text).ok()?;
    let item = item_at(&doc, key_path)?;
    let join = |rel: &str| {
        if key_path.is_empty() {
            rel.to_string()
        } else {
            format!("{key_path}.{rel}")
        }
    };
    // A fixed-size array of the wrong length names its key: the first array of that length
    // under that name (the item itself when serde kept the whole path).
    if let Some((name, got, _)) = crate::scene::desc::exact_array::parse_message(message) {
        let mut all = Vec::new();
        leaves(item, "", &mut all);
        let hit = all.iter().find_map(|(p, off, v)| {
            // An element of the item itself (`opacity[1]`) joins without a dot.
            let full = if p.starts_with('[') {
                format!("{key_path}{p}")
            } else {
                join(p)
            };
            let full = full.trim_end_matches('.');
            let last = full.rsplit('.').next().unwrap_or(full);
            let last = last.split('[').next().unwrap_or(last);
            let right = matches!(v, toml_edit::Value::Array(a) if a.len() == got);
            (right && last == name).then(|| (full.to_string(), *off))
        })?;
        return Some((hit.0, line_of(text, hit.1?)));
    }
    // A keyed message (`desc::keyed`) names its key like an unknown field does.
    let named = crate::scene::desc::keyed::parse_message(message)
        .map(|(k, _)| format!("unknown field `{k}`"));
    let message = named.as_deref().unwrap_or(message);
    for u in ["unknown field `", "duplicate field `"] {
        if let Some(start) = message.find(u) {
            let rest = &message[start + u.len()..];
            let word = &rest[..rest.find('`')?];
            let mut all = Vec::new();
            leaves(item, "", &mut all);
            // The shallowest key with that name.
            let hit = all
                .iter()
                .filter(|(p, _, _)| p.rsplit('.').next() == Some(word))
                .min_by_key(|(p, _, _)| p.matches('.').count())?;
            return Some((join(&hit.0), line_of(text, hit.1?)));
        }
    }
    let mut all = Vec::new();
    leaves(item, "", &mut all);
    let hits: Vec<_> = all
        .iter()
        .filter(|(_, _, v)| value_matches(message, v) == Some(true))
        .collect();
    match hits.as_slice() {
        [one] => Some((join(&one.0), line_of(text, one.1?))),
        _ => None,
    }
}

/// Parse TOML `text` into `T`, with errors naming file, line and key path.
pub fn parse_toml<T: serde::de::DeserializeOwned>(file: &Path, text: &str) -> Result<T, Error> {
    let de = toml::Deserializer::new(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let mut path = e.path().to_string();
        if path == "." {
            path.clear();
        }
        let inner = e.into_inner();
        let message = inner.message().trim().to_string();
        // A fixed-size array's message names its key only for finding it.
        let shown = match crate::scene::desc::exact_array::parse_message(&message) {
            Some((_, _, shown)) => shown.to_string(),
            None => match crate::scene::desc::keyed::parse_message(&message) {
                Some((_, shown)) => shown.to_string(),
                None => with_suggestion(&message),
            },
        };
        let (key, line) = match refine(text, &path, &message) {
            // A key path never ends in a separator (the leaf search can leave one after a
            // tag such as `type`).
            Some((k, l)) => (k.trim_end_matches('.').to_string(), Some(l)),
            None => {
                let line = inner
                    .span()
                    .map(|s| line_of(text, s.start))
                    .or_else(|| line_of_key(text, &path));
                (path, line)
            }
        };
        Error::Scene {
            file: file.to_path_buf(),
            line,
            key,
            message: shown,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_lines_of_nested_keys() {
        let text = "name = \"x\"\n[camera]\nfov = 3\n\n[[medium]]\na = 1\n[[medium]]\nshape = { type = \"box\", min = [0, 0] }\n";
        assert_eq!(line_of_key(text, "camera.fov"), Some(3));
        assert_eq!(line_of_key(text, "medium[1].shape.min"), Some(8));
        assert_eq!(line_of_key(text, "medium[0].a"), Some(6));
        assert_eq!(line_of_key(text, "name"), Some(1));
    }

    #[test]
    fn suggests_the_nearest_key() {
        let m = with_suggestion("unknown field `fvo`, expected one of `position`, `fov`, `up`");
        assert!(m.ends_with("did you mean `fov`?"), "{m}");
        let m = with_suggestion("unknown field `zzzzzzzz`, expected `fov`");
        assert!(!m.contains("did you mean"));
    }
}
