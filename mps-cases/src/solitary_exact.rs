//! The exact (fully nonlinear, irrotational) solitary gravity wave over a flat bed.
//!
//! Method: Clamond & Dutykh (2013), "Fast accurate computation of the fully nonlinear solitary
//! surface gravity waves", Computers & Fluids 84, 35-38, doi:10.1016/j.compfluid.2013.05.010.
//! The fluid domain is the conformal image `z = x + i y` of the strip `-1 < sigma < 0` of
//! `zeta = xi + i sigma` (units: depth `h = 1`, gravity `g = 1`, bed `y = -1`, still level
//! `y = 0`, crest at `x = 0`, the wave runs towards `+x` at the Froude number `F = c/sqrt(g h)`).
//! The surface elevation `eta(xi)` solves the Babenko equation (their Eq. 6)
//!
//! `F^2 C(eta) - eta - C(eta^2)/2 - eta C(eta) = 0`,  `C = k coth k` (a Fourier multiplier),
//!
//! solved by the Petviashvili iteration at fixed amplitude `a = H/h`, with `F^2` updated each
//! sweep from the exact integral identity `F^2 = 1 + 3 P/M` (`M = int eta x_xi dxi` the mass,
//! `P = int eta^2 x_xi dxi / 2` the potential energy, both in conformal variables).
//! Initial guess: the third-order `F^2 = 1 + a - a^2/20 - 3 a^3/70` (Fenton 1972) and
//! `eta = a sech^2(kappa xi / 2)`, with `kappa` the exact tail decay rate, `tan kappa = F^2 kappa`.
//! The periodic box `|xi| < L` holds 17 decades of tail decay, `L = 17 ln 10 / kappa`.
//!
//! Everything else is closed form on the Fourier coefficients `eta_m` of `eta` (even in `xi`,
//! so real cosine coefficients), `k_m = m pi / L`:
//! * the map `z(zeta) = zeta + eta0 (zeta + i) + sum_m (2 i eta_m / sinh k_m) sinh(k_m (1 - i zeta))`
//!   (`eta0` the mean of `eta`; `Im z = -1` on `sigma = -1`, `Im z = eta` on `sigma = 0`);
//! * the lab-frame complex velocity `u - i v = F (1 - 1 / z_zeta)` (the wave-frame potential is
//!   the uniform stream `-F zeta`), so the bed is a streamline and `v = 0` there;
//! * the lab-frame potential `phi = F Re(z - zeta)`.
//!
//! A point `(x, y)` of the fluid is mapped back to `zeta` by Newton's method on `z(zeta)`;
//! a surface point `x` by a bracketed Newton on `x(xi, 0)`, which is monotone.
//! Everything is spectrally accurate up to the surface: no boundary integral, no
//! near-surface quadrature. The FFT is the module's own radix-2 transform (deterministic bits
//! on every machine; checked against a naive DFT in the tests).
//!
//! Dimensional wrapper ([`ExactSolitaryWave`]): depth `h`, height `H`, crest `x0`, gravity `g`;
//! `x = x0 + h X`, height above the bed `z' = h (1 + Y)`, velocity `sqrt(g h) (u, v)`,
//! potential `h sqrt(g h) phi`. Valid for `0 < H/h < 0.79` (the highest solitary wave is
//! `H/h = 0.8332`, and the iteration is slow near it).

use mps_core::math::{Real, Vec2};
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// Why an exact solitary wave could not be computed or evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExactWaveError {
    /// Depth, height, crest or gravity is not a positive finite number (crest: finite).
    #[error("exact solitary wave: expected finite h > 0, H > 0, g > 0 and a finite crest, got h = {depth} m, H = {height} m, g = {g} m/s^2, x0 = {x0} m")]
    Input {
        /// Depth h (m).
        depth: Real,
        /// Height H (m).
        height: Real,
        /// Gravity g (m/s^2).
        g: Real,
        /// Crest position (m).
        x0: Real,
    },
    /// `H/h` outside the range the solver is run for.
    #[error("exact solitary wave: expected 0 < H/h < {max}, got H/h = {ratio}")]
    Amplitude {
        /// The requested H/h.
        ratio: Real,
        /// The largest accepted H/h.
        max: Real,
    },
    /// The number of Fourier modes is not a power of two of at least 256.
    #[error("exact solitary wave: expected a power of two >= 256 Fourier modes, got {0}")]
    Modes(usize),
    /// The Petviashvili iteration did not reach the tolerance.
    #[error("exact solitary wave (H/h = {ratio}): the Petviashvili iteration did not converge in {iterations} sweeps (last change {change:.3e}, tolerance {tolerance:.1e})")]
    NotConverged {
        /// The requested H/h.
        ratio: Real,
        /// Sweeps done.
        iterations: usize,
        /// Last max-norm change of eta (units of h).
        change: Real,
        /// The tolerance (units of h).
        tolerance: Real,
    },
    /// Newton's method could not find the conformal pre-image of a point.
    #[error("exact solitary wave: no conformal pre-image found for the point ({x}, {y}) m (outside the fluid?)")]
    Inversion {
        /// x (m).
        x: Real,
        /// Height above the bed (m).
        y: Real,
    },
}

