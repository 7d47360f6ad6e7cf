//! pbrt-v4 front end: tokens, directives, semantics, errors.

use brume::math::{luminance, Rgb, Vec3};
use brume::pbrt::lexer::{tokenize, TokenKind};
use brume::pbrt::{
    parse_file, parse_str, LeScale, PbrtFilter, PbrtGeometry, PbrtLight, PbrtMaterial,
    PbrtMediumKind, PbrtScene, Projection,
};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/pbrt")
        .join(name)
}

fn parse(text: &str) -> PbrtScene {
    match parse_str(text, Path::new("scene.pbrt"), false) {
        Ok(s) => s,
        Err(e) => panic!("parse failed: {e}"),
    }
}

fn world(body: &str) -> PbrtScene {
    parse(&format!("WorldBegin\n{body}"))
}

/// The error message of a scene that must fail.
fn fails(text: &str) -> String {
    match parse_str(text, Path::new("scene.pbrt"), false) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-9
}

#[test]
fn tokens_comments_strings_numbers_and_positions() {
    let t = tokenize(
        "Foo \"a b\\\"c\\n\" # comment [ 7 ]\n [ -1.5e2 +3 .5 true ]",
        Path::new("t.pbrt"),
    )
    .unwrap();
    let kinds: Vec<_> = t.iter().map(|t| t.kind.clone()).collect();
    assert_eq!(
        kinds,
        vec![
            TokenKind::Ident("Foo".into()),
            TokenKind::Str("a b\"c\n".into()),
            TokenKind::LBracket,
            TokenKind::Num(-150.0),
            TokenKind::Num(3.0),
            TokenKind::Num(0.5),
            TokenKind::Bool(true),
            TokenKind::RBracket,
        ]
    );
    assert_eq!((t[1].loc.line, t[1].loc.col), (1, 5));
    assert_eq!((t[2].loc.line, t[2].loc.col), (2, 2));
    assert_eq!((t[4].loc.line, t[4].loc.col), (2, 11));
    let e = tokenize("Foo\n  \"never closed", Path::new("t.pbrt")).unwrap_err();
    assert!(e.to_string().starts_with("t.pbrt:2:"), "{e}");
    assert!(e.to_string().contains("unterminated string"), "{e}");
    assert!(tokenize("Translate 1.2.3 0 0", Path::new("t.pbrt")).is_err());
}

#[test]
fn transforms_compose_in_pbrt_order() {
    // Translate then Scale: the scale applies to points first.
    let s = world(
        "Translate 1 0 0\nScale 2 2 2\nShape \"trianglemesh\" \"point3 P\" [1 0 0  0 1 0  0 0 1]",
    );
    let PbrtGeometry::Triangles(t) = &s.shapes[0].geometry else {
        panic!()
    };
    assert!(close(t[0][0], Vec3::new(3.0, 0.0, 0.0)), "{:?}", t[0]);
    assert!(close(t[0][1], Vec3::new(1.0, 2.0, 0.0)));
    // Rotate is right-handed about the axis, in degrees.
    let s = world("Rotate 90 0 0 1\nShape \"trianglemesh\" \"point3 P\" [1 0 0  0 1 0  0 0 1]");
    let PbrtGeometry::Triangles(t) = &s.shapes[0].geometry else {
        panic!()
    };
    assert!(close(t[0][0], Vec3::new(0.0, 1.0, 0.0)));
    assert!(close(t[0][1], Vec3::new(-1.0, 0.0, 0.0)));
    // Transform reads column-major (translation in numbers 13-15); ConcatTransform multiplies;
    // CoordinateSystem / CoordSysTransform save and restore.
    let s = world(
        "Transform [1 0 0 0  0 1 0 0  0 0 1 0  4 5 6 1]\nCoordinateSystem \"a\"\n\
         ConcatTransform [2 0 0 0  0 2 0 0  0 0 2 0  0 0 0 1]\n\
         Shape \"sphere\"\nCoordSysTransform \"a\"\nShape \"sphere\"\n\
         CoordSysTransform \"world\"\nShape \"sphere\"",
    );
    let c: Vec<_> = s
        .shapes
        .iter()
        .map(|s| match s.geometry {
            PbrtGeometry::Sphere { center, radius, .. } => (center, radius),
            _ => panic!(),
        })
        .collect();
    assert!(close(c[0].0, Vec3::new(4.0, 5.0, 6.0)) && (c[0].1 - 2.0).abs() < 1e-12);
    assert!(close(c[1].0, Vec3::new(4.0, 5.0, 6.0)) && (c[1].1 - 1.0).abs() < 1e-12);
    assert!(close(c[2].0, Vec3::ZERO));
}

