//! Criterion benchmarks of the MPS core: neighbour search, PPE assembly + solve, one full
//! step. The still-water tank (built here without the cases crate) at about 2.6k and 42k
//! fluid particles (resolution 1 and 4 of the paper's 51 x 51).
#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{criterion_group, criterion_main, Criterion};
use mps_core::grid::Neighbours;
use mps_core::Simulation;

use mps_core::testing::lattice_tank as tank;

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
