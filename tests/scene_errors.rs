//! Scene errors name the file, the line and the key.

use brume::scene::Scene;
use brume::Error;
use std::path::Path;

const GOOD: &str = r#"name = "t"
[camera]
type = "perspective"
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 40

[[medium]]
type = "homogeneous"
shape = { type = "sphere", center = [0, 0, 0], radius = 1 }
sigma_a = 1
"#;

/// A grid the media below name; the tests fail before its file would be read.
const RAW_GRID: &str =
    "[grids.d]\ntype = \"raw\"\nfile = \"d.raw\"\ndims = [4, 4, 4]\nkind = \"f32\"\n";

fn err(text: &str) -> (Option<usize>, String, String) {
    match Scene::from_str(text, Path::new("dir/bad.toml")) {
        Err(Error::Scene {
            file,
            line,
            key,
            message,
        }) => {
            assert_eq!(file, Path::new("dir/bad.toml"));
            (line, key, message)
        }
        Err(e) => panic!("not a scene error: {e}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

#[test]
fn the_good_scene_parses() {
    Scene::from_str(GOOD, Path::new("good.toml")).unwrap();
}

#[test]
fn wrong_type_names_key_and_line() {
    let (line, key, msg) = err(&GOOD.replace("fov = 40", "fov = \"wide\""));
    assert_eq!(line, Some(6));
    assert_eq!(key, "camera.fov");
    assert!(msg.contains("invalid type"), "{msg}");
}

#[test]
fn unknown_key_names_key_line_and_suggestion() {
    let (line, key, msg) = err(&GOOD.replace("sigma_a = 1", "sigma_aa = 1"));
    assert_eq!(line, Some(11));
    assert!(key.starts_with("medium[0]"), "{key}");
    assert!(
        msg.contains("unknown field `sigma_aa`") && msg.contains("did you mean `sigma_a`?"),
        "{msg}"
    );
    let (line, _, msg) = err(&GOOD.replace("type = \"perspective\"", "type = \"perspectiv\""));
    assert_eq!(line, Some(3));
    assert!(msg.contains("did you mean `perspective`?"), "{msg}");
}

#[test]
fn out_of_range_values_name_key_and_line() {
    let (line, key, msg) = err(&GOOD.replace("fov = 40", "fov = 190"));
    assert_eq!((line, key.as_str()), (Some(6), "camera.fov"));
    assert!(msg.contains("(0, 180)"), "{msg}");
    let (line, key, _) = err(&GOOD.replace("sigma_a = 1", "sigma_a = [1, -2, 0]"));
    assert_eq!((line, key.as_str()), (Some(11), "medium[0].sigma_a"));
    let (line, key, _) = err(&GOOD.replace("radius = 1", "radius = 0"));
    assert_eq!((line, key.as_str()), (Some(10), "medium[0].shape.radius"));
    let (line, key, _) = err(&GOOD.replace("look_at = [0, 0, 0]", "look_at = [0, 0, 5]"));
    assert_eq!((line, key.as_str()), (Some(5), "camera.look_at"));
    for bad in ["0", "-0.5", "nan", "inf"] {
        let text = GOOD.replace(
            "name = \"t\"\n",
            &format!("name = \"t\"\n[integrator]\ntype = \"path\"\nrr_threshold = {bad}\n"),
        );
        let (line, key, msg) = err(&text);
        assert_eq!(
            (line, key.as_str()),
            (Some(4), "integrator.rr_threshold"),
            "{bad}"
        );
        assert!(msg.contains("finite and > 0"), "{msg}");
    }
    let (_, key, msg) = err(&GOOD.replace("sigma_a = 1", "sigma_a = [1, 2]"));
    assert!(
        key.starts_with("medium[0]") && msg.contains("three numbers"),
        "{key}: {msg}"
    );
}

#[test]
fn missing_required_key_and_bad_toml_give_lines() {
    let (_, _, msg) = err(&GOOD.replace("look_at = [0, 0, 0]\n", ""));
    assert!(msg.contains("missing field `look_at`"), "{msg}");
    let (line, _, _) = err(&GOOD.replace("fov = 40", "fov = = 40"));
    assert_eq!(line, Some(6));
}

#[test]
fn missing_file_names_the_file() {
    let e = Scene::load(Path::new("no/such/scene.toml")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }));
    assert!(e.to_string().contains("no/such/scene.toml"), "{e}");
}

#[test]
fn errors_inside_nested_tagged_tables_find_their_key() {
    let (line, key, msg) = err(&GOOD.replace("radius = 1 }", "radius = \"big\" }"));
    assert_eq!(
        (line, key.as_str()),
        (Some(10), "medium[0].shape.radius"),
        "{msg}"
    );
    let (line, key, msg) = err(&GOOD.replace("radius = 1 }", "radius = 1, centre = [0, 0, 0] }"));
    assert_eq!(
        (line, key.as_str()),
        (Some(10), "medium[0].shape.centre"),
        "{msg}"
    );
    assert!(msg.contains("did you mean `center`?"), "{msg}");
}

#[test]
fn an_unknown_variant_names_its_tag_key() {
    let text = format!("{GOOD}\n[[light]]\ntype = \"lamp\"\n");
    let (line, key, msg) = err(&text);
    assert_eq!(key, "light[0].type");
    assert_eq!(line, Some(14));
    assert!(msg.contains("unknown variant `lamp`"), "{msg}");
}

/// A scene with a fixed-size array of every kind of table: plain tables, tagged tables, inline
/// tables inside tagged ones, arrays of tables, `Option<[T; N]>` keys and `[[animate]]` pairs.
const ARRAYS: &str = r#"name = "t"
[camera]
type = "perspective"
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 40
shutter = [0, 0.5]

[film]
resolution = [8, 8]

[grids.g]
type = "procedural"
field = { type = "gaussians", blobs = [{ centre = [0, 0, 0], sigma = 0.3, weight = 1 }] }
bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [4, 4, 4] }
translate = [0, 0.5, 0]

