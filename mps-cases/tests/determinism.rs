//! Same input, same output bits, whatever the thread count (house rule; issues 6 and 8).

use mps_cases::case_by_id;
use mps_core::{ClosureSpec, OperatorVariant, Simulation};

fn run(threads: usize, closure: ClosureSpec) -> Vec<u64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let case = case_by_id("still-water").expect("case");
        let mut scene = case.build(0.5).expect("scene");
        OperatorVariant::HigherOrder.apply(&mut scene.params);
        scene.params.closure = closure;
        let mut sim = Simulation::new(scene.particles, scene.params).expect("sim");
        for _ in 0..15 {
            sim.step().expect("step");
        }
        let p = &sim.particles;
        p.pos
            .iter()
            .flat_map(|r| [r.x.to_bits(), r.y.to_bits()])
            .chain(p.pressure.iter().map(|v| v.to_bits()))
            .chain(p.nu_t.iter().map(|v| v.to_bits()))
            .collect()
    })
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    for closure in ClosureSpec::all() {
        assert_eq!(run(1, closure), run(2, closure), "{}", closure.slug());
    }
}
