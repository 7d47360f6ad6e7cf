//! Farm plans: the tasks that render a frame range in parts and merge each frame — one render
//! task per frame × tile × part (`brume render SCENE [--frames F] --spp N [--crop TILE]
//! --samples A..B --part P`; [`tile_window`] cuts the frame into tiles, [`part_range`] the
//! samples into parts) and one merge task per frame depending on all of that frame's render
//! tasks — written for Slurm ([`slurm`]: a
//! job array and dependent merges), as JSON for any other manager ([`json`]), or as a shell
//! script that runs them in sequence ([`shell`]).
//!
//! Every path in a plan is absolute: the plan assumes a file system shared by all nodes under
//! the same paths, the same brume build on every node, and inputs that do not change while it
//! runs ([`Plan::assumptions`]).
//!
//! Quoting: every value a script holds goes through [`shell_quote`] (a word, inert whatever it
//! contains) or [`comment`] (a `#` line that nothing can end early), and [`plan`] refuses
//! control characters in every value ([`check_no_control`]) and paths that are not absolute or
//! not UTF-8, so a writer built from these is safe by construction. A flag whose value starts
//! with `-` is written `--flag=value` ([`flag`]), as `brume render` would otherwise read the
//! value as a flag.

pub mod json;
pub mod shell;
pub mod slurm;

use crate::{Error, Result};
use serde::Serialize;
use std::path::PathBuf;

/// What to plan.
#[derive(Clone, Debug, Default)]
pub struct PlanOptions {
    /// The scene file (absolute).
    pub scene: PathBuf,
    /// The scene's name (file names).
    pub name: String,
    /// Frames to render; `None`: the scene's single image (no `--frames` in the commands).
    pub frames: Option<Vec<i64>>,
    /// Parts per frame (per tile, with tiles): sample ranges.
    pub split: u32,
    /// Tiles per frame, columns × rows (`[1, 1]`, or zeros: the whole frame in every task).
    pub tiles: [u32; 2],
    /// The frame's resolution (what the tiles cut).
    pub resolution: [u32; 2],
    /// Samples per pixel of each frame (also the strata layout every part uses).
    pub spp: u32,
    /// The seed (`None`: the scene's, the same on every node).
    pub seed: Option<u64>,
    /// Where parts, frames and logs go (absolute).
    pub out_dir: PathBuf,
    /// The brume binary every node runs (absolute).
    pub brume: PathBuf,
    /// Also write a PNG preview of each frame.
    pub preview: bool,
    /// Threads per render task (`None`: all the cores the task sees).
    pub threads: Option<u32>,
    /// More arguments for every render command (e.g. `--aov depth`).
    pub render_args: Vec<String>,
}

/// A render or a merge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    Render,
    Merge,
}

/// One task of a plan.
#[derive(Clone, Debug, Serialize)]
pub struct Task {
    pub id: String,
    pub kind: TaskKind,
    pub frame: Option<i64>,
    /// The tile a render task renders, `[x0, y0, x1, y1)` in pixels (plans with tiles).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tile: Option<[u32; 4]>,
    /// The command line, one argument per element.
    pub command: Vec<String>,
    /// Files it reads (the scene file and the files it reads; parts for a merge).
    pub inputs: Vec<String>,
    /// Files it writes.
    pub outputs: Vec<String>,
    /// Tasks that must succeed first (by id).
    pub depends_on: Vec<String>,
}

/// A plan: tasks in an order that satisfies their dependencies.
#[derive(Clone, Debug, Serialize)]
pub struct Plan {
    pub scene: String,
    pub frames: Option<Vec<i64>>,
    pub split: u32,
    /// Tiles per frame, columns × rows.
    pub tiles: [u32; 2],
    pub resolution: [u32; 2],
    pub spp: u32,
    pub seed: Option<u64>,
    pub brume_version: String,
    pub out_dir: String,
    pub assumptions: Vec<String>,
    pub tasks: Vec<Task>,
}

/// Samples `[A, B)` of part `i` of `k` of `spp` (even shares, the remainder spread).
pub fn part_range(i: u32, k: u32, spp: u32) -> (u32, u32) {
    let at = |j: u32| (j as u64 * spp as u64 / k as u64) as u32;
    (at(i), at(i + 1))
}

