//! Fully nonlinear potential-flow boundary-element (BEM) cross-check of the solitary-wave
//! run-up on a plane slope, for the same initial-value problem as the MPS `solitary-slope`
//! case (and its exact-wave verification twin `solitary-slope-exact`).
//!
//! # Method
//!
//! Mixed Eulerian-Lagrangian (MEL) time stepping of a 2-D, inviscid, irrotational flow, as in
//! Longuet-Higgins & Cokelet (1976), Proc. R. Soc. Lond. A 350:1-26, and Grilli, Skourup &
//! Svendsen (1989), Eng. Anal. Bound. Elem. 6(2):97-107 (whose slope run-up computations use
//! the same corner treatment):
//!
//! * Fluid domain: left wall x = 0, flat bed z = 0 up to the toe x_toe, plane slope
//!   z = (x - x_toe) tan(beta) (impermeable), free surface from the left wall to the moving
//!   contact point on the slope.
//! * Boundary-integral equation (Green's second identity, G = -ln(r)/(2 pi)) in the rigid-mode
//!   form  int (phi(Q) - phi(P)) dG/dn ds = int G dphi/dn ds,  so the free term (corner angle)
//!   never has to be computed. The wall x = 0 and the bed z = 0 are symmetry lines: the kernel
//!   carries the three images of the source point, so only the free surface and the slope are
//!   discretised (the contour with its images is closed).
//! * Linear boundary elements (straight panels, phi and dphi/dn linear on each), collocation at
//!   the nodes, every panel integral of ln r and d(ln r)/dn in closed form. The contact point
//!   is a double node (Grilli et al. 1989): phi is continuous (known from the surface),
//!   dphi/dn on its surface side is an unknown, 0 on its slope side. Unknowns: dphi/dn on the
//!   surface nodes, phi on the slope nodes below the contact. The dense system is solved by LU
//!   with partial pivoting at every Runge-Kutta stage.
//! * Surface velocity grad phi = phi_s t + phi_n n with phi_s, the tangent and the metric from
//!   4th-order finite differences in the node index (mirror ghosts at the wall, one-sided at the
//!   contact). The wall node moves vertically; the contact node moves with the fluid velocity
//!   projected on the slope (its normal part is a discretisation error), so it stays on it.
//! * Lagrangian nodes: Dx/Dt = grad phi, D phi/Dt = |grad phi|^2/2 - g (z - h); classical RK4
//!   with a fixed step. Optional 5-point smoothing (Longuet-Higgins & Cokelet) and equal-arclength
//!   redistribution of the surface nodes (6-point Lagrange interpolation).
//! * The slope is re-panelled at every stage from the contact point to the toe, the first
//!   panel as long as the last surface panel, growing geometrically (ratio 1.15) to the mean
//!   surface spacing.
//!
//! # Initial-value problem (SI units, g = 9.81 m/s^2)
//!
//! Still depth h, wave height H, crest at x0 (default 1.2 m), toe at x_toe (default
//! 3 - 1/60 m: the MPS case's toe at paper resolution, x_toe = 3 m - l0/2, l0 = 1/30 m).
//! `--ivp exact` (default): surface and surface potential of the exact irrotational solitary
//! wave (mps_cases::solitary_exact, Clamond & Dutykh 2013), truncated by the wall and the slope
//! exactly as the MPS case file `initial.velocity = "exact"` does. `--ivp tangential`: Eq. 29's
//! profile with the surface potential of the tangential part of the MPS "consistent"
//! long-wave velocity u = c eta/(h + eta), w = -z du/dx, c = sqrt(g (h + H)) (the irrotational
//! part of the shipped `solitary-slope` case's initial field; the MPS keeps its vorticity).
//!
//! The run-up R is the maximum over time of the contact point's elevation above h (parabola
//! through the three samples around the discrete maximum).
//!
//! # Running
//!
//! ```text
//! cargo run --release -p mps-validate --bin bem_slope_runup -- [options]
//!   --depth h[,h,...]  still depth(s) in m (default 0.5,0.6,0.7,0.8,0.9,1.0)
//!   --height H         wave height in m (default 0.2)
//!   --beta DEG         slope angle in degrees, 10 < beta <= 90 (default 45; 90 is a vertical
//!                      wall at x_toe, the check against bem_wall_runup)
//!   --toe X            toe abscissa in m (default 2.983333...)
//!   --x0 X0            initial crest position in m (default 1.2)
//!   --m M              surface panels (default 200)
//!   --cfl C            dt = C * (mean surface spacing) / sqrt(g (h + H)) (default 0.5)
//!   --dt DT            fixed time step in s (overrides --cfl)
//!   --tend T           end time in s (default 2.0; the run stops after the run-up maximum
//!                      once the contact has fallen by 0.1 H, see --stop-after-max)
//!   --smooth K         5-point smoothing every K steps (0 = off; default 0)
//!   --regrid K         equal-arclength redistribution every K steps (0 = off; default 0)
//!   --ivp exact|tangential|still
//!   --csv FILE         t, contact elevation, contact x, volume, energy per step
//!                      (with a --depth list: FILE_h<h>.csv per depth)
//!   --print DT         status print interval in s (default 0.1)
//!   --full             run to --tend even after the run-up maximum
//! ```
//!
//! Checks and results: `docs/slope-runup-potential-flow.md`.

