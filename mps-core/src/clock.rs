//! Time-step control (paper Eq. 31; numerics guide 1.10).
//!
//! `dt = min(dt_max, Cr l0 / |u|_max, Dn l0^2 / nu_eff,max)`: the Courant limit of Eq. 31 with
//! Cr = 0.2 and the explicit-diffusion limit with diffusion number Dn = 0.2 (TinyMPS), where
//! `nu_eff = nu + nu_t` includes the eddy viscosity.

use crate::math::Real;

/// Parameters of the time-step control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeControl {
    /// Largest allowed step `dt_max` (s); the paper uses 0.003 s.
    pub dt_max: Real,
    /// Courant number `Cr` of Eq. 31 (dimensionless).
    pub courant: Real,
    /// Diffusion number `nu_eff dt / l0^2` limit (dimensionless).
    pub diffusion_number: Real,
    /// Smallest step before the run is declared unstable (s).
    pub dt_min: Real,
    /// Long-wave speed `sqrt(g h)` of the case (m/s); 0 switches the wave limit off.
    pub wave_speed: Real,
    /// Gravity-wave Courant number `sqrt(g h) dt / l0` limit (dimensionless). The free
    /// surface is advanced explicitly, so surface gravity waves must not cross a particle
    /// spacing per step; measured on still water (issue 2 note): 1.07 (the paper's 0.003 s
    /// at l0 = 0.2/51 m) blows up within 0.5 s, 0.36 holds.
    pub wave_courant: Real,
}

impl Default for TimeControl {
    fn default() -> Self {
        Self {
            dt_max: 0.003,
            courant: 0.2,
            diffusion_number: 0.2,
            dt_min: 1e-7,
            wave_speed: 0.0,
            wave_courant: 0.36,
        }
    }
}

/// Which limit set the step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DtLimit {
    /// `dt_max`.
    #[default]
    Max,
    /// The Courant condition.
    Courant,
    /// The diffusion limit.
    Diffusion,
    /// The gravity-wave Courant limit.
    Wave,
    /// Clipped to land exactly on an output or end time.
    Output,
}

impl TimeControl {
    /// The step for maximum speed `u_max` (m/s) and largest effective viscosity (m^2/s).
    pub fn dt(&self, l0: Real, u_max: Real, nu_eff_max: Real) -> (Real, DtLimit) {
        let mut dt = self.dt_max;
        let mut why = DtLimit::Max;
        if u_max > 0.0 && self.courant * l0 / u_max < dt {
            dt = self.courant * l0 / u_max;
            why = DtLimit::Courant;
        }
        if self.wave_speed > 0.0 && self.wave_courant * l0 / self.wave_speed < dt {
            dt = self.wave_courant * l0 / self.wave_speed;
            why = DtLimit::Wave;
        }
        if nu_eff_max > 0.0 && self.diffusion_number * l0 * l0 / nu_eff_max < dt {
            dt = self.diffusion_number * l0 * l0 / nu_eff_max;
            why = DtLimit::Diffusion;
        }
        (dt, why)
    }

    /// The largest eddy viscosity the diffusion limit allows at the target step (the
    /// smaller of `dt_max` and the wave limit) (m^2/s).
    pub fn nu_max_at_dt_max(&self, l0: Real) -> Real {
        let mut dt = self.dt_max;
        if self.wave_speed > 0.0 {
            dt = dt.min(self.wave_courant * l0 / self.wave_speed);
        }
        self.diffusion_number * l0 * l0 / dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits() {
        let tc = TimeControl::default();
        assert_eq!(tc.dt(0.01, 0.0, 0.0), (0.003, DtLimit::Max));
        let (dt, w) = tc.dt(0.01, 2.0, 0.0);
        assert!((dt - 0.001).abs() < 1e-15 && w == DtLimit::Courant);
        let (dt, w) = tc.dt(0.005, 0.0, 1e-2);
        assert!((dt - 5e-4).abs() < 1e-15 && w == DtLimit::Diffusion);
    }
}