/// Tile `(c, r)` of a `width × height` frame cut into `cols × rows` tiles (even shares, the
/// remainder spread): `[x0, y0, x1, y1)`.
pub fn tile_window(c: u32, r: u32, [cols, rows]: [u32; 2], [width, height]: [u32; 2]) -> [u32; 4] {
    let (x0, x1) = part_range(c, cols, width);
    let (y0, y1) = part_range(r, rows, height);
    [x0, y0, x1, y1]
}

fn path(p: &std::path::Path) -> String {
    p.display().to_string()
}

/// Refuse a value with a control character (a newline would end the `#` comment or the command
/// line a script writes it into; a carriage return or an escape sequence would hide what a
/// script does from whoever reads it): `what` names the value in the error.
pub fn check_no_control(what: &str, value: &str) -> Result<()> {
    match value.chars().find(|c| c.is_control()) {
        Some(c) => Err(Error::Invalid(format!(
            "{what} {value:?} contains a control character (U+{:04X}): farm plans write it into \
             shell scripts; rename it",
            c as u32
        ))),
        None => Ok(()),
    }
}

/// `p` as a plan writes it: absolute, UTF-8 (a lossy conversion would name another file) and
/// free of control characters; `what` names it in the error.
fn plan_path(what: &str, p: &std::path::Path) -> Result<String> {
    let s = p.to_str().ok_or_else(|| {
        Error::Invalid(format!(
            "{what} {:?} is not valid UTF-8: a plan could not name it",
            p.display().to_string()
        ))
    })?;
    if !p.is_absolute() {
        return Err(Error::Invalid(format!(
            "{what} {s:?} is not an absolute path (every node must find it)"
        )));
    }
    check_no_control(what, s)?;
    Ok(s.to_string())
}

/// `flag value` as command words: two words, or `flag=value` when the value starts with `-`
/// (`--frames -2` would read as two flags). `flag` is a long flag (`--name`).
pub fn flag(flag: &str, value: impl Into<String>) -> Vec<String> {
    let value = value.into();
    if value.starts_with('-') {
        vec![format!("{flag}={value}")]
    } else {
        vec![flag.to_string(), value]
    }
}

