//! Solitary-wave slope case (paper section 5.3): the staircase slope gives full number
//! density, Mueller's formula against a hand calculation, the initial-state probe, a short
//! still-water run over the slope, and smoke runs of one member and of the sweep.

use mps_cases::solitary_slope::{
    mueller_r_over_h, wavelength_eq34, SlopeProbe, SolitarySlope, SolitarySlopeSweep, BETA, SWEEP,
    WAVE_HEIGHT,
};
use mps_cases::{run_case, Case, Metric, RunOptions};
use mps_core::grid::Neighbours;
use mps_core::operators::number_density_into;
use mps_core::weight::{LatticeSums, Standard};
use mps_core::{ParticleKind, Simulation};

fn metric<'a>(m: &'a [Metric], name: &str) -> &'a Metric {
    m.iter()
        .find(|x| x.metric == name)
        .unwrap_or_else(|| panic!("{name} missing"))
}

#[test]
fn mueller_eq33_matches_a_hand_calculation() {
    // h = 0.5 m, H = 0.2 m, beta = 45 deg:
    //   pi/(2 beta) = 2,            2^0.2      = 1.148698
    //   H/h = 0.4,                  0.4^1.25   = 0.318108
    //   L = 2.12 * 0.5 * sqrt(2.5) = 1.676007 m (Eq. 34), H/L = 0.119331,
    //                               0.119331^-0.15 = 1.375583
    //   R/h = 1.25 * 1.148698 * 0.318108 * 1.375583 = 0.628316  (R = 0.314 m)
    // h = 1.0 m: L = 4.740464 m, H/L = 0.042190,
    //   R/h = 1.25 * 1.148698 * 0.133748 * 1.607750 = 0.308761.
    assert!((wavelength_eq34(0.5, 0.2) - 1.676007).abs() < 1e-6);
    let r = mueller_r_over_h(0.5, 0.2, BETA);
    assert!((r - 0.628316).abs() < 2e-6, "R/h = {r}");
    let r = mueller_r_over_h(1.0, 0.2, BETA);
    assert!((r - 0.308761).abs() < 2e-6, "R/h = {r}");
    // Eq. 34's 2.12 is atanh(0.95) sqrt(4/3) = 2.1152: L = atanh(0.95)/k.
    let k = (3.0_f64 * 0.2 / (4.0 * 0.5_f64.powi(3))).sqrt();
    assert!((wavelength_eq34(0.5, 0.2) - 0.95_f64.atanh() / k).abs() < 3e-3 * 1.676);
}

/// Number density of every fluid particle and every wall particle at least `re_max` below the
/// still-water surface equals the interior lattice value, for both radii; returns the count
/// of checked fluid particles within 1.5 l0 of the slope.
fn check_full_density(res: f64) -> usize {
    let case = SolitarySlope::still_water(0.5);
    let scene = case.build(res).expect("scene");
    let p = &scene.particles;
    let l0 = scene.params.l0;
    let radii = scene.params.radii;
    let ch = SolitarySlope::channel(l0, mps_cases::geometry::solid_layers(radii.laplacian));
    let y_s = 0.5 - 0.5 * l0;
    let mut nb = Neighbours::new(radii.max(l0), 0.0);
    nb.rebuild(&p.pos);
    let mut near_slope = 0;
    for re in [radii.number_density * l0, radii.laplacian * l0] {
        let n0 = LatticeSums::from_lattice::<Standard>(l0, re).n0;
        let mut n = vec![0.0; p.len()];
        number_density_into(&nb, re, &mut n);
        for i in 0..p.len() {
            let r = p.pos[i];
            let deep = r.y < y_s - radii.laplacian * l0 - 1e-9;
            if deep && p.kind[i] != ParticleKind::Dummy {
                assert!(
                    (n[i] - n0).abs() < 1e-9 * n0,
                    "res {res} re {re}: {:?} at {r:?} (slope distance {:.3} l0): {} vs {n0}",
                    p.kind[i],
                    ch.slope_distance(r, l0) / l0,
                    n[i]
                );
                if p.kind[i] == ParticleKind::Fluid
                    && r.x > ch.x_toe(l0)
                    && ch.slope_distance(r, l0) <= 1.5 * l0
                {
                    near_slope += 1;
                }
            }
        }
    }
    near_slope
}