#[test]
fn camera_frame_fov_on_short_axis_and_handedness() {
    let s = parse(
        "LookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 45\n\
         Film \"rgb\" \"integer xresolution\" 200 \"integer yresolution\" 100\nWorldBegin",
    );
    let c = &s.camera;
    assert_eq!(c.projection, Projection::Perspective { fov_degrees: 45.0 });
    // 2:1 film: the fov spans the vertical (shorter) axis, [-1, 1].
    assert_eq!(c.screen_window, [-2.0, 2.0, -1.0, 1.0]);
    assert!(close(c.position, Vec3::new(0.0, 0.0, 5.0)));
    assert!(close(c.forward, -Vec3::Z) && close(c.up, Vec3::Y));
    // pbrt's left-handed camera: image right is up × forward = world −x here.
    assert!(close(c.right, -Vec3::X));
    assert!(c.mirrored);
    assert_eq!((s.film.width, s.film.height), (200, 100));
    // The usual exporter fix flips it back.
    let s = parse(
        "Scale -1 1 1\nLookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\"\n\
         Film \"rgb\" \"integer xresolution\" 100 \"integer yresolution\" 200\nWorldBegin",
    );
    assert!(close(s.camera.right, Vec3::X) && !s.camera.mirrored);
    assert_eq!(s.camera.screen_window, [-1.0, 1.0, -2.0, 2.0]);
    assert_eq!(
        s.camera.projection,
        Projection::Perspective { fov_degrees: 90.0 }
    );
    // Orthographic with an explicit window; the camera medium is the outside medium.
    let s = parse(
        "MakeNamedMedium \"m\" \"string type\" \"homogeneous\"\nMediumInterface \"\" \"m\"\n\
         Camera \"orthographic\" \"float screenwindow\" [-3 3 -1 1]\nWorldBegin",
    );
    assert_eq!(s.camera.projection, Projection::Orthographic);
    assert_eq!(s.camera.screen_window, [-3.0, 3.0, -1.0, 1.0]);
    assert_eq!(s.camera_medium.as_deref(), Some("m"));
}

#[test]
fn options_defaults_and_fallbacks() {
    let s = parse("WorldBegin");
    assert_eq!(
        (s.film.width, s.film.height, s.spp, s.max_depth),
        (1280, 720, 16, 5)
    );
    assert_eq!(s.film.filename, "pbrt.exr");
    assert_eq!(s.filter, PbrtFilter::DefaultGaussian);
    assert!(!s.warnings.is_empty());
    let s = parse(
        "Sampler \"stratified\" \"integer xsamples\" 3 \"integer ysamples\" 5\n\
         Integrator \"bdpt\" \"integer maxdepth\" 7\n\
         PixelFilter \"box\" \"float xradius\" 1\nOption \"bool disablepixeljitter\" true\nWorldBegin",
    );
    assert_eq!((s.spp, s.max_depth), (15, 7));
    assert_eq!(s.integrator, "bdpt");
    assert_eq!(s.filter, PbrtFilter::Box { radius: [1.0, 0.5] });
    assert!(
        s.warnings.iter().any(|w| w.contains("volpath-like")),
        "{:?}",
        s.warnings
    );
    assert!(s.warnings.iter().any(|w| w.contains("disablepixeljitter")));
    assert!(fails("PixelFilter \"gaussian\"\nWorldBegin").contains("scene.pbrt:1:"));
    assert!(fails("Option \"bool bogus\" true").contains("bogus"));
}

