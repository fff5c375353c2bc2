//! Shared solitary-wave helpers (paper section 5.2, Eqs. 29-30; numerics guide F4 and 6).
//!
//! Profile (Eq. 29 shifted by the crest position `x0`):
//! `eta(x) = H sech^2(k (x - x0))`, `k = sqrt(3 H / (4 h^3))`.
//!
//! Initial velocity, two forms ([`SolitaryVelocity`]):
//! * [`SolitaryVelocity::Consistent`] (default, guide F4): `u = c eta / (h + eta)` with
//!   `c = sqrt(g (h + H))`, and `w = -z' du/dx` (z' = height above the bed). Continuity
//!   `du/dx + dw/dz' = 0` holds exactly, so the first projection sees no spurious divergence.
//! * [`SolitaryVelocity::PaperEq30`]: the paper's depth-uniform linear long-wave velocity
//!   `U = sqrt(g h) eta / h`, `w = 0`; it is not divergence-free (`div u = sqrt(g h) eta'/h`)
//!   and overestimates the peak velocity by `sqrt(1 + H/h)`.
//!
//! Particles fill the lattice sites `(i + 1/2, j + 1/2) l0` whose centre lies below the
//! surface `h + eta(x)` ([`fill_solitary`]); the initial pressure is hydrostatic below the
//! highest particle centre of each column (the Dirichlet level, as in the still-water case).

use crate::geometry::site;
use mps_core::math::{Real, Vec2};
use mps_core::{ParticleKind, ParticleSet};

/// Which initial velocity field to impose.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum SolitaryVelocity {
    /// `u = c eta/(h + eta)`, `c = sqrt(g (h + H))`, `w = -z' du/dx` (guide F4; default).
    #[default]
    Consistent,
    /// The paper's Eq. 30: `U = sqrt(g h) eta / h`, depth-uniform, `w = 0`.
    PaperEq30,
}

impl SolitaryVelocity {
    /// Short label used in case titles and sources.
    pub fn slug(self) -> &'static str {
        match self {
            SolitaryVelocity::Consistent => "consistent",
            SolitaryVelocity::PaperEq30 => "paper-eq30",
        }
    }
}

/// A right-running solitary wave over a flat bed at `y = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolitaryWave {
    /// Still-water depth `h` (m).
    pub depth: Real,
    /// Wave height `H` (m).
    pub height: Real,
    /// Initial crest position `x0` (m).
    pub x0: Real,
    /// Gravity magnitude `g` (m/s^2).
    pub g: Real,
}

impl SolitaryWave {
    /// Wave number `k = sqrt(3 H / (4 h^3))` (1/m).
    pub fn k(&self) -> Real {
        (3.0 * self.height / (4.0 * self.depth.powi(3))).sqrt()
    }

    /// Celerity `c = sqrt(g (h + H))` (m/s), the reference of the crest speed.
    pub fn celerity(&self) -> Real {
        (self.g * (self.depth + self.height)).sqrt()
    }

    /// Distance from the crest at which `eta = 0.05 H`: `arccosh(sqrt(20))/k = 2.178/k` (m).
    /// (The numerics guide writes "~ 2.99/k", a slip: 2.99/k is the 1 % distance.)
    pub fn five_percent_distance(&self) -> Real {
        (20.0 as Real).sqrt().acosh() / self.k()
    }

    /// Surface elevation `eta(x)` above still water (m).
    pub fn eta(&self, x: Real) -> Real {
        let c = (self.k() * (x - self.x0)).cosh();
        self.height / (c * c)
    }

    /// `d eta / dx` (1).
    pub fn deta_dx(&self, x: Real) -> Real {
        let a = self.k() * (x - self.x0);
        let c = a.cosh();
        -2.0 * self.k() * self.height * a.tanh() / (c * c)
    }

    /// `int_a^b eta dx = (H/k) [tanh(k (x - x0))]_a^b` (m^2).
    pub fn eta_integral(&self, a: Real, b: Real) -> Real {
        let k = self.k();
        self.height / k * ((k * (b - self.x0)).tanh() - (k * (a - self.x0)).tanh())
    }

    /// Velocity (m/s) at `(x, z')`, `z'` = height above the bed (m).
    pub fn velocity(&self, x: Real, z: Real, form: SolitaryVelocity) -> Vec2 {
        let h = self.depth;
        let eta = self.eta(x);
        match form {
            SolitaryVelocity::Consistent => {
                let c = self.celerity();
                let u = c * eta / (h + eta);
                let du_dx = c * h * self.deta_dx(x) / ((h + eta) * (h + eta));
                Vec2::new(u, -z * du_dx)
            }
            SolitaryVelocity::PaperEq30 => Vec2::new((self.g * h).sqrt() * eta / h, 0.0),
        }
    }
}