#[test]
fn staircase_slope_gives_full_number_density_next_to_slope_and_toe() {
    for res in [0.5, 1.0, 2.0] {
        let k = check_full_density(res);
        assert!(
            k > 10,
            "res {res}: only {k} fluid particles next to the slope checked"
        );
    }
}

#[test]
fn geometry_and_initial_state_at_paper_resolution() {
    let still = SolitarySlope::still_water(0.5);
    let scene = still.build(1.0).expect("scene");
    let l0 = scene.params.l0;
    assert!((l0 - 1.0 / 30.0).abs() < 1e-15);
    let ch = SolitarySlope::channel(l0, 4);
    let x_toe = ch.x_toe(l0);
    assert!((x_toe - (3.0 - 0.5 * l0)).abs() < 1e-12);
    // Still-water volume: the channel plus the triangle over the slope, exactly on the lattice
    // up to the staircase (which has the slope line as its mean).
    let n = scene.particles.count(ParticleKind::Fluid) as f64;
    let exact = 0.5 * x_toe + 0.5 * 0.5 * 0.5;
    assert!(
        (n * l0 * l0 - exact).abs() < 0.5 * 0.5 * l0,
        "{} vs {exact}",
        n * l0 * l0
    );
    // The contact point at rest is the shoreline x = x_toe + h: R = 0 exactly.
    let sim = Simulation::new(scene.particles, scene.params).expect("sim");
    let [t, z1, z2, y_toe] = SlopeProbe::measure(&sim, &ch);
    assert_eq!(t, 0.0);
    assert!((z1 - 0.5).abs() < 1e-12, "z_contact {z1}");
    assert!((z2 - 0.5).abs() < 1e-12, "z_contact_2 {z2}");
    assert!(
        (y_toe - (0.5 - 0.5 * l0)).abs() < 1e-12,
        "toe level {y_toe}"
    );
    // The wave member: between ~1770 fluid particles (h = 0.5) and ~3700 (h = 1.0).
    let mut total = 0;
    for &h in &SWEEP {
        let s = SolitarySlope::member(h).build(1.0).expect("scene");
        let nf = s.particles.count(ParticleKind::Fluid);
        println!("h = {h}: {nf} fluid, {} total", s.particles.len());
        total += nf;
    }
    let avg = total / SWEEP.len();
    assert!((2000..3200).contains(&avg), "average {avg} fluid particles");
}

#[test]
fn still_water_over_the_slope_stays_still_coarse() {
    let opts = RunOptions {
        resolution: 0.5,
        end_time: Some(0.3),
        ..Default::default()
    };
    let out = run_case(&SolitarySlope::still_water(0.5), &opts, |_, _| {}).expect("run");
    assert!(out.error.is_none(), "{:?}", out.error);
    for m in &out.metrics {
        println!("{} = {:.4e} (ref {:?})", m.metric, m.value, m.reference);
    }
    // The solver's still-water noise (the flat still-water tank and the wall case's flat
    // channel show the same 0.1-0.2 m/s) is not the staircase's; bound it loosely.
    let v = metric(&out.metrics, "still_max_speed_max").value;
    assert!(v < 0.15 * (9.81_f64 * 0.5).sqrt(), "max speed {v}");
    let e = metric(&out.metrics, "still_toe_bed_pressure_mean_rel_error").value;
    assert!(e.abs() < 0.05, "toe bed pressure error {e}");
    let e = metric(&out.metrics, "still_slope_wall_pressure_rms_rel_error").value;
    assert!(e < 0.1, "slope wall pressure rms error {e}");
}

