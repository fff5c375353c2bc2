//! Solitary-wave wall case (paper section 5.2): geometry and initial condition at coarse
//! resolution, the divergence of the two initial velocity fields, the initial-state probe,
//! and short smoke runs of one member and of the sweep.

use mps_cases::solitary::SolitaryVelocity;
use mps_cases::solitary_wall::{
    celerity_fit, crest_fit, flume_celerity, RunUpProbe, SolitaryWall, SolitaryWallSweep, DEPTH,
    LENGTH, SWEEP, X0,
};
use mps_cases::{run_case, Case, RunOptions};
use mps_core::grid::Neighbours;
use mps_core::operators::divergence_into;
use mps_core::weight::{LatticeSums, Standard};
use mps_core::{ParticleKind, Simulation};

fn member(hh: f64, velocity: SolitaryVelocity) -> SolitaryWall {
    SolitaryWall {
        h_over_h: hh,
        velocity,
    }
}

#[test]
fn fluid_volume_is_still_water_plus_wave_within_one_particle_row() {
    for res in [0.5, 1.0] {
        for &hh in &SWEEP {
            let case = member(hh, SolitaryVelocity::Consistent);
            let scene = case.build(res).expect("scene");
            let l0 = scene.params.l0;
            let n = scene.particles.count(ParticleKind::Fluid) as f64;
            let wave = case.wave(9.81);
            let exact = DEPTH * LENGTH + wave.eta_integral(0.0, LENGTH);
            let vol = n * l0 * l0;
            // One particle row: L * l0.
            assert!(
                (vol - exact).abs() < LENGTH * l0,
                "res {res} H/h {hh}: {vol} vs {exact} (row {})",
                LENGTH * l0
            );
            // In practice the column errors are +-l0/2 and cancel: much better than a row.
            assert!(
                (vol - exact).abs() < 0.1 * LENGTH * l0,
                "res {res} H/h {hh}: {vol} vs {exact}"
            );
        }
    }
}

#[test]
fn paper_resolution_particle_count_is_close_to_the_papers_1600() {
    let scene = member(0.40, SolitaryVelocity::Consistent)
        .build(1.0)
        .expect("scene");
    let n = scene.particles.count(ParticleKind::Fluid);
    assert!((1300..1800).contains(&n), "{n} fluid particles");
    assert!((scene.params.l0 - 0.5 / 14.0).abs() < 1e-15);
}

/// RMS of the discrete MPS divergence (Eq. 8 style, `d/n0 sum (u_j - u_i).r_ij w / r^2`,
/// radius of the number density) over interior fluid particles whose whole neighbourhood is
/// fluid (at least `re` from the bed, the walls and the surface), scaled by `h/c`.
fn interior_divergence(velocity: SolitaryVelocity, res: f64) -> f64 {
    let case = member(0.40, velocity);
    let scene = case.build(res).expect("scene");
    let p = &scene.particles;
    let l0 = scene.params.l0;
    let re = scene.params.radii.gradient * l0;
    let mut nb = Neighbours::new(scene.params.radii.max(l0), 0.0);
    nb.rebuild(&p.pos);
    let n0 = LatticeSums::from_lattice::<Standard>(l0, re).n0;
    let mut div = vec![0.0; p.len()];
    divergence_into(&nb, &p.vel, re, n0, &mut div);
    let wave = case.wave(9.81);
    let mut s = 0.0;
    let mut k = 0usize;
    for i in 0..p.len() {
        let r = p.pos[i];
        let interior = p.kind[i] == ParticleKind::Fluid
            && r.y > re
            && r.x > re
            && r.x < LENGTH - re
            && r.y + re < DEPTH + wave.eta(r.x) - l0;
        if interior {
            s += div[i] * div[i];
            k += 1;
        }
    }
    assert!(k > 100, "{k} interior particles");
    (s / k as f64).sqrt() * DEPTH / wave.celerity()
}

