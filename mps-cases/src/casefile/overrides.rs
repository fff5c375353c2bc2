//! The one way to set solver parameters: [`SolverOverrides`], the `[solver]` table of a case
//! file, which `mps-validate run --set solver.KEY=VALUE` also fills ([`set_table`]) and the
//! developer examples read from their `--set` arguments.
//!
//! Every field is optional (absent: the case's own value; `end_time` is required in a case
//! file by the semantic checks, not by the type) and every table denies unknown fields, so a
//! mistyped key is an error naming the key and the allowed ones. Named options are serde
//! enums spelled as in the case files (`kebab-case`), so every wrong name gets the same
//! wording: ``unknown variant `x`, expected one of `a`, `b` ``. The semantic checks (ranges,
//! fields that do not apply) are `build::solver`'s, shared by case files and by
//! [`WithSolver`](crate::casefile::WithSolver) for the built-in cases.

use super::CaseFileError;
use mps_core::collision::CollisionModel;
use mps_core::linalg::LinearSolverKind;
use mps_core::operators::WallViscosity;
use mps_core::ppe::DensityKernel;
use mps_core::turbulence::ShearVelocity;
use mps_core::OperatorVariant;
use serde::Deserialize;

/// `[solver]`: solver options, each overriding the case's own (docs/case-format.md, "`[solver]`").
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverOverrides {
    /// Operator variant (README, "Operator variants"; default higher-order).
    pub variant: Option<VariantName>,
    /// PPE source term (Eq. 24); `variant` keeps the variant's own.
    pub source: Option<SourceName>,
    /// Weight `gamma` (1) of the number-density term of the PPE source, in [0, 1]; without
    /// `source` it sets the weight of the variant's own source.
    pub source_gamma: Option<f64>,
    /// Error-compensating source term (only with `source = "higher-order"`).
    pub source_ecs: Option<bool>,
    /// Relative residual tolerance `|b - A x| / |b|` (1) of the PPE solve, in (0, 1)
    /// (default 1e-7).
    pub ppe_tol: Option<f64>,
    /// Linear solver of the PPE (default `auto`).
    pub ppe_solver: Option<PpeSolverName>,
    /// Solves one PPE preconditioner (IC(0)/MIC(0) factor or AMG hierarchy) may serve in a
    /// row while the unknowns stay the same, at least 1 (default 8; 1 = built for every
    /// matrix).
    pub ppe_reuse: Option<u32>,
    /// Weight `w` (Eq. 4 or Wendland C2) of the number density in the source's
    /// density-invariance term; `variant` keeps the variant's own.
    pub density_kernel: Option<DensityKernelName>,
    /// Wall treatment of the viscous term (default `mirror`).
    pub wall_viscosity: Option<WallViscosityName>,
    /// Pairwise collision model (default `minimum-distance`).
    pub collision: Option<CollisionName>,
    /// Minimum distance `alpha_c` (in spacings `l0`) of the minimum-distance collision model
    /// (absent: the variant's own; higher-order 0.9, standard 0.5).
    pub collision_distance: Option<f64>,
    /// Coefficient of restitution `e` (1) of the minimum-distance collision model, in [0, 1]
    /// (default 0.2).
    pub collision_restitution: Option<f64>,
    /// Verlet skin of the neighbour list, in spacings `l0`, in [0, 2) (default 0.3): the list
    /// holds the pairs within `re + skin` and is rebuilt once a particle has moved `skin / 2`.
    /// A numerical setting, not physics: it changes only the order in which pair sums are
    /// added (rounding) and the cost.
    pub neighbour_skin: Option<f64>,
    /// Free-surface threshold `beta` (1) of Eq. 28 on the particle number density, in (0, 1).
    pub surface_beta: Option<f64>,
    /// Neighbour-count sub-check of the free-surface test: fraction (1) of the lattice
    /// neighbour count `N0`, in [0, 1]; 0 = off.
    pub surface_count_ratio: Option<f64>,
    /// Centroid-deviation (NPCD) sub-check of the free-surface test, in spacings `l0`;
    /// 0 = off.
    pub surface_npcd: Option<f64>,
    /// Clip the extrapolated wall and dummy pressures at 0 before the pressure gradient
    /// (absent: the variant's own; higher-order false, standard true).
    pub ghost_clip: Option<bool>,
    /// Fickian shifting coefficient `A` (1) at resolution 1 (absent: the variant's own;
    /// higher-order 0.005, standard off; 0 = off).
    pub shifting: Option<f64>,
    /// `[solver.closure]`: the turbulence closure and its constants.
    pub closure: Option<ClosureSection>,
    /// Courant number `Cr` (1) of Eq. 31, in (0, 1].
    pub courant: Option<f64>,
    /// Largest time step `dt_max` (s).
    pub dt_max: Option<f64>,
    /// Long-wave speed `sqrt(g h)` of the gravity-wave step limit (m/s); 0 = off.
    pub wave_speed: Option<f64>,
    /// End time (s); required in a case file.
    pub end_time: Option<f64>,
    /// Sampling interval of the surface probes (s); 0 = every step.
    pub output_interval: Option<f64>,
}