/// Appends fluid particles on the lattice sites `0 <= i < nx` (all rows from the bed) whose
/// centre lies strictly below `h + eta(x)`, with the chosen initial velocity. Returns the
/// per-column height of the highest particle centre (m; `-l0/2` for an empty column), the
/// Dirichlet level of [`hydrostatic_pressure_columns`].
pub fn fill_solitary(
    p: &mut ParticleSet,
    l0: Real,
    nx: i64,
    wave: &SolitaryWave,
    form: SolitaryVelocity,
) -> Vec<Real> {
    let mut top = vec![-0.5 * l0; nx.max(0) as usize];
    for i in 0..nx {
        let x = site(i, 0, l0).x;
        let surf = wave.depth + wave.eta(x);
        let mut j = 0;
        loop {
            let r = site(i, j, l0);
            if r.y >= surf {
                break;
            }
            p.push(r, wave.velocity(r.x, r.y, form), ParticleKind::Fluid);
            top[i as usize] = r.y;
            j += 1;
        }
    }
    top
}

/// Sets `P = rho g (y_s(x) - y)` (clipped at 0) on every particle, with `y_s` the highest fluid
/// centre of the column containing `x` (columns `[i l0, (i+1) l0)`, clamped to `0..nx`).
pub fn hydrostatic_pressure_columns(
    p: &mut ParticleSet,
    rho: Real,
    g: Real,
    l0: Real,
    top: &[Real],
) {
    if top.is_empty() {
        return;
    }
    let n = top.len() as i64;
    for i in 0..p.len() {
        let r = p.pos[i];
        let c = ((r.x / l0).floor() as i64).clamp(0, n - 1) as usize;
        p.pressure[i] = (rho * g * (top[c] - r.y)).max(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave() -> SolitaryWave {
        SolitaryWave {
            depth: 0.4,
            height: 0.1,
            x0: 3.0,
            g: 9.81,
        }
    }

    #[test]
    fn guide_example_numbers() {
        // Numerics guide 6: h = 0.4 m, H = 0.1 m gives k = 1.083 1/m and a 5 % distance of
        // 2.01 m. Note arccosh(sqrt(20)) = 2.178, so the distance is 2.18/k; the guide's
        // "~ 2.99/k" is a slip (2.99/k is the 1 % distance), its 2.01 m is right.
        let w = wave();
        assert!((w.k() - 1.0825).abs() < 1e-3, "k = {}", w.k());
        let d = w.five_percent_distance();
        assert!((d - 2.01).abs() < 5e-3, "d = {d}");
        assert!((w.eta(w.x0 + d) / w.height - 0.05).abs() < 1e-12);
        // u_max = c H/(h + H) = sqrt(9.81 * 0.5) * 0.1 / 0.5 = 0.443 m/s (guide 6).
        let u = w.velocity(w.x0, 0.2, SolitaryVelocity::Consistent);
        assert!((u.x - 0.443).abs() < 1e-3 && u.y.abs() < 1e-12);
        let u30 = w.velocity(w.x0, 0.2, SolitaryVelocity::PaperEq30);
        assert!((u30.x - 0.495).abs() < 1e-3);
    }

    #[test]
    fn derivative_and_integral_match_finite_differences() {
        let w = wave();
        for x in [1.0, 2.5, 3.0, 3.7, 5.0] {
            let e = 1e-6;
            let fd = (w.eta(x + e) - w.eta(x - e)) / (2.0 * e);
            assert!((fd - w.deta_dx(x)).abs() < 1e-7, "x = {x}");
        }
        // Midpoint rule over [0, 6].
        let n = 60000;
        let dx = 6.0 / n as Real;
        let s: Real = (0..n).map(|i| w.eta((i as Real + 0.5) * dx) * dx).sum();
        assert!((s - w.eta_integral(0.0, 6.0)).abs() < 1e-9);
    }

    #[test]
    fn consistent_field_is_divergence_free_analytically() {
        let w = wave();
        let f = SolitaryVelocity::Consistent;
        for (x, z) in [(2.0, 0.1), (3.3, 0.3), (4.1, 0.05)] {
            let e = 1e-5;
            let div = (w.velocity(x + e, z, f).x - w.velocity(x - e, z, f).x) / (2.0 * e)
                + (w.velocity(x, z + e, f).y - w.velocity(x, z - e, f).y) / (2.0 * e);
            assert!(div.abs() < 1e-7, "div = {div}");
        }
    }
}