#[test]
fn smoke_member_and_sweep_run_a_few_steps() {
    let opts = RunOptions {
        resolution: 0.5,
        end_time: Some(0.03),
        ..Default::default()
    };
    let out = run_case(&SolitarySlope::member(0.5), &opts, |_, _| {}).expect("run");
    assert!(out.error.is_none(), "{:?}", out.error);
    assert!(metric(&out.metrics, "steps").value >= 10.0);
    let r = metric(&out.metrics, "slope_runup_R_over_h[h=0.50]");
    assert!((r.reference.unwrap() - mueller_r_over_h(0.5, WAVE_HEIGHT, BETA)).abs() < 1e-12);
    metric(&out.metrics, "slope_runup_rel_error[h=0.50]");
    let sweep = SolitarySlopeSweep::default();
    assert_eq!(sweep.id(), "solitary-slope");
    let opts = RunOptions {
        resolution: 0.5,
        end_time: Some(0.01),
        ..Default::default()
    };
    let out = run_case(&sweep, &opts, |_, _| {}).expect("sweep");
    assert!(out.error.is_none(), "{:?}", out.error);
    for &h in &SWEEP {
        for name in [
            "slope_runup_R_over_h",
            "slope_runup_rel_error",
            "particles",
            "steps",
        ] {
            metric(&out.metrics, &format!("{name}[h={h:.2}]"));
        }
        let t = format!("runup_h{h:.2}");
        assert!(out.tables.iter().any(|x| x.name == t), "{t} missing");
    }
}

#[test]
fn toe_pressure_and_snapshots_of_the_h050_run() {
    // Coarse, to just past the toe time: the toe metric and the first snapshot exist.
    let opts = RunOptions {
        resolution: 0.5,
        end_time: Some(0.52),
        ..Default::default()
    };
    let out = run_case(&SolitarySlope::member(0.5), &opts, |_, _| {}).expect("run");
    assert!(out.error.is_none(), "{:?}", out.error);
    for m in &out.metrics {
        println!("{} = {:.4e} (ref {:?})", m.metric, m.value, m.reference);
    }
    let e = metric(&out.metrics, "toe_pressure_mean_rel_error").value;
    assert!(e.is_finite() && e.abs() < 0.5, "toe error {e}");
    let snap = out
        .tables
        .iter()
        .find(|t| t.name == "snapshot_t0.40")
        .expect("snapshot");
    // Shared `probes::Snapshots` layout: x, y, u, v, p; only times the run reached.
    assert!(snap.rows.len() > 500 && snap.columns.len() == 5);
    assert!(!out.tables.iter().any(|t| t.name == "snapshot_t0.70"));
}

/// Paper-resolution still water over the slope (the staircase's effect), 1 s. Run with
/// `cargo test --release -p mps-cases --test solitary_slope -- --ignored --nocapture`.
#[test]
#[ignore]
fn still_water_over_the_slope_paper_resolution() {
    let opts = RunOptions::default();
    let out = run_case(&SolitarySlope::still_water(0.5), &opts, |_, _| {}).expect("run");
    for m in &out.metrics {
        println!("{} = {:.4e} (ref {:?})", m.metric, m.value, m.reference);
    }
    assert!(out.error.is_none(), "{:?}", out.error);
}

/// Paper-resolution runs of the h = 0.5 m member and of the whole sweep (closure none).
/// Run with `cargo test --release -p mps-cases --test solitary_slope -- --ignored --nocapture`.
#[test]
#[ignore]
fn paper_resolution_h050_and_sweep() {
    let opts = RunOptions::default();
    for case in [
        Box::new(SolitarySlope::member(0.5)) as Box<dyn Case>,
        Box::new(SolitarySlopeSweep::default()),
    ] {
        let out = run_case(case.as_ref(), &opts, |_, _| {}).expect("run");
        println!("== {}", case.id());
        for m in &out.metrics {
            println!(
                "{} = {:.4e} (ref {:?}, rel {:?})",
                m.metric, m.value, m.reference, m.rel_error
            );
        }
        assert!(out.error.is_none(), "{:?}", out.error);
    }
}

/// The potential-flow reference holds every depth of the sweep at H = 0.2 m, and only those.
#[test]
fn potential_flow_reference_covers_the_sweep() {
    use mps_cases::solitary_slope::{potential_flow_exact_r_over_h, WAVE_HEIGHT};
    for h in [0.5, 0.6, 0.7, 0.8, 0.9, 1.0] {
        let r = potential_flow_exact_r_over_h(h, WAVE_HEIGHT).expect("row for every depth");
        // sanity range of the file (catches a swapped column): above the linear standing-wave
        // limit 2H/h, below 3H/h
        assert!(
            r > 2.0 * WAVE_HEIGHT / h && r < 3.0 * WAVE_HEIGHT / h,
            "h = {h}: {r}"
        );
    }
    assert!(potential_flow_exact_r_over_h(0.55, WAVE_HEIGHT).is_none());
    assert!(potential_flow_exact_r_over_h(0.5, 0.1).is_none());
}
