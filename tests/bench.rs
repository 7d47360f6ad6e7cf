//! The benchmark suite on a tiny scene (a procedural blob in a 16³ grid, 16×16 pixels): the
//! report and plots are written, the error falls with the sample count, the reference is cached
//! between runs, comparing a baseline with itself gives ratios of 1, and the CLI runs end to end.

use brume_bench::{self as bench, baseline, BenchOptions, Profile, Study};
use std::path::{Path, PathBuf};

const TINY: &str = r#"
name = "tiny"

[render]
spp = 4

[integrator]
type = "path"
max_depth = 8

[camera]
type = "perspective"
position = [0, 0, 4]
look_at = [0, 0, 0]
fov = 35

[film]
resolution = [16, 16]

[grids.density]
type = "procedural"
field = { type = "gaussians", blobs = [{ centre = [0, 0, 0], sigma = 0.4, weight = 1.0 }] }
bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [16, 16, 16] }

[[medium]]
type = "grid"
density = "density"
sigma_s = 2.0
sigma_a = 0.5

[[light]]
type = "directional"
direction = [-1, -1, -1]
irradiance = 2.0

[[light]]
type = "environment"
radiance = 0.2
"#;

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("brume-bench-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn options(dir: &Path, scene: &Path) -> BenchOptions {
    // Peers are never run in tests: the section reports them skipped.
    std::env::set_var("BRUME_PBRT", dir.join("no-such-pbrt"));
    std::env::set_var("BRUME_PYTHON", "brume-no-such-python");
    BenchOptions {
        scenes: vec![scene.to_path_buf()],
        out_dir: dir.join("out"),
        report: dir.join("report").join("benchmarks.md"),
        profile: Profile {
            // A wide ladder so the error must fall by about 4× from its first to its last run.
            ladder: vec![1, 4, 16],
            ..Profile::quick()
        },
        threads: Some(2),
        skip_peers: false,
        peers: bench::peer::Peers::All,
        peers_only: false,
        scaling: false,
        child_exe: None,
        compare: None,
        verbose: false,
    }
}

#[test]
fn report_errors_cache_and_baseline() {
    let dir = temp_dir("lib");
    let scene = dir.join("tiny.toml");
    std::fs::write(&scene, TINY).unwrap();
    let opts = options(&dir, &scene);
    let run = bench::run(&opts).unwrap();

    // The report and its plots exist.
    let md = std::fs::read_to_string(&opts.report).unwrap();
    for section in [
        "## Majorant tightness",
        "## Adaptive sampling",
        "## The error estimate against the truth",
        "## Peer renderers",
        "## Path guiding at equal time",
        "#### guiding",
        "#### storage",
    ] {
        assert!(md.contains(section), "report lacks {section}");
    }
    assert!(md.contains("](images/bench/tiny-estimator.png)"));
    assert!(run.plots.len() >= 4, "{:?}", run.plots);
    for p in &run.plots {
        let bytes = std::fs::read(p).unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG"),
            "{} is not a PNG",
            p.display()
        );
        assert!(p.starts_with(dir.join("report/images/bench")));
    }

    // The error falls with the sample count: the expected RMSE ratio from 1 to 16 spp is 1/4;
    // allow up to 1/2.
    let scene_result = &run.scenes[0];
    assert_eq!((scene_result.width, scene_result.height), (16, 16));
    let mut checked = 0;
    for s in &scene_result.series {
        if s.study == Study::Adaptive {
            continue;
        }
        let (first, last) = (s.points[0], s.last());
        assert_eq!((first.spp, last.spp), (1, 16), "{}", s.label);
        assert!(
            last.rmse < 0.5 * first.rmse,
            "{}: RMSE {} at 1 spp, {} at 16 spp",
            s.label,
            first.rmse,
            last.rmse
        );
        assert!(last.lookups_per_sample > 0.0 && last.tightness > 0.0 && last.tightness <= 1.0);
        checked += 1;
    }
    // 3 estimators + the sky light-sampled + 5 majorant settings + 2 storages + unguided and
    // guided.
    assert_eq!(checked, 13);
    assert!(scene_result
        .study(Study::Guiding)
        .any(|s| s.label == "guiding"));
    assert!(scene_result
        .study(Study::Estimator)
        .any(|s| s.label == "ratio + environment_nee"));
    // The global majorant is never tighter than the hierarchy.
    let tight = |label: &str| {
        scene_result
            .study(Study::Majorant)
            .find(|s| s.label == label)
            .unwrap()
            .last()
    };
    assert!(tight("global").tightness < tight("hierarchy merge=0").tightness);
    assert!(tight("global").lookups_per_sample > tight("hierarchy merge=0").lookups_per_sample);
    // pbrt-v4's uniform 16³ grid lies between the two.
    let uniform = tight("uniform 16³ merge=0");
    assert!(tight("global").tightness < uniform.tightness);
    assert!(tight("global").lookups_per_sample > uniform.lookups_per_sample);
    assert!(!scene_result.references[0].cached);

    // A baseline compared with itself gives ratios of exactly 1; through the JSON file, 1 up to
    // the text's last-digit rounding.
    let file = dir.join("baseline.json");
    baseline::write(&file, &run.baseline).unwrap();
    let read = baseline::read(&file).unwrap();
    assert_eq!(read.profile, "quick");
    for (against, tol) in [(&read, 0.0), (&run.baseline, 1e-12)] {
        let (ratios, missing) = baseline::compare(against, &read);
        assert!(missing.is_empty() && ratios.len() == run.baseline.entries.len());
        for r in &ratios {
            for v in [r.samples_per_second, r.efficiency, r.lookups_per_sample] {
                assert!((v - 1.0).abs() <= tol, "{}: {v}", r.key);
            }
        }
    }

    // Second run: the reference comes from the cache, and --compare adds a table.
    let again = bench::run(&BenchOptions {
        compare: Some(file),
        skip_peers: true,
        ..opts.clone()
    })
    .unwrap();
    assert!(again.scenes[0].references.iter().all(|r| r.cached));
    assert_eq!(
        again.scenes[0].references[0].key,
        scene_result.references[0].key
    );
    let table = again.comparison.unwrap();
    assert!(table.contains("tiny/estimator/ratio"), "{table}");
}

