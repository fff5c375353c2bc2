//! The built-in cases are their shipped case files: for every case, every sweep member and
//! the resolutions 0.5 (the snapshot test's), 1 and 2 (and 4 for still water), the scene the
//! case builds (through the case-file loader on `mps-cases/cases/*.toml`) equals, bit for
//! bit, the scene of the Rust geometry builders it replaced (`rust_scene`, the naive twin):
//! positions, velocities, pressures, kinds, wall-surface points, body indices, rest
//! positions and motion, and every solver parameter. So the solver sees the same input and
//! every result (insta snapshots included) is unchanged by the switch.

use mps_cases::landslide::Landslide;
use mps_cases::solitary::SolitaryVelocity;
use mps_cases::solitary_slope::{self, SolitarySlope};
use mps_cases::solitary_wall::{self, SolitaryWall};
use mps_cases::still_water::StillWater;
use mps_cases::{casefile, Case, Scene};

mod common;

fn bits(v: &[mps_core::math::Vec2]) -> Vec<(u64, u64)> {
    v.iter().map(|r| (r.x.to_bits(), r.y.to_bits())).collect()
}

/// Asserts that two scenes are bit-identical, except the computational box: the domain
/// bounds only end a run when a fluid particle leaves them (`ParticleEscaped`), and the
/// files place them to within one spacing of the Rust builders (which pad the wall tops and
/// the slope diagonals by formulas the coordinate forms do not all reproduce bit for bit).
fn assert_bit_identical(label: &str, a: &Scene, b: &Scene) {
    let (pa, pb) = (&a.particles, &b.particles);
    assert_eq!(pa.len(), pb.len(), "{label}: particle counts");
    let first_diff = |x: &[(u64, u64)], y: &[(u64, u64)]| x.iter().zip(y).position(|(p, q)| p != q);
    if let Some(i) = first_diff(&bits(&pa.pos), &bits(&pb.pos)) {
        panic!("{label}: position {i}: {:?} vs {:?}", pa.pos[i], pb.pos[i]);
    }
    if let Some(i) = first_diff(&bits(&pa.vel), &bits(&pb.vel)) {
        panic!("{label}: velocity {i}: {:?} vs {:?}", pa.vel[i], pb.vel[i]);
    }
    assert_eq!(pa.kind, pb.kind, "{label}: kinds");
    let pbits = |p: &[f64]| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    if let Some(i) = (0..pa.len()).find(|&i| pa.pressure[i].to_bits() != pb.pressure[i].to_bits()) {
        panic!(
            "{label}: pressure {i} at {:?}: {} vs {}",
            pa.pos[i], pa.pressure[i], pb.pressure[i]
        );
    }
    if let Some(i) = first_diff(&bits(&pa.wall_normal), &bits(&pb.wall_normal)) {
        panic!(
            "{label}: wall normal {i} at {:?} ({:?}): {:?} vs {:?}",
            pa.pos[i], pa.kind[i], pa.wall_normal[i], pb.wall_normal[i]
        );
    }
    assert_eq!(
        pbits(&pa.wall_dist),
        pbits(&pb.wall_dist),
        "{label}: wall distances"
    );
    assert_eq!(pa.body, pb.body, "{label}: body flags");
    // Every other parameter, through its full debug form (shortest round-trip decimals, so
    // equal text is equal bits).
    let key = |s: &Scene| {
        let mut p = s.params.clone();
        p.domain_min = mps_core::math::Vec2::zeros();
        p.domain_max = mps_core::math::Vec2::zeros();
        format!("{p:?}")
    };
    assert_eq!(key(a), key(b), "{label}: solver parameters");
    let l0 = a.params.l0;
    for (x, y, what) in [
        (a.params.domain_min, b.params.domain_min, "domain min"),
        (a.params.domain_max, b.params.domain_max, "domain max"),
    ] {
        assert!((x - y).abs().max() <= l0, "{label}: {what} {x:?} vs {y:?}");
    }
    assert_eq!(
        a.end_time.to_bits(),
        b.end_time.to_bits(),
        "{label}: end time"
    );
    assert_eq!(a.bodies.len(), b.bodies.len(), "{label}: bodies");
    for (ba, bb) in a.bodies.iter().zip(&b.bodies) {
        assert_eq!(ba.particles, bb.particles, "{label}: body particles");
        assert_eq!(
            bits(&ba.rest),
            bits(&bb.rest),
            "{label}: body rest positions"
        );
        for k in 0..=200 {
            let t = k as f64 * 0.01;
            let (da, db) = (ba.motion.displacement(t), bb.motion.displacement(t));
            let (va, vb) = (ba.motion.velocity(t), bb.motion.velocity(t));
            let (aa, ab) = (ba.motion.acceleration(t), bb.motion.acceleration(t));
            assert_eq!(
                bits(&[da, va, aa]),
                bits(&[db, vb, ab]),
                "{label}: motion at {t} s"
            );
        }
    }
}

fn check(label: &str, case: &dyn Case, twin: impl Fn(f64) -> Scene, resolutions: &[f64]) {
    for &r in resolutions {
        let a = case
            .build(r)
            .unwrap_or_else(|e| panic!("{label} at {r}: {e}"));
        let b = twin(r);
        assert_bit_identical(&format!("{label} at resolution {r}"), &a, &b);
    }
}