fn lights(body: &str) -> Vec<PbrtLight> {
    world(body).lights
}

#[test]
fn light_power_and_illuminance_normalisation() {
    let l = lights(
        "LightSource \"point\" \"point3 from\" [1 2 3] \"float power\" 100\n\
         LightSource \"point\" \"rgb I\" [1 0.5 0.25] \"float scale\" 2\n\
         LightSource \"spot\" \"float coneangle\" 30 \"float conedelta\" 10 \"float power\" 50\n\
         LightSource \"distant\" \"point3 from\" [0 10 0] \"point3 to\" [0 0 0] \"rgb L\" [0.5 1 2] \"float scale\" 2 \"float illuminance\" 3\n\
         LightSource \"infinite\" \"float illuminance\" 6.283185307179586\n\
         LightSource \"infinite\" \"string filename\" \"sky.exr\" \"float scale\" 0.5",
    );
    let PbrtLight::Point {
        position,
        intensity,
        ..
    } = l[0]
    else {
        panic!()
    };
    assert!(close(position, Vec3::new(1.0, 2.0, 3.0)));
    // 100 lm over 4π sr.
    assert!(
        close(intensity, Rgb::splat(7.957_747_154_594_767)),
        "{intensity}"
    );
    let PbrtLight::Point { intensity, .. } = l[1] else {
        panic!()
    };
    assert!(close(intensity, Rgb::new(2.0, 1.0, 0.5)));
    let PbrtLight::Spot {
        intensity,
        cos_falloff_start,
        cos_falloff_end,
        axis,
        ..
    } = l[2]
    else {
        panic!()
    };
    // k_e = 2π((1 − cos20°) + (cos20° − cos30°)/2) = 0.610354826…; 50 / k_e:
    assert!(
        close(intensity, Rgb::splat(81.919_561_884_176_64)),
        "{intensity}"
    );
    assert!((cos_falloff_start - 20f64.to_radians().cos()).abs() < 1e-12);
    assert!((cos_falloff_end - 30f64.to_radians().cos()).abs() < 1e-12);
    assert!(close(axis, Vec3::Z));
    let PbrtLight::Distant {
        direction,
        radiance,
    } = l[3]
    else {
        panic!()
    };
    assert!(close(direction, Vec3::Y));
    assert!(close(radiance, Rgb::new(3.0, 6.0, 12.0)), "{radiance}");
    // Uniform sky: E / π = 2.
    let PbrtLight::InfiniteUniform { radiance } = l[4] else {
        panic!()
    };
    assert!(close(radiance, Rgb::splat(2.0)), "{radiance}");
    let PbrtLight::InfiniteImage {
        filename,
        scale,
        illuminance,
        ..
    } = &l[5]
    else {
        panic!()
    };
    assert_eq!(filename, &PathBuf::from("sky.exr"));
    assert_eq!((*scale, *illuminance), (0.5, None));
}

#[test]
fn blackbody_lights_have_luminance_equal_to_scale() {
    for t in [2700.0, 6500.0] {
        let l = lights(&format!(
            "LightSource \"point\" \"blackbody I\" {t} \"float scale\" 3"
        ));
        let PbrtLight::Point { intensity, .. } = l[0] else {
            panic!()
        };
        assert!(
            (luminance(intensity) - 3.0).abs() < 1e-9,
            "{t}: {intensity}"
        );
        assert!(intensity.x > intensity.z || t > 6000.0, "{t}: {intensity}");
    }
    // A named spectrum is rejected.
    let e = fails("WorldBegin\nLightSource \"point\" \"spectrum I\" \"metal-Cu-eta\"");
    assert!(
        e.contains("scene.pbrt:2:") && e.contains("metal-Cu-eta"),
        "{e}"
    );
}

