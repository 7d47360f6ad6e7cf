//! The work counters of `brume::stats` on scenes where the path tracer's counts are known
//! exactly. One test in its own binary: the counters are process-wide, so a render running
//! beside it in another test thread would add to them.

mod common;
use brume::render::{render, RenderOptions};
use common::scenes::scene;

fn counts(text: &str, spp: u32) -> brume::stats::Totals {
    render(
        &scene(text),
        &RenderOptions {
            spp,
            seed: 9,
            threads: Some(2),
            ..Default::default()
        },
    )
    .unwrap()
    .stats
}

#[test]
fn path_vertices_and_tentative_collisions_are_counted_exactly() {
    // An infinite medium without lights, roulette after the depth cap: every path scatters
    // exactly max_depth = 5 times, and its sixth flight ends at a real collision too. A
    // homogeneous medium's majorant is exact, so each flight has one tentative collision.
    let infinite = r#"
        [integrator]
        type = "path"
        max_depth = 5
        rr_depth = 10
        [camera]
        type = "radiance_meter"
        position = [0.0, 0.0, 0.0]
        direction = [0.3, -0.2, 1.0]
        [[medium]]
        type = "homogeneous"
        shape = { type = "everywhere" }
        sigma_s = 0.8
        sigma_a = 0.2
        "#;
    let spp = 1000;
    let t = counts(infinite, spp);
    assert_eq!(t.scatterings, 5 * spp as u64, "{t:?}");
    assert_eq!(t.surface_events, 0, "{t:?}");
    assert_eq!(t.flight_collisions, 6 * spp as u64, "{t:?}");
    assert_eq!(
        t.collisions, t.flight_collisions,
        "no light, no shadow ray: {t:?}"
    );
    // A floor seen from above with a sun and no medium: one surface vertex per path, since a
    // ray leaving a plane upwards never meets it again.
    let floor = r#"
        [integrator]
        type = "path"
        max_depth = 3
        [camera]
        type = "radiance_meter"
        position = [0.0, 1.0, 0.0]
        direction = [0.2, -1.0, 0.1]
        [[light]]
        type = "directional"
        direction = [-0.3, -1.0, -0.2]
        irradiance = 1.0
        [[surface]]
        type = "plane"
        albedo = 0.5
        "#;
    let t = counts(floor, spp);
    assert_eq!(
        (t.surface_events, t.scatterings, t.collisions),
        (spp as u64, 0, 0),
        "{t:?}"
    );
}
