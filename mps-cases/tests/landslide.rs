//! Landslide case (paper section 5.4): geometry, the Eq. 36 motion law, a coarse smoke run
//! with the wedge moving, the reference-data loader (synthetic CSV) and the self-convergence
//! metric.

use mps_cases::landslide::{
    eta_self_convergence, load_reference, method_a_crossing, method_a_lattice_offset, motion_law,
    profile_name, Landslide, LandslideProbe, Layout, ReferenceError, DEPTH, PROFILE_TIMES,
    WEDGE_LEG,
};
use mps_cases::probes::ProbeTable;
use mps_cases::{run_case, Case, RunOptions};
use mps_core::body::MotionLaw;
use mps_core::grid::Neighbours;
use mps_core::operators::number_density_into;
use mps_core::weight::{LatticeSums, Standard, WeightFn};
use mps_core::{ParticleKind, SolverParams, Vec2};

#[test]
fn wedge_starts_just_above_the_water_and_sits_on_the_slope() {
    for res in [0.5, 1.0, 2.0] {
        let scene = Landslide::default().build(res).expect("scene");
        let l0 = scene.params.l0;
        let body = &scene.bodies[0];
        let p = &scene.particles;
        let lowest = body
            .particles
            .iter()
            .map(|&q| p.pos[q as usize].y)
            .fold(f64::INFINITY, f64::min);
        // The toe (lowest point of the triangle) is 4.8 mm above the water, Eq. 36 z(0).
        let rows = (DEPTH / l0).round() as i64;
        let lay = Layout::new(rows, 3.1);
        let toe = lay.initial_toe_y();
        assert!((toe - (DEPTH + 0.0048)).abs() < 1e-12, "toe {toe}");
        assert!(lowest > DEPTH && lowest < toe + 2.0 * l0, "lowest {lowest}");
        // Wedge particles are above the slope line (x + y > h) and left of the front face.
        let (xf, yt) = lay.wedge_faces(mps_core::Vec2::zeros());
        for &q in &body.particles {
            let r = p.pos[q as usize];
            assert!(r.x + r.y > DEPTH + 0.4 * l0, "{r:?} below the slope line");
            assert!(r.x < xf && r.y < yt);
        }
        // Its particle area is the 0.5 x 0.5 / 2 triangle to within one l0 strip per face.
        let area = body.particles.len() as f64 * l0 * l0;
        let exact = 0.5 * WEDGE_LEG * WEDGE_LEG;
        assert!(
            (area - exact).abs() < 2.5 * WEDGE_LEG * l0,
            "{area} vs {exact}"
        );
        // No fluid above the still-water level, and the fluid area is the water area exactly.
        let fluid: Vec<_> = (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Fluid)
            .collect();
        assert!(fluid.iter().all(|&i| p.pos[i].y < DEPTH));
        let x_r = lay.channel.right_wall_x(l0);
        let water = DEPTH * x_r - 0.5 * DEPTH * DEPTH;
        assert!(
            (fluid.len() as f64 * l0 * l0 - water).abs() < 1e-9,
            "fluid area"
        );
    }
    let n = Landslide::default()
        .build(1.0)
        .unwrap()
        .particles
        .count(ParticleKind::Fluid);
    assert_eq!(
        n, 2457,
        "paper resolution: 2457 fluid particles (paper: 2444)"
    );
}