/// The plan for `opts`; `inputs` are the files the scene reads (the scene file first).
pub fn plan(opts: &PlanOptions, inputs: &[PathBuf]) -> Result<Plan> {
    if opts.split == 0 || opts.split > opts.spp {
        return Err(Error::Invalid(format!(
            "--split {} needs 1 ≤ split ≤ spp ({})",
            opts.split, opts.spp
        )));
    }
    let tiles = [opts.tiles[0].max(1), opts.tiles[1].max(1)];
    let [w, h] = opts.resolution;
    let tiled = tiles != [1, 1];
    if tiled && (tiles[0] > w || tiles[1] > h) {
        return Err(Error::Invalid(format!(
            "--tiles {}x{}: more tiles than pixels across the {w}×{h} frame",
            tiles[0], tiles[1]
        )));
    }
    // `--crop 0,0,1,1` would read as fractions (the whole image).
    if tiled && tile_window(0, 0, tiles, opts.resolution)[2..] == [1, 1] {
        return Err(Error::Invalid(format!(
            "--tiles {}x{}: tiles of one pixel are too small for the {w}×{h} frame",
            tiles[0], tiles[1]
        )));
    }
    let windows: Vec<Option<[u32; 4]>> = if tiled {
        (0..tiles[1])
            .flat_map(|r| (0..tiles[0]).map(move |c| Some(tile_window(c, r, tiles, [w, h]))))
            .collect()
    } else {
        vec![None]
    };
    // Every value the scripts hold: a control character could end a comment or a command.
    // The name first: the default --out-dir holds it.
    check_no_control("scene name", &opts.name)?;
    let brume = plan_path("--brume", &opts.brume)?;
    let scene = plan_path("scene file", &opts.scene)?;
    let out_dir = plan_path("--out-dir", &opts.out_dir)?;
    for a in &opts.render_args {
        check_no_control("render argument", a)?;
    }
    let frames: Vec<Option<i64>> = match &opts.frames {
        Some(f) => f.iter().map(|&f| Some(f)).collect(),
        None => vec![None],
    };
    let stem = |f: Option<i64>| match f {
        Some(f) => format!("{}.{f:04}", opts.name),
        None => opts.name.clone(),
    };
    let inputs: Vec<String> = inputs.iter().map(|p| path(p)).collect();
    let mut tasks = Vec::new();
    for &frame in &frames {
        let mut parts = Vec::new();
        let mut ids = Vec::new();
        for (k, &tile) in windows.iter().enumerate() {
            // `.tNNN` names the tile (plans with tiles).
            let t = if tiled {
                format!(".t{k:03}")
            } else {
                String::new()
            };
            for i in 0..opts.split {
                let (a, b) = part_range(i, opts.split, opts.spp);
                let part = opts
                    .out_dir
                    .join("parts")
                    .join(format!("{}{t}.p{i:03}.brpart", stem(frame)));
                let mut command = vec![brume.clone(), "render".into(), scene.clone()];
                if let Some(f) = frame {
                    command.extend(flag("--frames", f.to_string()));
                }
                command.extend(flag("--spp", opts.spp.to_string()));
                if let Some(s) = opts.seed {
                    command.extend(flag("--seed", s.to_string()));
                }
                if let Some(t) = opts.threads {
                    command.extend(flag("--threads", t.to_string()));
                }
                command.extend(opts.render_args.iter().cloned());
                if let Some([x0, y0, x1, y1]) = tile {
                    command.extend(flag("--crop", format!("{x0},{y0},{x1},{y1}")));
                }
                command.extend(flag("--samples", format!("{a}..{b}")));
                command.extend(flag("--part", path(&part)));
                command.push("--quiet".into());
                let id = format!("render-{}{}-p{i:03}", stem(frame), t.replace('.', "-"));
                tasks.push(Task {
                    id: id.clone(),
                    kind: TaskKind::Render,
                    frame,
                    tile,
                    command,
                    inputs: inputs.clone(),
                    outputs: vec![path(&part)],
                    depends_on: Vec::new(),
                });
                parts.push(path(&part));
                ids.push(id);
            }
        }
        let exr = opts
            .out_dir
            .join("frames")
            .join(format!("{}.exr", stem(frame)));
        // The parts and the outputs are absolute: none starts with `-`.
        let mut command = vec![brume.clone(), "merge".into()];
        command.extend(parts.iter().cloned());
        command.extend(["-o".into(), path(&exr)]);
        let mut outputs = vec![path(&exr)];
        if opts.preview {
            let png = exr.with_extension("png");
            command.extend(flag("--preview", path(&png)));
            outputs.push(path(&png));
        }
        tasks.push(Task {
            id: format!("merge-{}", stem(frame)),
            kind: TaskKind::Merge,
            frame,
            tile: None,
            command,
            inputs: parts,
            outputs,
            depends_on: ids,
        });
    }
    Ok(Plan {
        scene,
        frames: opts.frames.clone(),
        split: opts.split,
        tiles,
        resolution: opts.resolution,
        spp: opts.spp,
        seed: opts.seed,
        brume_version: env!("CARGO_PKG_VERSION").into(),
        out_dir,
        assumptions: vec![
            "every path in this plan is on a file system shared by all nodes, under the same \
             absolute path"
                .into(),
            format!(
                "every node runs the same brume build ({} {}); a merge refuses parts from another \
                 version",
                brume,
                env!("CARGO_PKG_VERSION")
            ),
            "the scene and the files it reads do not change while the plan runs (each part \
             records their content hashes; a merge refuses parts that disagree)"
                .into(),
            "a frame's image is bit-identical to `brume render --spp N` on one machine; the \
             thread count per task, the tiles and the split do not matter"
                .into(),
        ],
        tasks,
    })
}

/// `s` as one inert shell word: bare when it holds only safe characters, else single-quoted
/// (nothing inside is special to the shell). The result never holds a control character: a
/// string with one (which [`plan`] refuses) is written in bash's `$'…'` form with the control
/// characters escaped, so no value can break a script's line structure (a comment, a here-doc).
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c))
    {
        s.to_string()
    } else if !s.chars().any(|c| c.is_control()) {
        format!("'{}'", s.replace('\'', r"'\''"))
    } else {
        let mut q = String::from("$'");
        for c in s.chars() {
            match c {
                '\\' => q += r"\\",
                '\'' => q += r"\'",
                // Its UTF-8 bytes as `\xHH` (whatever the locale).
                c if c.is_control() => {
                    let mut b = [0; 4];
                    for byte in c.encode_utf8(&mut b).bytes() {
                        q += &format!("\\x{byte:02x}");
                    }
                }
                c => q.push(c),
            }
        }
        q + "'"
    }
}