/// The former name of [`SolverOverrides`].
pub type SolverSection = SolverOverrides;

impl SolverOverrides {
    /// The keys of `[solver]` (and of `--set solver.KEY=VALUE`), in table order.
    pub const KEYS: [&'static str; 24] = [
        "variant",
        "source",
        "source_gamma",
        "source_ecs",
        "ppe_tol",
        "ppe_solver",
        "ppe_reuse",
        "density_kernel",
        "wall_viscosity",
        "collision",
        "collision_distance",
        "collision_restitution",
        "neighbour_skin",
        "surface_beta",
        "surface_count_ratio",
        "surface_npcd",
        "ghost_clip",
        "shifting",
        "closure",
        "courant",
        "dt_max",
        "wave_speed",
        "end_time",
        "output_interval",
    ];

    /// The `solver` table of `set` (a document `{ solver = { ... } }`, e.g. from
    /// [`set_table`]), typed; errors name the key (`solver.KEY`) and label the file `file`.
    pub fn from_set(set: &toml::Table, file: &str) -> Result<Self, CaseFileError> {
        let Some(solver) = set.get("solver") else {
            return Ok(Self::default());
        };
        serde_path_to_error::deserialize(solver.clone()).map_err(|e| {
            let path = e.path().to_string();
            let path = if path == "." {
                "solver".to_string()
            } else {
                format!("solver.{path}")
            };
            CaseFileError::new(file, path, super::plain_types(e.inner().message()))
        })
    }
}

/// `[solver.closure]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClosureSection {
    /// The closure family.
    pub kind: ClosureKind,
    /// Constant eddy viscosity `nu_t` (m^2/s), `constant`.
    pub nu_t: Option<f64>,
    /// von Karman `kappa` (1) of Eq. 10, `mixing-length`.
    pub kappa: Option<f64>,
    /// Shear velocity `u*` of Eq. 10, `mixing-length`.
    pub shear_velocity: Option<ShearVelocityName>,
    /// `C_mu` (1), `k-epsilon`.
    pub c_mu: Option<f64>,
    /// `sigma_k` (1), `k-epsilon`.
    pub sigma_k: Option<f64>,
    /// `sigma_eps` (1), `k-epsilon`.
    pub sigma_eps: Option<f64>,
    /// `C_eps,1` (1), `k-epsilon`.
    pub c1: Option<f64>,
    /// `C_eps,2` (1), `k-epsilon`.
    pub c2: Option<f64>,
    /// Initial `k0` (m^2/s^2), `k-epsilon`.
    pub k0: Option<f64>,
    /// Initial `nu_t0` (m^2/s), `k-epsilon`.
    pub nu_t0: Option<f64>,
    /// Production limiter of Eq. 16, `k-epsilon`.
    pub limiter: Option<bool>,
}