#[test]
fn staircase_slope_gives_full_number_density_next_to_the_slope() {
    let scene = Landslide::default().build(1.0).expect("scene");
    let p = &scene.particles;
    let l0 = scene.params.l0;
    let mut nb = Neighbours::new(3.1 * l0, 0.0);
    nb.rebuild(&p.pos);
    for re in [2.1, 3.1] {
        let mut n = vec![0.0; p.len()];
        number_density_into(&nb, re * l0, &mut n);
        let n0 = LatticeSums::from_lattice::<Standard>(l0, re * l0).n0;
        let mut checked = 0;
        for i in 0..p.len() {
            let r = p.pos[i];
            // Near the slope (within 3 l0 normal distance of x + y = h), submerged, clear of
            // the free surface and of the toe corner's far side.
            let dist = (r.x + r.y - DEPTH) / 2f64.sqrt();
            let near_slope = dist.abs() < 3.0 * l0;
            let submerged = r.y < DEPTH - re * l0 - 0.5 * l0;
            let fluid_or_wall = p.kind[i] != ParticleKind::Dummy && p.body[i] == 0;
            if near_slope && submerged && fluid_or_wall && r.y > 0.0 {
                assert!(
                    (n[i] - n0).abs() < 1e-9 * n0,
                    "re {re}: {:?} at {r:?}: n = {} vs n0 = {n0}",
                    p.kind[i],
                    n[i]
                );
                checked += 1;
            }
        }
        assert!(checked > 30, "{checked} particles checked");
    }
}

#[test]
fn motion_law_is_eq36_and_consistent_under_finite_differences() {
    let law = motion_law();
    // Before the stop, the drop is Eq. 36 relative to t = 0 along (1, -1).
    for t in [0.0, 0.1, 0.3, 0.5] {
        let z = 0.87 * t * t + 0.2321 * t;
        let d = law.displacement(t);
        assert!((d.x - z).abs() < 1e-14 && (d.y + z).abs() < 1e-14, "t {t}");
    }
    // Finite differences of displacement and velocity match velocity and acceleration,
    // away from the two kinks of the ramp (where the acceleration jumps).
    let s = law.stop.expect("stop");
    let h = 1e-6;
    for k in 0..300 {
        let t = k as f64 * 0.005 + 0.0013;
        if (t - s.t_start).abs() < 2.0 * h || (t - s.t_start - s.ramp).abs() < 2.0 * h {
            continue;
        }
        let v_fd = (law.displacement(t + h) - law.displacement(t - h)) / (2.0 * h);
        let a_fd = (law.velocity(t + h) - law.velocity(t - h)) / (2.0 * h);
        assert!((v_fd - law.velocity(t)).norm() < 1e-7, "t {t}: v");
        assert!((a_fd - law.acceleration(t)).norm() < 1e-5, "t {t}: a");
    }
    // Stops with the toe at the bed: total drop = h - z(0).
    let end = law.displacement(2.0);
    assert!((end.x - (DEPTH + 0.0048)).abs() < 1e-12, "{end:?}");
    assert!(law.velocity(2.0).norm() == 0.0 && law.acceleration(2.0).norm() == 0.0);
    assert!(
        (s.t_start + s.ramp - 0.58).abs() < 0.02,
        "rest at {}",
        s.t_start + s.ramp
    );
}

#[test]
fn method_a_offset_is_the_flat_lattice_value() {
    let l0 = 0.01;
    let n0 = LatticeSums::from_lattice::<Standard>(l0, 2.1 * l0).n0;
    let off = method_a_lattice_offset(l0, 2.1 * l0, 0.5 * n0);
    assert!((off / l0 - 0.279).abs() < 0.01, "offset {} l0", off / l0);
}

/// The naive twin of `method_a_crossing`: every point in every density sum.
fn method_a_crossing_naive(pts: &[Vec2], x: f64, re: f64, level: f64, l0: f64) -> Option<f64> {
    let nd = |y: f64| -> f64 {
        pts.iter()
            .map(|p| Standard::w(((p.x - x).powi(2) + (p.y - y).powi(2)).sqrt(), re))
            .sum()
    };
    let (lo, hi) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    let mut y = hi + re;
    while y > lo - re {
        let y_next = y - l0 / 8.0;
        if nd(y_next) >= level {
            let (mut a, mut b) = (y_next, y);
            for _ in 0..40 {
                let m = 0.5 * (a + b);
                if nd(m) >= level {
                    a = m;
                } else {
                    b = m;
                }
            }
            return Some(0.5 * (a + b));
        }
        y = y_next;
    }
    None
}