/// Numerical parameters of the exact solitary-wave solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactSolitaryParams {
    /// Fourier modes `N` of the periodic box (power of two, >= 256).
    pub modes: usize,
    /// Stop when the max-norm change of `eta` between sweeps is below this (units of h).
    pub tolerance: Real,
    /// Sweep cap; reaching it is an error.
    pub max_iterations: usize,
    /// Box half-length in decades of tail decay: `L = decades ln 10 / kappa`.
    pub decades: Real,
}

impl Default for ExactSolitaryParams {
    fn default() -> Self {
        Self {
            modes: 8192,
            tolerance: 1e-13,
            max_iterations: 5000,
            decades: 17.0,
        }
    }
}

/// How the solution was reached (dimensionless; units of h).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactSolitaryInfo {
    /// Petviashvili sweeps.
    pub iterations: usize,
    /// Last max-norm change of eta.
    pub change: Real,
    /// Max-norm residual of the Babenko equation at the solution.
    pub residual: Real,
    /// Fourier modes kept for evaluation (of N/2): up to the first below 1e-14 of the first.
    pub modes_kept: usize,
    /// Box half-length `L` in xi.
    pub half_length: Real,
}

/// Largest `H/h` accepted.
pub const MAX_RATIO: Real = 0.79;

/// A right-running exact solitary wave over a flat bed at height 0 (dimensional interface).
#[derive(Clone, Debug, PartialEq)]
pub struct ExactSolitaryWave {
    /// Still-water depth `h` (m).
    pub depth: Real,
    /// Wave height `H` (m).
    pub height: Real,
    /// Crest position `x0` (m).
    pub x0: Real,
    /// Gravity `g` (m/s^2).
    pub g: Real,
    /// The dimensionless solution (units of h, g = 1).
    sol: Babenko,
}

/// The map `z(zeta)` and `z_zeta` at one point.
#[derive(Clone, Copy, Debug)]
struct MapPoint {
    z: C64,
    dz: C64,
}

impl ExactSolitaryWave {
    /// Solves for the wave of height `height` on depth `depth`, crest at `x0`.
    pub fn new(
        depth: Real,
        height: Real,
        x0: Real,
        g: Real,
        params: &ExactSolitaryParams,
    ) -> Result<Self, ExactWaveError> {
        let ok = |v: Real| v.is_finite() && v > 0.0;
        if !(ok(depth) && ok(height) && ok(g) && x0.is_finite()) {
            return Err(ExactWaveError::Input {
                depth,
                height,
                g,
                x0,
            });
        }
        let a = height / depth;
        if !(a > 0.0 && a < MAX_RATIO) {
            return Err(ExactWaveError::Amplitude {
                ratio: a,
                max: MAX_RATIO,
            });
        }
        let n = params.modes;
        if n < 256 || !n.is_power_of_two() {
            return Err(ExactWaveError::Modes(n));
        }
        Ok(Self {
            depth,
            height,
            x0,
            g,
            sol: solve_babenko_memo(a, params)?,
        })
    }

    /// `F^2 = c^2 / (g h)`.
    pub fn froude2(&self) -> Real {
        self.sol.froude2
    }

    /// Phase speed `c = F sqrt(g h)` (m/s).
    pub fn celerity(&self) -> Real {
        (self.sol.froude2 * self.g * self.depth).sqrt()
    }

    /// How the solution was reached.
    pub fn info(&self) -> ExactSolitaryInfo {
        self.sol.info
    }

    /// `sqrt(g h)` (m/s).
    fn u0(&self) -> Real {
        (self.g * self.depth).sqrt()
    }

