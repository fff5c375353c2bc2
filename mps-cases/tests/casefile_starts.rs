//! Case-file starts and load checks: the solitary hump released from rest, the exact
//! solitary-wave starts on the flat bed and on the slope, bodies that overlap the fluid or the
//! walls, and a pressure probe in a scene without walls.

use mps_cases::casefile;
use mps_cases::Scene;
use std::path::Path;

mod common;
use common::assert_exact_wave;
#[allow(dead_code)]
mod casefile_common;
use casefile_common::{assert_err, base, load_err, replace, step_scene};

/// `initial.velocity = "rest"` releases the solitary hump from rest: the same particles as
/// the shipped wall file (the surface is the same Eq. 29 profile) with every velocity zero,
/// while the default form moves them (the crest particles at about c H/(h + H)). An unknown
/// form is refused with the three choices named.
#[test]
fn solitary_hump_released_from_rest() {
    let text = std::fs::read_to_string(casefile::shipped_dir().join("solitary-wall.toml"))
        .expect("shipped wall file");
    let moving = casefile::from_str(&text, "bad.toml", Path::new("."))
        .and_then(|c| c.build_scene(1.0))
        .expect("wall scene");
    let rest_text = replace(&text, "velocity = \"consistent\"", "velocity = \"rest\"");
    let rest = casefile::from_str(&rest_text, "bad.toml", Path::new("."))
        .and_then(|c| c.build_scene(1.0))
        .expect("rest scene");
    assert_eq!(moving.particles.len(), rest.particles.len());
    let fastest = |s: &Scene| s.particles.vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
    assert!(fastest(&moving) > 0.5, "{}", fastest(&moving));
    assert_eq!(fastest(&rest), 0.0);
    let bad = replace(&text, "velocity = \"consistent\"", "velocity = \"still\"");
    assert_err(&load_err(&bad), "initial.velocity", "\"rest\"");
    // A hump at rest is no travelling solitary wave: H/h = 1.2 builds at rest, and is
    // refused for the moving form (which breaks near H/h = 0.78).
    let high = |form: &str| {
        replace(
            &replace(&text, "height = 0.2\n", "height = 0.6\n"),
            "velocity = \"consistent\"",
            &format!("velocity = \"{form}\""),
        )
    };
    casefile::from_str(&high("rest"), "bad.toml", Path::new("."))
        .and_then(|c| c.build_scene(1.0))
        .expect("a high hump at rest builds");
    assert_err(
        &load_err(&high("consistent")),
        "initial.height",
        "H/h < 0.8",
    );
}

/// `initial.velocity = "exact"` fills the tank with the exact solitary wave: every fluid
/// particle lies below the exact surface and carries the exact velocity at its position
/// (checked against `solitary_exact` directly, so the fill and the dispatch are tested, not
/// the wave itself, which has its own tests); the surface is the exact wave's, so the particle
/// count differs from the Eq. 29 fill (the exact wave is wider than sech^2 at the same H:
/// at H/h = 0.4 it holds more water). Its height bound is the solver's range, H/h < 0.79.
#[test]
fn exact_solitary_start() {
    let text = mps_cases::SOLITARY_WALL_EXACT_FILE;
    let exact = casefile::from_str(text, "exact.toml", Path::new("."))
        .and_then(|c| c.build_scene(1.0))
        .expect("exact scene");
    let checked = assert_exact_wave(&exact, (0.5, 0.2, 1.2), |_| true);
    assert!(checked > 1400, "{checked} fluid particles");
    let long_wave = casefile::from_str(
        &replace(text, "velocity = \"exact\"", "velocity = \"consistent\""),
        "lw.toml",
        Path::new("."),
    )
    .and_then(|c| c.build_scene(1.0))
    .expect("long-wave scene");
    assert!(exact.particles.len() > long_wave.particles.len());
    let high = replace(text, "height = 0.2\n", "height = 0.395\n");
    assert_err(&load_err(&high), "initial.height", "H/h < 0.79");
    let bad = replace(text, "velocity = \"exact\"", "velocity = \"fenton\"");
    assert_err(&load_err(&bad), "initial.velocity", "\"exact\"");
}

/// The slope verification file is the shipped solitary-slope file with the exact wave: the
/// same walls and dummies (bit for bit), every fluid particle under the exact surface with the
/// exact velocity at its position, and fluid only on the fluid side of the slope.
#[test]
fn exact_solitary_start_on_the_slope() {
    let exact = casefile::from_str(
        mps_cases::SOLITARY_SLOPE_EXACT_FILE,
        "slope-exact.toml",
        Path::new("."),
    )
    .and_then(|c| c.build_scene(1.0))
    .expect("exact slope scene");
    let shipped = casefile::from_str(
        mps_cases::solitary_slope::CASE_FILE,
        "slope.toml",
        Path::new("."),
    )
    .and_then(|c| c.build_scene(1.0))
    .expect("shipped slope scene");
    let solid = |s: &mps_cases::Scene| -> Vec<(u64, u64, String)> {
        let p = &s.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] != mps_core::ParticleKind::Fluid)
            .map(|i| {
                (
                    p.pos[i].x.to_bits(),
                    p.pos[i].y.to_bits(),
                    format!("{:?}", p.kind[i]),
                )
            })
            .collect()
    };
    assert_eq!(solid(&exact), solid(&shipped), "walls and dummies differ");
    let x_toe = 3.0 - 1.0 / 60.0;
    let checked = assert_exact_wave(&exact, (0.5, 0.2, 1.2), |r| r.y > r.x - x_toe);
    assert!(checked > 1500, "{checked} fluid particles");
}

/// A body placed inside the fluid, or over the tank wall, is refused at load with its path
/// and a site of the overlap; the same body above the water (the stepped scene) loads.
#[test]
fn bodies_overlapping_fluid_or_walls_are_rejected() {
    let dir = std::env::temp_dir().join(format!("mps-casefile-overlap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = step_scene("per-wall", &dir);
    casefile::from_str(&good, "bad.toml", &dir)
        .and_then(|c| c.build_scene(1.0))
        .expect("the body above the water loads");
    let above = "polygon = [[0.12, 0.25], [0.18, 0.25], [0.18, 0.29], [0.12, 0.29]]";
    for (polygon, what) in [
        // In the water (the fluid fills y < 0.2 m).
        (
            "polygon = [[0.12, 0.10], [0.18, 0.10], [0.18, 0.14], [0.12, 0.14]]",
            "overlaps the fluid",
        ),
        // Across the right wall (x = 0.3 m) above the water.
        (
            "polygon = [[0.27, 0.25], [0.35, 0.25], [0.35, 0.29], [0.27, 0.29]]",
            "overlaps a wall or dummy particle",
        ),
    ] {
        let text = replace(&good, above, polygon);
        let e = casefile::from_str(&text, "bad.toml", &dir)
            .and_then(|c| c.build_scene(1.0))
            .err()
            .unwrap_or_else(|| panic!("accepted: {polygon}"));
        assert_err(&e, "body[0]", what);
        assert!(e.message.contains("spacings"), "{e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A pressure probe in a scene without wall particles would read another particle: the
/// still-water tank without its wall is refused at the probe.
#[test]
fn a_pressure_probe_without_walls_is_rejected() {
    let text = replace(
        &base(),
        "[[wall]]\npoints = [[0.0, 0.302], [0.0, 0.0], [0.2, 0.0], [0.2, 0.302]]",
        "",
    );
    let e = load_err(&text);
    assert_err(&e, "probe[0]", "no wall particle");
}
