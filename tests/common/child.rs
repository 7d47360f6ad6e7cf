//! The `brume` binary as a child process killed after a bound, so a hang fails the test instead
//! of stalling the suite (the bounds are hang detectors, not timing assertions), and the
//! scratch folders those runs work in.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Kill bound for a run that should end at once (an error, a tiny render).
pub const QUICK: u64 = 60;

/// The `brume` binary built for these tests.
pub fn brume() -> Command {
    Command::new(env!("CARGO_BIN_EXE_brume"))
}

/// An empty folder `name` for this test process under the system's temporary directory, named
/// after the test binary (so two binaries running at once never share one).
pub fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "brume-{}-{}-{name}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Wait for `child` at most `secs` seconds; kill it and fail the test if it is still running.
pub fn bounded(mut child: Child, secs: u64, what: &str) -> Output {
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "{what}: still running after {secs} s (killed); stderr: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Run `cmd` (no stdin, output captured), killed after `secs`.
pub fn run_bounded(cmd: &mut Command, secs: u64, what: &str) -> Output {
    let child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    bounded(child, secs, what)
}

/// Run `brume ARGS` in `dir`, killed after `secs`.
pub fn run_in(dir: &Path, args: &[&str], secs: u64) -> Output {
    run_bounded(
        brume().args(args).current_dir(dir),
        secs,
        &format!("brume {}", args.join(" ")),
    )
}

/// Start `brume ARGS` in `dir`, send it SIGINT (a Ctrl-C) after `after`, then wait for it as
/// [`bounded`] does (`secs`, `what`).
pub fn run_interrupted(
    dir: &Path,
    args: &[&str],
    after: Duration,
    secs: u64,
    what: &str,
) -> Output {
    let child = brume()
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    bounded(child, secs, what)
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// No panic, nor a backtrace hint, in `o`'s stderr.
pub fn assert_no_panic(o: &Output) {
    let e = stderr(o);
    assert!(
        !e.contains("panicked") && !e.contains("RUST_BACKTRACE"),
        "{e}"
    );
}

/// A failure with a clear message containing `needle`, and no panic.
pub fn assert_error(o: &Output, needle: &str) {
    assert_no_panic(o);
    let e = stderr(o);
    assert!(
        !o.status.success(),
        "expected an error containing {needle:?}; stderr: {e}"
    );
    assert!(e.contains("error: ") && e.contains(needle), "{e}");
}