#[test]
fn method_a_window_equals_the_sum_over_every_point() {
    // Jittered water columns of several depths, with a detached droplet above some of them
    // (the scan must pass it) and points exactly re away from the crossing's heights: the
    // windowed crossing must have the bits of the naive one (the dropped terms are exact
    // zeros), including `None` for a column too sparse to reach the level.
    let l0 = 0.01;
    let re = 2.1 * l0;
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let n0 = 6.0; // a level of the order of the lattice's n0 at 2.1 l0
    let mut checked = 0;
    for (rows, droplet, level) in [
        (5, false, n0),
        (40, true, n0),
        (80, false, 0.5 * n0),
        (2, true, 1e3),
    ] {
        let mut pts = Vec::new();
        for i in -4..=4 {
            for j in 0..rows {
                let jit = if (i + j) % 3 == 0 { 0.0 } else { 0.2 * l0 };
                pts.push(Vec2::new(
                    i as f64 * l0 + jit * rnd(),
                    j as f64 * l0 + jit * rnd(),
                ));
            }
        }
        if droplet {
            pts.push(Vec2::new(0.5 * l0, rows as f64 * l0 + 7.0 * re));
        }
        let pts: Vec<Vec2> = pts.into_iter().filter(|p| p.x.abs() < re).collect();
        let naive = method_a_crossing_naive(&pts, 0.0, re, level, l0);
        let fast = method_a_crossing(&pts, 0.0, re, level, l0);
        assert_eq!(
            naive.map(f64::to_bits),
            fast.map(f64::to_bits),
            "rows {rows}"
        );
        checked += naive.is_some() as usize;
    }
    // Three of the four columns cross the level (the 1e3 one cannot): the comparison is not
    // only of `None`s.
    assert_eq!(checked, 3);
}

#[test]
fn coarse_smoke_run_moves_the_wedge_and_keeps_still_water_level() {
    let case = Landslide::default();
    let scene = case.build(0.5).expect("scene");
    // The initial state reads eta = 0 and the water area of the particles.
    let probe = LandslideProbe::new(&scene);
    let l0 = scene.params.l0;
    let n_fluid = scene.particles.count(ParticleKind::Fluid) as f64;
    let rel = (probe.initial_area() - n_fluid * l0 * l0) / (n_fluid * l0 * l0);
    assert!(rel.abs() < 2e-3, "initial area rel {rel}");
    let opts = RunOptions {
        resolution: 0.5,
        end_time: Some(0.1),
        ..Default::default()
    };
    let out = run_case(&case, &opts, |_, _| {}).expect("run");
    assert!(out.error.is_none(), "{:?}", out.error);
    let w = out
        .tables
        .iter()
        .find(|t| t.name == "wedge")
        .expect("wedge");
    let drop = w.column("drop").unwrap();
    let law = w.column("drop_law").unwrap();
    let last = *drop.last().unwrap();
    assert!(last > 0.03, "wedge drop after 0.1 s: {last}");
    assert!((last - law.last().unwrap()).abs() < 1e-12);
    let get = |n: &str| out.metrics.iter().find(|m| m.metric == n).map(|m| m.value);
    assert!(get("wedge_position_error_max").unwrap() < 1e-12);
    let dv = get("volume_change_rel").expect("volume metric");
    assert!(dv.abs() < 0.02, "volume change {dv}");
    // Gauges far from the slide still read ~0.
    let g = out.tables.iter().find(|t| t.name == "gauges").unwrap();
    let e = g.column("eta_A_x3.00").unwrap();
    assert!(e.iter().all(|v| v.abs() < 0.3 * l0), "{e:?}");
    assert!(out.metrics.iter().all(|m| m.value.is_finite()));
    assert!(!out
        .metrics
        .iter()
        .any(|m| m.metric.starts_with("eta_self_convergence_rel")));
}

