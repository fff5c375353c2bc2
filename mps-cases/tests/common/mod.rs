//! Helpers shared by the integration tests of the exact-wave starts.

use mps_cases::solitary_exact::{ExactSolitaryParams, ExactSolitaryWave};
use mps_cases::Scene;

/// Every fluid particle of `scene` lies under the exact wave of height `height` on depth
/// `depth` with its crest at `x0`, satisfies `inside`, and carries the exact velocity at its
/// position (1e-13 m/s); returns how many were checked.
pub fn assert_exact_wave(
    scene: &Scene,
    (depth, height, x0): (f64, f64, f64),
    inside: impl Fn(mps_core::Vec2) -> bool,
) -> usize {
    let w =
        ExactSolitaryWave::new(depth, height, x0, 9.81, &ExactSolitaryParams::default()).unwrap();
    let p = &scene.particles;
    let mut checked = 0;
    for i in 0..p.len() {
        if p.kind[i] != mps_core::ParticleKind::Fluid {
            continue;
        }
        let r = p.pos[i];
        assert!(
            r.y < depth + w.eta(r.x),
            "particle above the surface at {r:?}"
        );
        assert!(inside(r), "particle outside the fluid region at {r:?}");
        let v = w.velocity(r.x, r.y).unwrap();
        assert!(
            (p.vel[i] - v).norm() < 1e-13,
            "{r:?}: {:?} vs {v:?}",
            p.vel[i]
        );
        checked += 1;
    }
    checked
}