    /// Map and derivative at `zeta = xi + i sigma` (dimensionless).
    fn map(&self, zeta: C64) -> MapPoint {
        let (xi, sigma) = (zeta.re, zeta.im);
        let s1 = 1.0 + sigma;
        // z - zeta - eta0 (zeta + i) = sum_m c_m [cosh(k s1) sin(k xi) + i sinh(k s1) cos(k xi)]
        // z_zeta - 1 - eta0          = sum_m c_m k [cosh(k s1) cos(k xi) - i sinh(k s1) sin(k xi)]
        // Recurrences in m for the trigonometric and exponential factors, re-seeded every 32
        // modes so the rounding never grows past ~32 ulp.
        let (mut zr, mut zi, mut dr, mut di) = (0.0, 0.0, 0.0, 0.0);
        let (step_s, step_c) = (self.sol.dk * xi).sin_cos();
        let step_e = (self.sol.dk * s1).exp();
        let (mut sn, mut cs, mut e) = (0.0, 1.0, 1.0);
        for (idx, &c) in self.sol.coef.iter().enumerate() {
            let m = idx + 1;
            let k = m as Real * self.sol.dk;
            if idx % 32 == 0 {
                let (s_, c_) = (k * xi).sin_cos();
                sn = s_;
                cs = c_;
                e = (k * s1).exp();
            } else {
                let s_ = sn * step_c + cs * step_s;
                cs = cs * step_c - sn * step_s;
                sn = s_;
                e *= step_e;
            }
            let (ch, sh) = (0.5 * (e + 1.0 / e), 0.5 * (e - 1.0 / e));
            zr += c * ch * sn;
            zi += c * sh * cs;
            dr += c * k * ch * cs;
            di -= c * k * sh * sn;
        }
        let z = zeta + self.sol.eta0 * (zeta + C64::new(0.0, 1.0)) + C64::new(zr, zi);
        let dz = C64::new(1.0 + self.sol.eta0 + dr, di);
        MapPoint { z, dz }
    }

    /// Conformal pre-image `xi` of the surface point at dimensionless `X`, or `None` beyond
    /// the box (where the wave is below 1e-17 h).
    fn surface_xi(&self, xx: Real) -> Option<Real> {
        let l = self.sol.info.half_length;
        let x_max = (1.0 + self.sol.eta0) * l;
        if !(xx.abs() < x_max) {
            return None;
        }
        // x(xi, 0) is increasing (x_xi = 1 + C eta > 0): bracketed Newton.
        let (mut lo, mut hi) = (-l, l);
        let mut xi = xx / (1.0 + self.sol.eta0);
        for _ in 0..200 {
            let p = self.map(C64::new(xi, 0.0));
            let f = p.z.re - xx;
            if f > 0.0 {
                hi = xi;
            } else {
                lo = xi;
            }
            let mut next = xi - f / p.dz.re;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            let done = (next - xi).abs() < 1e-15 * (1.0 + xi.abs());
            xi = next;
            if done || hi - lo < 1e-15 * (1.0 + xi.abs()) {
                break;
            }
        }
        Some(xi)
    }

    /// Surface elevation above still water at `x` (m); 0 beyond the computational box.
    pub fn eta(&self, x: Real) -> Real {
        let xx = (x - self.x0) / self.depth;
        match self.surface_xi(xx) {
            Some(xi) => self.map(C64::new(xi, 0.0)).z.im * self.depth,
            None => 0.0,
        }
    }

    /// Surface velocity potential at `x` (m^2/s), the lab-frame `phi = F (x - xi)` on the
    /// surface; beyond the box it is continued by its constant limits.
    pub fn surface_potential(&self, x: Real) -> Real {
        let xx = (x - self.x0) / self.depth;
        let f = self.sol.froude2.sqrt();
        let phi = match self.surface_xi(xx) {
            Some(xi) => f * (self.map(C64::new(xi, 0.0)).z.re - xi),
            None => self.far_potential(xx),
        };
        phi * self.depth * self.u0()
    }

    /// Dimensionless potential beyond the box at `X`: the limits `+-F (x - xi)(L) = +-F eta0 L`.
    fn far_potential(&self, xx: Real) -> Real {
        self.sol.froude2.sqrt() * self.sol.eta0 * self.sol.info.half_length * xx.signum()
    }