fn synthetic_profiles(f: impl Fn(f64, f64) -> f64, grid: &[f64]) -> Vec<ProbeTable> {
    PROFILE_TIMES
        .iter()
        .map(|&t| {
            let mut tab = ProbeTable::new(
                &profile_name(t),
                &[("x", "m"), ("eta_A", "m"), ("eta_B", "m")],
            );
            tab.rows = grid.iter().map(|&x| vec![x, f(t, x), f(t, x)]).collect();
            tab
        })
        .collect()
}

#[test]
fn reference_loader_and_eta_rel_error_on_a_synthetic_csv() {
    let dir = std::env::temp_dir().join(format!("landslide-ref-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let _ = std::fs::remove_file(dir.join("eta.csv"));
    // Missing file: the dedicated error, and the metric is omitted.
    assert!(matches!(
        load_reference(&dir),
        Err(ReferenceError::Missing(_))
    ));
    let case = Landslide {
        reference_dir: dir.clone(),
    };
    let grid: Vec<f64> = (0..50).map(|k| 0.5 + 0.02 * k as f64).collect();
    let sim = synthetic_profiles(|_, x| 0.1 * x, &grid);
    let params = SolverParams::default();
    assert!(case
        .metrics(&params, 1.5, &sim)
        .iter()
        .all(|m| !m.metric.starts_with("eta_rel_error")));
    // Reference: eta = 0.1 x + 0.01 at t = 0.6 (three points), exact at t = 1.0.
    std::fs::write(
        dir.join("eta.csv"),
        "# synthetic test data\nt [s],x [m],eta [m],source\n\
         0.6,0.6,0.07,\"synthetic, test\"\n0.6,0.8,0.09,synthetic\n0.6,1.0,0.11,synthetic\n\
         1.0,0.7,0.07,synthetic\n",
    )
    .unwrap();
    let r = load_reference(&dir).expect("loads");
    assert_eq!(r.len(), 4);
    assert_eq!(r[0].source, "synthetic, test");
    let m = case.metrics(&params, 1.5, &sim);
    let get = |n: &str| m.iter().find(|m| m.metric == n).map(|m| m.value);
    let e06 = get("eta_rel_error[t=0.6]").expect("t=0.6");
    assert!((e06 - 0.01 / 0.11).abs() < 1e-9, "{e06}");
    assert!(get("eta_rel_error[t=1.0]").unwrap().abs() < 1e-9);
    assert!(
        get("eta_rel_error[t=1.5]").is_none(),
        "no reference at 1.5 s"
    );
    // A malformed line is a parse error with its line number.
    std::fs::write(dir.join("eta.csv"), "t,x,eta,source\n0.6,abc,0.1,s\n").unwrap();
    match load_reference(&dir) {
        Err(ReferenceError::Parse { line, .. }) => assert_eq!(line, 2),
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn self_convergence_metric_from_two_runs_tables() {
    let grid: Vec<f64> = (0..100).map(|k| 0.02 * k as f64).collect();
    let fine = synthetic_profiles(|_, x| 0.1 * (-x).exp(), &grid);
    let coarse = synthetic_profiles(|_, x| 0.1 * (-x).exp() + 0.005, &grid[10..]);
    let m = eta_self_convergence(&coarse, &fine);
    assert_eq!(m.len(), 3);
    for (mm, t) in m.iter().zip(["0.6", "1.0", "1.5"]) {
        assert_eq!(mm.metric, format!("eta_self_convergence_rel[t={t}]"));
        // RMS difference 0.005 over max |eta_fine| on the common points (x >= 0.2).
        let peak = 0.1 * (-0.2f64).exp();
        assert!((mm.value - 0.005 / peak).abs() < 1e-9, "{}", mm.value);
    }
    assert!(eta_self_convergence(&coarse, &[]).is_empty());
}
