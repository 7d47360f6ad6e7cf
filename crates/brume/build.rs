//! The build's identity, recorded in checkpoints and part files (and the EXR's `brume/build`):
//! images are bit-identical only within one build, so `brume merge` refuses parts of two builds
//! and `--resume` a checkpoint of another build.
//!
//! `BRUME_BUILD_ID` is a 64-bit hash (16 hex digits) of what decides the compiled code: the
//! renderer library's sources (`crates/brume/src/`), its `Cargo.toml`, the workspace's `Cargo.lock`
//! (the dependencies' versions), this file, the
//! compiler (`rustc -vV`), the target, profile, optimisation level, `RUSTFLAGS`, target features
//! and enabled cargo features. Two builds of the same sources with the same toolchain and flags
//! get the same identity (a farm may build brume on every node); any change to them gives another.
//! `BRUME_BUILD_COMMIT` is the git commit (with `-dirty` when the sources differ from it), or
//! empty outside a git checkout: a label for people, not part of the identity.

use std::path::{Path, PathBuf};
use std::process::Command;

/// FNV-1a, 64-bit, fed in pieces.
struct Fnv(u64);

impl Fnv {
    fn feed(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ *b as u64).wrapping_mul(0x0100_0000_01b3);
        }
        // A separator, so pieces cannot run into each other.
        self.0 = (self.0 ^ 0xff).wrapping_mul(0x0100_0000_01b3);
    }
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            files_under(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let o = Command::new("git")
        .args(args)
        .current_dir(dir)
        .output()
        .ok()?;
    o.status
        .success()
        .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into()));
    let mut files = Vec::new();
    files_under(&root.join("src"), &mut files);
    for f in ["Cargo.toml", "../../Cargo.lock", "build.rs"] {
        files.push(root.join(f));
    }
    files.sort();
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap_or(f);
        h.feed(rel.to_string_lossy().as_bytes());
        h.feed(&std::fs::read(f).unwrap_or_default());
    }
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = Command::new(&rustc)
        .arg("-vV")
        .output()
        .map(|o| o.stdout)
        .unwrap_or_default();
    h.feed(&version);
    let mut env: Vec<(String, String)> = std::env::vars()
        .filter(|(k, _)| {
            k.starts_with("CARGO_FEATURE_")
                || [
                    "TARGET",
                    "PROFILE",
                    "OPT_LEVEL",
                    "DEBUG",
                    "CARGO_ENCODED_RUSTFLAGS",
                    "CARGO_CFG_TARGET_FEATURE",
                ]
                .contains(&k.as_str())
        })
        .collect();
    env.sort();
    for (k, v) in &env {
        h.feed(k.as_bytes());
        h.feed(v.as_bytes());
    }
    println!("cargo:rustc-env=BRUME_BUILD_ID={:016x}", h.0);

    // The commit, as a label.
    let commit = git(&root, &["rev-parse", "--short=12", "HEAD"])
        .map(|c| {
            let dirty = git(
                &root,
                &[
                    "status",
                    "--porcelain",
                    "--",
                    "src",
                    "Cargo.toml",
                    "../../Cargo.lock",
                    "build.rs",
                ],
            )
            .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{c}-dirty")
            } else {
                c
            }
        })
        .unwrap_or_default();
    println!("cargo:rustc-env=BRUME_BUILD_COMMIT={commit}");

    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
    println!("cargo:rerun-if-changed=../../Cargo.lock");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=RUSTFLAGS");
    println!("cargo:rerun-if-env-changed=CARGO_ENCODED_RUSTFLAGS");
    // A new commit renews the label.
    if let Some(log) = git(&root, &["rev-parse", "--git-path", "logs/HEAD"]) {
        let log = root.join(log);
        if log.exists() {
            println!("cargo:rerun-if-changed={}", log.display());
        }
    }
}