#[test]
fn consistent_velocity_has_near_zero_discrete_divergence_compared_with_eq30() {
    for res in [1.0, 2.0] {
        let d_cons = interior_divergence(SolitaryVelocity::Consistent, res);
        let d_30 = interior_divergence(SolitaryVelocity::PaperEq30, res);
        println!(
            "res {res}: RMS div * h/c: consistent {d_cons:.3e}, Eq. 30 {d_30:.3e}, ratio {:.3e}",
            d_cons / d_30
        );
        // The Eq. 30 field has div u = sqrt(g h) eta'/h, O(0.1 c/h) at H/h = 0.4; the
        // consistent field is divergence-free, up to the operator's O(l0^2) truncation.
        assert!(d_30 > 0.05, "Eq. 30 divergence {d_30}");
        assert!(d_cons < 0.01 * d_30, "consistent {d_cons} vs Eq. 30 {d_30}");
    }
}

#[test]
fn initial_state_probe_sees_the_wave() {
    let case = member(0.40, SolitaryVelocity::Consistent);
    let scene = case.build(1.0).expect("scene");
    let l0 = scene.params.l0;
    let wave = case.wave(9.81);
    let sim = Simulation::new(scene.particles, scene.params).expect("sim");
    let [t, z1, z2, xc, eta_c] = RunUpProbe::measure(&sim, 0.5 / wave.k());
    println!(
        "initial crest x {xc} (x0 {X0}), eta {eta_c} (H {})",
        wave.height
    );
    assert_eq!(t, 0.0);
    // Contact at the wall: h + eta(L - l0/2) to within half a spacing.
    let z_wall = DEPTH + wave.eta(LENGTH - 0.5 * l0);
    assert!((z1 - z_wall).abs() <= 0.5 * l0 + 1e-12, "{z1} vs {z_wall}");
    assert!((z2 - z1).abs() <= l0 + 1e-12, "2-layer {z2} vs {z1}");
    assert!((xc - X0).abs() < 0.5 * l0, "crest at {xc}");
    assert!((eta_c - wave.height).abs() < 0.25 * l0, "crest {eta_c}");
}

#[test]
fn smoke_member_and_sweep_run_a_few_steps() {
    let opts = RunOptions {
        resolution: 0.5,
        end_time: Some(0.03),
        ..Default::default()
    };
    for v in [SolitaryVelocity::Consistent, SolitaryVelocity::PaperEq30] {
        let out = run_case(&member(0.40, v), &opts, |_, _| {}).expect("run");
        assert!(out.error.is_none(), "{:?}", out.error);
        assert!(out.tables.iter().any(|t| t.name == "runup"));
        let steps = out
            .metrics
            .iter()
            .find(|m| m.metric == "steps")
            .map(|m| m.value)
            .unwrap_or(0.0);
        assert!(steps >= 10.0);
        assert!(out.metrics.iter().any(|m| m.metric == "R_over_h[H/h=0.40]"));
    }
    let sweep = SolitaryWallSweep::default();
    assert_eq!(sweep.id(), "solitary-wall");
    let opts = RunOptions {
        resolution: 0.5,
        end_time: Some(0.01),
        ..Default::default()
    };
    let out = run_case(&sweep, &opts, |_, _| {}).expect("sweep");
    assert!(out.error.is_none(), "{:?}", out.error);
    for &hh in &SWEEP {
        for name in ["R_over_h", "particles", "steps", "wall_time_s"] {
            let k = format!("{name}[H/h={hh:.2}]");
            assert!(out.metrics.iter().any(|m| m.metric == k), "{k} missing");
        }
        let t = format!("runup_Hh{hh:.2}");
        assert!(out.tables.iter().any(|x| x.name == t), "{t} missing");
    }
    for name in ["particles", "steps", "wall_time_s"] {
        assert_eq!(out.metrics.iter().filter(|m| m.metric == name).count(), 1);
    }
}

/// The wave itself travels at `sqrt(g (h + H))`: in the long flume ([`flume_celerity`], 10 m,
/// ~1.3 s window, paper resolution) the crest speed is within 2% of it (the bound;
/// measured +1.10%, -0.04%, -0.18% at H/h = 0.30, 0.40, 0.60 with the same crest fit as the
/// tank probe; the sweep's largest is +1.23% at 0.35, so 2% leaves ~0.8% for run-to-run and
/// platform differences). About 1 min per member on one core, so behind `--ignored`.
#[test]
#[ignore]
fn flume_celerity_is_within_two_percent_of_sqrt_g_h_plus_h() {
    for hh in [0.30, 0.40, 0.60] {
        let f = flume_celerity(&member(hh, SolitaryVelocity::Consistent), 1.0).expect("flume");
        println!("H/h {hh}: {f:?}");
        assert!(f.window_s > 1.0, "window {} s", f.window_s);
        assert!(f.rel_error.abs() < 0.02, "H/h {hh}: {:+.4}", f.rel_error);
    }
}

