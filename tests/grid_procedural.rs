//! Procedural fields: baked grids reproduce the analytic fields; parameters parse strictly.

use brume::grid::procedural::{bake, Bake, Field, Gaussian, Noise, Shape};
use brume::grid::Storage;
use glam::DVec3;

fn cube(res: usize, half: f64) -> Bake {
    Bake {
        min: [-half; 3],
        max: [half; 3],
        resolution: [res; 3],
        storage: Storage::F32,
    }
}

#[test]
fn sphere_sdf_grid_matches_analytic_distance_and_normals() {
    let f = Field::SphereSdf {
        centre: [0.1, -0.2, 0.0],
        radius: 1.0,
    };
    let b = cube(49, 2.0);
    let g = bake("sdf", &f, &b).unwrap();
    let h = 4.0 / 48.0;
    let c = DVec3::new(0.1, -0.2, 0.0);
    for i in 0..200 {
        let t = i as f64 * 0.618;
        let p = DVec3::new(t.sin(), (1.3 * t).cos(), (0.7 * t).sin()) * 1.5;
        let exact = f.eval(p);
        // Trilinear error ≤ h²/8·(f_xx + f_yy + f_zz) = h²/8 · 2/r over the cell (+ f32
        // rounding); the cell's nearest point to the centre is within √3·h of p.
        let r = (p - c).length();
        if r < 0.5 {
            continue;
        }
        let bound = h * h / 8.0 * 2.0 / (r - 3f64.sqrt() * h) + 1e-5;
        assert!((g.sample_world(p) as f64 - exact).abs() <= bound);
    }
    for d in [DVec3::X, DVec3::new(0.3, 0.9, -0.2).normalize()] {
        let n = g.normal_world(c + d).unwrap();
        assert!(n.dot(-d) > 0.999, "{n}");
    }
    assert!(g.background() > 3.0);
}

#[test]
fn fog_fields_have_the_documented_values() {
    let blobs = Field::Gaussians {
        blobs: vec![Gaussian {
            centre: [0.0; 3],
            sigma: 0.3,
            weight: 2.0,
        }],
    };
    let g = bake("blob", &blobs, &cube(41, 1.0)).unwrap();
    assert!((g.sample_world(DVec3::ZERO) - 2.0).abs() < 1e-5);
    let at = DVec3::new(0.3, 0.0, 0.0);
    assert!((g.sample_world(at) as f64 - 2.0 * (-0.5f64).exp()).abs() < 5e-3);
    assert_eq!(g.background(), 0.0);

    let fog = Field::SdfFog {
        shapes: vec![
            Shape::Sphere {
                centre: [-0.5, 0.0, 0.0],
                radius: 0.3,
            },
            Shape::Box {
                centre: [0.5, 0.0, 0.0],
                half_size: [0.2, 0.3, 0.2],
            },
        ],
        edge: 0.1,
        density: 3.0,
    };
    assert_eq!(fog.eval(DVec3::new(-0.5, 0.0, 0.0)), 3.0);
    assert_eq!(fog.eval(DVec3::new(0.5, 0.25, 0.0)), 3.0);
    assert_eq!(fog.eval(DVec3::new(0.0, 0.0, 0.0)), 0.0);
    assert!((fog.eval(DVec3::new(-0.2, 0.0, 0.0)) - 1.5).abs() < 1e-12);
    let g = bake("fog", &fog, &cube(33, 1.0)).unwrap();
    let (lo, hi) = g.value_range();
    assert!(lo == 0.0 && hi == 3.0);

    let cloud = Field::Cloud {
        centre: [0.0; 3],
        radii: [0.8, 0.5, 0.8],
        density: 1.0,
        edge: 0.3,
        amplitude: 0.4,
        noise: Noise::default(),
    };
    let g1 = bake("cloud", &cloud, &cube(24, 1.0)).unwrap();
    let g2 = bake("cloud", &cloud, &cube(24, 1.0)).unwrap();
    let (lo, hi) = g1.value_range();
    assert!(lo >= 0.0 && hi <= 1.0 && hi > 0.5);
    for i in 0..50 {
        let p = DVec3::splat(i as f64 / 50.0 - 0.5);
        assert_eq!(g1.sample_world(p), g2.sample_world(p));
    }
    // Outside the ellipsoid plus the noise amplitude the cloud is empty.
    assert_eq!(cloud.eval(DVec3::new(0.0, 0.95, 0.0)), 0.0);
}

#[test]
fn parameters_parse_strictly_and_validate() {
    let ok: Field = toml::from_str(
        "type = \"sdf_fog\"\nedge = 0.1\nshapes = [{ type = \"sphere\", centre = [0,0,0], radius = 1.0 }]\n",
    )
    .unwrap();
    assert!(matches!(ok, Field::SdfFog { density, .. } if density == 1.0));
    assert!(toml::from_str::<Field>(
        "type = \"sphere_sdf\"\ncentre = [0,0,0]\nradius = 1\ncolour = 2\n"
    )
    .is_err());
    let b: Bake =
        toml::from_str("min = [0,0,0]\nmax = [1,1,1]\nresolution = [8,8,8]\nstorage = \"f16\"\n")
            .unwrap();
    assert_eq!(b.storage, Storage::F16);
    let bad = Field::Gaussians {
        blobs: vec![Gaussian {
            centre: [0.0; 3],
            sigma: 0.0,
            weight: 1.0,
        }],
    };
    assert!(bake("b", &bad, &b).is_err());
    let mut tiny = b.clone();
    tiny.resolution = [1, 8, 8];
    assert!(bake("s", &ok, &tiny).is_err());
    let g = bake("h", &ok, &b).unwrap();
    assert_eq!(g.storage(), Storage::F16);
}
