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

/// A linear velocity ramp to rest at the end of a [`PolynomialAlongLine`] motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RampStop {
    /// Drop at which the body comes to rest (m, the polynomial's own drop coordinate).
    pub z_stop: Real,
    /// Duration of the ramp (s).
    pub ramp: Real,
    /// Time at which the ramp starts (s), chosen so that the body rests exactly at `z_stop`.
    pub t_start: Real,
    /// Drop at the start of the ramp (m).
    pub z_start: Real,
    /// Drop rate at the start of the ramp (m/s).
    pub v_start: Real,
}

/// Translation along a fixed straight line whose *vertical drop* is a polynomial in time,
/// `z(tau) = sum_k c_k tau^k` with `tau = t + time_shift`, e.g. the landslide law of the
/// paper's Eq. 36, `z = 0.87 t^2 + 0.2321 t - 0.0048` (drop positive downward).
///
/// The displacement from the initial position is `(z(t) - z(0)) e / (-e_y)` for the unit
/// direction `e` (which must point downward), so the vertical component of the displacement
/// is exactly `-(z(t) - z(0))`; on a 45-degree line `e = (1, -1)/sqrt 2` the horizontal
/// displacement equals the drop. An optional [`RampStop`] brings the body to rest with a
/// linear velocity ramp (constant deceleration) ending exactly at `z_stop` (numerics guide 7:
/// an instantaneous stop gives a pressure spike).
#[derive(Clone, Debug, PartialEq)]
pub struct PolynomialAlongLine {
    /// Coefficients `c_k` of the drop (m/s^k), ascending powers.
    pub coeffs: Vec<Real>,
    /// Unit direction of motion (downward component `e_y < 0`).
    pub direction: Vec2,
    /// Polynomial time at `t = 0` (s): `tau = t + time_shift`.
    pub time_shift: Real,
    /// Optional stop.
    pub stop: Option<RampStop>,
}

impl PolynomialAlongLine {
    /// A law without stop and without time shift. `direction` is normalised; it must point
    /// downward.
    pub fn new(coeffs: Vec<Real>, direction: Vec2) -> Result<Self, String> {
        let n = direction.norm();
        if !(n.is_finite() && n > 0.0) || direction.y >= 0.0 {
            return Err(format!(
                "direction {direction:?} must be finite and point downward"
            ));
        }
        if coeffs.iter().any(|c| !c.is_finite()) {
            return Err(format!("non-finite coefficient in {coeffs:?}"));
        }
        Ok(Self {
            coeffs,
            direction: direction / n,
            time_shift: 0.0,
            stop: None,
        })
    }

    /// The polynomial drop and its first two derivatives at polynomial time `tau`.
    pub fn poly(&self, tau: Real) -> (Real, Real, Real) {
        let (mut z, mut dz, mut ddz) = (0.0, 0.0, 0.0);
        // Horner's scheme for the value and the first two derivatives.
        for &c in self.coeffs.iter().rev() {
            ddz = ddz * tau + dz * 2.0;
            dz = dz * tau + z;
            z = z * tau + c;
        }
        (z, dz, ddz)
    }

    /// Drop `z`, drop rate and drop acceleration at time `t` (s), including the stop.
    pub fn drop_at(&self, t: Real) -> (Real, Real, Real) {
        match self.stop {
            Some(s) if t >= s.t_start => {
                let tt = (t - s.t_start).min(s.ramp);
                let z = s.z_start + s.v_start * tt - 0.5 * s.v_start * tt * tt / s.ramp;
                if t - s.t_start < s.ramp {
                    (z, s.v_start * (1.0 - tt / s.ramp), -s.v_start / s.ramp)
                } else {
                    (z, 0.0, 0.0)
                }
            }
            _ => self.poly(t + self.time_shift),
        }
    }

    /// The first time `t >= t_lo` at which the polynomial drop (no stop) reaches `z`, for a
    /// drop that increases from `t_lo` on; `None` if it does not within 1e3 s.
    pub fn time_at_drop(&self, z: Real, t_lo: Real) -> Option<Real> {
        let f = |t: Real| self.poly(t + self.time_shift).0 - z;
        bisect(f, t_lo)
    }

    /// Shifts the time origin so that the polynomial drop is 0 at `t = 0` (guide F7 option a).
    pub fn with_origin_at_zero_drop(mut self) -> Result<Self, String> {
        let tau0 = self
            .time_at_drop(0.0, -self.time_shift)
            .ok_or("the drop never reaches 0")?;
        self.time_shift += tau0;
        Ok(self)
    }