/// The crest fit on a sampled sech^2 profile (the Eq. 29 wave on the l0 bins, quantised to the
/// particle tops as in the probe: floor to a multiple of l0 on the lattice) finds the crest
/// within a small fraction of l0, and its speed from a translated profile exactly.
#[test]
fn crest_fit_recovers_a_translating_sech2_crest() {
    let l0 = DEPTH / 14.0;
    let wave = member(0.30, SolitaryVelocity::Consistent).wave(9.81);
    let nb = (LENGTH / l0).round() as usize;
    let c = wave.celerity();
    let (mut ts, mut xs) = (Vec::new(), Vec::new());
    for step in 0..130 {
        let t = 0.003 * step as f64;
        let w = mps_cases::solitary::SolitaryWave {
            x0: X0 + c * t,
            ..wave
        };
        let top: Vec<f64> = (0..nb).map(|b| w.eta((b as f64 + 0.5) * l0)).collect();
        let (x, e) = crest_fit(&top, l0, 0.5 / wave.k(), LENGTH - 0.5);
        // Smooth samples: the parabola through +-0.5/k of a symmetric sech^2 is centred on
        // the crest up to the bin discretisation (one bin = l0), far below l0/10.
        assert!((x - w.x0).abs() < 0.1 * l0, "t {t}: {x} vs {}", w.x0);
        // sech^2 drops by 21% at 0.5/k: the parabola's vertex height stays within 2% of H.
        assert!((e - wave.height).abs() < 0.02 * wave.height, "{e}");
        ts.push(t);
        xs.push(x);
    }
    let (cf, a, b) = celerity_fit(&ts, &xs, X0 + 0.15, LENGTH - 0.9).expect("window");
    assert!(b > a + 20);
    // Slope of positions each within l0/10: over >= 0.06 s the speed is within ~1%.
    assert!((cf / c - 1.0).abs() < 0.01, "{cf} vs {c}");
}

#[test]
fn connected_fluid_from_the_neighbour_list_equals_the_grid_fill() {
    // The fill over the simulation's neighbour list against its naive twin, the fill over a
    // cell grid of its own: the same set after several steps (the list is then older than the
    // positions), and with one particle thrown 10 m up (the list no longer holds every pair,
    // so the grid is used, and the droplet is not connected while the water is).
    use mps_cases::measure::{connected_fluid, connected_fluid_by_grid};
    let case = member(0.40, SolitaryVelocity::Consistent);
    let scene = case.build(0.5).expect("scene");
    let mut sim = Simulation::new(scene.particles, scene.params).expect("sim");
    assert_eq!(connected_fluid(&sim), connected_fluid_by_grid(&sim));
    for step in 0..6 {
        sim.step().expect("step");
        assert!(
            sim.neighbours
                .complete_within(&sim.particles.pos, 1.5 * sim.params.l0),
            "a few steps move no particle far: the list path is taken (step {step})"
        );
        assert_eq!(
            connected_fluid(&sim),
            connected_fluid_by_grid(&sim),
            "step {step}"
        );
    }
    let fluid = (0..sim.particles.len())
        .rev()
        .find(|&i| sim.particles.kind[i] == ParticleKind::Fluid)
        .expect("fluid");
    sim.particles.pos[fluid].y += 10.0;
    assert!(!sim
        .neighbours
        .complete_within(&sim.particles.pos, 1.5 * sim.params.l0));
    let ok = connected_fluid(&sim);
    assert_eq!(ok, connected_fluid_by_grid(&sim));
    assert!(
        !ok[fluid],
        "a droplet 10 m above the water is not connected"
    );
    assert!(ok.iter().filter(|&&c| c).count() > 100, "the water body is");
}
