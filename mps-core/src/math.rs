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

/// Knuth's MMIX linear congruential generator; [`Lcg::next_f64`] is its top 53 bits as a
/// uniform number in [0, 1). The one deterministic source of jitter of the unit tests (no
/// `rand` dependency).
#[cfg(test)]
pub(crate) struct Lcg(pub u64);

#[cfg(test)]
impl Lcg {
    /// The next number in [0, 1).
    pub(crate) fn next_f64(&mut self) -> Real {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as Real / (1u64 << 53) as Real
    }
}

/// Builds a [`Vec2`] from two components.
#[inline]
pub fn vec2(x: Real, y: Real) -> Vec2 {
    Vec2::new(x, y)
}