#[test]
fn homogeneous_and_grid_media() {
    let s = world(
        "Translate 0 0 1\nMakeNamedMedium \"h\" \"string type\" \"homogeneous\" \"rgb sigma_a\" [1 2 3]\n\
           \"float sigma_s\" 4 \"float scale\" 0.5 \"float g\" 0.7 \"rgb Le\" [1 1 0] \"float Lescale\" 2\n\
         MakeNamedMedium \"g\" \"string type\" \"uniformgrid\" \"integer nx\" 2 \"integer ny\" 1 \"integer nz\" 2\n\
           \"float density\" [0 1 2 3] \"point3 p0\" [-1 -2 -3] \"point3 p1\" [1 2 3]\n\
           \"float temperature\" [100 200 300 400] \"float temperaturecutoff\" 50 \"float temperaturescale\" 2",
    );
    let h = &s.media[0];
    assert_eq!(h.name, "h");
    assert!(close(
        h.medium_to_world.transform_point3(Vec3::ZERO),
        Vec3::Z
    ));
    let PbrtMediumKind::Homogeneous {
        sigma_a,
        sigma_s,
        scale,
        g,
        le,
    } = h.kind
    else {
        panic!()
    };
    assert_eq!(
        (sigma_a, sigma_s, scale, g),
        (Rgb::new(1.0, 2.0, 3.0), Rgb::splat(4.0), 0.5, 0.7)
    );
    assert!(close(le, Rgb::new(2.0, 2.0, 0.0)));
    let PbrtMediumKind::UniformGrid {
        dims,
        density,
        sigma_a,
        le_scale,
        temperature,
        temperature_offset,
        temperature_scale,
        ..
    } = &s.media[1].kind
    else {
        panic!()
    };
    assert_eq!((dims.nx, dims.ny, dims.nz), (2, 1, 2));
    assert_eq!(
        (dims.p0, dims.p1),
        (Vec3::new(-1.0, -2.0, -3.0), Vec3::new(1.0, 2.0, 3.0))
    );
    assert_eq!(density, &vec![0.0f32, 1.0, 2.0, 3.0]);
    assert_eq!(*sigma_a, Rgb::ONE);
    assert_eq!(le_scale, &LeScale::Constant(1.0));
    assert_eq!(
        temperature.as_deref(),
        Some(&[100.0f32, 200.0, 300.0, 400.0][..])
    );
    assert_eq!((*temperature_offset, *temperature_scale), (50.0, 2.0));
    // density count ≠ nx·ny·nz, reported on the parameter's line.
    let e = fails(
        "WorldBegin\nMakeNamedMedium \"g\" \"string type\" \"uniformgrid\" \"integer nx\" 2\n\
         \"float density\" [0 1 2]",
    );
    assert!(
        e.contains("scene.pbrt:3:") && e.contains("expected nx·ny·nz = 2"),
        "{e}"
    );
    // Negative or non-finite density is an error on the parameter's line, as for grid files.
    let e = fails(
        "WorldBegin\nMakeNamedMedium \"g\" \"string type\" \"uniformgrid\" \"integer nx\" 2\n\
         \"float density\" [0.5 -1]",
    );
    assert!(
        e.contains("scene.pbrt:3:") && e.contains("not finite and >= 0") && e.contains("voxel 1"),
        "{e}"
    );
    let s = world(
        "MakeNamedMedium \"r\" \"string type\" \"rgbgrid\" \"integer nx\" 2 \"rgb sigma_s\" [1 2 3 4 5 6]\n\
         MakeNamedMedium \"c\" \"string type\" \"cloud\" \"float wispiness\" 2\n\
         MakeNamedMedium \"v\" \"string type\" \"nanovdb\" \"string filename\" \"smoke.nvdb\"",
    );
    let PbrtMediumKind::RgbGrid {
        sigma_a, sigma_s, ..
    } = &s.media[0].kind
    else {
        panic!()
    };
    assert!(sigma_a.is_none() && sigma_s.as_ref().unwrap()[1] == [4.0, 5.0, 6.0]);
    let PbrtMediumKind::Cloud {
        wispiness,
        frequency,
        ..
    } = s.media[1].kind
    else {
        panic!()
    };
    assert_eq!((wispiness, frequency), (2.0, 5.0));
    let PbrtMediumKind::NanoVdb { filename, .. } = &s.media[2].kind else {
        panic!()
    };
    assert_eq!(filename, &PathBuf::from("smoke.nvdb"));
}

