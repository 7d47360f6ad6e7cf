//! Volume path guiding (`guiding = true`, `brume::guide`): the learned directional histogram
//! samples what its pdf says, the trained guide points where the light comes from, a guided
//! render converges to the unguided one, and its image depends on (scene, spp, seed) only.

mod common;

use brume::guide::{bin_of, DirHist, BINS};
use brume::integrator::Integrator;
use brume::math::Vec3;
use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use common::chi2::SphereChi2;
use common::scenes::{assert_agree, scene};

/// Thin fog in a box lit by a sun behind the camera, plus a dim sky: most of the multiple
/// scattering the camera sees comes back from near the sun's direction.
fn fog(guiding: bool, size: u32) -> String {
    format!(
        r#"
        [integrator]
        type = "path"
        guiding = {guiding}
        [camera]
        type = "perspective"
        position = [0, 0, 4]
        look_at = [0, 0, 0]
        fov = 40
        [film]
        resolution = [{size}, {size}]
        [[light]]
        type = "directional"
        direction = [0.3, -0.2, -1.0]
        irradiance = 4.0
        [[light]]
        type = "environment"
        radiance = [0.05, 0.07, 0.1]
        [[medium]]
        type = "homogeneous"
        shape = {{ type = "box", min = [-2, -2, -2], max = [2, 2, 2] }}
        sigma_s = [0.5, 0.6, 0.7]
        sigma_a = 0.02
        phase = {{ type = "hg", g = 0.7 }}
        "#
    )
}

#[test]
fn the_histogram_samples_its_pdf() {
    // Uneven weights, some cells empty (they keep the uniform floor).
    let mut w = [0.0; BINS];
    for (b, x) in w.iter_mut().enumerate() {
        *x = match b % 7 {
            0 => 0.0,
            k => (k * k) as f64 + (b / 16) as f64,
        };
    }
    let h = DirHist::from_weights(&w).expect("positive weights");
    for axis in [Vec3::Z, Vec3::new(0.3, -0.5, 0.8)] {
        // The pdf jumps at the cells' edges, which the χ² bins do not follow: a fine
        // quadrature integrates it over each bin.
        let chi2 = SphereChi2 {
            subdivisions: 24,
            ..SphereChi2::new(axis, 5)
        };
        let r = chi2.run(|u| Some(h.sample(u).0), |d| h.pdf(d));
        assert!(
            (r.pdf_integral - 1.0).abs() < 2e-3,
            "∫ pdf = {}",
            r.pdf_integral
        );
        assert_eq!(r.failed, 0);
        r.chi2.assert_accepts(1e-3, "guide histogram");
    }
    // Every sampled direction lands in a cell the histogram gives probability to, and
    // `bin_of` agrees with where `sample` put it.
    // A sample's pdf is the pdf of where it landed: `bin_of` finds the cell `sample` drew
    // (directions on a cell's edge may land either side; none should in 10⁵ samples).
    let mut s = brume::sampler::Sampler::from_seed(9);
    for _ in 0..100_000 {
        let (d, p) = h.sample(s.next_2d());
        assert!(p > 0.0 && bin_of(d) < BINS);
        assert_eq!(h.pdf(d), p, "{d:?}");
    }
    // The cells are equal in solid angle: uniform directions fill them evenly.
    let mut counts = [0.0; BINS];
    for _ in 0..BINS * 1000 {
        let (u, v) = s.next_2d();
        let z = 2.0 * u - 1.0;
        let r = (1.0 - z * z).sqrt();
        let phi = 2.0 * std::f64::consts::PI * v;
        counts[bin_of(Vec3::new(r * phi.cos(), r * phi.sin(), z))] += 1.0;
    }
    common::chi2::chi2_counts(&counts, &[1000.0; BINS], 5.0).assert_accepts(1e-3, "bin_of");
    assert!(DirHist::from_weights(&[0.0; BINS]).is_none());
}