#[test]
fn cli_quick_run() {
    let dir = temp_dir("cli");
    let scene = dir.join("tiny.toml");
    std::fs::write(&scene, TINY).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_brume"))
        .arg("bench")
        .arg(&scene)
        .args(["--quick", "--skip-peers", "--threads", "2"])
        .arg("--out")
        .arg(dir.join("out"))
        .arg("--write-baseline")
        .arg(dir.join("baseline.json"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let md = std::fs::read_to_string(dir.join("out/benchmarks.md")).unwrap();
    assert!(md.contains("## Scaling") && md.contains("### grid resolution"));
    // Scaling rows ran in child processes, so each has its own peak resident set.
    assert!(md.contains("a fresh child process per row"));
    assert!(dir.join("out/images/bench/scaling-grid.png").exists());
    let b = baseline::read(&dir.join("baseline.json")).unwrap();
    assert_eq!(b.profile, "quick");
    assert!(b.entries.contains_key("tiny/majorant/global"));
}

#[test]
fn a_baseline_with_an_unknown_key_is_refused_naming_file_line_and_key() {
    let dir = temp_dir("baseline_keys");
    let file = dir.join("baseline.json");
    let entry = r#"{ "samples_per_second": 1.0, "efficiency": 2.0, "lookups_per_sample": 3.0 }"#;
    std::fs::write(
        &file,
        format!("{{\n  \"profile\": \"quick\",\n  \"entries\": {{ \"a/b/c\": {entry} }}\n}}\n"),
    )
    .unwrap();
    baseline::read(&file).unwrap();
    for (text, key, line) in [
        (
            "{\n  \"profile\": \"quick\",\n  \"entires\": {}\n}\n".to_string(),
            "entires",
            3,
        ),
        (
            format!(
                "{{\n  \"profile\": \"quick\",\n  \"entries\": {{\n    \"a/b/c\": {}\n  }}\n}}\n",
                entry.replace("\"efficiency\"", "\"eficiency\"")
            ),
            "eficiency",
            4,
        ),
    ] {
        std::fs::write(&file, text).unwrap();
        let e = baseline::read(&file).unwrap_err().to_string();
        assert!(
            e.contains(&file.display().to_string())
                && e.contains(&format!("unknown field `{key}`"))
                && e.contains(&format!("line {line}")),
            "{e}"
        );
    }
}