#[test]
fn medium_interface_and_materials_scope_through_attributes() {
    let s = world(
        "MakeNamedMedium \"a\" \"string type\" \"homogeneous\"\n\
         MakeNamedMaterial \"red\" \"string type\" \"diffuse\" \"rgb reflectance\" [0.8 0.1 0.1]\n\
         AttributeBegin\n MediumInterface \"a\"\n NamedMaterial \"red\"\n Shape \"sphere\"\n\
           AttributeBegin\n  MediumInterface \"\" \"a\"\n  Material \"interface\"\n  Shape \"sphere\"\n AttributeEnd\n\
         Shape \"sphere\"\nAttributeEnd\nShape \"sphere\"",
    );
    let got: Vec<_> = s
        .shapes
        .iter()
        .map(|s| (s.inside.as_deref(), s.outside.as_deref(), s.material))
        .collect();
    let red = PbrtMaterial::Diffuse(Rgb::new(0.8, 0.1, 0.1));
    assert_eq!(got[0], (Some("a"), Some("a"), red));
    assert_eq!(got[1], (None, Some("a"), PbrtMaterial::Interface));
    assert_eq!(got[2], (Some("a"), Some("a"), red));
    assert_eq!(got[3], (None, None, PbrtMaterial::Diffuse(Rgb::splat(0.5))));
    assert!(
        fails("WorldBegin\nMediumInterface \"nope\"\nShape \"sphere\"").contains("scene.pbrt:2:")
    );
    assert!(fails("WorldBegin\nNamedMaterial \"x\"\nShape \"sphere\"").contains("\"x\""));
}

#[test]
fn orientation_is_baked_into_winding() {
    let tri = "Shape \"trianglemesh\" \"point3 P\" [0 0 0 1 0 0 0 1 0] \"integer indices\" [0 1 2]";
    let normal = |s: &PbrtScene| match &s.shapes[0].geometry {
        PbrtGeometry::Triangles(t) => (t[0][1] - t[0][0]).cross(t[0][2] - t[0][0]).normalize(),
        _ => panic!(),
    };
    assert!(close(normal(&world(tri)), Vec3::Z));
    assert!(close(
        normal(&world(&format!("ReverseOrientation\n{tri}"))),
        -Vec3::Z
    ));
    // pbrt-v4 flips the normal of the transformed points' winding when the CTM swaps
    // handedness: `Scale 1 1 -1` leaves these points in place but flips the normal; with
    // `ReverseOrientation` as well, the two flips cancel and the winding of the mirrored
    // points (here −z for `Scale -1 1 1`) is kept.
    assert!(close(
        normal(&world(&format!("Scale 1 1 -1\n{tri}"))),
        -Vec3::Z
    ));
    assert!(close(
        normal(&world(&format!("Scale -1 1 1\n{tri}"))),
        Vec3::Z
    ));
    assert!(close(
        normal(&world(&format!("ReverseOrientation\nScale -1 1 1\n{tri}"))),
        -Vec3::Z
    ));
    // Shading normals decide when given.
    let n = "\"normal N\" [0 0 -1 0 0 -1 0 0 -1]";
    assert!(close(normal(&world(&format!("{tri} {n}"))), -Vec3::Z));
    let s = world("ReverseOrientation\nShape \"sphere\"");
    assert!(matches!(
        s.shapes[0].geometry,
        PbrtGeometry::Sphere {
            inward_normal: true,
            ..
        }
    ));
}

