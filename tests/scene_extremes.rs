//! Every number of every bundled TOML scene set, one at a time, to extreme values (±1e308, 0,
//! 1e-308, inf): the scene must load (parse → validate → build) or be refused with an error,
//! never panic. A deterministic sweep in the spirit of the `scene_parse` fuzz target, cheap
//! enough for the suite (every `resolution` is first set to 8 per axis): grids and the film are
//! built under a 16 MiB budget, so huge bakes and
//! films are refused by the budget instead of being allocated.

use brume::scene::{load_str_with, LoadOptions};
use std::path::{Path, PathBuf};

#[path = "common/literals.rs"]
mod literals;
use literals::numbers;

const EXTREMES: [&str; 5] = ["1e308", "-1e308", "0", "1e-308", "inf"];

fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            toml_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}

/// The scene with every `resolution` (film and bakes) at 8 per axis, so a load is cheap.
fn shrink(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find("resolution = [") {
        let (head, tail) = rest.split_at(i + "resolution = [".len());
        out += head;
        let end = tail.find(']').unwrap();
        let n = tail[..end].split(',').count();
        out += &vec!["8"; n].join(", ");
        rest = &tail[end..];
    }
    out + rest
}

#[test]
fn every_number_of_the_bundled_scenes_at_extremes_loads_or_is_refused() {
    let mut files = Vec::new();
    toml_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"),
        &mut files,
    );
    files.sort();
    let opts = LoadOptions {
        max_memory: Some(16 << 20),
        sanitize: false,
    };
    let (mut runs, mut refused) = (0usize, 0usize);
    for f in &files {
        let text = shrink(&std::fs::read_to_string(f).unwrap());
        for (a, b) in numbers(&text) {
            for x in EXTREMES {
                let mutated = format!("{}{x}{}", &text[..a], &text[b..]);
                let r = std::panic::catch_unwind(|| load_str_with(&mutated, f, &opts).is_err());
                match r {
                    Ok(err) => refused += usize::from(err),
                    Err(_) => panic!("{}: `{}` set to {x} panics", f.display(), &text[a..b]),
                }
                runs += 1;
            }
        }
    }
    eprintln!(
        "{runs} mutated scenes from {} files, {refused} refused",
        files.len()
    );
    assert!(runs > 500, "{runs}");
}
