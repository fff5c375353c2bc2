//! Shared pieces of the two potential-flow cross-check solvers (`src/bin/bem_wall_runup.rs`,
//! `src/bin/bem_slope_runup.rs`; docs/wall-runup-potential-flow.md and
//! docs/slope-runup-potential-flow.md): the Lagrangian surface state and its Runge-Kutta
//! update, the dense solve, the argument parsers, the discrete-maximum refinement and the
//! MPS long-wave initial surface potential (Eq. 29 with the "consistent" velocity).
//!
//! Both solvers are std-only numerics on top of these; they share no code with the MPS solver.

use std::borrow::Borrow;

/// Gravity (m/s^2) of both solvers and of the MPS cases.
pub const GRAV: f64 = 9.81;
/// Water density (kg/m^3).
pub const RHO: f64 = 1000.0;

/// Lagrangian free-surface nodes: positions and surface potential.
#[derive(Clone, Debug)]
pub struct SurfaceState {
    /// Abscissae (m).
    pub x: Vec<f64>,
    /// Elevations above the bed (m).
    pub z: Vec<f64>,
    /// Surface velocity potential (m^2/s).
    pub phi: Vec<f64>,
}

/// Time derivatives of a [`SurfaceState`] (one Runge-Kutta stage).
#[derive(Clone, Debug)]
pub struct StageRates {
    /// Dx/Dt per node (m/s).
    pub dx: Vec<f64>,
    /// Dz/Dt per node (m/s).
    pub dz: Vec<f64>,
    /// Dphi/Dt per node (m^2/s^2).
    pub dphi: Vec<f64>,
}

/// `s + h r` (one Runge-Kutta stage).
pub fn axpy(s: &SurfaceState, h: f64, r: &StageRates) -> SurfaceState {
    let f = |v: &[f64], d: &[f64]| v.iter().zip(d).map(|(a, b)| a + h * b).collect();
    SurfaceState {
        x: f(&s.x, &r.dx),
        z: f(&s.z, &r.dz),
        phi: f(&s.phi, &r.dphi),
    }
}

/// The classical RK4 update of `s` with the four stage rates.
pub fn rk4_update(s: &mut SurfaceState, dt: f64, k: [&StageRates; 4]) {
    let w6 = dt / 6.0;
    for i in 0..s.x.len() {
        s.x[i] += w6 * (k[0].dx[i] + 2.0 * k[1].dx[i] + 2.0 * k[2].dx[i] + k[3].dx[i]);
        s.z[i] += w6 * (k[0].dz[i] + 2.0 * k[1].dz[i] + 2.0 * k[2].dz[i] + k[3].dz[i]);
        s.phi[i] += w6 * (k[0].dphi[i] + 2.0 * k[1].dphi[i] + 2.0 * k[2].dphi[i] + k[3].dphi[i]);
    }
}

/// One classical RK4 step of `s` from its first-stage rates `k1` (computed by the caller,
/// whose diagnostics use them too); `rhs` evaluates the other stages (anything holding
/// [`StageRates`]). On a failed stage `s` is unchanged and the stage's error is returned.
pub fn rk4_step<R: Borrow<StageRates>>(
    s: &mut SurfaceState,
    dt: f64,
    k1: &StageRates,
    rhs: impl Fn(&SurfaceState) -> Result<R, String>,
) -> Result<(), String> {
    let k2 = rhs(&axpy(s, 0.5 * dt, k1))?;
    let k3 = rhs(&axpy(s, 0.5 * dt, k2.borrow()))?;
    let k4 = rhs(&axpy(s, dt, k3.borrow()))?;
    rk4_update(s, dt, [k1, k2.borrow(), k3.borrow(), k4.borrow()]);
    Ok(())
}

/// What a mixed Eulerian-Lagrangian surface solver provides to [`mel_advance`].
pub trait MelSurface {
    /// The result of one boundary-value solve; it holds the stage rates.
    type Rates: Borrow<StageRates>;
    /// Solves the boundary-value problem on `s` and returns the node rates.
    fn rates(&self, s: &SurfaceState) -> Result<Self::Rates, String>;
    /// Puts the end nodes back on their boundaries after an update.
    fn constrain(&self, s: &mut SurfaceState);
    /// Smooths the surface (filters the grid-scale sawtooth).
    fn smooth(&self, s: &mut SurfaceState);
    /// Redistributes the surface nodes.
    fn regrid(&self, s: &mut SurfaceState);
}

/// Advances `s` by one RK4 step from its first-stage rates `k1`, constrains the end nodes,
/// then smooths and regrids when `step_after` (the step count after this step) is a multiple
/// of `smooth_every` / `regrid_every` (0 = never).
pub fn mel_advance<M: MelSurface>(
    solver: &M,
    s: &mut SurfaceState,
    dt: f64,
    k1: &StageRates,
    step_after: usize,
    (smooth_every, regrid_every): (usize, usize),
) -> Result<(), String> {
    rk4_step(s, dt, k1, |st| solver.rates(st))?;
    solver.constrain(s);
    if smooth_every > 0 && step_after.is_multiple_of(smooth_every) {
        solver.smooth(s);
    }
    if regrid_every > 0 && step_after.is_multiple_of(regrid_every) {
        solver.regrid(s);
    }
    Ok(())
}

