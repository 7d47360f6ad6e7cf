//! Editing a parsed scene document by key path: `--set key.path=value` and the values
//! `[[animate]]` writes per frame. Edits are made to the TOML document before it is read, so
//! every edited value goes through the same parse → validate → build as the file's own.
//!
//! A key path is keys separated by `.` with `[i]` indices into arrays and arrays of tables:
//! `camera.fov`, `light[0].direction`, `camera.position[1]`, `grids.smoke.file`.

use super::locate::Seg;
use toml_edit::{DocumentMut, Item, Value};

/// One `--set key.path=value`, parsed.
#[derive(Clone, Debug)]
pub struct Override {
    /// The key path as written.
    pub key: String,
    /// The value: TOML (`40`, `[1, 2, 3]`, `"a.vdb"`, `true`), or a bare word taken as a string.
    pub value: Value,
    /// `key=value` as given, for messages.
    pub text: String,
}

impl Override {
    /// Parse `key.path=value`.
    pub fn parse(text: &str) -> Result<Override, String> {
        let (key, raw) = text
            .split_once('=')
            .ok_or_else(|| format!("--set `{text}`: expected key.path=value"))?;
        let key = key.trim();
        parse_key_path(key).map_err(|e| format!("--set `{text}`: {e}"))?;
        let raw = raw.trim();
        if raw.is_empty() {
            return Err(format!("--set `{text}`: no value after `=`"));
        }
        let value = match raw.parse::<Value>() {
            Ok(v) => v,
            // A bare word (`path`, `smoke.vdb`) is a string.
            Err(_) => Value::from(raw),
        };
        Ok(Override {
            key: key.to_string(),
            value,
            text: text.to_string(),
        })
    }
}

/// Parse a key path strictly (every segment non-empty, indices whole numbers).
pub(super) fn parse_key_path(path: &str) -> Result<Vec<Seg>, String> {
    let bad = |why: &str| Err(format!("bad key path `{path}`: {why}"));
    if path.is_empty() {
        return bad("empty");
    }
    let mut out = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(b) => (&part[..b], &part[b..]),
            None => (part, ""),
        };
        if name.is_empty() && (out.is_empty() || rest.is_empty()) {
            return bad("an empty key");
        }
        if !name.is_empty() {
            if !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return bad("keys are letters, digits, `_` and `-`");
            }
            out.push(Seg::Key(name.to_string()));
        }
        while !rest.is_empty() {
            let Some(inner) = rest.strip_prefix('[') else {
                return bad("expected `[index]`");
            };
            let Some(e) = inner.find(']') else {
                return bad("an unclosed `[`");
            };
            let Ok(i) = inner[..e].parse::<usize>() else {
                return bad("an index must be a whole number ≥ 0");
            };
            out.push(Seg::Index(i));
            rest = &inner[e + 1..];
        }
    }
    Ok(out)
}

