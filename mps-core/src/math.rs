//! Scalar and vector types shared by the whole workspace.
//!
//! The solver is two-dimensional and works in SI units throughout (m, s, kg, Pa).

/// Floating-point type of every physical quantity.
pub type Real = f64;
/// A 2-D vector (position in m, velocity in m/s, ...).
pub type Vec2 = nalgebra::Vector2<Real>;

/// Number of space dimensions, `d` in the paper's Eqs. 6 and 8.
pub const DIM: usize = 2;
/// `d` as a real number.
pub const D: Real = DIM as Real;

/// Builds a [`Vec2`] from two components.
#[inline]
pub fn vec2(x: Real, y: Real) -> Vec2 {
    Vec2::new(x, y)
}