/// Redistributes the interior nodes 1..m-1 of a surface to equal chord length: `pts` holds
/// the nodes `(x, z, phi)` 0..=m preceded by `ghosts` mirror ghosts (and possibly followed by
/// more); `s` gets the new interior nodes, by 6-point Lagrange interpolation in the
/// chord-length parameter (the stencil clamped inside `pts`). The end nodes stay.
pub fn regrid_equal_chord(s: &mut SurfaceState, pts: &[(f64, f64, f64)], ghosts: usize) {
    let m = s.x.len() - 1;
    let mut sig = vec![0.0; pts.len()];
    for k in 1..pts.len() {
        sig[k] = sig[k - 1] + (pts[k].0 - pts[k - 1].0).hypot(pts[k].1 - pts[k - 1].1);
    }
    let off = sig[ghosts];
    sig.iter_mut().for_each(|v| *v -= off);
    let total = sig[ghosts + m];
    let mut k = ghosts; // index into pts of the left end of the bracketing interval
    for i in 1..m {
        let target = total * i as f64 / m as f64;
        while sig[k + 1] < target {
            k += 1;
        }
        let lo = k.saturating_sub(2).min(pts.len() - 6);
        let (mut x, mut z, mut f) = (0.0, 0.0, 0.0);
        for a in lo..lo + 6 {
            let mut w = 1.0;
            for b in lo..lo + 6 {
                if b != a {
                    w *= (target - sig[b]) / (sig[a] - sig[b]);
                }
            }
            x += w * pts[a].0;
            z += w * pts[a].1;
            f += w * pts[a].2;
        }
        s.x[i] = x;
        s.z[i] = z;
        s.phi[i] = f;
    }
}

/// Parses a finite number for option `key`.
pub fn parse_f64(key: &str, v: &str) -> Result<f64, String> {
    let x: f64 = v
        .parse()
        .map_err(|_| format!("{key}: cannot parse '{v}' as a number"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("{key}: value must be finite"))
    }
}

/// Parses a non-negative integer for option `key`.
pub fn parse_usize(key: &str, v: &str) -> Result<usize, String> {
    v.parse()
        .map_err(|_| format!("{key}: cannot parse '{v}' as a non-negative integer"))
}

/// Parses a comma-separated list of finite numbers for option `key`.
pub fn parse_list(key: &str, v: &str) -> Result<Vec<f64>, String> {
    v.split(',')
        .filter(|s| !s.is_empty())
        .map(|s| parse_f64(key, s))
        .collect()
}

/// Solves `a x = b` in place (`b` becomes `x`) by Gaussian elimination with partial
/// pivoting; `a` is row-major `n x n` and is destroyed.
pub fn lu_solve(a: &mut [f64], n: usize, b: &mut [f64]) -> Result<(), String> {
    for k in 0..n {
        let mut p = k;
        let mut maxv = a[k * n + k].abs();
        for i in k + 1..n {
            let v = a[i * n + k].abs();
            if v > maxv {
                maxv = v;
                p = i;
            }
        }
        if !(maxv > 1e-300) {
            return Err(format!("singular matrix at column {k}"));
        }
        if p != k {
            for c in 0..n {
                a.swap(k * n + c, p * n + c);
            }
            b.swap(k, p);
        }
        let piv = a[k * n + k];
        let (top, bottom) = a.split_at_mut((k + 1) * n);
        let rowk = &top[k * n..];
        for i in 0..n - k - 1 {
            let row = &mut bottom[i * n..(i + 1) * n];
            let f = row[k] / piv;
            if f != 0.0 {
                for c in k..n {
                    row[c] -= f * rowk[c];
                }
                b[k + 1 + i] -= f * b[k];
            }
        }
    }
    for k in (0..n).rev() {
        let row = &a[k * n..(k + 1) * n];
        let mut s = b[k];
        for c in k + 1..n {
            s -= row[c] * b[c];
        }
        b[k] = s / row[k];
    }
    Ok(())
}

/// Parabolic refinement of a discrete maximum at index `k` of equally spaced samples:
/// `(t, v)` of the vertex of the parabola through the three samples around it.
pub fn refine_max(t: &[f64], v: &[f64], k: usize) -> (f64, f64) {
    if k == 0 || k + 1 >= v.len() {
        return (t[k], v[k]);
    }
    let (a, b, c) = (v[k - 1], v[k], v[k + 1]);
    let den = a - 2.0 * b + c;
    if den >= 0.0 {
        return (t[k], b);
    }
    let d = 0.5 * (a - c) / den;
    (t[k] + d * (t[k + 1] - t[k]), b - 0.25 * (a - c) * d)
}

