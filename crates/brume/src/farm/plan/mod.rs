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
    let brume = path(&opts.brume);
    let scene = path(&opts.scene);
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
                    command.extend(["--frames".into(), f.to_string()]);
                }
                command.extend(["--spp".into(), opts.spp.to_string()]);
                if let Some(s) = opts.seed {
                    command.extend(["--seed".into(), s.to_string()]);
                }
                if let Some(t) = opts.threads {
                    command.extend(["--threads".into(), t.to_string()]);
                }
                command.extend(opts.render_args.iter().cloned());
                if let Some([x0, y0, x1, y1]) = tile {
                    command.extend(["--crop".into(), format!("{x0},{y0},{x1},{y1}")]);
                }
                command.extend([
                    "--samples".into(),
                    format!("{a}..{b}"),
                    "--part".into(),
                    path(&part),
                    "--quiet".into(),
                ]);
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
        let mut command = vec![brume.clone(), "merge".into()];
        command.extend(parts.iter().cloned());
        command.extend(["-o".into(), path(&exr)]);
        let mut outputs = vec![path(&exr)];
        if opts.preview {
            let png = exr.with_extension("png");
            command.extend(["--preview".into(), path(&png)]);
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
        out_dir: path(&opts.out_dir),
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

/// `s` quoted for a POSIX shell.
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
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
    }
}
