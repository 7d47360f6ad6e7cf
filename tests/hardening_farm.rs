//! Farm plans under hostile input (issue 35): scene paths, scene names, `--out-dir` and `--brume`
//! paths with spaces, quotes, `$(…)`, backticks and `"; cmd; "` are written into the shell and
//! Slurm scripts as inert words — the scripts are run (Slurm's `sbatch` replaced by a stub that
//! keeps each job script, which the test then runs as a node would) and no injected command
//! runs, while every value reaches brume verbatim; control characters are refused in every
//! format; values that start with `-` are passed as `--flag=value`; absurd `--retries` and
//! `--throttle 0` are refused.
//!
//! Every run of the binary or of a script is a child process killed after a bound (a hang fails
//! the test instead of stalling the suite); the bounds are hang detectors, not timing assertions.

mod common;
use common::child::{brume, run_bounded, stderr, stdout, tmpdir};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Kill bound for a plan, a script of a few tiny renders, or an error.
const BOUND: u64 = 120;

/// The command the hostile values try to run (in the script's current folder).
const PWN: &str = "touch PWNED";

/// `brume farm plan SCENE ARGS…` (run in `cwd`).
fn plan(cwd: &Path, scene: &Path, args: &[&std::ffi::OsStr]) -> Output {
    run_bounded(
        brume()
            .args(["farm", "plan"])
            .arg(scene)
            .args(args)
            .current_dir(cwd),
        BOUND,
        "brume farm plan",
    )
}

fn os(s: &str) -> &std::ffi::OsStr {
    s.as_ref()
}

fn ok(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what} failed: {}\nstdout: {}",
        stderr(o),
        stdout(o)
    );
}

/// A failure with a clear message containing every one of `needles`, and no panic.
fn assert_error(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert!(!e.contains("panicked"), "{e}");
    assert!(
        !o.status.success(),
        "expected an error containing {needles:?}"
    );
    for n in needles {
        assert!(e.contains("error: ") && e.contains(n), "{n:?} not in: {e}");
    }
}

/// Every file named `PWNED` under `root` (an injected command ran).
fn pwned(root: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if e.file_name() == "PWNED" {
                found.push(p.clone());
            }
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                stack.push(p);
            }
        }
    }
    found
}

fn assert_not_pwned(root: &Path, what: &str) {
    let p = pwned(root);
    assert!(p.is_empty(), "{what}: an injected command ran: {p:?}");
}

/// `s` as a TOML basic string.
fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out += "\\\"",
            '\\' => out += "\\\\",
            '\n' => out += "\\n",
            '\t' => out += "\\t",
            c if c.is_control() => out += &format!("\\u{:04X}", c as u32),
            c => out.push(c),
        }
    }
    out + "\""
}

/// A tiny emission–absorption scene named `name` (a glowing sphere, 6×6, 2 spp) in `dir/s.toml`.
fn scene(dir: &Path, name: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("s.toml");
    std::fs::write(
        &path,
        format!(
            "name = {}\n[render]\nspp = 2\n[integrator]\ntype = \"emission_absorption\"\n\
             [camera]\ntype = \"perspective\"\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 40\n\
             [film]\nresolution = [6, 6]\n\
             [[medium]]\ntype = \"homogeneous\"\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\n\
             sigma_a = 1.0\nemission = 1.0\n",
            toml_string(name)
        ),
    )
    .unwrap();
    path
}

/// A `brume` reachable under `dir/brume` (a symlink to the test's binary).
fn brume_at(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let link = dir.join("brume");
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_brume"), &link).unwrap();
    link
}

/// Folder and file names an attacker or a careless user picks: quotes of both kinds, `$(…)`,
/// backticks, `"; cmd; "`, `%` (an sbatch filename pattern), spaces, a leading `-`.
fn hostile(tag: &str) -> String {
    format!("-{tag} a'b\"c $({PWN}) `{PWN}` \"; {PWN}; \" '; {PWN}; ' %j %%A")
}

