//! Peak memory against `--max-memory` (issue 17): for each input that used to allocate far beyond
//! the budget, a child `brume render` under the budget reports its peak resident set (`VmHWM`,
//! printed when `BRUME_PEAK_RSS` is set), which must stay within the budget plus [`SLACK`] — the
//! binary, thread stacks and allocator overhead, which no budget can count. Every child is
//! killed after a bound, so a hang fails instead of stalling the suite.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// What the process holds beyond the budget: code, stacks, the allocator's slack.
const SLACK: u64 = 16 << 20;

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brume-peak-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `brume ARGS` in `dir` (through `sh -c` with `prefix` when given, e.g. a `ulimit`), with its
/// peak RSS in bytes; killed after 120 s.
fn run(dir: &Path, prefix: Option<&str>, args: &[&str]) -> (Output, u64) {
    let exe = env!("CARGO_BIN_EXE_brume");
    let mut cmd = match prefix {
        Some(p) => {
            let mut c = Command::new("sh");
            c.arg("-c")
                .arg(format!("{p}; exec \"$0\" \"$@\""))
                .arg(exe)
                .args(args);
            c
        }
        None => {
            let mut c = Command::new(exe);
            c.args(args);
            c
        }
    };
    let mut child = cmd
        .current_dir(dir)
        .env("BRUME_PEAK_RSS", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!(
                "brume {}: still running after 120 s (killed)",
                args.join(" ")
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let kib: u64 = err
        .lines()
        .find_map(|l| l.strip_prefix("peak RSS: "))
        .and_then(|v| v.trim_end_matches(" kB").trim().parse().ok())
        .unwrap_or_else(|| panic!("no peak RSS in: {err}"));
    (out, kib * 1024)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn within(case: &str, peak: u64, budget: u64) {
    eprintln!(
        "{case}: peak RSS {:.1} MiB, budget {:.1} MiB (+ {} MiB slack)",
        peak as f64 / 1048576.0,
        budget as f64 / 1048576.0,
        SLACK >> 20
    );
    assert!(
        peak <= budget + SLACK,
        "{case}: peak RSS {peak} bytes > budget {budget} + {SLACK}"
    );
}

fn refused(o: &Output, needle: &str) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains(needle) && !e.contains("panicked"), "{e}");
}

const CAMERA: &str = "[render]\nspp = 1\n[camera]\ntype = \"perspective\"\nposition = [0, 0, 4]\n\
                      look_at = [0, 0, 0]\nfov = 40\n[film]\nresolution = [4, 4]\n";

fn vdb_scene() -> String {
    format!(
        "{CAMERA}[grids.g]\ntype = \"vdb\"\nfile = \"g.vdb\"\n\
         [[medium]]\ntype = \"grid\"\ndensity = \"g\"\nsigma_a = 1\nsigma_s = 0\n"
    )
}

/// A `.vdb` file with one float grid `g` of `nodes` empty 32³ internal nodes (each: origin, two
/// 4096-byte masks, one metadata byte, no values); its record claims `claim` bytes when given
/// (past the data: the rest of the file is a hole).
fn vdb_of_empty_nodes(nodes: usize, claim: Option<u64>) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend([0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0]);
    b.extend(224u32.to_le_bytes());
    b.extend(10u32.to_le_bytes());
    b.extend(0u32.to_le_bytes());
    b.push(1);
    b.extend([b'0'; 36]);
    let string = |b: &mut Vec<u8>, s: &[u8]| {
        b.extend((s.len() as u32).to_le_bytes());
        b.extend(s);
    };
    b.extend(0u32.to_le_bytes());
    b.extend(1i32.to_le_bytes());
    string(&mut b, b"g");
    string(&mut b, b"Tree_float_5_4_3");
    string(&mut b, b"");
    let mut r = Vec::new();
    r.extend(2u32.to_le_bytes()); // ACTIVE_MASK: a node stores its active values only
    r.extend(0u32.to_le_bytes());
    string(&mut r, b"UniformScaleMap");
    for v in [
        1.0f64, 1., 1., 1., 1., 1., 1., 1., 1., 1., 1., 1., 0.5, 0.5, 0.5,
    ] {
        r.extend(v.to_le_bytes());
    }
    r.extend(1i32.to_le_bytes());
    r.extend(0f32.to_le_bytes());
    r.extend(0u32.to_le_bytes());
    r.extend((nodes as u32).to_le_bytes());
    for i in 0..nodes {
        for o in [(i as i32) * 4096, 0, 0] {
            r.extend(o.to_le_bytes());
        }
        r.resize(r.len() + 2 * 4096 + 1, 0);
    }
    let grid_pos = (b.len() + 24) as u64;
    let block = grid_pos + r.len() as u64;
    for p in [grid_pos, block, claim.unwrap_or(block)] {
        b.extend(p.to_le_bytes());
    }
    b.extend(r);
    b
}