#[test]
fn still_water_is_its_file_at_every_resolution() {
    check(
        "still-water",
        &StillWater,
        |r| StillWater.rust_scene(r).unwrap(),
        &[0.5, 1.0, 2.0, 4.0],
    );
}

#[test]
fn every_solitary_wall_member_is_its_file() {
    for velocity in [SolitaryVelocity::Consistent, SolitaryVelocity::PaperEq30] {
        for hh in solitary_wall::SWEEP {
            let case = SolitaryWall {
                h_over_h: hh,
                velocity,
            };
            let label = format!("solitary-wall H/h={hh:.2} {}", velocity.slug());
            check(
                &label,
                &case,
                |r| {
                    solitary_wall::wave_tank_scene(
                        &case,
                        solitary_wall::LENGTH,
                        solitary_wall::X0,
                        solitary_wall::END_TIME,
                        r,
                    )
                    .unwrap()
                },
                &[0.5, 1.0, 2.0],
            );
        }
    }
}

#[test]
fn every_solitary_flume_member_is_its_file() {
    for hh in solitary_wall::SWEEP {
        let case = SolitaryWall {
            h_over_h: hh,
            velocity: SolitaryVelocity::Consistent,
        };
        let flume = solitary_wall::SolitaryFlume {
            h_over_h: hh,
            start: solitary_wall::FlumeStart::LongWave,
        };
        check(
            &format!("solitary-flume H/h={hh:.2}"),
            &flume,
            |r| {
                solitary_wall::wave_tank_scene(
                    &case,
                    solitary_wall::FLUME_LENGTH,
                    solitary_wall::FLUME_X0,
                    solitary_wall::FLUME_END_TIME,
                    r,
                )
                .unwrap()
            },
            // The flume holds ~5800 particles at resolution 1; resolution 2 (~23000) is
            // left to the wall tank, which shares the builder and the file layout.
            &[0.5, 1.0],
        );
    }
}

#[test]
fn every_solitary_slope_member_is_its_file() {
    for velocity in [SolitaryVelocity::Consistent, SolitaryVelocity::PaperEq30] {
        for h in solitary_slope::SWEEP {
            let case = SolitarySlope {
                velocity,
                ..SolitarySlope::member(h)
            };
            check(
                &format!("solitary-slope h={h:.2} {}", velocity.slug()),
                &case,
                |r| case.rust_scene(r).unwrap(),
                &[0.5, 1.0, 2.0],
            );
        }
    }
}

#[test]
fn landslide_is_its_file() {
    let case = Landslide::default();
    check(
        "landslide",
        &case,
        |r| case.rust_scene(r).unwrap(),
        &[0.5, 1.0, 2.0],
    );
}

/// The members of the shipped sweeps are the Rust sweeps, in order (the metric suffixes and
/// the report depend on them).
#[test]
fn shipped_sweeps_list_the_builtin_members() {
    let labels = |name: &str, text: &str| -> Vec<String> {
        casefile::shipped(name, text)
            .unwrap()
            .members
            .iter()
            .map(|(l, _)| format!("[{l}]"))
            .collect()
    };
    let wall: Vec<String> = mps_cases::case_by_id("solitary-wall")
        .unwrap()
        .sweep()
        .into_iter()
        .map(|(s, _)| s)
        .collect();
    assert_eq!(wall.len(), 7);
    assert_eq!(labels("solitary-wall.toml", solitary_wall::WALL_FILE), wall);
    let flume: Vec<String> = mps_cases::case_by_id("solitary-flume")
        .unwrap()
        .sweep()
        .into_iter()
        .map(|(s, _)| s)
        .collect();
    assert_eq!(
        labels("solitary-flume.toml", solitary_wall::FLUME_FILE),
        flume
    );
    let slope: Vec<String> = mps_cases::case_by_id("solitary-slope")
        .unwrap()
        .sweep()
        .into_iter()
        .map(|(s, _)| s)
        .collect();
    assert_eq!(slope.len(), 6);
    assert_eq!(
        labels("solitary-slope.toml", solitary_slope::CASE_FILE),
        slope
    );
}

/// `solitary-flume-exact` is the shipped flume with the exact wave: the same walls (bit for
/// bit) and every fluid particle under the exact surface with the exact velocity there.
#[test]
fn exact_flume_is_the_flume_with_the_exact_wave() {
    let member = |start| solitary_wall::SolitaryFlume {
        h_over_h: 0.40,
        start,
    };
    let exact = member(solitary_wall::FlumeStart::Exact).build(0.5).unwrap();
    let long_wave = member(solitary_wall::FlumeStart::LongWave)
        .build(0.5)
        .unwrap();
    let solid = |s: &mps_cases::Scene| -> Vec<(u64, u64)> {
        let p = &s.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] != mps_core::ParticleKind::Fluid)
            .map(|i| (p.pos[i].x.to_bits(), p.pos[i].y.to_bits()))
            .collect()
    };
    assert_eq!(solid(&exact), solid(&long_wave));
    let wave = (0.5, 0.4 * 0.5, solitary_wall::FLUME_X0);
    let n = common::assert_exact_wave(&exact, wave, |_| true);
    assert!(n > 1000, "{n} fluid particles");
}
