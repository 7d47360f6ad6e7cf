//! Checks on `brume render`'s outputs before any work is done: the format matches the file
//! name, no output is an input or the other output, and each output's folder is writable.
//!
//! Where outputs go: a relative path — from `-o`/`--preview` or from the scene's
//! `render.output`/`render.preview` (or pbrt's `Film "filename"`) — is relative to the current
//! folder; inputs (grids, transfer functions, maps, includes) are relative to the scene file.

use anyhow::{bail, Result};
use std::path::{Component, Path, PathBuf};

/// Most files followed when collecting a scene's inputs (pbrt includes of includes).
const MAX_INPUT_FILES: usize = 4096;

/// `path` made absolute (against the current folder) with `.` and `..` removed lexically, so
/// two spellings of one not-yet-existing file compare equal.
pub fn normalized(path: &Path) -> PathBuf {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    // An existing file (or folder) is compared through its real path (symbolic links).
    std::fs::canonicalize(&out).unwrap_or(out)
}

/// Whether `path` has the extension `ext` (case-insensitive).
fn has_ext(path: &Path, ext: &str) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// Files the scene file names (every string value of a TOML scene, every quoted string of a
/// pbrt scene and of the pbrt files it includes) that exist, resolved against the naming
/// file's folder, plus the scene file itself.
pub fn input_files(scene_file: &Path) -> Vec<PathBuf> {
    let mut out = vec![normalized(scene_file)];
    let mut queue = vec![scene_file.to_path_buf()];
    while let Some(file) = queue.pop() {
        if out.len() >= MAX_INPUT_FILES {
            break;
        }
        let Ok(text) = std::fs::read_to_string(&file) else {
            continue;
        };
        let dir = file.parent().unwrap_or(Path::new("")).to_path_buf();
        let strings: Vec<String> = if has_ext(&file, "pbrt") {
            text.split('"')
                .skip(1)
                .step_by(2)
                .map(str::to_string)
                .collect()
        } else {
            let mut v = Vec::new();
            if let Ok(value) = text.parse::<toml::Table>() {
                collect_strings(&toml::Value::Table(value), &mut v);
            }
            v
        };
        for s in strings {
            if s.is_empty() || s.len() > 4096 {
                continue;
            }
            let p = dir.join(&s);
            if p.is_file() {
                let n = normalized(&p);
                if !out.contains(&n) {
                    out.push(n);
                    if has_ext(&p, "pbrt") {
                        queue.push(p);
                    }
                }
            }
        }
    }
    out
}

fn collect_strings(v: &toml::Value, out: &mut Vec<String>) {
    match v {
        toml::Value::String(s) => out.push(s.clone()),
        toml::Value::Array(a) => a.iter().for_each(|x| collect_strings(x, out)),
        toml::Value::Table(t) => t.values().for_each(|x| collect_strings(x, out)),
        _ => {}
    }
}

/// Refuse outputs that would destroy an input or each other, or that cannot be written, before
/// rendering. `what` names each output for the messages (`-o`, `--preview`, ...).
pub fn check(scene_file: &Path, outputs: &[(&str, &Path, &str)]) -> Result<()> {
    for (what, path, ext) in outputs {
        if !has_ext(path, ext) {
            bail!(
                "{what} {}: the file is written as {}, so its name must end in .{ext}",
                path.display(),
                if *ext == "exr" { "OpenEXR" } else { "PNG" }
            );
        }
    }
    let inputs = input_files(scene_file);
    for (i, (what, path, _)) in outputs.iter().enumerate() {
        let n = normalized(path);
        if let Some(input) = inputs.iter().find(|p| **p == n) {
            bail!(
                "{what} {}: that is an input of the scene ({}); choose another output",
                path.display(),
                input.display()
            );
        }
        for (other, opath, _) in &outputs[..i] {
            if normalized(opath) == n {
                bail!(
                    "{what} {} is the same file as {other}; choose two different files",
                    path.display()
                );
            }
        }
        writable(what, path)?;
    }
    Ok(())
}

/// Whether a file can be created next to `path` (in its folder, or in the nearest existing
/// folder above a missing one): tried with a probe file, removed at once.
fn writable(what: &str, path: &Path) -> Result<()> {
    if path.is_dir() {
        bail!("{what} {}: is a folder, not a file", path.display());
    }
    let mut dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
    while !dir.as_os_str().is_empty() && !dir.exists() {
        dir = dir.parent().unwrap_or(Path::new("")).to_path_buf();
    }
    let shown = if dir.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        dir.clone()
    };
    if !shown.is_dir() {
        bail!(
            "{what} {}: {} is not a folder",
            path.display(),
            shown.display()
        );
    }
    let probe = shown.join(format!(".brume-write-test.{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => bail!(
            "{what} {}: cannot write in {}: {e}",
            path.display(),
            shown.display()
        ),
    }
}