#[test]
fn vdb_record_claiming_gigabytes_is_refused_before_it_is_read() {
    let d = tmpdir("record");
    std::fs::write(d.join("s.toml"), vdb_scene()).unwrap();
    // A sparse file: 8 KiB of data, 4 GiB long.
    let f = std::fs::File::create(d.join("g.vdb")).unwrap();
    let claim = 4u64 << 30;
    std::io::Write::write_all(&mut &f, &vdb_of_empty_nodes(1, Some(claim))).unwrap();
    f.set_len(claim + 16).unwrap();
    drop(f);
    let (o, peak) = run(
        &d,
        None,
        &["render", "s.toml", "--max-memory", "64M", "-o", "o.exr"],
    );
    refused(&o, "is more than the memory budget");
    within(
        "VDB record claiming 4 GiB, --max-memory 64M",
        peak,
        64 << 20,
    );
}

#[test]
fn vdb_of_empty_internal_nodes_is_refused_before_they_are_held() {
    let d = tmpdir("nodes");
    std::fs::write(d.join("s.toml"), vdb_scene()).unwrap();
    // 3000 empty nodes: 25 MB of file, 3000 × 32768 slots (768 MiB with their child indices).
    std::fs::write(d.join("g.vdb"), vdb_of_empty_nodes(3000, None)).unwrap();
    let (o, peak) = run(
        &d,
        None,
        &["render", "s.toml", "--max-memory", "32M", "-o", "o.exr"],
    );
    refused(&o, "internal nodes of 32³");
    within("25 MB of empty VDB nodes, --max-memory 32M", peak, 32 << 20);
}

/// A pbrt scene with an n³ `uniformgrid` of two-character numbers.
fn pbrt_scene(n: usize) -> String {
    let values: Vec<&str> = (0..n * n * n).map(|i| ["1", "2"][i % 2]).collect();
    format!(
        "Film \"rgb\" \"integer xresolution\" 4 \"integer yresolution\" 4\n\
         Camera \"perspective\" \"float fov\" 40\nWorldBegin\n\
         MakeNamedMedium \"g\" \"string type\" \"uniformgrid\" \"integer nx\" {n} \"integer ny\" {n} \
         \"integer nz\" {n} \"float density\" [{}]\n\
         AttributeBegin\nMediumInterface \"g\" \"\"\nShape \"sphere\" \"float radius\" 10\nAttributeEnd\n",
        values.join(" ")
    )
}

#[test]
fn pbrt_text_is_budgeted_for_what_parsing_holds() {
    let d = tmpdir("pbrt");
    // 100³ samples: 2 MB of text.
    std::fs::write(d.join("s.pbrt"), pbrt_scene(100)).unwrap();
    let args = |b: &'static str| {
        [
            "render",
            "s.pbrt",
            "--spp",
            "1",
            "--max-memory",
            b,
            "-o",
            "o.exr",
        ]
    };
    let (o, peak) = run(&d, None, &args("64M"));
    refused(&o, "the scene text");
    within(
        "2 MB of pbrt text, --max-memory 64M (refused)",
        peak,
        64 << 20,
    );
    let (o, peak) = run(&d, None, &args("200M"));
    assert!(o.status.success(), "{}", stderr(&o));
    within(
        "2 MB of pbrt text, --max-memory 200M (rendered)",
        peak,
        200 << 20,
    );
}

