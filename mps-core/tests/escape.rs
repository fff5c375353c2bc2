//! Fluid particles leaving the domain (module `domain`): removed and counted by default, the
//! end of the run under `DomainExit::Stop`; the removal keeps every per-particle state
//! consistent (particle arrays, body indices, closure state), does not depend on the thread
//! count, and a checkpoint taken after a removal resumes bit-identically.

use mps_core::body::{PolynomialAlongLine, RigidBody};
use mps_core::io::checkpoint::Checkpoint;
use mps_core::math::{Real, Vec2};
use mps_core::step::DomainExit;
use mps_core::testing::lattice_tank;
use mps_core::{ClosureSpec, MpsError, ParticleKind, Simulation};
use std::path::Path;

/// Top of the domain (m): above the tank walls (0.3 m), 0.12 m above the water.
const TOP: Real = 0.32;

/// A 12 x 12 tank whose two top rows of the middle columns are thrown upwards at 3 m/s
/// (ballistic apex 0.46 m above the surface), under a domain top at [`TOP`]; the right
/// wall's top rows (above the thrown rows in index order) form a body that does not move.
fn fountain(closure: ClosureSpec, exit: DomainExit) -> Simulation {
    let (mut p, mut params) = lattice_tank(12);
    params.closure = closure;
    params.domain_exit = exit;
    params.domain_max = Vec2::new(1.0, TOP);
    params.domain_min = Vec2::new(-1.0, -1.0);
    let l0 = params.l0;
    let top_fluid = p
        .pos
        .iter()
        .zip(&p.kind)
        .filter(|(_, &k)| k == ParticleKind::Fluid)
        .map(|(r, _)| r.y)
        .fold(Real::MIN, Real::max);
    for i in 0..p.len() {
        let r = p.pos[i];
        if p.kind[i] == ParticleKind::Fluid
            && r.y > top_fluid - 1.5 * l0
            && (0.06..0.14).contains(&r.x)
        {
            p.vel[i] = Vec2::new(0.0, 3.0);
        }
    }
    let body: Vec<u32> = (0..p.len())
        .filter(|&i| p.kind[i].is_solid() && p.pos[i].x > 0.2 && p.pos[i].y > top_fluid - 2.5 * l0)
        .map(|i| i as u32)
        .collect();
    let rest = body.iter().map(|&i| p.pos[i as usize]).collect();
    let mut sim = Simulation::new(p, params).expect("sim");
    sim.add_body(RigidBody {
        particles: body,
        rest,
        motion: Box::new(PolynomialAlongLine::new(vec![0.0], Vec2::new(0.0, -1.0)).unwrap()),
    });
    sim
}

fn steps(sim: &mut Simulation, n: usize) {
    for _ in 0..n {
        sim.step().unwrap();
    }
}

fn bits(sim: &Simulation) -> Vec<u64> {
    let p = &sim.particles;
    let mut v: Vec<u64> = p
        .pos
        .iter()
        .chain(&p.vel)
        .flat_map(|r| [r.x.to_bits(), r.y.to_bits()])
        .chain(p.pressure.iter().chain(&p.nu_t).map(|x| x.to_bits()))
        .collect();
    for (_, a) in sim.closure.state() {
        v.extend(a.iter().map(|x| x.to_bits()));
    }
    v.extend(sim.escapes.removed().iter().map(|&r| r as u64));
    v.push(sim.t.to_bits());
    v.push(sim.steps);
    v
}

/// Steps until the first removal (at most 200 steps); returns the step count.
fn until_first_escape(sim: &mut Simulation) -> u64 {
    while sim.escapes.count() == 0 {
        assert!(sim.steps < 200, "no particle left the domain in 200 steps");
        sim.step().unwrap();
    }
    sim.steps
}

