//! Typed errors of the solver library.

use crate::math::Real;

/// Everything that can go wrong inside the solver. User input never panics: it ends here.
#[derive(thiserror::Error, Debug, Clone)]
pub enum MpsError {
    /// A NaN or infinity appeared.
    #[error("non-finite {field} at step {step}, particle {particle}")]
    NonFinite {
        /// Step number.
        step: u64,
        /// Particle index.
        particle: usize,
        /// Name of the field.
        field: &'static str,
    },
    /// A fluid particle left the computational domain (a droplet or a leak through a wall)
    /// under `DomainExit::Stop`, or was outside it at the start.
    #[error("particle {particle} left the domain at step {step} (x = {x:.4} m, y = {y:.4} m)")]
    ParticleEscaped {
        /// Step number.
        step: u64,
        /// Particle index.
        particle: usize,
        /// x position (m).
        x: Real,
        /// y position (m).
        y: Real,
    },
    /// Every fluid particle has left the domain and been removed.
    #[error("every fluid particle has left the domain by step {step} ({removed} removed)")]
    NoFluidLeft {
        /// Step number.
        step: u64,
        /// Particles removed in all.
        removed: usize,
    },
    /// The pressure Poisson equation was not solved to tolerance.
    #[error("pressure Poisson equation not converged at step {step}: {iterations} iterations, relative residual {residual:.3e}")]
    PpeNotConverged {
        /// Step number.
        step: u64,
        /// Iterations performed.
        iterations: usize,
        /// Final relative residual.
        residual: Real,
    },
    /// The PPE matrix was not positive definite or contained non-finite values.
    #[error("pressure Poisson equation failed at step {step}: {reason}")]
    PpeFailed {
        /// Step number.
        step: u64,
        /// What failed.
        reason: String,
    },
    /// A parameter is out of range.
    #[error("invalid parameter: {0}")]
    InvalidParams(String),
}