/// The trained scene (its path tracer holds the guide).
fn trained(text: &str, seed: u64) -> Scene {
    brume::guide::train(&scene(text), seed).expect("guiding applies to this scene")
}

#[test]
fn the_trained_guide_points_towards_the_light() {
    let s = trained(&fog(true, 16), 3);
    let Integrator::Path(t) = &s.integrator else {
        panic!("a path tracer")
    };
    let g = t.guide.as_ref().expect("a guide");
    assert!(g.leaves() > 0);
    // At the fog's centre, light scattered forward once arrives from around the sun.
    let to_sun = -Vec3::new(0.3, -0.2, -1.0).normalize();
    let h = g.at(Vec3::ZERO).expect("light reaches the centre");
    let towards = h.pdf(to_sun);
    let away = h.pdf(-to_sun);
    assert!(
        towards > 3.0 * away && towards > 1.0 / (4.0 * std::f64::consts::PI),
        "pdf towards the sun {towards}, away {away}"
    );
    // Without `guiding` (or with a meter camera) nothing is trained.
    assert!(brume::guide::train(&scene(&fog(false, 16)), 3).is_none());
}

/// Mean over the image per channel and its standard error.
fn image_mean(text: &str, spp: u32, seed: u64) -> ([f64; 3], [f64; 3]) {
    let s = scene(text);
    let f = render(
        &s,
        &RenderOptions {
            spp,
            seed,
            ..Default::default()
        },
    )
    .unwrap()
    .film;
    let (mut m, mut v) = ([0.0; 3], [0.0; 3]);
    let n = (f.width * f.height) as f64;
    for y in 0..f.height {
        for x in 0..f.width {
            let (c, _) = f.mean(x, y);
            let se = f.std_error(x, y);
            for k in 0..3 {
                m[k] += c[k] / n;
                v[k] += (se[k] / n).powi(2);
            }
        }
    }
    (m, v.map(f64::sqrt))
}

#[test]
fn a_guided_render_converges_to_the_unguided_one() {
    // Both estimators are unbiased; their means over a small image agree within 5σ.
    let unguided = image_mean(&fog(false, 6), 4096, 1);
    let guided = image_mean(&fog(true, 6), 4096, 2);
    assert_agree("unguided against guided", unguided, guided, 5.0);
    for c in 0..3 {
        let (m, se) = (unguided.0[c], unguided.1[c]);
        assert!(m > 0.01 && se < 0.02 * m, "channel {c}: {m} ± {se}");
    }
}

#[test]
fn guided_images_depend_on_the_scene_seed_and_spp_only() {
    let s = scene(&fog(true, 13));
    let opts = |threads: usize, crop: Option<[u32; 4]>| RenderOptions {
        spp: 6,
        seed: 4,
        threads: Some(threads),
        crop,
        ..Default::default()
    };
    let one = render(&s, &opts(1, None)).unwrap().film;
    let two = render(&s, &opts(2, None)).unwrap().film;
    let bits = |f: &brume::film::Film| -> Vec<u32> {
        f.rgba_f32().iter().flatten().map(|x| x.to_bits()).collect()
    };
    assert_eq!(bits(&one), bits(&two));
    // A crop trains the full frame's guide, so its pixels are the full render's.
    let crop = render(&s, &opts(2, Some([3, 4, 9, 8]))).unwrap().film;
    for y in 0..4 {
        for x in 0..6 {
            let (a, _) = crop.mean(x, y);
            let (b, _) = one.mean(x + 3, y + 4);
            assert_eq!(
                a.to_array().map(f64::to_bits),
                b.to_array().map(f64::to_bits)
            );
        }
    }
    // Guiding changes the image (it is not silently off).
    let off = render(&scene(&fog(false, 13)), &opts(2, None))
        .unwrap()
        .film;
    assert_ne!(bits(&one), bits(&off));
}