/// A PATH whose `sbatch` keeps each job script (`jobN.sh`, its stdin) and its arguments
/// (`argsN`, NUL-separated) in `jobs/`, and answers job id `470N;cluster` (`--parsable`).
fn fake_slurm(root: &Path) -> (PathBuf, PathBuf) {
    let bin = root.join("fakebin");
    let jobs = root.join("jobs");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::create_dir_all(&jobs).unwrap();
    let sbatch = bin.join("sbatch");
    std::fs::write(
        &sbatch,
        "#!/usr/bin/env bash\nset -eu\nn=$(cat \"$FAKE_SLURM/count\" 2>/dev/null || echo 0)\n\
         echo $((n + 1)) > \"$FAKE_SLURM/count\"\ncat > \"$FAKE_SLURM/job$n.sh\"\n\
         printf '%s\\0' \"$@\" > \"$FAKE_SLURM/args$n\"\necho \"470$n;cluster\"\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&sbatch, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    (PathBuf::from(path), jobs)
}

/// `bash SCRIPT` in `cwd` with `env`.
fn bash(script: &Path, cwd: &Path, env: &[(&str, &std::ffi::OsStr)]) -> Output {
    let mut cmd = Command::new("bash");
    cmd.arg(script).current_dir(cwd);
    for (k, v) in env {
        cmd.env(k, v);
    }
    run_bounded(&mut cmd, BOUND, &format!("bash {}", script.display()))
}

/// The job scripts the stub kept, in submission order, with their sbatch arguments.
fn jobs(dir: &Path) -> Vec<(PathBuf, Vec<String>)> {
    let n: usize = std::fs::read_to_string(dir.join("count"))
        .map(|s| s.trim().parse().unwrap())
        .unwrap_or(0);
    (0..n)
        .map(|i| {
            let args = std::fs::read(dir.join(format!("args{i}"))).unwrap();
            let args = String::from_utf8(args).unwrap();
            let args = args
                .split('\0')
                .filter(|a| !a.is_empty())
                .map(String::from)
                .collect();
            (dir.join(format!("job{i}.sh")), args)
        })
        .collect()
}

/// The array size of `--array=0-N…` in `args` (1 for a merge).
fn array_len(args: &[String]) -> usize {
    args.iter()
        .find_map(|a| a.strip_prefix("--array=0-"))
        .map(|a| a.split('%').next().unwrap().parse::<usize>().unwrap() + 1)
        .unwrap_or(1)
}

/// What [`submit_and_run`] saw: the submission, the jobs it submitted (script, sbatch
/// arguments) and the jobs' failures.
struct Submitted {
    output: Output,
    jobs: Vec<(PathBuf, Vec<String>)>,
    failures: Vec<String>,
}

/// Submit `script` through the stub, then run every job it submitted as Slurm would (each array
/// task with its `SLURM_ARRAY_TASK_ID`, renders before merges), all in `work`.
fn submit_and_run(root: &Path, script: &Path, work: &Path) -> Submitted {
    let (path, jobs_dir) = fake_slurm(root);
    let env = [
        ("PATH", path.as_os_str()),
        ("FAKE_SLURM", jobs_dir.as_os_str()),
    ];
    let output = bash(script, work, &env);
    let jobs = jobs(&jobs_dir);
    let mut failures = Vec::new();
    for (job, args) in &jobs {
        for i in 0..array_len(args) {
            let id = i.to_string();
            let o = bash(
                job,
                work,
                &[("SLURM_ARRAY_TASK_ID", os(&id)), ("PATH", path.as_os_str())],
            );
            if !o.status.success() {
                failures.push(format!("{} task {i}: {}", job.display(), stderr(&o)));
            }
        }
    }
    Submitted {
        output,
        jobs,
        failures,
    }
}

/// Under `root`: the scene named `name` in a hostile folder, a `brume` in another and an empty
/// `work` folder; returns (scene, brume, work).
fn hostile_layout(root: &Path, name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let scene = scene(&root.join(hostile("scene")), name);
    let brume = brume_at(&root.join(hostile("bin")));
    let work = root.join("work");
    std::fs::create_dir_all(&work).unwrap();
    (scene, brume, work)
}

/// `brume farm plan SCENE --frames 1 --split 2 --format FORMAT --out-dir OUT_DIR --brume BRUME
/// EXTRA… --out SCRIPT` (run in `work`).
fn split_plan(
    work: &Path,
    scene: &Path,
    format: &str,
    [out_dir, brume, script]: [&Path; 3],
    extra: &[&std::ffi::OsStr],
) -> Output {
    let mut args = vec![
        os("--frames"),
        os("1"),
        os("--split"),
        os("2"),
        os("--format"),
        os(format),
        os("--out-dir"),
        out_dir.as_os_str(),
        os("--brume"),
        brume.as_os_str(),
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(&[os("--out"), script.as_os_str()]);
    plan(work, scene, &args)
}

#[test]
fn a_shell_plan_with_hostile_names_runs_them_verbatim() {
    let root = tmpdir("shell");
    let name = format!("shot$({PWN}) `{PWN}` '\"; {PWN}; \" %d");
    let (scene, brume, work) = hostile_layout(&root, &name);
    let out_dir = root.join(hostile("out"));
    let script = root.join("plan.sh");
    let o = split_plan(&work, &scene, "shell", [&out_dir, &brume, &script], &[]);
    ok(&o, "farm plan --format shell");
    let ran = bash(&script, &work, &[]);
    assert_not_pwned(&root, "the shell plan");
    ok(&ran, "the shell plan");
    // Every value reached brume as it was given: the frame is where the plan says.
    let frame = out_dir.join("frames").join(format!("{name}.0001.exr"));
    assert!(
        frame.is_file(),
        "{} missing; ran: {}",
        frame.display(),
        stdout(&ran)
    );
    assert!(stdout(&ran).contains(&format!("render-{name}.0001-p001")));
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_slurm_plan_with_hostile_names_submits_and_echoes_them_verbatim() {
    // The issue's cases as given, then everything at once.
    slurm_case("plain", &format!("shot$({PWN})"), &format!("o$({PWN})"));
    slurm_case(
        "all",
        &format!("shot$({PWN}) `{PWN}` '\"; {PWN}; \" %A"),
        &hostile("out"),
    );
}

fn slurm_case(tag: &str, name: &str, out: &str) {
    let root = tmpdir(&format!("slurm-{tag}"));
    let (scene, brume, work) = hostile_layout(&root, name);
    let out_dir = root.join(out);
    let script = root.join("submit.sh");
    let partition = format!("p$({PWN})");
    let o = split_plan(
        &work,
        &scene,
        "slurm",
        [&out_dir, &brume, &script],
        &[os("--partition"), os(&partition)],
    );
    ok(&o, "farm plan --format slurm");
    let Submitted {
        output: submitted,
        jobs,
        failures,
    } = submit_and_run(&root, &script, &work);
    assert_not_pwned(&root, &format!("the Slurm plan ({tag})"));
    ok(&submitted, "the Slurm submission");
    assert!(failures.is_empty(), "{failures:?}");
    // What the submitting host prints: the job ids and the values, verbatim.
    let logs = out_dir.join("logs");
    let printed = stdout(&submitted);
    assert_eq!(
        printed,
        format!(
            "render array 0: 4700 (2 tasks, logs {}/render-4700_N.log)\nmerge-{name}.0001: 4701\n",
            logs.display()
        )
    );
    // sbatch got the values as single words; `%` in a log path is sbatch's `%%`.
    assert_eq!(jobs.len(), 2);
    let pct = |p: &Path| p.display().to_string().replace('%', "%%");
    assert!(
        jobs[0]
            .1
            .contains(&format!("--output={}/render-%A_%a.log", pct(&logs))),
        "{:?}",
        jobs[0].1
    );
    assert!(
        jobs[1].1.contains(&format!(
            "--output={}/merge-{}.0001-%j.log",
            pct(&logs),
            name.replace('%', "%%")
        )),
        "{:?}",
        jobs[1].1
    );
    assert!(jobs[0].1.contains(&format!("--partition=p$({PWN})")));
    assert!(jobs[1]
        .1
        .contains(&"--dependency=afterok:4700_0:4700_1".to_string()));
    // The jobs ran on the "node" with the values verbatim: the frame is where the plan says.
    let frame = out_dir.join("frames").join(format!("{name}.0001.exr"));
    assert!(frame.is_file(), "{} missing", frame.display());
    std::fs::remove_dir_all(&root).ok();
}

/// Plan `scene` in every format with `extra` arguments; where a plan is written, run it (the
/// Slurm one through the stub, its jobs too) and check that nothing injected ran; then check the
/// plan was refused naming `what`.
fn refused_in_every_format(root: &Path, scene: &Path, extra: &[&std::ffi::OsStr], what: &str) {
    let work = root.join("work");
    std::fs::create_dir_all(&work).unwrap();
    for format in ["shell", "slurm", "json"] {
        let script = root.join(format!("plan-{format}"));
        let mut args = vec![
            os("--frames"),
            os("1"),
            os("--format"),
            os(format),
            os("--out"),
            script.as_os_str(),
        ];
        args.extend_from_slice(extra);
        let o = plan(&work, scene, &args);
        if o.status.success() {
            match format {
                "shell" => drop(bash(&script, &work, &[])),
                "slurm" => drop(submit_and_run(root, &script, &work)),
                _ => {}
            }
            assert_not_pwned(root, &format!("{what}, --format {format}"));
        }
        assert_error(&o, &["control character", what]);
        assert!(!script.exists(), "{format}: a refused plan was written");
    }
}

#[test]
fn control_characters_in_plan_values_are_refused_in_every_format() {
    let evil = format!("x\n{PWN}\n");
    // In the scene file's path.
    let root = tmpdir("ctl-scene");
    let s = scene(&root.join(&evil), "ok");
    refused_in_every_format(&root, &s, &[], "scene file");
    std::fs::remove_dir_all(&root).ok();
    // In the scene's name.
    let root = tmpdir("ctl-name");
    let s = scene(&root.join("s"), &evil);
    refused_in_every_format(&root, &s, &[], "scene name");
    std::fs::remove_dir_all(&root).ok();
    // In --brume.
    let root = tmpdir("ctl-brume");
    let s = scene(&root.join("s"), "ok");
    let b = brume_at(&root.join(&evil));
    refused_in_every_format(&root, &s, &[os("--brume"), b.as_os_str()], "--brume");
    std::fs::remove_dir_all(&root).ok();
    // In --out-dir (a carriage return and an escape too).
    for (tag, bad) in [("nl", evil.as_str()), ("cr", "o\r"), ("esc", "o\x1b[2J")] {
        let root = tmpdir(&format!("ctl-out-{tag}"));
        let s = scene(&root.join("s"), "ok");
        let out = root.join(bad);
        refused_in_every_format(&root, &s, &[os("--out-dir"), out.as_os_str()], "--out-dir");
        std::fs::remove_dir_all(&root).ok();
    }
    // In a Slurm option.
    let root = tmpdir("ctl-partition");
    let s = scene(&root.join("s"), "ok");
    let o = plan(
        &root,
        &s,
        &[os("--format"), os("slurm"), os("--partition"), os(&evil)],
    );
    assert_error(&o, &["control character", "--partition"]);
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn negative_frames_and_dash_values_are_passed_as_flag_equals_value() {
    let root = tmpdir("frames");
    let s = scene(&root.join("s"), "neg");
    let out_dir = root.join("farm");
    let o = plan(
        &root,
        &s,
        &[
            os("--frames=-2--1"),
            os("--format"),
            os("json"),
            os("--out-dir"),
            out_dir.as_os_str(),
        ],
    );
    ok(&o, "farm plan --frames=-2--1");
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let renders: Vec<Vec<String>> = json["tasks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|t| t["kind"] == "render")
        .map(|t| {
            t["command"]
                .as_array()
                .unwrap()
                .iter()
                .map(|a| a.as_str().unwrap().to_string())
                .collect()
        })
        .collect();
    assert_eq!(renders.len(), 2);
    for (cmd, f) in renders.iter().zip(["-2", "-1"]) {
        assert!(cmd.contains(&format!("--frames={f}")), "{cmd:?}");
        // No argument after the command's first two starts with `-` unless it is a flag.
        for w in cmd.windows(2) {
            assert!(
                !(w[0].starts_with('-')
                    && !w[0].contains('=')
                    && w[1].starts_with('-')
                    && w[1].parse::<f64>().is_ok()),
                "a value that starts with `-` after {:?}: {cmd:?}",
                w[0]
            );
        }
    }
    // The shell plan renders both frames (brume render reads `--frames=-2` as frame -2).
    let script = root.join("plan.sh");
    let o = plan(
        &root,
        &s,
        &[
            os("--frames=-2--1"),
            os("--format"),
            os("shell"),
            os("--out-dir"),
            out_dir.as_os_str(),
            os("--out"),
            script.as_os_str(),
        ],
    );
    ok(&o, "farm plan --format shell --frames=-2--1");
    ok(
        &bash(&script, &root, &[]),
        "the shell plan of frames -2 and -1",
    );
    for f in [-2, -1] {
        let frame = out_dir.join("frames").join(format!("neg.{f:04}.exr"));
        assert!(frame.is_file(), "{} missing", frame.display());
    }
    // An AOV list that starts with `-` stays the value of --aov.
    let o = plan(&root, &s, &[os("--aov=-depth"), os("--format"), os("json")]);
    ok(&o, "farm plan --aov=-depth");
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cmd = &json["tasks"][0]["command"];
    assert!(
        cmd.as_array().unwrap().iter().any(|a| a == "--aov=-depth"),
        "{cmd}"
    );
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn absurd_retries_and_a_zero_throttle_are_refused() {
    let root = tmpdir("retries");
    let s = scene(&root.join("s"), "r");
    let slurm = |extra: &[&str]| {
        let mut args = vec![os("--format"), os("slurm")];
        args.extend(extra.iter().map(|a| os(a)));
        plan(&root, &s, &args)
    };
    // `retries + 1` wrapped to 0: `seq 1 0`, no task would run.
    for n in ["4294967295", "1000000"] {
        assert_error(&slurm(&["--retries", n]), &["--retries", n]);
    }
    // `--array=0-0%0`.
    assert_error(&slurm(&["--throttle", "0"]), &["--throttle"]);
    // Ordinary values still plan.
    let o = slurm(&["--retries", "3", "--throttle", "2"]);
    ok(&o, "--retries 3 --throttle 2");
    let text = stdout(&o);
    assert!(
        text.contains("$(seq 1 4)") && text.contains("--array=0-0%2"),
        "{text}"
    );
    let o = slurm(&["--retries", "0"]);
    ok(&o, "--retries 0");
    assert!(stdout(&o).contains("$(seq 1 1)"));
    // A backslash in a Slurm log path turns off sbatch's `%A_%a` (every task one log file).
    let o = plan(
        &root,
        &s,
        &[os("--format"), os("slurm"), os("--out-dir"), os("a\\b")],
    );
    assert_error(&o, &["--out-dir", "backslash"]);
    std::fs::remove_dir_all(&root).ok();
}