/// A name enum of the `[solver]` table: its variants, their spellings and the solver value.
macro_rules! names {
    ($(#[$doc:meta])* $name:ident => $core:ty { $($(#[$vdoc:meta])* $v:ident = $slug:literal => $val:expr,)+ }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
        #[serde(rename_all = "kebab-case")]
        pub enum $name {
            $($(#[$vdoc])* $v,)+
        }
        impl $name {
            /// Every name, in documentation order.
            pub const ALL: &'static [$name] = &[$($name::$v,)+];
            /// The spelling in a case file.
            pub fn slug(self) -> &'static str {
                match self {
                    $($name::$v => $slug,)+
                }
            }
            /// The solver's value.
            pub fn value(self) -> $core {
                match self {
                    $($name::$v => $val,)+
                }
            }
        }
    };
}

names! {
    /// `solver.variant`.
    VariantName => OperatorVariant {
        /// The paper's standard operators.
        Standard = "standard" => OperatorVariant::Standard,
        /// The higher-order operators.
        HigherOrder = "higher-order" => OperatorVariant::HigherOrder,
    }
}

names! {
    /// `solver.source`: `None` keeps the variant's own term.
    SourceName => Option<&'static str> {
        /// The variant's own source term.
        Variant = "variant" => None,
        /// Number-density source.
        NumberDensity = "number-density" => Some("number-density"),
        /// Mixed source.
        Mixed = "mixed" => Some("mixed"),
        /// Higher-order source.
        HigherOrder = "higher-order" => Some("higher-order"),
    }
}

names! {
    /// `solver.ppe_solver`.
    PpeSolverName => LinearSolverKind {
        /// By the number of unknowns.
        Auto = "auto" => LinearSolverKind::Auto,
        /// Sparse Cholesky.
        Cholesky = "cholesky" => LinearSolverKind::Cholesky,
        /// IC(0)-preconditioned CG.
        Ic0Cg = "ic0-cg" => LinearSolverKind::Ic0Cg,
        /// MIC(0)-preconditioned CG.
        Mic0Cg = "mic0-cg" => LinearSolverKind::Mic0Cg,
        /// Jacobi-preconditioned CG.
        JacobiCg = "jacobi-cg" => LinearSolverKind::JacobiCg,
        /// AMG-preconditioned CG.
        AmgCg = "amg-cg" => LinearSolverKind::AmgCg,
    }
}

names! {
    /// `solver.density_kernel`: `None` keeps the variant's own.
    DensityKernelName => Option<DensityKernel> {
        /// The variant's own kernel.
        Variant = "variant" => None,
        /// The weight of Eq. 4.
        Standard = "standard" => Some(DensityKernel::Standard),
        /// The Wendland C2 weight.
        WendlandC2 = "wendland-c2" => Some(DensityKernel::WendlandC2),
    }
}

names! {
    /// `solver.wall_viscosity`.
    WallViscosityName => WallViscosity {
        /// Mirrored wall velocity (Morris et al. 1997).
        Mirror = "mirror" => WallViscosity::MIRROR,
        /// Solids as fluid at rest.
        Plain = "plain" => WallViscosity::Plain,
    }
}

names! {
    /// `solver.collision`.
    CollisionName => CollisionModel {
        /// The minimum-distance model.
        MinimumDistance = "minimum-distance" => CollisionModel::MinimumDistance,
        /// The dynamic particle collision (lambda = 0.2).
        Dynamic = "dynamic" => CollisionModel::Dynamic { lambda: 0.2 },
        /// No collision model.
        None = "none" => CollisionModel::None,
    }
}

names! {
    /// `solver.closure.kind`: the closure family by its CLI name.
    ClosureKind => &'static str {
        /// No closure.
        None = "none" => "none",
        /// Constant eddy viscosity.
        Constant = "constant" => "constant",
        /// Mixing length (Eq. 10).
        MixingLength = "mixing-length" => "mixing-length",
        /// k-epsilon (Eqs. 11-20).
        KEpsilon = "k-epsilon" => "k-epsilon",
    }
}

names! {
    /// `solver.closure.shear_velocity`.
    ShearVelocityName => ShearVelocity {
        /// Local shear velocity.
        Local = "local" => ShearVelocity::Local,
        /// Smooth-bed log law.
        BedLogLaw = "bed-log-law" => ShearVelocity::BedLogLaw,
    }
}

