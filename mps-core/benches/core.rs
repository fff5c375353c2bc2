//! Criterion benchmarks of the MPS core: neighbour search, PPE assembly + solve, one full
//! step. The still-water tank (built here without the cases crate) at about 2.6k and 42k
//! fluid particles (resolution 1 and 4 of the paper's 51 x 51).

use criterion::{criterion_group, criterion_main, Criterion};
use mps_core::grid::Neighbours;
use mps_core::math::Vec2;
use mps_core::{ParticleKind, ParticleSet, Simulation, SolverParams};

fn tank(n: i64) -> (ParticleSet, SolverParams) {
    let l0 = 0.2 / n as f64;
    let mut p = ParticleSet::new();
    let layers = 4i64;
    let site = |i: i64, j: i64| Vec2::new((i as f64 + 0.5) * l0, (j as f64 + 0.5) * l0);
    for j in -layers..(3 * n / 2) {
        for i in -layers..(n + layers) {
            let layer = (-j).max(-i).max(i - n + 1).max(0);
            if layer == 0 {
                if j < n {
                    p.push(site(i, j), Vec2::zeros(), ParticleKind::Fluid);
                }
            } else {
                let k = if layer == 1 {
                    ParticleKind::Wall
                } else {
                    ParticleKind::Dummy
                };
                p.push(site(i, j), Vec2::zeros(), k);
            }
        }
    }
    for i in 0..p.len() {
        p.pressure[i] = (1000.0 * 9.81 * (0.2 - 0.5 * l0 - p.pos[i].y)).max(0.0);
    }
    let params = SolverParams {
        l0,
        ..Default::default()
    };
    (p, params)
}

fn bench(c: &mut Criterion) {
    for (label, n) in [("2.6k", 51i64), ("42k", 204)] {
        let (p, params) = tank(n);
        let re = params.radii.max(params.l0);
        c.bench_function(&format!("neighbour_rebuild/{label}"), |b| {
            let mut nb = Neighbours::new(re, 0.3 * params.l0);
            b.iter(|| nb.rebuild(&p.pos))
        });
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
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