#![forbid(unsafe_code)]

use std::f64::consts::PI;
use std::io::Write as _;
use std::process::ExitCode;
use std::time::Instant;

use rayon::prelude::*;

use mps_validate::bem::{
    argmax, eta29, lu_solve, mel_advance, parse_f64, parse_list, parse_usize, refine_max,
    regrid_equal_chord, tangential_surface_potential, MelSurface, StageRates,
    SurfaceState as State, GRAV, RHO,
};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ivp {
    Exact,
    Tangential,
    Still,
}

#[derive(Clone, Debug)]
struct Config {
    depths: Vec<f64>,
    height: f64,
    beta: f64,
    toe: f64,
    x0: f64,
    m: usize,
    cfl: f64,
    dt: Option<f64>,
    tend: f64,
    smooth_every: usize,
    regrid_every: usize,
    ivp: Ivp,
    csv: Option<String>,
    print_every: f64,
    full: bool,
}

fn parse_args(args: &[String]) -> Result<Config, String> {
    let mut cfg = Config {
        depths: vec![0.5, 0.6, 0.7, 0.8, 0.9, 1.0],
        height: 0.2,
        beta: 45.0,
        toe: 3.0 - 1.0 / 60.0,
        x0: 1.2,
        m: 200,
        cfl: 0.5,
        dt: None,
        tend: 2.0,
        smooth_every: 0,
        regrid_every: 0,
        ivp: Ivp::Exact,
        csv: None,
        print_every: 0.1,
        full: false,
    };
    let mut it = args.iter();
    while let Some(key) = it.next() {
        if key == "--help" || key == "-h" {
            return Err(String::from("help"));
        }
        if key == "--full" {
            cfg.full = true;
            continue;
        }
        let val = it
            .next()
            .ok_or_else(|| format!("{key}: missing value"))?
            .as_str();
        match key.as_str() {
            "--depth" => cfg.depths = parse_list(key, val)?,
            "--height" => cfg.height = parse_f64(key, val)?,
            "--beta" => cfg.beta = parse_f64(key, val)?,
            "--toe" => cfg.toe = parse_f64(key, val)?,
            "--x0" => cfg.x0 = parse_f64(key, val)?,
            "--m" => cfg.m = parse_usize(key, val)?,
            "--cfl" => cfg.cfl = parse_f64(key, val)?,
            "--dt" => cfg.dt = Some(parse_f64(key, val)?),
            "--tend" => cfg.tend = parse_f64(key, val)?,
            "--smooth" => cfg.smooth_every = parse_usize(key, val)?,
            "--regrid" => cfg.regrid_every = parse_usize(key, val)?,
            "--csv" => cfg.csv = Some(val.to_string()),
            "--print" => cfg.print_every = parse_f64(key, val)?,
            "--ivp" => {
                cfg.ivp = match val {
                    "exact" => Ivp::Exact,
                    "tangential" => Ivp::Tangential,
                    "still" => Ivp::Still,
                    _ => return Err(format!("--ivp: unknown choice '{val}'")),
                }
            }
            _ => return Err(format!("unknown option '{key}'")),
        }
    }
    if cfg.depths.is_empty() || cfg.depths.iter().any(|h| *h <= 0.0) {
        return Err(String::from("--depth: give one or more positive depths"));
    }
    if !(10.0..=90.0).contains(&cfg.beta) {
        return Err(String::from("--beta must be in [10, 90] degrees"));
    }
    if !(cfg.height >= 0.0) {
        return Err(String::from("--height must be non-negative"));
    }
    let ratio_max = match cfg.ivp {
        Ivp::Exact => mps_cases::solitary_exact::MAX_RATIO,
        _ => 0.8,
    };
    if cfg.depths.iter().any(|h| cfg.height / h > ratio_max) {
        return Err(format!("H/h must not exceed {ratio_max} for this --ivp"));
    }
    if !(0.0 < cfg.x0 && cfg.x0 < cfg.toe) {
        return Err(String::from("--x0 must lie between the wall and the toe"));
    }
    if !(8..=3000).contains(&cfg.m) {
        return Err(String::from("--m must be between 8 and 3000"));
    }
    if cfg.cfl <= 0.0 || cfg.tend < 0.0 || cfg.print_every <= 0.0 {
        return Err(String::from(
            "--cfl and --print must be positive, --tend non-negative",
        ));
    }
    if let Some(d) = cfg.dt {
        if d <= 0.0 {
            return Err(String::from("--dt must be positive"));
        }
    }
    Ok(cfg)
}