#[test]
fn instances_expand_with_their_transforms() {
    let s = world(
        "ObjectBegin \"b\"\n Translate 1 0 0\n Shape \"sphere\"\nObjectEnd\n\
         Translate 5 0 0\nObjectInstance \"b\"\nTranslate 0 5 0\nScale 2 2 2\nObjectInstance \"b\"",
    );
    assert_eq!(s.shapes.len(), 2);
    let spheres: Vec<_> = s
        .shapes
        .iter()
        .map(|s| match s.geometry {
            PbrtGeometry::Sphere { center, radius, .. } => (center, radius),
            _ => panic!(),
        })
        .collect();
    assert!(close(spheres[0].0, Vec3::new(6.0, 0.0, 0.0)) && spheres[0].1 == 1.0);
    assert!(close(spheres[1].0, Vec3::new(7.0, 5.0, 0.0)) && spheres[1].1 == 2.0);
    assert!(fails("WorldBegin\nObjectInstance \"none\"").contains("scene.pbrt:2:"));
}

#[test]
fn include_resolves_relative_to_the_including_file() {
    let s = parse_file(&data("include_main.pbrt"), false).unwrap();
    let c: Vec<_> = s
        .shapes
        .iter()
        .map(|s| match s.geometry {
            PbrtGeometry::Sphere { center, radius, .. } => (center, radius),
            _ => panic!(),
        })
        .collect();
    // inner.pbrt (included by sub/part.pbrt) translates by y = 2; Include is inline, so the
    // translation persists for the following sphere.
    assert_eq!(
        c,
        vec![
            (Vec3::new(0.0, 2.0, 0.0), 0.5),
            (Vec3::new(0.0, 2.0, 0.0), 3.0)
        ]
    );
    assert!(
        s.shapes[0].location.contains("inner.pbrt:2"),
        "{}",
        s.shapes[0].location
    );
    let e = parse_str(
        "WorldBegin\n\nInclude \"missing.pbrt\"",
        &data("x.pbrt"),
        false,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("x.pbrt:3:") && e.to_string().contains("missing.pbrt"),
        "{e}"
    );
}

#[test]
fn errors_name_file_and_line() {
    let cases = [
        (
            "WorldBegin\nShape \"sphere\"\nFrobnicate 1 2",
            "scene.pbrt:3:",
            "Frobnicate",
        ),
        (
            "WorldBegin\n\nShape \"cylinder\"",
            "scene.pbrt:3:",
            "cylinder",
        ),
        (
            "WorldBegin\nShape \"plymesh\" \"string filename\" \"bunny.ply\"",
            "scene.pbrt:2:",
            "bunny.ply",
        ),
        (
            "WorldBegin\nLightSource \"goniometric\"",
            "scene.pbrt:2:",
            "goniometric",
        ),
        (
            "WorldBegin\nMakeNamedMedium \"m\" \"string type\" \"weird\"",
            "scene.pbrt:2:",
            "weird",
        ),
        (
            "WorldBegin\nLightSource \"point\"\n  \"float foo\" 1",
            "scene.pbrt:3:",
            "unused parameter `foo` of LightSource \"point\"",
        ),
        (
            "LookAt 0 0 5 0 0 0 0 1 0\nCamera \"perspective\" \"integer fov\" 45\nWorldBegin",
            "scene.pbrt:2:",
            "must be a float",
        ),
        (
            "WorldBegin\nLightSource \"point\" \"rgb I\" [1 2]",
            "scene.pbrt:2:",
            "multiple of 3",
        ),
        (
            "WorldBegin\nAttributeBegin\nAttributeEnd\nAttributeEnd",
            "scene.pbrt:4:",
            "AttributeEnd",
        ),
        (
            "WorldBegin\nAttributeBegin\n",
            "scene.pbrt:2:",
            "without matching end",
        ),
        (
            "WorldBegin\nShape \"sphere\" \"float zmax\" 0.5",
            "scene.pbrt:2:",
            "partial",
        ),
        ("Shape \"sphere\"", "scene.pbrt:1:", "after WorldBegin"),
        (
            "WorldBegin\nLightSource \"infinite\" \"point3 portal\" [0 0 0 1 0 0 1 1 0 0 1 0]",
            "scene.pbrt:2:",
            "portal",
        ),
        (
            "WorldBegin\nScale 1 2 1\nShape \"sphere\"",
            "scene.pbrt:3:",
            "uniform scale",
        ),
    ];
    for (text, line, what) in cases {
        let e = fails(text);
        assert!(e.contains(line) && e.contains(what), "{text:?} → {e}");
    }
}