#[test]
fn environment_maps_are_budgeted_before_decoding() {
    let d = tmpdir("env");
    let (w, h) = (1024usize, 512usize);
    let map = brume::film::ExrImage {
        width: w,
        height: h,
        channels: ["R", "G", "B"]
            .iter()
            .map(|c| (c.to_string(), vec![0.25f32; w * h]))
            .collect(),
        attributes: Vec::new(),
    };
    brume::film::write_exr(&map, &d.join("sky.exr")).unwrap();
    let scene = format!(
        "{}[integrator]\ntype = \"path\"\n[[light]]\ntype = \"environment\"\nmap = \"sky.exr\"\n",
        CAMERA
    );
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let args = |b: &'static str| ["render", "s.toml", "--max-memory", b, "-o", "o.exr"];
    // 512 Ki texels: an estimated 48 MiB.
    let (o, peak) = run(&d, None, &args("32M"));
    refused(&o, "the environment map");
    within(
        "1024×512 environment map, --max-memory 32M (refused)",
        peak,
        32 << 20,
    );
    let (o, peak) = run(&d, None, &args("96M"));
    assert!(o.status.success(), "{}", stderr(&o));
    within(
        "1024×512 environment map, --max-memory 96M (rendered)",
        peak,
        96 << 20,
    );
}

#[test]
fn default_budget_follows_the_address_space_limit() {
    let d = tmpdir("ulimit");
    // A 2000×2000 film (about 0.8 GiB of sums and output buffers) fits most machines' RAM but
    // not three quarters of a 1 GiB address space: refused with the limit named, not aborted.
    let scene = format!(
        "{}[[medium]]\ntype = \"homogeneous\"\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\nsigma_a = 1\nsigma_s = 0\n",
        CAMERA.replace("[4, 4]", "[2000, 2000]")
    );
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let (o, peak) = run(
        &d,
        Some("ulimit -v 1048576"),
        &["render", "s.toml", "-o", "o.exr"],
    );
    refused(&o, "the process's memory limit");
    within(
        "2000×2000 film under ulimit -v 1 GiB (refused)",
        peak,
        768 << 20,
    );
}

#[test]
fn the_checkpoint_buffer_counts_towards_the_budget() {
    use brume::grid::budget::{checkpoint_bytes, film_bytes};
    let d = tmpdir("checkpoint");
    let (w, h) = (256u32, 256u32);
    let scene = format!(
        "{}[[medium]]\ntype = \"homogeneous\"\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\nsigma_a = 1\nsigma_s = 0\n",
        CAMERA.replace("[4, 4]", &format!("[{w}, {h}]"))
    );
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let (film, ckpt) = (film_bytes(w, h, false), checkpoint_bytes(w, h));
    // Room for the film and half the checkpoint buffer.
    let tight = film + ckpt / 2;
    let render = |budget: u64, out: &str, checkpoint: bool| {
        let budget = budget.to_string();
        let mut a = vec!["render", "s.toml", "--max-memory", &budget, "-o", out];
        if checkpoint {
            a.extend(["--checkpoint", "0"]);
        }
        run(&d, None, &a)
    };
    let (o, peak) = render(tight, "plain.exr", false);
    assert!(o.status.success(), "{}", stderr(&o));
    within("256×256 film without a checkpoint", peak, tight);
    // With checkpoints the buffer does not fit: refused before rendering, nothing written.
    let (o, peak) = render(tight, "ckpt.exr", true);
    refused(&o, "the checkpoint buffer needs an estimated");
    refused(&o, "raise --max-memory");
    assert!(!d.join("ckpt.exr").exists() && !d.join("ckpt.exr.checkpoint").exists());
    within("256×256 film with a checkpoint (refused)", peak, tight);
    // With room for both, the checkpoint is written and the peak stays within the budget.
    let roomy = film + ckpt + (1 << 20);
    let (o, peak) = render(roomy, "ckpt.exr", true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("ckpt.exr").exists() && d.join("ckpt.exr.checkpoint").exists());
    within("256×256 film with a checkpoint (rendered)", peak, roomy);
}