/// Index of the first maximum of `v` (0 for an empty slice).
pub fn argmax(v: &[f64]) -> usize {
    let mut k = 0;
    for (i, x) in v.iter().enumerate() {
        if *x > v[k] {
            k = i;
        }
    }
    k
}

/// The paper's Eq. 29 profile `eta = H sech^2(k (x - x0))`, `k = sqrt(3 H / (4 h^3))`, and its
/// slope, on still depth `h` with height `hh`.
pub fn eta29(h: f64, hh: f64, x0: f64, x: f64) -> (f64, f64) {
    if hh == 0.0 {
        return (0.0, 0.0);
    }
    let k = (3.0 * hh / (4.0 * h.powi(3))).sqrt();
    let th = (k * (x - x0)).tanh();
    let sech2 = 1.0 - th * th;
    (hh * sech2, -2.0 * k * hh * sech2 * th)
}

/// `d phi_s/dx = u_s + w_s eta'` on the Eq. 29 surface with the MPS "consistent" long-wave
/// velocity `u = c eta/(h + eta)`, `w = -z du/dx`, `c = sqrt(g (h + H))` at `z = h + eta`.
pub fn dphis_dx_consistent(h: f64, hh: f64, x0: f64, x: f64) -> f64 {
    let c = (GRAV * (h + hh)).sqrt();
    let (e, ep) = eta29(h, hh, x0, x);
    c * e / (h + e) - c * h * ep * ep / (h + e)
}

/// The surface potential at the abscissae `x` (increasing) of the tangential part of the MPS
/// long-wave velocity: the integral of [`dphis_dx_consistent`] from `x[0]` (phi = 0 there),
/// 5-point Gauss-Legendre per interval.
pub fn tangential_surface_potential(h: f64, hh: f64, x0: f64, x: &[f64]) -> Vec<f64> {
    const GX: [f64; 5] = [
        -0.906_179_845_938_664,
        -0.538_469_310_105_683_1,
        0.0,
        0.538_469_310_105_683_1,
        0.906_179_845_938_664,
    ];
    const GW: [f64; 5] = [
        0.236_926_885_056_189_1,
        0.478_628_670_499_366_5,
        0.568_888_888_888_888_9,
        0.478_628_670_499_366_5,
        0.236_926_885_056_189_1,
    ];
    let mut phi = vec![0.0; x.len()];
    for j in 1..x.len() {
        let (a, b) = (x[j - 1], x[j]);
        let s: f64 = GX
            .iter()
            .zip(&GW)
            .map(|(xi, wi)| wi * dphis_dx_consistent(h, hh, x0, 0.5 * (a + b) + 0.5 * (b - a) * xi))
            .sum();
        phi[j] = phi[j - 1] + 0.5 * (b - a) * s;
    }
    phi
}

#[cfg(test)]
mod tests {
    use super::*;

    /// LU against a known solution of a non-symmetric system that needs pivoting.
    #[test]
    fn lu_solves_with_pivoting() {
        let mut a = vec![0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let x = [1.0, -2.0, 3.0];
        let mut b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| a[i * 3 + j] * x[j]).sum())
            .collect();
        lu_solve(&mut a, 3, &mut b).expect("regular");
        for (u, v) in b.iter().zip(&x) {
            assert!((u - v).abs() < 1e-14, "{b:?}");
        }
        let mut s = vec![1.0, 2.0, 2.0, 4.0];
        assert!(lu_solve(&mut s, 2, &mut [1.0, 1.0]).is_err());
    }

    /// The vertex of a sampled parabola is found exactly.
    #[test]
    fn refine_max_finds_a_parabola_vertex() {
        let t: Vec<f64> = (0..10).map(|i| i as f64 * 0.1).collect();
        let v: Vec<f64> = t.iter().map(|t| 2.0 - (t - 0.437).powi(2)).collect();
        let (tm, vm) = refine_max(&t, &v, argmax(&v));
        assert!(
            (tm - 0.437).abs() < 1e-12 && (vm - 2.0).abs() < 1e-12,
            "{tm} {vm}"
        );
    }

    /// The Gauss-integrated potential differentiates back to its integrand.
    #[test]
    fn tangential_potential_integrates_its_gradient() {
        let x: Vec<f64> = (0..=300).map(|i| 3.0 * i as f64 / 300.0).collect();
        let phi = tangential_surface_potential(0.5, 0.2, 1.2, &x);
        for i in 1..300 {
            let fd = (phi[i + 1] - phi[i - 1]) / (x[i + 1] - x[i - 1]);
            let exact = dphis_dx_consistent(0.5, 0.2, 1.2, x[i]);
            assert!(
                (fd - exact).abs() < 1e-3 * exact.abs().max(1e-2),
                "x = {}",
                x[i]
            );
        }
    }
}
