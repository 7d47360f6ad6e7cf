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