    /// Adds a stop at drop `z_stop` with a linear velocity ramp of `ramp` seconds.
    pub fn with_stop(mut self, z_stop: Real, ramp: Real) -> Result<Self, String> {
        if !(ramp > 0.0 && ramp.is_finite()) {
            return Err(format!("ramp {ramp} s must be > 0"));
        }
        self.stop = None;
        let f = |t: Real| {
            let (z, v, _) = self.poly(t + self.time_shift);
            z + 0.5 * v * ramp - z_stop
        };
        let t_start = bisect(f, 0.0).ok_or(format!("the drop never reaches {z_stop} m"))?;
        let (z_start, v_start, _) = self.poly(t_start + self.time_shift);
        if v_start <= 0.0 {
            return Err(format!(
                "drop rate {v_start} m/s at the ramp start is not > 0"
            ));
        }
        self.stop = Some(RampStop {
            z_stop,
            ramp,
            t_start,
            z_start,
            v_start,
        });
        Ok(self)
    }

    /// Time at which the body is at rest (s), if it stops.
    pub fn rest_time(&self) -> Option<Real> {
        self.stop.map(|s| s.t_start + s.ramp)
    }

    fn along(&self) -> Vec2 {
        self.direction / (-self.direction.y)
    }
}

/// Root of `f` on `[t_lo, ..)` with `f(t_lo) < 0` (bracket by doubling, then bisection).
fn bisect(f: impl Fn(Real) -> Real, t_lo: Real) -> Option<Real> {
    let mut a = t_lo;
    let fa = f(t_lo);
    if fa >= 0.0 {
        return if fa == 0.0 { Some(a) } else { None };
    }
    let mut step = 1e-3;
    let mut b = a + step;
    while f(b) < 0.0 {
        a = b;
        step *= 2.0;
        b = a + step;
        if b - t_lo > 1e3 {
            return None;
        }
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(m) < 0.0 {
            a = m;
        } else {
            b = m;
        }
        if b - a < 1e-15 * (1.0 + b.abs()) {
            break;
        }
    }
    Some(0.5 * (a + b))
}

impl MotionLaw for PolynomialAlongLine {
    fn displacement(&self, t: Real) -> Vec2 {
        (self.drop_at(t).0 - self.drop_at(0.0).0) * self.along()
    }
    fn velocity(&self, t: Real) -> Vec2 {
        self.drop_at(t).1 * self.along()
    }
    fn acceleration(&self, t: Real) -> Vec2 {
        self.drop_at(t).2 * self.along()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eq36() -> PolynomialAlongLine {
        PolynomialAlongLine::new(vec![-0.0048, 0.2321, 0.87], Vec2::new(1.0, -1.0)).unwrap()
    }

    #[test]
    fn polynomial_and_derivatives() {
        let m = eq36();
        let (z, v, a) = m.poly(0.5);
        assert!((z - (0.87 * 0.25 + 0.2321 * 0.5 - 0.0048)).abs() < 1e-15);
        assert!((v - (1.74 * 0.5 + 0.2321)).abs() < 1e-15);
        assert!((a - 1.74).abs() < 1e-15);
        // 45 degrees: horizontal displacement = drop, vertical = -drop.
        let d = m.displacement(0.5);
        assert!((d.x - (z + 0.0048)).abs() < 1e-15 && (d.y + d.x).abs() < 1e-15);
    }

    #[test]
    fn origin_shift_and_stop() {
        let m = eq36().with_origin_at_zero_drop().unwrap();
        assert!((m.time_shift - 0.019_3).abs() < 1e-4, "{}", m.time_shift);
        assert!(m.drop_at(0.0).0.abs() < 1e-12);
        let m = eq36().with_stop(0.4, 0.04).unwrap();
        let s = m.stop.unwrap();
        let rest = m.rest_time().unwrap();
        assert!((m.drop_at(rest).0 - 0.4).abs() < 1e-12);
        assert!((m.drop_at(rest + 1.0).0 - 0.4).abs() < 1e-12);
        assert_eq!(m.velocity(rest + 0.1), Vec2::zeros());
        // Continuous drop and rate at the ramp start.
        let (z0, v0, _) = m.poly(s.t_start);
        let (z1, v1, _) = m.drop_at(s.t_start + 1e-12);
        assert!((z0 - z1).abs() < 1e-9 && (v0 - v1).abs() < 1e-9);
    }
}