[grids.r]
type = "raw"
file = "r.raw"
dims = [2, 2, 2]
kind = "u8"

[[medium]]
type = "homogeneous"
shape = { type = "sphere", center = [0, 0, 0], radius = 1 }
sigma_a = 1

[[medium]]
type = "rgb_grid"
sigma_s = ["g", "g", "g"]

[[light]]
type = "directional"
direction = [0, -1, 0]

[[surface]]
type = "box"
min = [-2, -2, -2]
max = [2, -1.5, 2]

[volume]
grid = "g"
transfer = { colormap = "grey", range = [0, 1], opacity = [[0, 0], [1, 1]] }

[[animate]]
key = "camera.fov"
keys = [[1, 30], [2, 40]]

[integrator]
type = "path"
"#;

#[test]
fn fixed_length_arrays_refuse_extra_and_missing_elements_at_every_key() {
    // The unchanged scene is valid (the raw grid is never loaded: no medium names it).
    if let Err(e) = Scene::from_str(ARRAYS, Path::new("dir/good.toml")) {
        panic!("{e}");
    }
    // (text replaced, its replacement, the key named, the line, elements expected, given)
    let cases: &[(&str, &str, &str, usize, usize, usize)] = &[
        ("[0, 0, 5]", "[0, 0, 5, 1]", "camera.position", 4, 3, 4),
        (
            "look_at = [0, 0, 0]",
            "look_at = [0, 0]",
            "camera.look_at",
            5,
            3,
            2,
        ),
        ("[0, 0.5]", "[0, 0.5, 1]", "camera.shutter", 7, 2, 3),
        ("[8, 8]", "[480, 320, 3]", "film.resolution", 10, 2, 3),
        ("[8, 8]", "[8]", "film.resolution", 10, 2, 1),
        (
            "centre = [0, 0, 0]",
            "centre = [0, 0]",
            "grids.g.field.blobs[0].centre",
            14,
            3,
            2,
        ),
        (
            "[4, 4, 4]",
            "[4, 4, 4, 4]",
            "grids.g.bake.resolution",
            15,
            3,
            4,
        ),
        (
            "[0, 0.5, 0]",
            "[0, 0.5, 0, 0]",
            "grids.g.translate",
            16,
            3,
            4,
        ),
        ("[2, 2, 2]", "[2, 2, 2, 2]", "grids.r.dims", 21, 3, 4),
        (
            "center = [0, 0, 0]",
            "center = []",
            "medium[0].shape.center",
            26,
            3,
            0,
        ),
        (
            "[\"g\", \"g\", \"g\"]",
            "[\"g\", \"g\"]",
            "medium[1].sigma_s",
            31,
            3,
            2,
        ),
        (
            "[0, -1, 0]",
            "[0, -1, 0, 0]",
            "light[0].direction",
            35,
            3,
            4,
        ),
        ("[2, -1.5, 2]", "[2, -1.5]", "surface[0].max", 40, 3, 2),
        (
            "range = [0, 1]",
            "range = [0, 1, 2]",
            "volume.transfer.range",
            44,
            2,
            3,
        ),
        (
            "[1, 1]]",
            "[1, 1, 1]]",
            "volume.transfer.opacity[1]",
            44,
            2,
            3,
        ),
        ("[2, 40]]", "[2, 40, 50]]", "animate[0].keys[1]", 48, 2, 3),
    ];
    let mut wrong = Vec::new();
    for &(from, to, key, line, n, got) in cases {
        assert!(ARRAYS.contains(from), "{from}");
        let text = ARRAYS.replacen(from, to, 1);
        let want = format!("expected an array of {n} elements, got {got}");
        let got = match Scene::from_str(&text, Path::new("dir/bad.toml")) {
            Err(Error::Scene {
                line: l,
                key: k,
                message,
                ..
            }) => {
                if k == key && l == Some(line) && message.contains(&want) {
                    continue;
                }
                format!("key {k} at line {l:?}: {message}")
            }
            Err(e) => e.to_string(),
            Ok(_) => "accepted".to_string(),
        };
        wrong.push(format!(
            "{to}: want {key} at line {line}: {want}; got {got}"
        ));
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn a_velocity_that_is_not_grid_names_says_what_the_key_takes() {
    // `velocity` names grids; a vector (the likely mistake) or any other value is an error at
    // the key's line saying what it takes, not serde's "did not match any variant".
    // (Parsing fails before any grid file is read.)
    let grid = RAW_GRID;
    for (value, found) in [
        ("[1.0, 0.0, 0.0]", "found an array holding float 1.0"),
        ("3", "found integer 3"),
        ("{ x = \"vx\" }", "found table"),
        ("[\"vx\", 2]", "found an array holding integer 2"),
    ] {
        let text = format!(
            "{GOOD}{grid}[[medium]]\ntype = \"grid\"\ndensity = \"d\"\nvelocity = {value}\n"
        );
        let line = text.lines().count();
        let (l, key, message) = err(&text);
        assert_eq!(
            (l, key.as_str()),
            (Some(line), "medium[1].velocity"),
            "{message}"
        );
        assert!(
            message.contains("names grids, not a vector") && message.contains(found),
            "{value}: {message}"
        );
        assert!(!message.contains("untagged"), "{message}");
    }
    let text = format!(
        "{GOOD}{grid}[[medium]]\ntype = \"grid\"\ndensity = \"d\"\nvelocity = [\"a\", \"b\"]\n"
    );
    let (_, key, message) = err(&text);
    assert_eq!(key, "medium[1].velocity");
    assert!(
        message.contains("expected an array of 3 elements, got 2"),
        "{message}"
    );
}

#[test]
fn a_majorant_resolution_outside_its_range_or_mode_names_its_key_and_line() {
    // Validation runs before any grid file is read.
    let grid = RAW_GRID;
    for (majorant, want) in [
        (
            "{ mode = \"uniform\", resolution = 0 }",
            "must be in 1..=256, got 0",
        ),
        (
            "{ mode = \"uniform\", resolution = 257 }",
            "must be in 1..=256, got 257",
        ),
        ("{ resolution = 16 }", "applies to mode = \"uniform\" only"),
        (
            "{ mode = \"global\", resolution = 8 }",
            "applies to mode = \"uniform\" only",
        ),
    ] {
        let text = format!(
            "{GOOD}{grid}[[medium]]\ntype = \"grid\"\ndensity = \"d\"\nmajorant = {majorant}\n"
        );
        let line = text.lines().count();
        let (l, key, message) = err(&text);
        assert_eq!(
            (l, key.as_str()),
            (Some(line), "medium[1].majorant.resolution"),
            "{majorant}: {message}"
        );
        assert!(message.contains(want), "{majorant}: {message}");
    }
}

#[test]
fn a_majorant_slack_that_is_not_positive_names_its_key_and_line() {
    let grid = RAW_GRID;
    for (key, value) in [
        ("slack", "0"),
        ("fine_slack", "0"),
        ("fine_slack", "-1"),
        ("fine_slack", "nan"),
    ] {
        let text = format!(
            "{GOOD}{grid}[[medium]]\ntype = \"grid\"\ndensity = \"d\"\nmajorant = {{ {key} = {value} }}\n"
        );
        let line = text.lines().count();
        let (l, k, message) = err(&text);
        assert_eq!(
            (l, k.as_str()),
            (Some(line), format!("medium[1].majorant.{key}").as_str()),
            "{key} = {value}: {message}"
        );
        assert!(message.contains("finite and > 0"), "{message}");
    }
}
