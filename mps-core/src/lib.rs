//! # mps-core: a 2-D Moving Particle Semi-implicit (MPS) free-surface solver
//!
//! The method follows the seed paper (its Eqs. 1-36; `../shared/paper/`) with the sourced
//! corrections of the numerics guide (`../shared/design/numerics.md`):
//!
//! 1. kernel `w = re/r - 1` (Eq. 4), number density (Eq. 5), `n0` and `lambda` from discrete
//!    lattice sums ([`weight`]);
//! 2. cell-linked neighbour search with a Verlet skin ([`grid`]);
//! 3. operators: gradient (standard, CMPS, the paper's Eq. 6), Laplacian (Eq. 8), divergence,
//!    higher-order HL/HS pair ([`operators`]);
//! 4. turbulence closures: none, constant eddy viscosity, mixing length, k-epsilon
//!    ([`turbulence`], Eqs. 10-20);
//! 5. projection step: explicit viscosity + gravity, collision, free surface (Eq. 28),
//!    implicit PPE (Eq. 24, sign corrected), pressure correction ([`step`], [`ppe`]);
//! 6. wall and dummy particles, moving bodies ([`boundary`], [`body`]); fluid particles
//!    leaving the domain removed and counted, or fatal ([`domain`]);
//! 7. output and restart: ParaView `.vtu`/`.pvd` and CSV snapshots, checkpoints ([`io`]).
//!
//! References: Koshizuka & Oka (1996) Nucl. Sci. Eng. 123:421; Khayyer & Gotoh (2008)
//! Coastal Eng. J. 50:179, (2009) Coastal Eng. 56:419, (2010) Appl. Ocean Res. 32:124,
//! (2011) J. Comput. Phys. 230:3093; Tanaka & Masunaga (2010) J. Comput. Phys. 229:4279.

pub mod body;
pub mod boundary;
pub mod clock;
pub mod collision;
pub mod domain;
pub mod error;
pub mod free_surface;
pub mod grid;
pub mod io;
pub mod linalg;
pub mod math;
pub mod models;
pub mod operators;
pub mod params;
pub mod particles;
pub mod ppe;
pub mod shifting;
pub mod step;
pub mod testing;
pub mod turbulence;
pub mod weight;

pub use error::MpsError;
pub use math::{Real, Vec2};
pub use particles::{ParticleKind, ParticleSet};
pub use step::{OperatorVariant, Simulation, SolverParams, StepReport};
pub use turbulence::ClosureSpec;