/// A fresh cgroup child of this process's own memory cgroup, and the name of its limit file:
/// v2 (`memory.max`) when the memory controller is delegated there, else v1
/// (`memory.limit_in_bytes`, e.g. hybrid mode with memory on v1). `Err` says why there is none
/// here (not root, no memory controller, the folder cannot be made). The parent's settings are
/// never changed.
fn cgroup_child(tag: &str) -> Result<(PathBuf, &'static str), String> {
    let own = std::fs::read_to_string("/proc/self/cgroup").map_err(|e| e.to_string())?;
    let name = format!("brume-peak-{}-{tag}", std::process::id());
    let make = |parent: PathBuf, file: &'static str| {
        let child = parent.join(&name);
        std::fs::create_dir(&child).map_err(|e| format!("{}: {e}", child.display()))?;
        Ok((child, file))
    };
    let v2 = (|| {
        let rel = own
            .lines()
            .find_map(|l| l.strip_prefix("0::"))
            .ok_or("this process is in no cgroup v2 hierarchy")?
            .trim()
            .trim_start_matches('/');
        let root = ["/sys/fs/cgroup", "/sys/fs/cgroup/unified"]
            .iter()
            .map(Path::new)
            .find(|r| r.join("cgroup.controllers").exists())
            .ok_or("no cgroup v2 file system under /sys/fs/cgroup")?;
        let parent = root.join(rel);
        let delegated = std::fs::read_to_string(parent.join("cgroup.subtree_control"))
            .map_err(|e| format!("{}: {e}", parent.display()))?;
        if !delegated.split_whitespace().any(|c| c == "memory") {
            return Err(format!(
                "the v2 memory controller is not enabled for children of {} (subtree_control {:?})",
                parent.display(),
                delegated.trim()
            ));
        }
        Ok(parent)
    })();
    let v2_why = match v2 {
        Ok(parent) => return make(parent, "memory.max"),
        Err(why) => why,
    };
    // v1: a line `N:…memory…:/path`.
    let rel = own
        .lines()
        .filter_map(|l| {
            let mut f = l.splitn(3, ':').skip(1);
            f.next().zip(f.next())
        })
        .find(|(controllers, _)| controllers.split(',').any(|c| c == "memory"))
        .map(|(_, path)| path.trim().trim_start_matches('/').to_string())
        .ok_or_else(|| format!("{v2_why}; and no cgroup v1 memory controller"))?;
    let parent = Path::new("/sys/fs/cgroup/memory").join(rel);
    if !parent.join("memory.limit_in_bytes").exists() {
        return Err(format!(
            "{v2_why}; and no {}",
            parent.join("memory.limit_in_bytes").display()
        ));
    }
    make(parent, "memory.limit_in_bytes")
}

#[test]
fn default_budget_follows_a_cgroup_memory_limit() {
    let (cg, limit_file) = match cgroup_child("cgroup") {
        Ok(cg) => cg,
        Err(why) => {
            eprintln!("skipped: cannot run a child under a cgroup memory limit here: {why}");
            return;
        }
    };
    let limit: u64 = 256 << 20;
    let result = std::panic::catch_unwind(|| {
        std::fs::write(cg.join(limit_file), limit.to_string()).unwrap();
        let d = tmpdir("cgroup");
        // A 2000×2000 film (about 0.8 GiB) cannot fit in 256 MiB: refused with the cgroup's
        // limit as the default budget, not killed by the kernel's OOM killer.
        let scene = format!(
            "{}[[medium]]\ntype = \"homogeneous\"\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\nsigma_a = 1\nsigma_s = 0\n",
            CAMERA.replace("[4, 4]", "[2000, 2000]")
        );
        std::fs::write(d.join("s.toml"), scene).unwrap();
        // The shell moves itself into the cgroup, then becomes brume.
        let enter = format!("echo $$ > '{}'", cg.join("cgroup.procs").display());
        let (o, peak) = run(&d, Some(&enter), &["render", "s.toml", "-o", "o.exr"]);
        refused(&o, "the process's memory limit");
        assert!(
            stderr(&o).contains(&format!("({limit} bytes)")),
            "the budget is not the cgroup's limit: {}",
            stderr(&o)
        );
        within(
            "2000×2000 film under a 256 MiB cgroup (refused)",
            peak,
            limit,
        );
        // A 300×300 film fits: rendered under the limit, its peak within it.
        let small = std::fs::read_to_string(d.join("s.toml"))
            .unwrap()
            .replace("[2000, 2000]", "[300, 300]");
        std::fs::write(d.join("small.toml"), small).unwrap();
        let (o, peak) = run(
            &d,
            Some(&enter),
            &["render", "small.toml", "-o", "small.exr"],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(d.join("small.exr").exists());
        within(
            "300×300 film under a 256 MiB cgroup (rendered)",
            peak,
            limit,
        );
    });
    // The child has exited: the cgroup is empty and can go.
    let _ = std::fs::remove_dir(&cg);
    if let Err(p) = result {
        std::panic::resume_unwind(p);
    }
}