/// The document `{ solver = { KEY = VALUE, ... } }` of `--set` arguments `solver.KEY=VALUE`
/// (a dotted KEY reaches a sub-table: `solver.closure.kind=k-epsilon`). VALUE is a TOML
/// value (`1e-8`, `true`, `"amg-cg"`); anything that does not parse as one is a string
/// (`amg-cg`). Errors name the argument; the types and keys are checked by
/// [`SolverOverrides::from_set`].
pub fn set_table<S: AsRef<str>>(args: &[S]) -> Result<toml::Table, CaseFileError> {
    let mut doc = toml::Table::new();
    for arg in args {
        let arg = arg.as_ref();
        let usage = |msg: String| CaseFileError::new("--set", arg, msg);
        let Some((key, value)) = arg.split_once('=') else {
            return Err(usage(format!(
                "expected solver.KEY=VALUE (KEY one of {})",
                SolverOverrides::KEYS.join(", ")
            )));
        };
        let path: Vec<&str> = key.trim().split('.').collect();
        if path.len() < 2 || path[0] != "solver" || path.iter().any(|s| s.is_empty()) {
            return Err(usage(format!(
                "expected solver.KEY=VALUE (only the [solver] table can be set; KEY one of \
                 {})",
                SolverOverrides::KEYS.join(", ")
            )));
        }
        let value = value.trim();
        let parsed = format!("v = {value}")
            .parse::<toml::Table>()
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        let mut table = &mut doc;
        for seg in &path[..path.len() - 1] {
            let entry = table
                .entry(seg.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = match entry {
                toml::Value::Table(t) => t,
                _ => {
                    return Err(CaseFileError::new(
                        "--set",
                        key,
                        format!("'{seg}' is set to a value and cannot also hold keys"),
                    ))
                }
            };
        }
        table.insert(path[path.len() - 1].to_string(), parsed);
    }
    Ok(doc)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn de<T: for<'de> Deserialize<'de>>(slug: &str) -> T {
        toml::Value::String(slug.into()).try_into().unwrap()
    }

    #[test]
    fn names_match_the_solver_slugs() {
        for k in LinearSolverKind::ALL {
            assert_eq!(de::<PpeSolverName>(k.slug()).value(), k);
        }
        assert_eq!(PpeSolverName::ALL.len(), LinearSolverKind::ALL.len());
        for k in DensityKernel::ALL {
            assert_eq!(de::<DensityKernelName>(k.slug()).value(), Some(k));
        }
        for s in CollisionModel::SLUGS {
            let n: CollisionName = de(s);
            assert_eq!(Some(n.value()), CollisionModel::from_slug(s));
        }
        for s in mps_core::ClosureSpec::NAMES {
            assert_eq!(de::<ClosureKind>(s).value(), s);
        }
        for v in VariantName::ALL {
            assert_eq!(OperatorVariant::from_slug(v.slug()).unwrap(), v.value());
            assert_eq!(de::<VariantName>(v.slug()), *v);
        }
        for v in SourceName::ALL {
            assert_eq!(de::<SourceName>(v.slug()), *v);
        }
        for v in WallViscosityName::ALL {
            assert_eq!(de::<WallViscosityName>(v.slug()), *v);
        }
        for v in ShearVelocityName::ALL {
            assert_eq!(de::<ShearVelocityName>(v.slug()), *v);
        }
    }

    #[test]
    fn every_key_is_a_field() {
        for k in SolverOverrides::KEYS {
            let t: toml::Table = format!("[solver]\n{k} = []").parse().unwrap();
            let e = SolverOverrides::from_set(&t, "t").unwrap_err();
            assert!(!e.message.contains("unknown field"), "{k}: {e}");
        }
    }

    #[test]
    fn set_arguments_become_a_solver_table() {
        let t = set_table(&[
            "solver.ppe_tol=1e-8",
            "solver.ppe_solver=amg-cg",
            "solver.closure.kind=\"k-epsilon\"",
            "solver.ghost_clip=true",
        ])
        .unwrap();
        let o = SolverOverrides::from_set(&t, "--set").unwrap();
        assert_eq!(o.ppe_tol, Some(1e-8));
        assert_eq!(o.ppe_solver, Some(PpeSolverName::AmgCg));
        assert_eq!(o.closure.unwrap().kind, ClosureKind::KEpsilon);
        assert_eq!(o.ghost_clip, Some(true));
        let e = set_table(&["physics.density=1"]).unwrap_err();
        assert!(e.message.contains("solver.KEY=VALUE"), "{e}");
        let e = set_table(&["solver.ppe_tol"]).unwrap_err();
        assert!(e.message.contains("ppe_tol"), "{e}");
    }

    #[test]
    fn wrong_keys_and_values_name_the_key() {
        let t = set_table(&["solver.ppe_tolerance=1e-8"]).unwrap();
        let e = SolverOverrides::from_set(&t, "--set").unwrap_err();
        assert!(e.message.contains("unknown field `ppe_tolerance`"), "{e}");
        assert!(e.message.contains("`ppe_tol`"), "{e}");
        let t = set_table(&["solver.ppe_tol=small"]).unwrap();
        let e = SolverOverrides::from_set(&t, "--set").unwrap_err();
        assert_eq!(e.path, "solver.ppe_tol", "{e}");
        assert!(e.message.contains("expected a number"), "{e}");
        let t = set_table(&["solver.ppe_solver=amg"]).unwrap();
        let e = SolverOverrides::from_set(&t, "--set").unwrap_err();
        assert_eq!(e.path, "solver.ppe_solver", "{e}");
        assert!(e.message.contains("`amg-cg`"), "{e}");
    }
}