/// Integrals over the straight panel a -> b of the linear shape functions (N_a = 1 - s/l,
/// N_b = s/l) times ln|Q - P| and times d(ln|Q - P|)/dn_Q, n = (-t_z, t_x) (the left normal of
/// a -> b). Closed forms; returns ([g_a, g_b], [h_a, h_b]).
fn panel_ln(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> ([f64; 2], [f64; 2]) {
    let (tx, tz) = (b.0 - a.0, b.1 - a.1);
    let l = tx.hypot(tz);
    let (tx, tz) = (tx / l, tz / l);
    let (nx, nz) = (-tz, tx);
    let (px, pz) = (p.0 - a.0, p.1 - a.1);
    let xi = px * tx + pz * tz;
    let eta = px * nx + pz * nz;
    let e2 = eta * eta;
    let tiny = 1e-14 * l;
    let lnr2 = |u: f64| -> f64 {
        let r2 = u * u + e2;
        if r2 > 0.0 {
            r2.ln()
        } else {
            0.0
        }
    };
    // F(u) = int ln r du, E(u) = int u ln r du (u = s - xi)
    let f = |u: f64| -> f64 {
        let mut v = 0.5 * (u * lnr2(u)) - u;
        if eta.abs() > tiny {
            v += eta * (u / eta).atan();
        }
        v
    };
    let e = |u: f64| -> f64 {
        let r2 = u * u + e2;
        0.25 * (r2 * lnr2(u) - r2)
    };
    let (u0, u1) = (-xi, l - xi);
    let i0 = f(u1) - f(u0);
    let i1 = xi * i0 + e(u1) - e(u0);
    let (j0, j1) = if eta.abs() > tiny {
        let j0 = -((u1 / eta).atan() - (u0 / eta).atan());
        (j0, -0.5 * eta * (lnr2(u1) - lnr2(u0)) + xi * j0)
    } else {
        (0.0, 0.0)
    };
    ([i0 - i1 / l, i1 / l], [j0 - j1 / l, j1 / l])
}

/// The same integrals for the kernel with the three images of P about x = 0 and z = 0, scaled
/// to G = -ln(r)/(2 pi): returns ([G_a, G_b], [dG/dn_a, dG/dn_b]).
fn panel_g(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> ([f64; 2], [f64; 2]) {
    let mut g = [0.0; 2];
    let mut h = [0.0; 2];
    for img in [(p.0, p.1), (-p.0, p.1), (p.0, -p.1), (-p.0, -p.1)] {
        let (gi, hi) = panel_ln(img, a, b);
        for k in 0..2 {
            g[k] += gi[k];
            h[k] += hi[k];
        }
    }
    let s = -1.0 / (2.0 * PI);
    ([s * g[0], s * g[1]], [s * h[0], s * h[1]])
}

struct Rhs {
    rate: StageRates,
    volume: f64,
    energy: f64,
}

impl std::borrow::Borrow<StageRates> for Rhs {
    fn borrow(&self) -> &StageRates {
        &self.rate
    }
}

struct Geometry {
    depth: f64,
    toe: f64,
    /// unit tangent of the slope, up the slope
    tau: (f64, f64),
}

impl Geometry {
    /// Slope nodes from the contact point (excluded) down to the toe (included).
    fn slope_nodes(&self, contact: (f64, f64), first: f64, mean: f64) -> Vec<(f64, f64)> {
        let sc = ((contact.0 - self.toe) * self.tau.0 + contact.1 * self.tau.1).max(0.0);
        // geometric growth from `first` to `mean`, then uniform
        let mut lens = Vec::new();
        let mut tot = 0.0;
        let mut d = first.max(1e-6);
        while tot < sc {
            lens.push(d);
            tot += d;
            d = (d * 1.15).min(mean.max(first));
        }
        if lens.len() > 1 && tot - sc > 0.5 * lens[lens.len() - 1] {
            let last = lens.pop().unwrap_or(0.0);
            tot -= last;
        }
        let scale = sc / tot;
        let mut out = Vec::with_capacity(lens.len());
        let mut s = sc;
        for d in lens {
            s -= d * scale;
            let s = s.max(0.0);
            out.push((self.toe + s * self.tau.0, s * self.tau.1));
        }
        if let Some(last) = out.last_mut() {
            *last = (self.toe, 0.0);
        }
        out
    }
}

/// d/dp with 4th-order differences: mirror ghosts at node 0 (`even` says whether v is even
/// about x = 0), one-sided at the last node.
fn dp4(v: &[f64], even: bool) -> Vec<f64> {
    let n = v.len();
    let m = n - 1;
    let ghost = |k: isize| -> f64 {
        if k < 0 {
            let j = (-k) as usize;
            if even {
                v[j]
            } else {
                -v[j]
            }
        } else {
            v[k as usize]
        }
    };
    (0..n)
        .map(|i| {
            let ii = i as isize;
            if i + 2 <= m {
                (-ghost(ii + 2) + 8.0 * ghost(ii + 1) - 8.0 * ghost(ii - 1) + ghost(ii - 2)) / 12.0
            } else if i + 1 == m {
                (-ghost(ii - 3) + 6.0 * ghost(ii - 2) - 18.0 * ghost(ii - 1)
                    + 10.0 * v[i]
                    + 3.0 * v[i + 1])
                    / 12.0
            } else {
                (3.0 * ghost(ii - 4) - 16.0 * ghost(ii - 3) + 36.0 * ghost(ii - 2)
                    - 48.0 * ghost(ii - 1)
                    + 25.0 * v[i])
                    / 12.0
            }
        })
        .collect()
}

struct Bem {
    m: usize,
    geo: Geometry,
}

impl Bem {
    /// Solve the mixed boundary-value problem on the current surface: returns dphi/dn on the
    /// surface nodes and the slope nodes with their potentials.
    #[allow(clippy::type_complexity)]
    fn solve(&self, s: &State) -> Result<(Vec<f64>, Vec<(f64, f64)>, Vec<f64>), String> {
        let m = self.m;
        let mut mean = 0.0;
        for i in 0..m {
            mean += (s.x[i + 1] - s.x[i]).hypot(s.z[i + 1] - s.z[i]);
        }
        mean /= m as f64;
        let last = (s.x[m] - s.x[m - 1]).hypot(s.z[m] - s.z[m - 1]);
        let slope = self.geo.slope_nodes((s.x[m], s.z[m]), last, mean);
        let k = slope.len();
        // geometry nodes: surface 0..=m, slope m+1..=m+k
        let mut pts: Vec<(f64, f64)> = (0..=m).map(|i| (s.x[i], s.z[i])).collect();
        pts.extend_from_slice(&slope);
        let nn = m + 1 + k;
        let nu = nn; // unknowns: q_0..q_m, phi_{m+1}..phi_{m+k}
                     // Contact double node: where the surface meets the slope at an angle, the velocity
                     // there is fixed by the Dirichlet data alone (Grilli et al. 1989's compatibility
                     // condition): u = alpha tau (no flux through the slope) and u . t_s = dphi/ds along the
                     // surface, so q_M = alpha tau . n_s replaces the BIE row of the corner, which is only
                     // first-order accurate there. Degenerate when the surface meets the slope at a right
                     // angle (a vertical wall): then the BIE row is kept.
        let qm = self.contact_q(s);
        let mut a = vec![0.0; nu * nu];
        let mut rhs = vec![0.0; nu];
        // rows are independent (and each is summed in a fixed order): the result does not
        // depend on the number of threads; each thread reuses one pair of row buffers
        a.par_chunks_mut(nu)
            .zip(rhs.par_iter_mut())
            .enumerate()
            .for_each_init(
                || (vec![0.0; nn], vec![0.0; m + 1]),
                |(hrow, grow), (i, (row, r))| {
                    if let (true, Some(q)) = (i == m, qm) {
                        row[m] = 1.0;
                        *r = q;
                        return;
                    }
                    hrow.fill(0.0);
                    grow.fill(0.0);
                    let p = pts[i];
                    for j in 0..nn - 1 {
                        let (ga, hb) = panel_g(p, pts[j], pts[j + 1]);
                        hrow[j] += hb[0];
                        hrow[j + 1] += hb[1];
                        if j < m {
                            // surface panel: q linear between q_j and q_{j+1} (surface side)
                            grow[j] += ga[0];
                            grow[j + 1] += ga[1];
                        }
                    }
                    let sum: f64 = hrow.iter().sum();
                    hrow[i] -= sum;
                    let mut acc = 0.0;
                    for j in 0..=m {
                        row[j] = -grow[j];
                        acc -= hrow[j] * s.phi[j];
                    }
                    row[m + 1..nn].copy_from_slice(&hrow[m + 1..nn]);
                    *r = acc;
                },
            );
        lu_solve(&mut a, nu, &mut rhs)?;
        let q = rhs[..=m].to_vec();
        let phis = rhs[m + 1..].to_vec();
        Ok((q, slope, phis))
    }

    /// dphi/dn at the contact node from the compatibility condition, or None when the
    /// surface and the slope are too close to perpendicular (|tau . t_s| < 0.25).
    fn contact_q(&self, s: &State) -> Option<f64> {
        let m = self.m;
        let xp = dp4(&s.x[m - 4..], false)[4];
        let zp = dp4(&s.z[m - 4..], true)[4];
        let fp = dp4(&s.phi[m - 4..], true)[4];
        let sp = xp.hypot(zp);
        let (tx, tz) = (xp / sp, zp / sp);
        let (ta, tb) = self.geo.tau;
        let tdot = ta * tx + tb * tz;
        if tdot.abs() < 0.25 {
            return None;
        }
        let alpha = fp / sp / tdot;
        // n_s = (-t_z, t_x)
        Some(alpha * (-ta * tz + tb * tx))
    }

    fn rhs(&self, s: &State) -> Result<Rhs, String> {
        let m = self.m;
        let (q, slope, _phis) = self.solve(s)?;
        let xp = dp4(&s.x, false);
        let zp = dp4(&s.z, true);
        let fp = dp4(&s.phi, true);
        let mut dx = vec![0.0; m + 1];
        let mut dz = vec![0.0; m + 1];
        let mut dphi = vec![0.0; m + 1];
        for i in 0..=m {
            let sp = xp[i].hypot(zp[i]);
            let (tx, tz) = (xp[i] / sp, zp[i] / sp);
            let fs = fp[i] / sp;
            let mut u = fs * tx - q[i] * tz;
            let mut w = fs * tz + q[i] * tx;
            if i == 0 {
                u = 0.0;
            }
            if i == m {
                let (ta, tb) = self.geo.tau;
                let ut = u * ta + w * tb;
                u = ut * ta;
                w = ut * tb;
            }
            dx[i] = u;
            dz[i] = w;
            dphi[i] = 0.5 * (u * u + w * w) - GRAV * (s.z[i] - self.geo.depth);
        }
        // volume and energy from the closed polygon wall-bed-toe-slope-surface
        let mut poly: Vec<(f64, f64)> = vec![(0.0, 0.0)];
        poly.extend(slope.iter().rev().copied());
        poly.extend((0..=m).rev().map(|i| (s.x[i], s.z[i])));
        let (mut area, mut zint) = (0.0, 0.0);
        for w in 0..poly.len() {
            let (x1, z1) = poly[w];
            let (x2, z2) = poly[(w + 1) % poly.len()];
            area += 0.5 * (x1 * z2 - x2 * z1);
            zint -= (x2 - x1) * (z1 * z1 + z1 * z2 + z2 * z2) / 6.0;
        }
        // kinetic energy 1/2 rho int phi q ds over the surface (q = 0 elsewhere), trapezoid
        // products of the linear phi and q
        let mut ke = 0.0;
        for i in 0..m {
            let l = (s.x[i + 1] - s.x[i]).hypot(s.z[i + 1] - s.z[i]);
            let (f0, f1, q0, q1) = (s.phi[i], s.phi[i + 1], q[i], q[i + 1]);
            ke += l * (2.0 * f0 * q0 + f0 * q1 + f1 * q0 + 2.0 * f1 * q1) / 6.0;
        }
        Ok(Rhs {
            rate: StageRates { dx, dz, dphi },
            volume: area,
            energy: 0.5 * RHO * ke + RHO * GRAV * zint,
        })
    }

    fn ghost(s: &State, k: isize) -> (f64, f64, f64) {
        if k < 0 {
            let j = (-k) as usize;
            (-s.x[j], s.z[j], s.phi[j])
        } else {
            let j = k as usize;
            (s.x[j], s.z[j], s.phi[j])
        }
    }
}

impl MelSurface for Bem {
    type Rates = Rhs;

    fn rates(&self, s: &State) -> Result<Rhs, String> {
        self.rhs(s)
    }

    fn constrain(&self, s: &mut State) {
        s.x[0] = 0.0;
        // keep the contact exactly on the slope (remove the O(dt^5) drift)
        let m = self.m;
        let (ta, tb) = self.geo.tau;
        let sc = (s.x[m] - self.geo.toe) * ta + s.z[m] * tb;
        s.x[m] = self.geo.toe + sc * ta;
        s.z[m] = sc * tb;
    }

    /// Longuet-Higgins & Cokelet 5-point smoothing of nodes 1..M-2 (the two nodes next to the
    /// contact corner are left alone).
    fn smooth(&self, s: &mut State) {
        let m = self.m;
        let c = [-1.0, 4.0, 10.0, 4.0, -1.0];
        let mut out = s.clone();
        for i in 1..m - 1 {
            let (mut x, mut z, mut f) = (0.0, 0.0, 0.0);
            for (k, ck) in c.iter().enumerate() {
                let (gx, gz, gf) = Self::ghost(s, i as isize + k as isize - 2);
                x += ck * gx / 16.0;
                z += ck * gz / 16.0;
                f += ck * gf / 16.0;
            }
            out.x[i] = x;
            out.z[i] = z;
            out.phi[i] = f;
        }
        // the wall node: z and phi by the even stencil
        let (mut z, mut f) = (0.0, 0.0);
        for (k, ck) in c.iter().enumerate() {
            let (_, gz, gf) = Self::ghost(s, k as isize - 2);
            z += ck * gz / 16.0;
            f += ck * gf / 16.0;
        }
        out.z[0] = z;
        out.phi[0] = f;
        *s = out;
    }

    /// Redistribute surface nodes 1..M-1 to equal arclength (6-point Lagrange interpolation in
    /// the chord-length parameter; the stencil is clamped at the contact end).
    fn regrid(&self, s: &mut State) {
        let m = self.m as isize;
        let pts: Vec<(f64, f64, f64)> = (-3..=m).map(|k| Self::ghost(s, k)).collect();
        regrid_equal_chord(s, &pts, 3);
    }
}

/// Initial surface: nodes equally spaced in x from the wall to the contact point, where the
/// wave surface meets the slope.
fn init_state(cfg: &Config, h: f64, geo: &Geometry) -> Result<State, String> {
    let hh = cfg.height;
    let exact = if cfg.ivp == Ivp::Exact && hh > 0.0 {
        use mps_cases::solitary_exact::{ExactSolitaryParams, ExactSolitaryWave};
        let w = ExactSolitaryWave::new(h, hh, cfg.x0, GRAV, &ExactSolitaryParams::default())
            .map_err(|e| e.to_string())?;
        println!(
            "# exact solitary wave: F = {:.8}, c = {:.5} m/s (sqrt(g (h + H)) = {:.5} m/s)",
            w.froude2().sqrt(),
            w.celerity(),
            (GRAV * (h + hh)).sqrt()
        );
        Some(w)
    } else {
        None
    };
    let eta = |x: f64| -> f64 {
        match (&exact, cfg.ivp) {
            (Some(w), _) => w.eta(x),
            (None, Ivp::Tangential) => eta29(h, hh, cfg.x0, x).0,
            _ => 0.0,
        }
    };
    // contact: s sin(beta) = h + eta(toe + s cos(beta)), bisection in s
    let (ta, tb) = geo.tau;
    let fs = |s: f64| s * tb - h - eta(geo.toe + s * ta);
    let (mut lo, mut hi) = (0.0, (h + 2.0 * hh + 1e-9) / tb);
    if !(fs(lo) < 0.0 && fs(hi) > 0.0) {
        return Err(String::from("cannot locate the initial contact point"));
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if fs(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let sc = 0.5 * (lo + hi);
    let xc = geo.toe + sc * ta;
    let m = cfg.m;
    let x: Vec<f64> = (0..=m).map(|j| xc * j as f64 / m as f64).collect();
    let mut z: Vec<f64> = x.iter().map(|&xx| h + eta(xx)).collect();
    z[m] = sc * tb;
    let phi = match (&exact, cfg.ivp) {
        (Some(w), _) => x.iter().map(|&xx| w.surface_potential(xx)).collect(),
        (None, Ivp::Tangential) => tangential_surface_potential(h, hh, cfg.x0, &x),
        _ => vec![0.0; m + 1],
    };
    Ok(State { x, z, phi })
}

struct Summary {
    depth: f64,
    r_over_h: f64,
    t_max: f64,
    stopped: Option<String>,
    steps: usize,
    secs: f64,
    dv: f64,
    de: f64,
}

fn run(cfg: &Config, h: f64, csv: Option<String>) -> Result<Summary, String> {
    let wall = Instant::now();
    let beta = cfg.beta.to_radians();
    let tau = if (cfg.beta - 90.0).abs() < 1e-12 {
        (0.0, 1.0)
    } else {
        (beta.cos(), beta.sin())
    };
    let geo = Geometry {
        depth: h,
        toe: cfg.toe,
        tau,
    };
    let mut st = init_state(cfg, h, &geo)?;
    let bem = Bem { m: cfg.m, geo };
    let c = (GRAV * (h + cfg.height)).sqrt();
    let ds = st.x[cfg.m] / cfg.m as f64;
    let dt = cfg.dt.unwrap_or(cfg.cfl * ds / c);
    let nsteps = (cfg.tend / dt).round() as usize;
    println!(
        "# h = {h} m  H = {} m (H/h = {:.4})  beta = {} deg  toe = {:.6} m  x0 = {} m  ivp {:?}  M = {}  dt = {:.6} s  smooth {}  regrid {}",
        cfg.height,
        cfg.height / h,
        cfg.beta,
        cfg.toe,
        cfg.x0,
        cfg.ivp,
        cfg.m,
        dt,
        cfg.smooth_every,
        cfg.regrid_every
    );
    let mut file = match &csv {
        Some(p) => {
            let mut f = std::fs::File::create(p).map_err(|e| format!("cannot create {p}: {e}"))?;
            writeln!(f, "t,contact_eta,contact_x,volume,energy").map_err(|e| e.to_string())?;
            Some(f)
        }
        None => None,
    };
    let (mut ts, mut zc) = (Vec::new(), Vec::new());
    let (mut v0, mut e0, mut dv, mut de) = (0.0, 0.0, 0.0f64, 0.0f64);
    let mut stopped = None;
    let mut next_print = 0.0;
    let mut step = 0usize;
    let bound = 10.0 * (h + cfg.height) + cfg.toe;
    let mut zmax = f64::NEG_INFINITY;
    loop {
        let t = step as f64 * dt;
        let k1 = match bem.rhs(&st) {
            Ok(r) => r,
            Err(e) => {
                stopped = Some(format!("solve failed at t = {t:.4}: {e}"));
                break;
            }
        };
        if st.x.iter().chain(&st.z).any(|v| !(v.abs() < bound))
            || st.phi.iter().any(|v| !v.is_finite())
        {
            stopped = Some(format!("state diverged at t = {t:.4}"));
            break;
        }
        let mut lo = f64::INFINITY;
        for i in 0..cfg.m {
            lo = lo.min((st.x[i + 1] - st.x[i]).hypot(st.z[i + 1] - st.z[i]));
        }
        if lo < 1e-3 * ds {
            stopped = Some(format!("node spacing collapsed at t = {t:.4}"));
            break;
        }
        if step == 0 {
            v0 = k1.volume;
            e0 = k1.energy;
        }
        dv = dv.max((k1.volume - v0).abs());
        de = de.max((k1.energy - e0).abs());
        let eta_c = st.z[cfg.m] - h;
        ts.push(t);
        zc.push(eta_c);
        zmax = zmax.max(eta_c);
        if let Some(f) = file.as_mut() {
            writeln!(
                f,
                "{t:.6},{eta_c:.8},{:.8},{:.12},{:.10}",
                st.x[cfg.m], k1.volume, k1.energy
            )
            .map_err(|e| e.to_string())?;
        }
        if t + 1e-12 >= next_print {
            println!(
                "t = {t:7.4}  contact eta/h = {:.5}  x = {:.4}  dV = {:+.2e} m^2  dE = {:+.2e} J/m  ds min = {lo:.2e}  wall = {:.1} s",
                eta_c / h,
                st.x[cfg.m],
                k1.volume - v0,
                k1.energy - e0,
                wall.elapsed().as_secs_f64()
            );
            next_print += cfg.print_every;
        }
        // stop once the contact has fallen 0.1 H below its maximum (the run-up is over)
        if !cfg.full
            && cfg.height > 0.0
            && zmax > 0.5 * cfg.height
            && eta_c < zmax - 0.1 * cfg.height
        {
            break;
        }
        if step >= nsteps {
            break;
        }
        // RK4 (k1 above also feeds the diagnostics); a failed stage stops the run.
        let upkeep = (cfg.smooth_every, cfg.regrid_every);
        if let Err(e) = mel_advance(&bem, &mut st, dt, &k1.rate, step + 1, upkeep) {
            stopped = Some(format!("solve failed at t = {t:.4}: {e}"));
            break;
        }
        step += 1;
    }
    if ts.is_empty() {
        return Err(String::from("no time step completed"));
    }
    let (t_max, r) = refine_max(&ts, &zc, argmax(&zc));
    if let Some(s) = &stopped {
        println!("# STOPPED: {s}");
    }
    Ok(Summary {
        depth: h,
        r_over_h: r / h,
        t_max,
        stopped,
        steps: step,
        secs: wall.elapsed().as_secs_f64(),
        dv,
        de,
    })
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cfg = match parse_args(&args) {
        Ok(c) => c,
        Err(e) => {
            if e == "help" {
                println!("see the header of mps-validate/src/bin/bem_slope_runup.rs");
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let mut rows = Vec::new();
    for &h in &cfg.depths {
        let csv = cfg.csv.as_ref().map(|p| {
            if cfg.depths.len() > 1 {
                let stem = p.strip_suffix(".csv").unwrap_or(p);
                format!("{stem}_h{h:.2}.csv")
            } else {
                p.clone()
            }
        });
        match run(&cfg, h, csv) {
            Ok(s) => rows.push(s),
            Err(e) => {
                eprintln!("error: h = {h}: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    println!(
        "\n# h [m]  H/h  R/h  t_max [s]  steps  max|dV| [m^2]  max|dE| [J/m]  wall [s]  status"
    );
    for s in &rows {
        println!(
            "RESULT {:.2} {:.4} {:.5} {:.4} {} {:.2e} {:.2e} {:.1} {}",
            s.depth,
            cfg.height / s.depth,
            s.r_over_h,
            s.t_max,
            s.steps,
            s.dv,
            s.de,
            s.secs,
            s.stopped.as_deref().unwrap_or("ok")
        );
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form panel integrals against 2000-point Gauss-free midpoint sums.
    #[test]
    fn panel_integrals_match_quadrature() {
        let a = (0.3, 0.1);
        let b = (0.5, 0.25);
        for p in [
            (0.0, 0.0),
            (0.41, 0.2),
            (0.4, 0.175),
            (0.3, 0.1),
            (2.0, -1.0),
        ] {
            let (g, h) = panel_ln(p, a, b);
            let n = 200_000;
            let (tx, tz) = (b.0 - a.0, b.1 - a.1);
            let l = tx.hypot(tz);
            let (nx, nz) = (-tz / l, tx / l);
            let mut gq = [0.0; 2];
            let mut hq = [0.0; 2];
            for k in 0..n {
                let s = (k as f64 + 0.5) / n as f64;
                let q = (a.0 + s * tx, a.1 + s * tz);
                let (dx, dz) = (q.0 - p.0, q.1 - p.1);
                let r2 = dx * dx + dz * dz;
                let lnr = 0.5 * r2.ln();
                let dn = (dx * nx + dz * nz) / r2;
                let ds = l / n as f64;
                gq[0] += (1.0 - s) * lnr * ds;
                gq[1] += s * lnr * ds;
                hq[0] += (1.0 - s) * dn * ds;
                hq[1] += s * dn * ds;
            }
            for k in 0..2 {
                assert!(
                    (g[k] - gq[k]).abs() < 1e-6,
                    "{p:?} g {k}: {} {}",
                    g[k],
                    gq[k]
                );
                assert!(
                    (h[k] - hq[k]).abs() < 1e-6,
                    "{p:?} h {k}: {} {}",
                    h[k],
                    hq[k]
                );
            }
        }
    }

    /// The mixed boundary-value problem with a vertical "slope" (beta = 90 deg) at x = L: the
    /// harmonic phi = cos(k x) cosh(k z), k = j pi / L, has no flux through x = 0, z = 0 and
    /// x = L, so the computed dphi/dn on a wavy surface and phi on the wall must match it.
    /// Linear elements converge at second order: the error must fall by >= 3.5x when M doubles.
    #[test]
    fn mixed_bvp_converges_on_a_wall() {
        let (len, h) = (3.0, 0.5);
        let err = |m: usize| -> (f64, f64) {
            let bem = Bem {
                m,
                geo: Geometry {
                    depth: h,
                    toe: len,
                    tau: (0.0, 1.0),
                },
            };
            let k = 2.0 * PI / len;
            let x: Vec<f64> = (0..=m).map(|i| len * i as f64 / m as f64).collect();
            let z: Vec<f64> = x
                .iter()
                .map(|x| h + 0.1 * (PI * x / len).cos() + 0.03 * (3.0 * PI * x / len).cos())
                .collect();
            let phi: Vec<f64> = x
                .iter()
                .zip(&z)
                .map(|(x, z)| (k * x).cos() * (k * z).cosh())
                .collect();
            let s = State {
                x: x.clone(),
                z: z.clone(),
                phi,
            };
            let (q, slope, phis) = bem.solve(&s).expect("solve");
            let (mut eq, mut ef, mut gmax) = (0.0f64, 0.0f64, 0.0f64);
            // the corner node of a right-angle contact keeps the BIE row (the compatibility
            // condition is degenerate there) and converges at first order only: excluded
            for i in 0..m - 1 {
                let (xx, zz) = (x[i], z[i]);
                let zp = -0.1 * PI / len * (PI * xx / len).sin()
                    - 0.09 * PI / len * (3.0 * PI * xx / len).sin();
                let ue = -k * (k * xx).sin() * (k * zz).cosh();
                let we = k * (k * xx).cos() * (k * zz).sinh();
                let qe = (-zp * ue + we) / (1.0 + zp * zp).sqrt();
                gmax = gmax.max(ue.hypot(we));
                eq = eq.max((q[i] - qe).abs());
            }
            for (p, f) in slope.iter().zip(&phis) {
                let fe = (k * p.0).cos() * (k * p.1).cosh();
                ef = ef.max((f - fe).abs());
            }
            (eq / gmax, ef)
        };
        let (q1, f1) = err(50);
        let (q2, f2) = err(100);
        eprintln!("M = 50: {q1:.2e} {f1:.2e}; M = 100: {q2:.2e} {f2:.2e}");
        // (k ds)^2 = 4e-3 at M = 100: the size of a second-order error
        assert!(
            q2 < 5e-3 && f2 < 5e-3,
            "M = 100: q err {q2:.2e}, phi err {f2:.2e}"
        );
        assert!(
            q1 / q2 > 3.5 && f1 / f2 > 3.5,
            "order: q {q1:.2e} -> {q2:.2e}, phi {f1:.2e} -> {f2:.2e}"
        );
    }

    /// On a 45-degree slope there is no closed-form solution, so the same BVP is solved with
    /// M = 50, 100, 200 surface panels and the differences at the common nodes (every dphi/dn
    /// on the surface, the contact node included) must shrink by >= 3.5x per doubling
    /// (second order; the corner compatibility condition keeps the contact node at this order).
    #[test]
    fn mixed_bvp_self_converges_on_a_slope() {
        let (toe, h) = (2.0, 0.5);
        let tau = (0.5f64.sqrt(), 0.5f64.sqrt());
        let solve = |m: usize| -> Vec<f64> {
            let bem = Bem {
                m,
                geo: Geometry { depth: h, toe, tau },
            };
            // surface z = h + 0.05 cos(pi x / 2) meets the slope z = x - toe near x = 2.5
            let zs = |x: f64| h + 0.05 * (PI * x / 2.0).cos();
            let (mut lo, mut hi) = (toe, toe + 1.0);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if mid - toe < zs(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let xc = 0.5 * (lo + hi);
            let x: Vec<f64> = (0..=m).map(|i| xc * i as f64 / m as f64).collect();
            let mut z: Vec<f64> = x.iter().map(|&x| zs(x)).collect();
            z[m] = xc - toe;
            let k = 1.3;
            let phi = x
                .iter()
                .zip(&z)
                .map(|(x, z)| (k * x).cos() * (k * z).cosh())
                .collect();
            bem.solve(&State { x, z, phi }).expect("solve").0
        };
        let (q1, q2, q4) = (solve(50), solve(100), solve(200));

        let mut d12 = 0.0f64;
        let mut d24 = 0.0f64;
        // q has a steep (log-singular) gradient within ~0.05 m of the corner, which the
        // compatibility value fixes at the node itself; the last two coarse nodes are excluded.
        for i in 0..=47 {
            d12 = d12.max((q1[i] - q2[2 * i]).abs());
            d24 = d24.max((q2[2 * i] - q4[4 * i]).abs());
        }
        let dc12 = (q1[50] - q2[100]).abs();
        let dc24 = (q2[100] - q4[200]).abs();
        eprintln!("max diff {d12:.2e} -> {d24:.2e}; contact {dc12:.2e} -> {dc24:.2e}");
        assert!(d12 / d24 > 3.5, "order: {d12:.2e} -> {d24:.2e}");
        assert!(d24 < 1e-3, "M = 100 vs 200: {d24:.2e}");
        assert!(
            dc12 / dc24 > 3.5 && dc24 < 1e-6,
            "contact: {dc12:.2e} -> {dc24:.2e}"
        );
    }
}