/// A `#` comment line (with its newline) that shows `text`: control characters are escaped, so
/// nothing in `text` can end the comment and start a command.
pub fn comment(text: &str) -> String {
    let mut s = String::from("# ");
    for c in text.chars() {
        if c.is_control() {
            s.extend(c.escape_default());
        } else {
            s.push(c);
        }
    }
    s + "\n"
}

/// A command line for a POSIX shell.
pub fn shell_command(words: &[String]) -> String {
    words
        .iter()
        .map(|w| shell_quote(w))
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_tile_the_samples() {
        for (k, spp) in [(1, 1), (4, 64), (7, 50), (3, 3), (16, 1000)] {
            let mut at = 0;
            for i in 0..k {
                let (a, b) = part_range(i, k, spp);
                assert_eq!(a, at);
                assert!(b > a);
                at = b;
            }
            assert_eq!(at, spp);
        }
    }

    #[test]
    fn tiles_cover_the_frame_once() {
        for (tiles, res) in [([2, 2], [9, 7]), ([3, 1], [10, 4]), ([4, 5], [4, 5])] {
            let mut hits = vec![0; (res[0] * res[1]) as usize];
            for r in 0..tiles[1] {
                for c in 0..tiles[0] {
                    let w = tile_window(c, r, tiles, res);
                    assert!(w[0] < w[2] && w[1] < w[3], "{w:?}");
                    for y in w[1]..w[3] {
                        for x in w[0]..w[2] {
                            hits[(y * res[0] + x) as usize] += 1;
                        }
                    }
                }
            }
            assert!(hits.iter().all(|&h| h == 1), "{tiles:?} {res:?}");
        }
    }

    #[test]
    fn quoting() {
        assert_eq!(shell_quote("a/b.toml"), "a/b.toml");
        assert_eq!(shell_quote("it's here"), r"'it'\''s here'");
        assert_eq!(shell_quote(""), "''");
        assert_eq!(shell_quote("a\nb'c\\"), r"$'a\x0ab\'c\\'");
        assert_eq!(comment("a\nrm x"), "# a\\nrm x\n");
        assert_eq!(flag("--frames", "-2"), ["--frames=-2"]);
        assert_eq!(flag("--frames", "2"), ["--frames", "2"]);
    }

    /// Every quoted word reads back as itself in bash, and runs nothing.
    #[test]
    fn quoted_words_round_trip_through_bash() {
        let words = [
            "plain",
            "sp ace",
            "it's",
            "\"dq\" $(echo PWNED) `echo PWNED` ${HOME} \\ ! * ? [a] ~ # ; & | < >",
            "'; echo PWNED; '",
            "\"; echo PWNED; \"",
            "new\nline\ttab\r\u{1b}[0m\u{85}",
            "-x",
            "%A_%a",
            "",
        ];
        let script: String = words
            .iter()
            .map(|w| format!("printf '%s\\0' {}\n", shell_quote(w)))
            .collect();
        assert!(!script.contains('\r'));
        let out = match std::process::Command::new("bash")
            .args(["-c", &script])
            .output()
        {
            Ok(o) => o,
            Err(_) => return, // no bash here: the writers' scripts are bash scripts.
        };
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let got: Vec<String> = String::from_utf8(out.stdout)
            .unwrap()
            .split_terminator('\0')
            .map(String::from)
            .collect();
        assert_eq!(got, words);
    }

    #[test]
    fn control_characters_and_relative_paths_are_refused() {
        let ok = PlanOptions {
            scene: "/s/scene.toml".into(),
            name: "smoke".into(),
            split: 1,
            spp: 1,
            resolution: [4, 4],
            out_dir: "/s/farm".into(),
            brume: "/s/brume".into(),
            ..Default::default()
        };
        assert!(plan(&ok, &[]).is_ok());
        let bad = |f: &dyn Fn(&mut PlanOptions)| {
            let mut o = ok.clone();
            f(&mut o);
            plan(&o, &[]).unwrap_err().to_string()
        };
        let e = bad(&|o| o.name = "a\nb".into());
        assert!(
            e.contains("scene name \"a\\nb\"") && e.contains("control character"),
            "{e}"
        );
        let e = bad(&|o| o.out_dir = "/s/x\ry".into());
        assert!(e.contains("--out-dir") && e.contains("U+000D"), "{e}");
        let e = bad(&|o| o.brume = "brume".into());
        assert!(e.contains("--brume") && e.contains("absolute"), "{e}");
        let e = bad(&|o| o.render_args = vec!["--aov".into(), "d\x1b".into()]);
        assert!(e.contains("render argument"), "{e}");
    }
}