    /// The vertical line at `x` (m): its surface pre-image, found once for every point of
    /// the line ([`ExactColumn::eta`], [`ExactColumn::velocity`] give the bits of
    /// [`Self::eta`] and [`Self::velocity`]).
    pub fn column(&self, x: Real) -> ExactColumn<'_> {
        let xx = (x - self.x0) / self.depth;
        let surface = self
            .surface_xi(xx)
            .map(|xi0| (xi0, self.map(C64::new(xi0, 0.0)).z.im));
        ExactColumn {
            wave: self,
            x,
            surface,
        }
    }

    /// Pre-image `zeta` of the point `(x, z')`, `z'` = height above the bed (both m).
    fn preimage(&self, x: Real, zb: Real) -> Result<Option<C64>, ExactWaveError> {
        self.column(x).preimage(zb)
    }

    /// [`Self::preimage`] of `(x, z')` from the surface pre-image `xi0` at `x` and the
    /// dimensionless elevation `eta` there.
    fn preimage_from(
        &self,
        x: Real,
        zb: Real,
        xi0: Real,
        eta: Real,
    ) -> Result<Option<C64>, ExactWaveError> {
        let xx = (x - self.x0) / self.depth;
        let yy = zb / self.depth - 1.0;
        let target = C64::new(xx, yy);
        let mut zeta = C64::new(xi0, (yy + 1.0) / (1.0 + eta) - 1.0);
        for _ in 0..60 {
            let p = self.map(zeta);
            let step = (p.z - target) / p.dz;
            zeta -= step;
            if !(zeta.re.is_finite() && zeta.im.is_finite()) {
                break;
            }
            if step.norm() < 1e-14 {
                return Ok(Some(zeta));
            }
        }
        Err(ExactWaveError::Inversion { x, y: zb })
    }

    /// Lab-frame velocity (m/s) at `(x, z')`, `z'` = height above the bed (m); zero beyond the
    /// computational box.
    pub fn velocity(&self, x: Real, zb: Real) -> Result<Vec2, ExactWaveError> {
        self.column(x).velocity(zb)
    }

    /// Lab-frame velocity (m/s) at the pre-image `zeta`.
    fn velocity_at(&self, zeta: C64) -> Vec2 {
        let p = self.map(zeta);
        let f = self.sol.froude2.sqrt();
        let w = f * (C64::new(1.0, 0.0) - p.dz.inv());
        Vec2::new(w.re, -w.im) * self.u0()
    }

    /// Lab-frame velocity potential (m^2/s) at `(x, z')`, `phi = F Re(z - zeta)`; on the
    /// surface it equals [`Self::surface_potential`].
    pub fn potential(&self, x: Real, zb: Real) -> Result<Real, ExactWaveError> {
        let Some(zeta) = self.preimage(x, zb)? else {
            let xx = (x - self.x0) / self.depth;
            return Ok(self.far_potential(xx) * self.depth * self.u0());
        };
        let p = self.map(zeta);
        Ok(self.sol.froude2.sqrt() * (p.z - zeta).re * self.depth * self.u0())
    }
}

/// One vertical line `x` of an [`ExactSolitaryWave`] ([`ExactSolitaryWave::column`]): the
/// surface pre-image of the line is found once, so filling a lattice column costs one surface
/// search instead of one per particle.
#[derive(Clone, Copy, Debug)]
pub struct ExactColumn<'a> {
    wave: &'a ExactSolitaryWave,
    /// The line (m).
    x: Real,
    /// Surface pre-image `xi0` and dimensionless elevation there (`None` beyond the box).
    surface: Option<(Real, Real)>,
}

impl ExactColumn<'_> {
    /// Surface elevation above still water on this line (m), as [`ExactSolitaryWave::eta`].
    pub fn eta(&self) -> Real {
        self.surface.map_or(0.0, |(_, eta)| eta * self.wave.depth)
    }

    /// Lab-frame velocity (m/s) at height `zb` above the bed (m), as
    /// [`ExactSolitaryWave::velocity`].
    pub fn velocity(&self, zb: Real) -> Result<Vec2, ExactWaveError> {
        Ok(match self.preimage(zb)? {
            Some(zeta) => self.wave.velocity_at(zeta),
            None => Vec2::zeros(),
        })
    }

    fn preimage(&self, zb: Real) -> Result<Option<C64>, ExactWaveError> {
        match self.surface {
            Some((xi0, eta)) => self.wave.preimage_from(self.x, zb, xi0, eta),
            None => Ok(None),
        }
    }
}

/// [`solve_babenko`] remembered for the process: a report builds the scene of every exact-wave
/// member to hash its parameters and again to run it, and the solve is a deterministic
/// function of `(a, params)`, so the remembered solution has the bits of a new one.
fn solve_babenko_memo(a: Real, params: &ExactSolitaryParams) -> Result<Babenko, ExactWaveError> {
    type Memo = Vec<((u64, ExactSolitaryParams), Babenko)>;
    static MEMO: std::sync::Mutex<Memo> = std::sync::Mutex::new(Vec::new());
    let key = (a.to_bits(), *params);
    if let Some(b) = MEMO
        .lock()
        .ok()
        .and_then(|m| m.iter().find(|(k, _)| *k == key).map(|(_, b)| b.clone()))
    {
        return Ok(b);
    }
    let b = solve_babenko(a, params)?;
    if let Ok(mut m) = MEMO.lock() {
        // A bounded memo: the built-in sweeps have a few dozen members.
        if m.len() >= 64 {
            m.remove(0);
        }
        m.push((key, b.clone()));
    }
    Ok(b)
}