fn describe(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
        match seg {
            Seg::Key(k) if s.is_empty() => s.push_str(k),
            Seg::Key(k) => {
                s.push('.');
                s.push_str(k)
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// The item at `path` in `doc`, if it exists.
pub fn get<'a>(doc: &'a DocumentMut, path: &str) -> Option<&'a Item> {
    let mut item = doc.as_item();
    for seg in parse_key_path(path).ok()? {
        item = match seg {
            Seg::Key(k) => item.get(k.as_str())?,
            Seg::Index(i) => item.get(i)?,
        };
    }
    (!item.is_none()).then_some(item)
}

/// Set the value at `path` in `doc`, creating missing tables on the way (new tables go at the
/// end of the document, so the file's own lines keep their numbers). Whether the key is one the
/// scene format knows is left to reading the document; here only the shape is checked: a key
/// inside a value that is not a table, an index past the end of an array.
pub fn set(doc: &mut DocumentMut, path: &str, new: Value) -> Result<(), String> {
    let segs = parse_key_path(path)?;
    let mut item = doc.as_item_mut();
    for (n, seg) in segs.iter().enumerate() {
        let here = describe(&segs[..n]);
        match seg {
            Seg::Key(k) => {
                let is_table = item.is_table() || item.is_inline_table();
                if !is_table {
                    return Err(format!("`{here}` is not a table, so it has no key `{k}`"));
                }
                if item.get(k.as_str()).is_none() && n + 1 < segs.len() {
                    let fresh = match (&segs[n + 1], item.is_table()) {
                        (Seg::Index(_), _) => {
                            return Err(format!("`{}` does not exist", describe(&segs[..=n])))
                        }
                        (Seg::Key(_), true) => {
                            let mut t = toml_edit::Table::new();
                            t.set_implicit(true);
                            Item::Table(t)
                        }
                        (Seg::Key(_), false) => Item::Value(Value::InlineTable(Default::default())),
                    };
                    match item {
                        Item::Table(t) => {
                            t.insert(k, fresh);
                        }
                        Item::Value(Value::InlineTable(t)) => {
                            if let Item::Value(v) = fresh {
                                t.insert(k.as_str(), v);
                            }
                        }
                        _ => {}
                    }
                }
                item = match item.get_mut(k.as_str()) {
                    Some(i) => i,
                    None => return Err(format!("`{here}` is not a table")),
                };
            }
            Seg::Index(i) => {
                let len = match &*item {
                    Item::ArrayOfTables(a) => a.len(),
                    Item::Value(Value::Array(a)) => a.len(),
                    _ => return Err(format!("`{here}` is not an array")),
                };
                if *i >= len {
                    return Err(format!(
                        "`{here}` has {len} entr{}, so there is no `{here}[{i}]`",
                        if len == 1 { "y" } else { "ies" }
                    ));
                }
                item = match item.get_mut(*i) {
                    Some(x) => x,
                    None => return Err(format!("`{here}` is not an array")),
                };
            }
        }
    }
    match item {
        Item::Value(old) => {
            let decor = old.decor().clone();
            *old = new;
            *old.decor_mut() = decor;
            Ok(())
        }
        Item::None => {
            *item = Item::Value(new);
            Ok(())
        }
        Item::Table(_) | Item::ArrayOfTables(_) => Err(format!(
            "`{path}` is a table; set a key inside it (e.g. `{path}.KEY=value`)"
        )),
    }
}

/// Whether an error about `key` concerns the value set at `set` (the key itself, below it, or
/// the table that holds it).
pub fn concerns(key: &str, set: &str) -> bool {
    let below =
        |a: &str, b: &str| a == b || a.strip_prefix(b).is_some_and(|r| r.starts_with(['.', '[']));
    below(key, set) || (!key.is_empty() && below(set, key))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_values_at_key_paths() {
        let text = "[camera]\ntype = \"perspective\" # the camera\nposition = [0, 1, 5]\n\n[[light]]\ntype = \"point\"\n";
        let mut doc: DocumentMut = text.parse().unwrap();
        set(&mut doc, "camera.position[1]", Value::from(2.5)).unwrap();
        set(&mut doc, "camera.fov", Value::from(30)).unwrap();
        set(&mut doc, "light[0].position", "[1, 2, 3]".parse().unwrap()).unwrap();
        set(&mut doc, "film.resolution", "[64, 32]".parse().unwrap()).unwrap();
        let out = doc.to_string();
        assert!(out.contains("position = [0, 2.5, 5]"), "{out}");
        assert!(out.contains("fov = 30"), "{out}");
        assert!(out.contains("position = [1, 2, 3]"), "{out}");
        assert!(out.contains("[film]\nresolution = [64, 32]"), "{out}");
        // The file's lines keep their numbers.
        assert!(out.starts_with("[camera]\ntype = \"perspective\" # the camera\n"));
        for (path, want) in [
            ("light[3].position", "has 1 entry"),
            ("camera.type.x", "not a table"),
            ("camera", "is a table"),
            ("camera.fov[0]", "not an array"),
            ("a..b", "empty key"),
            ("a[x]", "whole number"),
        ] {
            let e = set(&mut doc, path, Value::from(1)).unwrap_err();
            assert!(e.contains(want), "{path}: {e}");
        }
    }

    #[test]
    fn parses_assignments() {
        let o = Override::parse("camera.fov=40").unwrap();
        assert_eq!(
            (o.key.as_str(), o.value.as_integer()),
            ("camera.fov", Some(40))
        );
        let o = Override::parse("integrator.type=path").unwrap();
        assert_eq!(o.value.as_str(), Some("path"));
        let o = Override::parse("grids.d.file=\"a b.vdb\"").unwrap();
        assert_eq!(o.value.as_str(), Some("a b.vdb"));
        assert!(Override::parse("camera.fov").is_err());
        assert!(Override::parse("camera.fov=").is_err());
        assert!(concerns("camera.fov", "camera.fov"));
        assert!(concerns("camera.position[1]", "camera.position"));
        assert!(concerns("camera", "camera.fov"));
        assert!(!concerns("camera.fovx", "camera.fov"));
    }
}