#[test]
fn lenient_mode_turns_unsupported_into_warnings() {
    let text = "WorldBegin\nFrobnicate 1 [ 2 ] \"x\"\nShape \"sphere\" \"float foo\" 2\nShape \"cylinder\"";
    let s = parse_str(text, Path::new("scene.pbrt"), true).unwrap();
    assert_eq!(s.shapes.len(), 1);
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("scene.pbrt:2") && w.contains("Frobnicate")),
        "{:?}",
        s.warnings
    );
    assert!(s
        .warnings
        .iter()
        .any(|w| w.contains("scene.pbrt:3") && w.contains("foo")));
    assert!(s
        .warnings
        .iter()
        .any(|w| w.contains("scene.pbrt:4") && w.contains("cylinder")));
}

#[test]
fn example_scene_parses_into_the_expected_ir() {
    let s = parse_file(&data("example.pbrt"), false).unwrap();
    assert_eq!(
        (s.film.width, s.film.height, s.spp, s.max_depth),
        (320, 240, 64, 20)
    );
    assert_eq!(s.film.filename, "fog.exr");
    assert_eq!(s.filter, PbrtFilter::Box { radius: [0.5, 0.5] });
    assert!(close(s.camera.position, Vec3::new(0.0, 1.0, 6.0)));
    assert!(close(s.camera.forward, -Vec3::Z));
    assert_eq!(s.camera.screen_window, [-4.0 / 3.0, 4.0 / 3.0, -1.0, 1.0]);
    assert_eq!(s.lights.len(), 2);
    let PbrtLight::Distant {
        direction,
        radiance,
    } = s.lights[0]
    else {
        panic!()
    };
    assert!(close(direction, Vec3::new(1.0, 4.0, 2.0).normalize()));
    assert!(close(radiance, Rgb::new(3.0, 2.85, 2.7)));
    let PbrtLight::InfiniteUniform { radiance } = s.lights[1] else {
        panic!()
    };
    assert!(close(radiance, Rgb::new(0.4, 0.5, 0.7)));
    assert_eq!(s.media.len(), 1);
    let PbrtMediumKind::Homogeneous {
        sigma_a,
        sigma_s,
        scale,
        g,
        le,
    } = s.media[0].kind
    else {
        panic!()
    };
    assert_eq!(
        (sigma_a, sigma_s, scale, g, le),
        (
            Rgb::splat(0.05),
            Rgb::new(0.8, 0.9, 1.0),
            2.0,
            0.3,
            Rgb::ZERO
        )
    );
    assert_eq!(s.shapes.len(), 2);
    let PbrtGeometry::Quads(q) = &s.shapes[0].geometry else {
        panic!()
    };
    assert_eq!(q.len(), 1);
    assert!((q[0][1] - q[0][0]).cross(q[0][2] - q[0][0]).y != 0.0);
    assert_eq!(
        s.shapes[0].material,
        PbrtMaterial::Diffuse(Rgb::new(0.4, 0.4, 0.35))
    );
    assert_eq!(
        (
            s.shapes[0].inside.as_deref(),
            s.shapes[0].outside.as_deref()
        ),
        (None, None)
    );
    let PbrtGeometry::Sphere {
        center,
        radius,
        inward_normal,
    } = s.shapes[1].geometry
    else {
        panic!()
    };
    assert!(close(center, Vec3::Y) && radius == 1.0 && !inward_normal);
    assert_eq!(s.shapes[1].material, PbrtMaterial::Interface);
    assert_eq!(
        (
            s.shapes[1].inside.as_deref(),
            s.shapes[1].outside.as_deref()
        ),
        (Some("fog"), None)
    );
    assert_eq!(s.camera_medium, None);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}
