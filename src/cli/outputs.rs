//! Checks on the outputs of `brume render` (`-o`, `--preview`, `--part`), `brume merge` and
//! `brume slice` before any work is done: the format matches the file name, no output is an
//! input (the files the frame actually read, and every file the scene file names) or another
//! output — compared by normalized path and, for existing files, by device and inode — and each
//! output's folder is writable. An output is checked as the file a write reaches
//! ([`brume::film::atomic::target`]: symbolic links followed); a device or FIFO is written in
//! place, so it needs neither the extension nor a writable folder.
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

/// One file compared by identity: its normalized path, and (for an existing file) its device and
/// inode, so a hard link or another spelling of the same file is the same file.
#[derive(Debug)]
struct FileId {
    path: PathBuf,
    #[cfg(unix)]
    inode: Option<(u64, u64)>,
}

impl FileId {
    fn of(path: &Path) -> FileId {
        FileId {
            path: normalized(path),
            #[cfg(unix)]
            inode: {
                use std::os::unix::fs::MetadataExt;
                std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
            },
        }
    }

    fn same(&self, other: &FileId) -> bool {
        #[cfg(unix)]
        if let (Some(a), Some(b)) = (self.inode, other.inode) {
            return a == b;
        }
        self.path == other.path
    }
}

/// Whether `a` and `b` name the same file: the same path once normalized (symbolic links
/// resolved), or, when both exist, the same device and inode (hard links).
pub fn same_file(a: &Path, b: &Path) -> bool {
    FileId::of(a).same(&FileId::of(b))
}

/// What a file written with extension `ext` holds, for messages.
fn format_name(ext: &str) -> &'static str {
    match ext {
        "exr" => "OpenEXR",
        "png" => "PNG",
        "brpart" => "a brume part file",
        _ => "its own format",
    }
}

/// Refuse `brume render`'s outputs when one would destroy an input or another output, or
/// cannot be written, before rendering. The inputs are `read` (the files the frame's scene
/// actually read while it loaded: after `--set` and frame patterns) and every file the scene
/// file names ([`input_files`]). `what` names each output for the messages (`-o`, `--preview`,
/// ...); `ext` is the extension its format needs.
pub fn check(scene_file: &Path, read: &[PathBuf], outputs: &[(&str, &Path, &str)]) -> Result<()> {
    let mut inputs = input_files(scene_file);
    inputs.extend(read.iter().cloned());
    check_files(&inputs, outputs)
}

/// Refuse outputs that would destroy one of `inputs` or each other, or that cannot be written.
///
/// Devices and FIFOs (symbolic links followed) are written in place: they need no extension
/// and no writable folder, and two outputs may both be a character device (`/dev/null`).
/// A symbolic link is checked as the file it leads to, which is what is written.
pub fn check_files(inputs: &[PathBuf], outputs: &[(&str, &Path, &str)]) -> Result<()> {
    let mut targets = Vec::with_capacity(outputs.len());
    for (what, path, ext) in outputs {
        let target =
            brume::film::atomic::target(path).map_err(|e| anyhow::anyhow!("{what} {e}"))?;
        let stream = matches!(target, brume::film::atomic::Target::Stream(_));
        if !stream && !has_ext(path, ext) {
            bail!(
                "{what} {}: the file is written as {}, so its name must end in .{ext}",
                path.display(),
                format_name(ext)
            );
        }
        targets.push((target, stream));
    }
    let inputs: Vec<(FileId, &PathBuf)> = inputs.iter().map(|p| (FileId::of(p), p)).collect();
    let mut ids: Vec<FileId> = Vec::with_capacity(outputs.len());
    for (i, ((what, path, _), (target, stream))) in outputs.iter().zip(&targets).enumerate() {
        let id = FileId::of(target.path());
        if let Some((_, input)) = inputs.iter().find(|(p, _)| p.same(&id)) {
            bail!(
                "{what} {}: that is an input of the scene ({}); choose another output",
                path.display(),
                input.display()
            );
        }
        for (j, (other, _, _)) in outputs[..i].iter().enumerate() {
            let both_devices = is_char_device(target.path()) && is_char_device(targets[j].0.path());
            if !both_devices && ids[j].same(&id) {
                bail!(
                    "{what} {} is the same file as {other}; choose two different files",
                    path.display()
                );
            }
        }
        if !stream {
            writable(what, target.path())?;
        }
        ids.push(id);
    }
    Ok(())
}

/// Whether `path` is a character device (symbolic links followed).
fn is_char_device(path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        std::fs::metadata(path).is_ok_and(|m| m.file_type().is_char_device())
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        false
    }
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
    let probe = shown.join(format!(".brume-write-test.{:016x}", rand::random::<u64>()));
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
