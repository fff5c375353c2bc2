//! Criterion benchmarks of the MPS core on the still-water lattice tank (built here without
//! the cases crate): neighbour search, PPE assembly, PPE solve with each linear solver, one
//! full step, at N = 2.5k, 10k, 40k and 100k fluid particles (50^2, 100^2, 200^2, 316^2; the
//! Foundation issue asks for still water at resolutions 1 and 4, about 2.6k and 40k), and 1M
//! (1000^2) when `MPS_BENCH_1M=1`. Thread count: `RAYON_NUM_THREADS`.
#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use mps_core::grid::Neighbours;
use mps_core::linalg::{LinearSolver, LinearSolverKind, LinearSolverParams};
use mps_core::ppe::{PpeInput, PressureSolver};
use mps_core::testing::lattice_tank as tank;
use mps_core::{Simulation, Vec2};

fn sizes() -> Vec<(&'static str, i64)> {
    let mut v = vec![("2.5k", 50), ("10k", 100), ("40k", 200), ("100k", 316)];
    if std::env::var("MPS_BENCH_1M").is_ok_and(|s| s == "1") {
        v.push(("1M", 1000));
    }
    v
}

fn bench(c: &mut Criterion) {
    for (label, n) in sizes() {
        let (p, params) = tank(n);
        let re = params.radii.max(params.l0);
        // The list as the step keeps it: every operator radius indexed.
        let indexed = || {
            let mut nb = Neighbours::new(re, params.skin * params.l0);
            let r = &params.radii;
            for f in [r.number_density, r.gradient, r.laplacian] {
                nb.index_radius(f * params.l0);
            }
            nb
        };
        c.bench_function(&format!("neighbour_rebuild/{label}"), |b| {
            let mut nb = indexed();
            b.iter(|| nb.rebuild(&p.pos))
        });
        c.bench_function(&format!("neighbour_refresh/{label}"), |b| {
            let mut nb = indexed();
            nb.rebuild(&p.pos);
            b.iter(|| nb.refresh(&p.pos))
        });

        // A state after two steps: neighbour list, n* and surface flags as the PPE sees them.
        let mut sim = Simulation::new(p.clone(), params.clone()).expect("valid scene");
        for _ in 0..2 {
            sim.step().expect("step");
        }
        let np = sim.particles.len();
        let accel = vec![Vec2::zeros(); np];
        let input = PpeInput {
            nb: &sim.neighbours,
            kind: &sim.particles.kind,
            surface: &sim.particles.surface,
            vel: &sim.particles.vel,
            n_star: &sim.particles.n,
            n_start: &sim.particles.n,
            accel: &accel,
            reference: &sim.reference,
            rho: params.rho,
            dt: sim.last.dt,
            gravity: params.gravity,
            step: 0,
        };
        let mut ppe = PressureSolver::new();
        c.bench_function(&format!("ppe_assembly/{label}"), |b| {
            b.iter(|| ppe.assemble(&input, &params.ppe))
        });
        let (a, rhs) = (&ppe.matrix, &ppe.rhs);
        let mut group = c.benchmark_group(format!("ppe_solve/{label}"));
        for kind in [
            LinearSolverKind::Ic0Cg,
            LinearSolverKind::Cholesky,
            LinearSolverKind::AmgCg,
        ] {
            // IC(0)-CG and the direct solver take seconds per solve at 1M (see
            // docs/performance.md); only AMG is benched there.
            if n >= 1000 && kind != LinearSolverKind::AmgCg {
                continue;
            }
            let prm = LinearSolverParams {
                kind,
                max_iters: 10_000,
                ..params.ppe.solver
            };
            let mut solver = LinearSolver::new();
            let mut x = vec![0.0; a.n];
            group.bench_function(BenchmarkId::from_parameter(format!("{kind:?}")), |b| {
                b.iter(|| {
                    // Cold start (zero guess): the conservative case; the step warm-starts.
                    x.fill(0.0);
                    solver.solve(a, rhs, &mut x, &prm).expect("solve")
                })
            });
        }
        group.finish();

        let mut sim = Simulation::new(p.clone(), params.clone()).expect("valid scene");
        c.bench_function(&format!("full_step/{label}"), |b| {
            b.iter(|| {
                if sim.step().is_err() || sim.t > 0.1 {
                    sim = Simulation::new(p.clone(), params.clone()).expect("valid scene");
                }
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
