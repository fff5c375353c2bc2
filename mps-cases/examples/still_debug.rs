//! Debug driver: prints per-step diagnostics of the still-water case.
use mps_cases::{still_water::StillWater, Case};
use mps_core::{OperatorVariant, ParticleKind, Simulation};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let variant =
        OperatorVariant::from_slug(args.get(1).map(|s| s.as_str()).unwrap_or("higher-order"))
            .unwrap();
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(100);
    let mut scene = StillWater.build(1.0).unwrap();
    variant.apply(&mut scene.params);
    if std::env::var("NODUMMY").is_ok() {
        scene.params.ppe.dummy_hydrostatic = false;
    }
    if let Ok(g) = std::env::var("GAMMA") {
        if let mps_core::ppe::SourceTerm::HigherOrder { ref mut gamma, .. } =
            scene.params.ppe.source
        {
            *gamma = g.parse().unwrap();
        }
    }
    if let Ok(g) = std::env::var("ECS") {
        if let mps_core::ppe::SourceTerm::HigherOrder { ref mut ecs, .. } = scene.params.ppe.source
        {
            *ecs = g == "1";
        }
    }
    if let Ok(g) = std::env::var("LAP") {
        scene.params.ppe.laplacian = match g.as_str() {
            "std" => mps_core::ppe::LaplacianForm::Standard,
            _ => mps_core::ppe::LaplacianForm::HigherOrder,
        };
    }
    if let Ok(g) = std::env::var("MIXED") {
        scene.params.ppe.source = mps_core::ppe::SourceTerm::Mixed {
            gamma: g.parse().unwrap(),
        };
    }
    if let Ok(g) = std::env::var("GRAD") {
        scene.params.gradient = match g.as_str() {
            "std" => mps_core::operators::GradientForm::Standard,
            "eq6" => mps_core::operators::GradientForm::PaperEq6,
            _ => mps_core::operators::GradientForm::Cmps,
        };
    }
    if std::env::var("GZERO").is_ok() {
        scene.params.gravity = mps_core::Vec2::zeros();
        for p in scene.particles.pressure.iter_mut() {
            *p = 0.0;
        }
    }
    if let Ok(g) = std::env::var("GAMMAS") {
        scene.params.ppe.source = mps_core::ppe::SourceTerm::NumberDensity {
            gamma: g.parse().unwrap(),
        };
    }
    if let Ok(g) = std::env::var("SKIN") {
        scene.params.skin = g.parse().unwrap();
    }
    if let Ok(g) = std::env::var("NU") {
        scene.params.nu = g.parse().unwrap();
    }
    if let Ok(g) = std::env::var("ALPHA") {
        scene.params.ppe.compressibility = g.parse().unwrap();
    }
    if std::env::var("CHOL").is_ok() {
        scene.params.ppe.solver.kind = mps_core::linalg::LinearSolverKind::Cholesky;
    }
    if let Ok(g) = std::env::var("COUNT") {
        scene.params.surface_count_ratio = Some(g.parse().unwrap());
    }
    if let Ok(g) = std::env::var("DT") {
        scene.params.time.dt_max = g.parse().unwrap();
    }
    let mut sim = Simulation::new(scene.particles, scene.params).unwrap();
    let bed = (0..sim.particles.len())
        .filter(|&i| sim.particles.kind[i] == ParticleKind::Wall)
        .min_by(|&a, &b| {
            ((sim.particles.pos[a] - mps_core::Vec2::new(0.1, -0.002)).norm())
                .total_cmp(&(sim.particles.pos[b] - mps_core::Vec2::new(0.1, -0.002)).norm())
        })
        .unwrap();
    for s in 0..steps {
        match sim.step() {
            Ok(r) => {
                if s % std::env::var("EVERY")
                    .ok()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or((steps / 20).max(1))
                    == 0
                    || s < 5
                {
                    let p = &sim.particles;
                    let pmax = p.pressure.iter().cloned().fold(0.0, f64::max);
                    let im = (0..p.len())
                        .filter(|&i| p.kind[i] == ParticleKind::Fluid)
                        .max_by(|&a, &b| p.vel[a].norm().total_cmp(&p.vel[b].norm()))
                        .unwrap();
                    println!(
                        "   fastest {} at ({:.4},{:.4}) v=({:.3e},{:.3e}) n={:.3} surf={}",
                        im,
                        p.pos[im].x,
                        p.pos[im].y,
                        p.vel[im].x,
                        p.vel[im].y,
                        p.n[im],
                        p.surface[im]
                    );
                    println!("step {s} t={:.3} dt={:.4} umax={:.4e} it={} res={:.1e} nsurf={} coll={} pbed={:.1} pmax={:.1} unknowns={} iso={}",
                    r.t, r.dt, r.max_speed, r.ppe.iterations, r.ppe.rel_residual, r.n_surface, r.collisions, p.pressure[bed], pmax, r.ppe.unknowns, r.ppe.isolated_clusters);
                }
            }
            Err(e) => {
                println!("error {e}");
                break;
            }
        }
    }
}
