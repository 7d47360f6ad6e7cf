//! Slab reflectance and transmittance: an index-matched slab of optical thickness τ under
//! collimated normal incidence, measured with irradiance meters above (facing the slab) and below.
//!
//! References: adding–doubling by iadpython 0.5.3 at 24 quadrature points (script and its full
//! output, with 16/24/32-point convergence, in `tests/data/slab/make_references.py`); 16 and 24
//! points agree to 1e-5 while 32 is known to be unstable in that version. The first case is also the
//! one quoted in the issue (R = 0.09739, T = 0.66096).

mod common;
use common::scenes::{assert_close, meter};

fn slab(tau: f64, albedo: f64, g: f64, below: bool) -> String {
    let (y, ny) = if below {
        (-1e-3, 1.0)
    } else {
        (tau + 1e-3, -1.0)
    };
    format!(
        r#"
        [integrator]
        type = "path"
        max_depth = 1000
        [camera]
        type = "irradiance_meter"
        position = [0.0, {y}, 0.0]
        normal = [0.0, {ny}, 0.0]
        [[light]]
        type = "directional"
        direction = [0.0, -1.0, 0.0]
        irradiance = 1.0
        [[medium]]
        type = "homogeneous"
        shape = {{ type = "box", min = [-1000, 0, -1000], max = [1000, {tau}, 1000] }}
        sigma_s = {albedo}
        sigma_a = {absorb}
        phase = {{ type = "hg", g = {g} }}
        "#,
        absorb = 1.0 - albedo
    )
}

#[test]
fn slab_reflectance_and_transmittance_match_adding_doubling() {
    // (τ, albedo, g, R, T)
    let cases = [
        (2.0, 0.9, 0.75, 0.097395, 0.660958),
        (1.0, 0.5, 0.0, 0.099119, 0.446058),
        (4.0, 0.99, 0.9, 0.110026, 0.835001),
        (0.5, 0.8, -0.5, 0.213112, 0.672805),
        (8.0, 0.95, 0.5, 0.398204, 0.112501),
    ];
    for (i, (tau, a, g, r, t)) in cases.into_iter().enumerate() {
        let (m, se) = meter(&slab(tau, a, g, false), 60000, 100 + i as u64);
        assert_close(&format!("R τ={tau} a={a} g={g}"), m, se, [r; 3], 5.0, 1e-4);
        let (m, se) = meter(&slab(tau, a, g, true), 60000, 200 + i as u64);
        assert_close(&format!("T τ={tau} a={a} g={g}"), m, se, [t; 3], 5.0, 1e-4);
    }
}