/// The solution in units of h (g = 1); the box half-length `L` in xi is `info.half_length`,
/// and `x(L) = (1 + eta0) L`.
#[derive(Clone, Debug, PartialEq)]
struct Babenko {
    /// `F^2 = c^2 / (g h)`.
    froude2: Real,
    /// Mean of eta over the box, `eta0`.
    eta0: Real,
    /// Mode spacing `pi / L`.
    dk: Real,
    /// `2 eta_m / sinh k_m`, m = 1..=K.
    coef: Vec<Real>,
    info: ExactSolitaryInfo,
}

/// Tail decay rate `kappa` of `eta ~ exp(-kappa |x|)`: `sin kappa = F^2 kappa cos kappa` on
/// `(0, pi/2)` (bisection; `tan kappa / kappa` increases from 1 there).
fn decay_rate(f2: Real) -> Real {
    let (mut lo, mut hi) = (1e-9, 0.5 * PI - 1e-9);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid.sin() - f2 * mid * mid.cos() > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

/// `F^2 = 1 + 3 P / M` from eta and `C eta` on the grid (the module header's identity;
/// `x_xi = 1 + C eta`; the common factor dxi cancels).
fn froude2_identity(eta: &[Real], c_eta: &[Real]) -> Real {
    let (mut m0, mut p0) = (0.0, 0.0);
    for (&e, &c) in eta.iter().zip(c_eta) {
        m0 += e * (1.0 + c);
        p0 += 0.5 * (1.0 + c) * e * e;
    }
    1.0 + 3.0 * p0 / m0
}

fn solve_babenko(a: Real, params: &ExactSolitaryParams) -> Result<Babenko, ExactWaveError> {
    let n = params.modes;
    let fft = Fft::new(n);
    let f2_guess = 1.0 + a - a * a / 20.0 - 3.0 * a.powi(3) / 70.0;
    let kappa = decay_rate(f2_guess);
    let l = params.decades * (10.0 as Real).ln() / kappa;
    let dxi = 2.0 * l / n as Real;
    let dk = PI / l;
    // Grid xi_j = (j + 1 - N/2) dxi: xi = 0 (the crest) is node N/2 - 1.
    let xi: Vec<Real> = (0..n)
        .map(|j| (j as Real + 1.0 - (n / 2) as Real) * dxi)
        .collect();
    let wave_number = |j: usize| -> Real {
        let m = if j < n / 2 {
            j as Real
        } else {
            j as Real - n as Real
        };
        m * dk
    };
    let c_op: Vec<Real> = (0..n)
        .map(|j| {
            let k = wave_number(j);
            if k == 0.0 {
                1.0
            } else {
                k / k.tanh()
            }
        })
        .collect();
    let mut eta: Vec<Real> = xi
        .iter()
        .map(|&s| {
            let c = (0.5 * kappa * s).cosh();
            a / (c * c)
        })
        .collect();
    let mut buf = vec![C64::new(0.0, 0.0); n];
    let mut eh = vec![C64::new(0.0, 0.0); n];
    let mut nl = vec![C64::new(0.0, 0.0); n];
    let mut c_eta = vec![0.0; n];
    let mut next = vec![0.0; n];
    // C applied to a real field given its transform `src`, into `out`.
    let apply_c = |src: &[C64], buf: &mut [C64], out: &mut [Real]| {
        for j in 0..n {
            buf[j] = src[j] * c_op[j];
        }
        fft.inverse(buf);
        for j in 0..n {
            out[j] = buf[j].re;
        }
    };
    let transform = |f: &dyn Fn(usize) -> Real, out: &mut [C64]| {
        for (j, o) in out.iter_mut().enumerate() {
            *o = C64::new(f(j), 0.0);
        }
        fft.forward(out);
    };
    let mut change = Real::INFINITY;
    let mut iterations = 0;
    while iterations < params.max_iterations {
        iterations += 1;
        transform(&|j| eta[j], &mut eh);
        apply_c(&eh, &mut buf, &mut c_eta);
        let f2 = froude2_identity(&eta, &c_eta);
        // N(eta) = C(eta^2)/2 + eta C(eta), in Fourier space.
        transform(&|j| eta[j] * eta[j], &mut nl);
        transform(&|j| eta[j] * c_eta[j], &mut buf);
        for j in 0..n {
            nl[j] = nl[j] * (0.5 * c_op[j]) + buf[j];
        }
        // Petviashvili stabilising factor S = <eta, L eta> / <eta, N>, exponent 2 (quadratic N).
        let (mut num, mut den) = (0.0, 0.0);
        for j in 0..n {
            let lop = f2 * c_op[j] - 1.0;
            num += lop * eh[j].norm_sqr();
            den += (eh[j].conj() * nl[j]).re;
        }
        let s = num / den;
        for j in 0..n {
            buf[j] = nl[j] * (s * s / (f2 * c_op[j] - 1.0));
        }
        fft.inverse(&mut buf);
        let peak = buf.iter().map(|v| v.re).fold(Real::NEG_INFINITY, Real::max);
        let scale = a / peak;
        change = 0.0;
        for j in 0..n {
            next[j] = buf[j].re * scale;
            change = Real::max(change, (next[j] - eta[j]).abs());
        }
        std::mem::swap(&mut eta, &mut next);
        if !change.is_finite() {
            break;
        }
        if change < params.tolerance {
            break;
        }
    }
    if !(change < params.tolerance) {
        return Err(ExactWaveError::NotConverged {
            ratio: a,
            iterations,
            change,
            tolerance: params.tolerance,
        });
    }
    // Final F^2 and residual of the Babenko equation, L eta - N(eta).
    transform(&|j| eta[j], &mut eh);
    apply_c(&eh, &mut buf, &mut c_eta);
    let f2 = froude2_identity(&eta, &c_eta);
    let mut c_eta2 = vec![0.0; n];
    transform(&|j| eta[j] * eta[j], &mut nl);
    apply_c(&nl, &mut buf, &mut c_eta2);
    let residual = (0..n)
        .map(|j| (f2 * c_eta[j] - eta[j] - 0.5 * c_eta2[j] - eta[j] * c_eta[j]).abs())
        .fold(0.0, Real::max);
    // Cosine coefficients about xi = 0: eta(xi) = eta0 + sum_m 2 eta_m cos(k_m xi).
    // The transform is relative to xi_0 = (1 - N/2) dxi: shift by exp(-i k xi_0).
    let xi0 = xi[0];
    let eta_m = |m: usize| -> Real {
        let k = m as Real * dk;
        (eh[m] * C64::from_polar(1.0, -k * xi0)).re / n as Real
    };
    let eta0 = eh[0].re / n as Real;
    // Keep the modes up to where the (exponentially decaying) spectrum first meets the
    // rounding floor of the transform, about 1e-15 of the leading mode; the rest is noise.
    let first = eta_m(1).abs();
    let kept = (1..n / 2)
        .find(|&m| eta_m(m).abs() < 1e-14 * first)
        .unwrap_or(n / 2);
    let coef = (1..=kept)
        .map(|m| 2.0 * eta_m(m) / (m as Real * dk).sinh())
        .collect();
    Ok(Babenko {
        froude2: f2,
        eta0,
        dk,
        coef,
        info: ExactSolitaryInfo {
            iterations,
            change,
            residual,
            modes_kept: kept,
            half_length: l,
        },
    })
}

/// Iterative radix-2 complex FFT (forward `exp(-2 pi i jk/N)`, inverse scaled by `1/N`).
#[derive(Clone, Debug)]
pub struct Fft {
    n: usize,
    /// `exp(-2 pi i k / N)`, k < N/2, each from its own angle (no accumulated rounding).
    twiddles: Vec<C64>,
}

impl Fft {
    /// Plan for `n` points (`n` a power of two).
    pub fn new(n: usize) -> Self {
        assert!(n.is_power_of_two(), "FFT size must be a power of two");
        let twiddles = (0..n / 2)
            .map(|k| C64::from_polar(1.0, -2.0 * PI * k as Real / n as Real))
            .collect();
        Self { n, twiddles }
    }

    fn transform(&self, a: &mut [C64], inverse: bool) {
        let n = self.n;
        assert_eq!(a.len(), n, "FFT buffer length");
        // Bit reversal.
        let bits = n.trailing_zeros();
        if bits > 0 {
            for i in 0..n {
                let j = i.reverse_bits() >> (usize::BITS - bits);
                if j > i {
                    a.swap(i, j);
                }
            }
        }
        let mut len = 2;
        while len <= n {
            let stride = n / len;
            for start in (0..n).step_by(len) {
                for k in 0..len / 2 {
                    let mut w = self.twiddles[k * stride];
                    if inverse {
                        w = w.conj();
                    }
                    let u = a[start + k];
                    let v = a[start + k + len / 2] * w;
                    a[start + k] = u + v;
                    a[start + k + len / 2] = u - v;
                }
            }
            len <<= 1;
        }
        if inverse {
            let s = 1.0 / n as Real;
            for v in a.iter_mut() {
                *v *= s;
            }
        }
    }

    /// In-place forward transform.
    pub fn forward(&self, a: &mut [C64]) {
        self.transform(a, false);
    }

    /// In-place inverse transform (scaled by `1/N`).
    pub fn inverse(&self, a: &mut [C64]) {
        self.transform(a, true);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave(a: Real) -> ExactSolitaryWave {
        ExactSolitaryWave::new(1.0, a, 0.0, 1.0, &ExactSolitaryParams::default()).unwrap()
    }

    #[test]
    fn fft_matches_naive_dft() {
        let n = 64;
        let x: Vec<C64> = (0..n)
            .map(|j| C64::new((0.3 * j as Real).sin() + 0.1 * j as Real, (j as Real).cos()))
            .collect();
        let naive: Vec<C64> = (0..n)
            .map(|k| {
                (0..n)
                    .map(|j| x[j] * C64::from_polar(1.0, -2.0 * PI * (j * k) as Real / n as Real))
                    .sum()
            })
            .collect();
        let f = Fft::new(n);
        let mut y = x.clone();
        f.forward(&mut y);
        for k in 0..n {
            assert!((y[k] - naive[k]).norm() < 1e-11, "k = {k}");
        }
        f.inverse(&mut y);
        for j in 0..n {
            assert!((y[j] - x[j]).norm() < 1e-13);
        }
    }

    #[test]
    fn froude_number_matches_the_weakly_nonlinear_series_at_small_amplitude() {
        // Fenton (1972): F^2 = 1 + a - a^2/20 - 3 a^3/70 + O(a^4); the a^4 coefficient from
        // squaring Fenton's c-series is about -0.034, so at a = 0.1 the truncation is 3.4e-6:
        // a tolerance of 1e-5 passes the series and fails any error at O(a^2) (5e-4) or O(a^3).
        let a: Real = 0.1;
        let w = wave(a);
        let series = 1.0 + a - a * a / 20.0 - 3.0 * a.powi(3) / 70.0;
        assert!(
            (w.froude2() - series).abs() < 1e-5,
            "F^2 = {} vs {series}",
            w.froude2()
        );
        assert!(w.info().residual < 1e-12, "{:?}", w.info());
    }

    #[test]
    fn crest_height_and_symmetry() {
        let w = wave(0.6);
        assert!((w.eta(0.0) - 0.6).abs() < 1e-12);
        for x in [0.3, 1.0, 2.5] {
            assert!((w.eta(x) - w.eta(-x)).abs() < 1e-12);
            assert!(w.eta(x) < w.eta(0.5 * x));
        }
    }

    #[test]
    fn surface_satisfies_bernoulli_in_the_wave_frame() {
        // Wave frame: |velocity|^2 / 2 + eta = F^2 / 2 on the free surface (g = h = 1).
        // The velocity is evaluated through the inverse map at the surface point, so this
        // checks the map, its inversion and F^2 together.
        for a in [0.3, 0.6] {
            let w = wave(a);
            let f = w.froude2().sqrt();
            for x in [0.0, 0.4, 1.1, 2.0, 4.0] {
                let eta = w.eta(x);
                let u = w.velocity(x, 1.0 + eta).unwrap();
                let q = (u.x - f).powi(2) + u.y.powi(2);
                let b = 0.5 * q + eta - 0.5 * f * f;
                assert!(b.abs() < 1e-10, "a = {a}, x = {x}: Bernoulli residual {b}");
            }
        }
    }

    #[test]
    fn mass_flux_and_bed_condition() {
        // Steady in the wave frame, so the lab-frame flux through a section is
        // int_0^{1+eta} u dz = F eta. Gauss-Legendre, 8 points on 4 panels (exact to ~1e-12
        // for this analytic profile).
        let gl = [
            (-0.960_289_856_497_536, 0.101_228_536_290_376),
            (-0.796_666_477_413_627, 0.222_381_034_453_374),
            (-0.525_532_409_916_329, 0.313_706_645_877_887),
            (-0.183_434_642_495_650, 0.362_683_783_378_362),
            (0.183_434_642_495_650, 0.362_683_783_378_362),
            (0.525_532_409_916_329, 0.313_706_645_877_887),
            (0.796_666_477_413_627, 0.222_381_034_453_374),
            (0.960_289_856_497_536, 0.101_228_536_290_376),
        ];
        let w = wave(0.5);
        let f = w.froude2().sqrt();
        for x in [0.0, 0.7, 1.8] {
            let top = 1.0 + w.eta(x);
            let panels = 4;
            let mut q = 0.0;
            for p in 0..panels {
                let (z0, z1) = (top * p as Real / 4.0, top * (p + 1) as Real / 4.0);
                for (t, wt) in gl {
                    let z = 0.5 * (z0 + z1) + 0.5 * (z1 - z0) * t;
                    q += 0.5 * (z1 - z0) * wt * w.velocity(x, z).unwrap().x;
                }
            }
            assert!(
                (q - f * w.eta(x)).abs() < 1e-9,
                "x = {x}: flux {q} vs F eta {}",
                f * w.eta(x)
            );
            let bed = w.velocity(x, 0.0).unwrap();
            assert!(bed.y.abs() < 1e-12, "v at bed {}", bed.y);
        }
    }

    #[test]
    fn velocity_is_the_gradient_of_the_potential() {
        // phi and (u, v) come from different formulas (Re(z - zeta) and 1 - 1/z_zeta), so a
        // central difference checks one against the other (step 1e-4: error ~1e-8).
        let w = wave(0.45);
        let e = 1e-4;
        for (x, z) in [(0.2, 0.5), (1.0, 1.2), (-0.8, 0.1)] {
            let u = w.velocity(x, z).unwrap();
            let dx = (w.potential(x + e, z).unwrap() - w.potential(x - e, z).unwrap()) / (2.0 * e);
            let dz = (w.potential(x, z + e).unwrap() - w.potential(x, z - e).unwrap()) / (2.0 * e);
            assert!((dx - u.x).abs() < 1e-7 && (dz - u.y).abs() < 1e-7);
        }
        // On the surface the potential is the surface potential.
        let x = 0.6;
        let s = w.surface_potential(x);
        let b = w.potential(x, 1.0 + w.eta(x)).unwrap();
        assert!((s - b).abs() < 1e-12);
    }

    #[test]
    fn dimensional_scaling() {
        // h = 0.5 m, g = 9.81: eta scales with h, velocity with sqrt(g h), x with h about x0.
        let unit = wave(0.4);
        let w =
            ExactSolitaryWave::new(0.5, 0.2, 1.5, 9.81, &ExactSolitaryParams::default()).unwrap();
        assert!((w.eta(1.5 + 0.5 * 0.8) - 0.5 * unit.eta(0.8)).abs() < 1e-12);
        let (u1, u) = (
            unit.velocity(0.8, 0.9).unwrap(),
            w.velocity(1.5 + 0.4, 0.45).unwrap(),
        );
        let s = (9.81 * 0.5 as Real).sqrt();
        assert!((u.x - s * u1.x).abs() < 1e-11 && (u.y - s * u1.y).abs() < 1e-11);
        assert!((w.celerity() - s * unit.froude2().sqrt()).abs() < 1e-12);
    }

    #[test]
    fn more_modes_change_nothing() {
        // Spectral convergence: doubling N moves F^2 and the crest-region profile < 1e-11.
        let p = ExactSolitaryParams {
            modes: 16384,
            ..Default::default()
        };
        let a = wave(0.6);
        let b = ExactSolitaryWave::new(1.0, 0.6, 0.0, 1.0, &p).unwrap();
        assert!((a.froude2() - b.froude2()).abs() < 1e-11);
        for x in [0.5, 1.5] {
            assert!((a.eta(x) - b.eta(x)).abs() < 1e-11);
        }
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let p = ExactSolitaryParams::default();
        assert!(matches!(
            ExactSolitaryWave::new(1.0, 0.85, 0.0, 1.0, &p),
            Err(ExactWaveError::Amplitude { .. })
        ));
        assert!(matches!(
            ExactSolitaryWave::new(Real::NAN, 0.3, 0.0, 1.0, &p),
            Err(ExactWaveError::Input { .. })
        ));
        let q = ExactSolitaryParams { modes: 1000, ..p };
        assert!(matches!(
            ExactSolitaryWave::new(1.0, 0.3, 0.0, 1.0, &q),
            Err(ExactWaveError::Modes(1000))
        ));
        let q = ExactSolitaryParams {
            max_iterations: 2,
            ..p
        };
        assert!(matches!(
            ExactSolitaryWave::new(1.0, 0.3, 0.0, 1.0, &q),
            Err(ExactWaveError::NotConverged { .. })
        ));
    }
}