#[test]
fn droplets_are_removed_counted_and_the_run_goes_on() {
    let mut sim = fountain(ClosureSpec::None, DomainExit::Remove);
    let (n0, fluid0) = (
        sim.particles.len(),
        sim.particles.count(ParticleKind::Fluid),
    );
    let initial = sim.particles.clone();
    let first = until_first_escape(&mut sim);
    steps(&mut sim, 60);
    let removed = sim.escapes.count();
    assert!(removed > 0);
    assert_eq!(sim.particles.len(), n0 - removed);
    assert_eq!(sim.particles.count(ParticleKind::Fluid), fluid0 - removed);
    sim.particles.check_lengths();
    assert_eq!(sim.escapes.first_step(), Some(first));
    let t_first = sim.escapes.first_time().unwrap();
    assert!(t_first > 0.0 && t_first < sim.t);
    // Every removed particle was fluid; every remaining one keeps its kind, and every solid
    // sits where it started (the body's indices followed the removal).
    for &r in sim.escapes.removed() {
        assert_eq!(initial.kind[r as usize], ParticleKind::Fluid);
    }
    for i in 0..sim.particles.len() {
        let i0 = sim.escapes.initial_index(i);
        assert_eq!(sim.escapes.current_index(i0), Some(i));
        assert_eq!(sim.particles.kind[i], initial.kind[i0]);
        if initial.kind[i0].is_solid() {
            assert_eq!(sim.particles.pos[i], initial.pos[i0], "solid {i0} moved");
        }
    }
    for b in &sim.bodies {
        for (&q, r0) in b.particles.iter().zip(&b.rest) {
            assert!(sim.particles.kind[q as usize].is_solid());
            assert_eq!(sim.particles.pos[q as usize], *r0);
        }
    }
    // Nothing left outside, and the list was rebuilt for the new count.
    let p = &sim.particles;
    assert!((0..p.len()).all(|i| p.kind[i].is_solid() || p.pos[i].y <= TOP));
    assert_eq!(sim.neighbours.len(), p.len());
}

#[test]
fn strict_domain_stops_at_the_first_escape() {
    let mut removing = fountain(ClosureSpec::None, DomainExit::Remove);
    let first = until_first_escape(&mut removing);
    let mut strict = fountain(ClosureSpec::None, DomainExit::Stop);
    let err = loop {
        match strict.step() {
            Ok(_) => assert!(strict.steps < first, "no stop by step {first}"),
            Err(e) => break e,
        }
    };
    assert!(
        matches!(err, MpsError::ParticleEscaped { step, .. } if step == first),
        "{err}"
    );
    assert!(err.to_string().contains("left the domain"));
}

#[test]
fn removal_is_thread_count_independent() {
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let closure = ClosureSpec::from_slug("k-epsilon").unwrap();
    let run = || {
        let mut sim = fountain(closure, DomainExit::Remove);
        until_first_escape(&mut sim);
        steps(&mut sim, 30);
        assert!(sim.escapes.count() > 0);
        assert_eq!(sim.closure.state()[0].1.len(), sim.particles.len());
        bits(&sim)
    };
    let one = pool(1).install(run);
    let two = pool(2).install(run);
    assert_eq!(one, two);
}

/// A checkpoint taken after the first removal, loaded into a freshly built scene, continues
/// bit-identically through later removals, for every closure.
#[test]
fn restart_after_a_removal_is_bit_identical() {
    for closure in ClosureSpec::all() {
        let mut first = fountain(closure, DomainExit::Remove);
        let k = until_first_escape(&mut first) as usize + 2;
        steps(&mut first, 2);
        let removed_at_k = first.escapes.count();
        let bytes = Checkpoint::capture(&first, "fountain", Vec::new()).to_bytes();
        let mut straight = fountain(closure, DomainExit::Remove);
        steps(&mut straight, k + 40);
        let mut resumed = fountain(closure, DomainExit::Remove);
        Checkpoint::from_bytes(&bytes, Path::new("mem"))
            .unwrap()
            .restore(&mut resumed, "fountain")
            .unwrap();
        assert_eq!(resumed.escapes, first.escapes, "{}", closure.slug());
        assert_eq!(resumed.particles.len(), first.particles.len());
        steps(&mut resumed, 40);
        assert!(
            straight.escapes.count() > removed_at_k,
            "{}: no removal after the checkpoint, the test would not cover it",
            closure.slug()
        );
        assert_eq!(bits(&resumed), bits(&straight), "{}", closure.slug());
        assert_eq!(resumed.escapes, straight.escapes);
    }
}
