//! The solver overrides ([`SolverOverrides`]): the `[solver]` table of a case file takes the
//! same keys as `--set` ([`set_table`]); a built-in case with overrides ([`WithSolver`]) runs
//! with exactly the parameters of its shipped file with the overrides merged in; unknown keys
//! and out-of-range values name the key.

#[allow(dead_code)]
mod casefile_common;

use casefile_common::{assert_err, base, load_err, replace};
use mps_cases::casefile::{self, set_table, SolverOverrides, WithSolver};
use mps_cases::still_water::{StillWater, CASE_FILE};
use mps_cases::{configure_params, Case, RunOptions};
use mps_core::ppe::SourceTerm;
use mps_core::OperatorVariant;
use std::path::Path;

/// The configured parameters of `case`'s scene at resolution 0.5 under `variant`.
fn params(case: &dyn Case, variant: OperatorVariant) -> String {
    let opts = RunOptions {
        variant,
        resolution: 0.5,
        ..RunOptions::default()
    };
    let mut s = case.build(opts.resolution).unwrap();
    configure_params(case, &mut s.params, &opts);
    format!("{:?} end {}", s.params, s.end_time)
}

#[test]
fn a_builtin_case_with_overrides_is_its_file_with_them_merged_in() {
    let set = set_table(&[
        "solver.ppe_tol=1e-9",
        "solver.ppe_solver=jacobi-cg",
        "solver.density_kernel=standard",
        "solver.source_gamma=0.3",
        "solver.courant=0.15",
        "solver.ghost_clip=true",
        "solver.collision=dynamic",
        "solver.collision_distance=0.8",
        "solver.collision_restitution=0.3",
        "solver.surface_npcd=0.1",
        "solver.end_time=0.5",
    ])
    .unwrap();
    let over = SolverOverrides::from_set(&set, "--set").unwrap();
    let builtin = WithSolver::new(Box::new(StillWater), over).unwrap();
    let file = casefile::from_str_with(
        CASE_FILE,
        "still-water.toml",
        &casefile::shipped_dir(),
        &set,
    )
    .unwrap();
    for v in [OperatorVariant::HigherOrder, OperatorVariant::Standard] {
        let (a, b) = (params(&builtin, v), params(&file, v));
        assert_eq!(a, b, "{v:?}");
        assert_ne!(
            a,
            params(&StillWater, v),
            "{v:?}: the overrides changed nothing"
        );
    }
    let mut p = builtin.build(0.5).unwrap().params;
    let opts = RunOptions::default();
    configure_params(&builtin, &mut p, &opts);
    assert_eq!(p.ppe.solver.rel_tol, 1e-9);
    assert_eq!(p.ppe.source, SourceTerm::default().with_gamma(0.3));
    assert_eq!((p.collision.alpha, p.collision.restitution), (0.8, 0.3));
    assert!(p.ghost_clip);
    // No overrides: the built-in case's own parameters.
    let none = WithSolver::new(Box::new(StillWater), SolverOverrides::default()).unwrap();
    assert_eq!(
        params(&none, OperatorVariant::HigherOrder),
        params(&StillWater, OperatorVariant::HigherOrder)
    );
}

#[test]
fn solver_keys_of_a_file_are_checked() {
    // `ppe_tol` sets the PPE tolerance.
    let t = replace(&base(), "[solver]", "[solver]\nppe_tol = 1e-9");
    let cf = casefile::from_str(&t, "bad.toml", Path::new(".")).unwrap();
    assert_eq!(cf.build_scene(1.0).unwrap().params.ppe.solver.rel_tol, 1e-9);
    // An unknown key names itself and the keys there are.
    let t = replace(&base(), "[solver]", "[solver]\nppe_tolerance = 1e-9");
    let e = load_err(&t);
    assert_err(&e, "solver.ppe_tolerance", "unknown field `ppe_tolerance`");
    for k in SolverOverrides::KEYS {
        assert!(e.message.contains(&format!("`{k}`")), "{k} missing in: {e}");
    }
    assert_err(
        &load_err(&replace(&base(), "[solver]", "[solver]\nppe_tol = 1.5")),
        "solver.ppe_tol",
        "0 < tol < 1",
    );
    assert_err(
        &load_err(&replace(
            &base(),
            "[solver]",
            "[solver]\nppe_tol = \"tight\"",
        )),
        "solver.ppe_tol",
        "expected a number",
    );
    assert_err(
        &load_err(&replace(
            &base(),
            "[solver]",
            "[solver]\nppe_solver = \"lu\"",
        )),
        "solver.ppe_solver",
        "unknown variant `lu`, expected one of `auto`, `cholesky`, `ic0-cg`, `mic0-cg`, \
         `jacobi-cg`, `amg-cg`",
    );
    // The preconditioner reuse and the Verlet skin reach their parameters, and out-of-range
    // values name the key.
    let t = replace(
        &base(),
        "[solver]",
        "[solver]\nppe_reuse = 1\nneighbour_skin = 0.5",
    );
    let p = casefile::from_str(&t, "ok.toml", Path::new("."))
        .unwrap()
        .build_scene(1.0)
        .unwrap()
        .params;
    assert_eq!(
        (p.ppe.solver.ic_reuse, p.ppe.solver.amg.reuse, p.skin),
        (1, 1, 0.5)
    );
    assert_err(
        &load_err(&replace(&base(), "[solver]", "[solver]\nppe_reuse = 0")),
        "solver.ppe_reuse",
        "at least 1",
    );
    assert_err(
        &load_err(&replace(
            &base(),
            "[solver]",
            "[solver]\nneighbour_skin = 2.5",
        )),
        "solver.neighbour_skin",
        "0 <= skin < 2",
    );
    // The end time stays required.
    let t = base();
    let line = t.lines().find(|l| l.starts_with("end_time")).unwrap();
    assert_err(
        &load_err(&replace(&t, line, "")),
        "solver",
        "missing field `end_time`",
    );
}

#[test]
fn set_merges_into_a_file_and_its_sweep_members() {
    let text = mps_cases::solitary_wall::WALL_FILE;
    let dir = casefile::shipped_dir();
    let set = set_table(&["solver.ppe_tol=1e-9", "solver.closure.kind=k-epsilon"]).unwrap();
    let cf = casefile::from_str_with(text, "solitary-wall.toml", &dir, &set).unwrap();
    assert!(!cf.members.is_empty());
    assert_eq!(cf.closure.slug(), "k-epsilon");
    for (label, m) in &cf.members {
        assert_eq!(m.params.ppe.solver.rel_tol, 1e-9, "{label}");
        assert_eq!(m.closure.slug(), "k-epsilon", "{label}");
    }
    let bad = set_table(&["solver.courant=0"]).unwrap();
    let e = casefile::from_str_with(text, "solitary-wall.toml", &dir, &bad).unwrap_err();
    assert_eq!(e.path, "solver.courant", "{e}");
    let bad = set_table(&["solver.ppe_tolx=1"]).unwrap();
    let e = casefile::from_str_with(text, "solitary-wall.toml", &dir, &bad).unwrap_err();
    assert!(e.message.contains("unknown field `ppe_tolx`"), "{e}");
}
