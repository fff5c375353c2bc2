//! Rigid bodies with prescribed motion (wall + dummy particles moved by a motion law).
//!
//! Positions are set from the law at every step, `r_p(t) = r_p(0) + s(t)`, instead of being
//! integrated from the velocity, so a body never drifts (numerics guide 7). The body's
//! velocity enters the viscous term, the divergence and the collision model through the
//! particles' velocity; its acceleration enters the hydrostatic dummy coupling of the PPE
//! and the dummy pressure extrapolation (Adami, Hu & Adams 2012).

use crate::math::{Real, Vec2};
use std::fmt::Debug;

/// A prescribed rigid translation.
pub trait MotionLaw: Send + Sync + Debug {
    /// Displacement from the initial position at time `t` (m).
    fn displacement(&self, t: Real) -> Vec2;
    /// Velocity at time `t` (m/s).
    fn velocity(&self, t: Real) -> Vec2;
    /// Acceleration at time `t` (m/s^2).
    fn acceleration(&self, t: Real) -> Vec2;
}

/// A set of solid particles that move together.
#[derive(Debug)]
pub struct RigidBody {
    /// Particle indices of the body.
    pub particles: Vec<u32>,
    /// Their positions at t = 0 (m).
    pub rest: Vec<Vec2>,
    /// The motion law.
    pub motion: Box<dyn MotionLaw>,
}
