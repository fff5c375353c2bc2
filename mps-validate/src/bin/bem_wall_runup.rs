//! Fully nonlinear potential-flow boundary-integral (BEM) cross-check of the solitary-wave
//! run-up on a vertical wall, for the same initial-value problem as the MPS `solitary-wall` case.
//!
//! # Method
//!
//! Mixed Eulerian-Lagrangian (MEL) time stepping of the free surface of a 2-D, inviscid,
//! irrotational flow, as in Longuet-Higgins & Cokelet (1976), Proc. R. Soc. Lond. A 350:1-26,
//! and Grilli, Skourup & Svendsen (1989), Eng. Anal. Bound. Elem. 6(2):97-107:
//!
//! * At every Runge-Kutta stage the Laplace problem is solved with a boundary-integral equation
//!   (Green's second identity, G = -ln(r)/(2 pi)): phi is known (Dirichlet) on the free surface,
//!   d phi/dn = 0 on the bed and on both walls; the unknown is d phi/dn on the surface.
//! * The Neumann boundaries are represented exactly by images instead of being discretised:
//!   the walls x = 0 and x = L are symmetry lines, so the flow is the even, 2L-periodic
//!   extension in x (periodic Green's function -ln|2 sin(pi (zeta - zeta')/(2L))|/(2 pi)),
//!   and the flat bed z = 0 adds the mirror source at (x', -z'). The free surface, mirrored
//!   about the walls, is a single closed periodic curve (smooth where the surface meets the
//!   walls at right angles; the truncated initial profile does not, which leaves small slope
//!   kinks at t = 0); the two wall contact points are ordinary (symmetric) nodes of it, so no
//!   corner / double-node treatment is needed and the contact point moves exactly along the
//!   wall (u = 0 there by symmetry).
//! * Nystrom discretisation in the node parameter p (one period of N = 2M nodes): the
//!   double-layer integral uses the rigid-mode form  int (phi - phi_i) dG/dn ds  (so phi = const is
//!   exact and the free term alpha never has to be computed) with the trapezoidal rule; the
//!   logarithmic singularity of the single layer is integrated with the Kress (1991, Math.
//!   Comput. Modelling 15:229-243)
//!   trigonometric product weights for ln|2 sin(pi (p - p_i)/N)| after subtracting it; the rest
//!   is smooth and uses the trapezoidal rule. The dense (M+1) x (M+1) system (the mirror
//!   symmetry halves it) is solved by LU with partial pivoting at every stage.
//! * Tangent vectors, arclength metric and d phi/ds come from 6th-order periodic finite
//!   differences in p; grad phi = phi_s t + phi_n n.
//! * Lagrangian nodes: Dx/Dt = grad phi, D phi/Dt = |grad phi|^2/2 - g (z - h); classical RK4 with
//!   a fixed step. Optional Longuet-Higgins & Cokelet 5-point smoothing (`--smooth K`, every K
//!   steps) and optional redistribution of the nodes to equal chord length with 6-point
//!   Lagrange interpolation (`--regrid K`); both are off by default.
//!
//! # Initial-value problem (SI units, g = 9.81 m/s^2)
//!
//! Tank 0 <= x <= L (default 3 m), flat bed z = 0, still depth h (0.5 m), walls at x = 0 and x = L.
//! Initial surface z = h + eta(x), eta = H sech^2(k (x - x0)), k = sqrt(3 H / (4 h^3)), truncated at the
//! walls. The MPS initial velocity is u = c eta/(h + eta), w = -z du/dx, c = sqrt(g (h + H)); the
//! potential flow takes its irrotational part through the surface potential
//! d phi_s/dx = u_s + w_s eta'(x) (tangential velocity integrated along the initial surface,
//! phi_s(0) = 0); the wall condition d phi/dn = 0 is then imposed by the boundary-value problem.
//!
//! # Running
//!
//! ```text
//! cargo run --release -p mps-validate --bin bem_wall_runup -- [options]
//!   --mode runup|flume|bvp|still|slosh  (default runup; slosh: standing wave
//!                  eta = eps h cos(2 pi x/L), phi = 0, period compared with linear theory)
//!   --eps H/h      amplitude ratio, or a comma list for a sweep (runup mode; default 0.6;
//!                  --mode still forces 0)
//!   --m M          number of surface panels between the walls (nodes = M + 1, default 200)
//!   --dt DT        time step in s (default: --cfl * (L/M) / sqrt(g (h + H)))
//!   --cfl C        used only when --dt is absent (default 1.0)
//!   --tend T       end time in s (default 1.2; 2.0 for flume)
//!   --len L        tank length in m (default 3; 15 for flume)
//!   --x0 X0        initial crest position in m (default 1.2; 3 for flume)
//!   --depth h      still depth in m (default 0.5)
//!   --smooth K     5-point smoothing every K steps (0 = off, default)
//!   --regrid K     equal-chord node redistribution every K steps (0 = off, default)
//!   --gauges a,b   gauge positions in m (default 2.0,2.8)
//!   --csv FILE     write t, contact elevation, gauges, crest, volume, energy per step
//!                  (with an --eps list: FILE_e<eps>.csv per amplitude)
//!   --print DT     status print interval in s (default 0.1)
//!   --dump T:FILE  write the surface nodes (x, z, phi) at the first step with t >= T
//!   --ivp tangential|normal|rest|exact
//!                  tangential (default): phi_s from the tangential MPS
//!                  velocity; normal (sensitivity variant): phi_s from the Neumann problem with
//!                  the MPS normal velocity -c eta'/sqrt(1 + eta'^2), its net wall flux removed
//!                  by the uniform shift eta' -> eta' - (eta(L) - eta(0))/L; rest: phi_s = 0,
//!                  the hump released from rest (MPS case files: initial.velocity = "rest");
//!                  exact: surface and phi_s of the exact irrotational solitary wave
//!                  (mps_cases::solitary_exact, Clamond & Dutykh 2013; MPS case files:
//!                  initial.velocity = "exact"), H/h < 0.79
//! ```
//!
//! Examples (the numbers quoted in `docs/wall-runup-potential-flow.md` come from these):
//!
//! ```text
//! # the sweep with projection A, 401 surface nodes (about 30 s per amplitude on one core)
//! cargo run --release -p mps-validate --bin bem_wall_runup -- \
//!     --eps 0.3,0.35,0.4,0.45,0.5,0.55,0.6 --m 400 --smooth 10
//! # finest level at H/h = 0.6 (about 10 min); write the contact elevation per step
//! cargo run --release -p mps-validate --bin bem_wall_runup -- \
//!     --eps 0.6 --m 800 --smooth 2 --csv contact_e060_m800.csv
//! # solitary wave in a 15 m flume, crest starting at x = 3 m
//! cargo run --release -p mps-validate --bin bem_wall_runup -- \
//!     --mode flume --eps 0.6 --m 750 --smooth 10 --gauges 5,10
//! # accuracy of the boundary-value solver alone; linear sloshing period; still water
//! cargo run --release -p mps-validate --bin bem_wall_runup -- --mode bvp --m 200
//! cargo run --release -p mps-validate --bin bem_wall_runup -- --mode slosh --eps 0.0002 --m 100 --tend 7
//! cargo run --release -p mps-validate --bin bem_wall_runup -- --mode still --tend 1
//! ```
//!
//! Without smoothing every run of this IVP develops a grid-scale sawtooth (it starts near the
//! wall contact points, where the truncated profile has slope kinks and the MPS velocity
//! violates the wall condition) and stops with a solver failure; `--smooth 10` (or `2` at
//! M = 800) keeps it stable, and the run-up changes by less than 1e-4 h between smoothing
//! intervals of 1 to 10 steps.
//!
//! The run-up R is the maximum over time of the elevation of the right-wall contact point
//! above h (refined by a parabola through the three samples around the discrete maximum).
//! A run that fails (non-finite state, collapsed node spacing or a singular matrix) stops
//! with a message and reports the last trustworthy time; the table flags it.

#![forbid(unsafe_code)]

use std::f64::consts::PI;
use std::io::Write as _;
use std::process::ExitCode;
use std::time::Instant;

use mps_validate::bem::{
    argmax, eta29, lu_solve, mel_advance, parse_f64, parse_list, parse_usize, refine_max,
    regrid_equal_chord, tangential_surface_potential, MelSurface, StageRates,
    SurfaceState as State, GRAV, RHO,
};

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Mode {
    Runup,
    Flume,
    Bvp,
    Still,
    Slosh,
}

#[derive(Clone, Debug)]
struct Config {
    mode: Mode,
    eps: f64,
    eps_list: Vec<f64>,
    depth: f64,
    len: f64,
    x0: f64,
    m: usize,
    dt: Option<f64>,
    cfl: f64,
    tend: f64,
    smooth_every: usize,
    regrid_every: usize,
    gauges: Vec<f64>,
    csv: Option<String>,
    print_every: f64,
    dump: Option<(f64, String)>,
    ivp: Ivp,
}

fn usage() -> &'static str {
    "usage: bem_wall_runup [--mode runup|flume|bvp|still|slosh] [--eps H/h] [--m panels] [--dt s] \
     [--cfl c] [--tend s] [--len m] [--x0 m] [--depth m] [--smooth K] [--regrid K] \
     [--gauges x1,x2,...] [--csv file] [--print s] [--dump TIME:FILE] [--ivp tangential|normal|rest]"
}

fn parse_args(args: &[String]) -> Result<Config, String> {
    let mut mode = Mode::Runup;
    let mut eps = 0.6;
    let mut eps_list = vec![0.6];
    let mut depth = 0.5;
    let mut len: Option<f64> = None;
    let mut x0: Option<f64> = None;
    let mut m = 200usize;
    let mut dt = None;
    let mut cfl = 1.0;
    let mut tend: Option<f64> = None;
    let mut smooth_every = 0usize;
    let mut regrid_every = 0usize;
    let mut gauges = vec![2.0, 2.8];
    let mut csv = None;
    let mut print_every = 0.1;
    let mut dump = None;
    let mut ivp = Ivp::Tangential;
    let mut it = args.iter();
    while let Some(key) = it.next() {
        if key == "--help" || key == "-h" {
            return Err(String::from("help"));
        }
        let val = it
            .next()
            .ok_or_else(|| format!("{key}: missing value"))?
            .as_str();
        match key.as_str() {
            "--mode" => {
                mode = match val {
                    "runup" => Mode::Runup,
                    "flume" => Mode::Flume,
                    "bvp" => Mode::Bvp,
                    "still" => Mode::Still,
                    "slosh" => Mode::Slosh,
                    _ => return Err(format!("--mode: unknown mode '{val}'")),
                }
            }
            "--eps" => {
                eps_list = parse_list(key, val)?;
                eps = *eps_list
                    .first()
                    .ok_or_else(|| String::from("--eps: empty list"))?;
            }
            "--depth" => depth = parse_f64(key, val)?,
            "--len" => len = Some(parse_f64(key, val)?),
            "--x0" => x0 = Some(parse_f64(key, val)?),
            "--m" => m = parse_usize(key, val)?,
            "--dt" => dt = Some(parse_f64(key, val)?),
            "--cfl" => cfl = parse_f64(key, val)?,
            "--tend" => tend = Some(parse_f64(key, val)?),
            "--smooth" => smooth_every = parse_usize(key, val)?,
            "--regrid" => regrid_every = parse_usize(key, val)?,
            "--gauges" => {
                gauges = parse_list(key, val)?;
            }
            "--csv" => csv = Some(val.to_string()),
            "--print" => print_every = parse_f64(key, val)?,
            "--ivp" => {
                ivp = match val {
                    "tangential" => Ivp::Tangential,
                    "normal" => Ivp::Normal,
                    "rest" => Ivp::Rest,
                    "exact" => Ivp::Exact,
                    _ => return Err(format!("--ivp: unknown choice '{val}'")),
                }
            }
            "--dump" => {
                let (a, b) = val
                    .split_once(':')
                    .ok_or_else(|| String::from("--dump: expected TIME:FILE"))?;
                dump = Some((parse_f64(key, a)?, b.to_string()));
            }
            _ => return Err(format!("unknown option '{key}'")),
        }
    }
    let flume = mode == Mode::Flume;
    let len = len.unwrap_or(if flume { 15.0 } else { 3.0 });
    let x0 = x0.unwrap_or(if flume { 3.0 } else { 1.2 });
    let tend = tend.unwrap_or(if flume {
        2.0
    } else if mode == Mode::Slosh {
        3.5
    } else {
        1.2
    });
    if mode == Mode::Still {
        eps = 0.0;
        eps_list = vec![0.0];
    }
    // A travelling solitary wave breaks near H/h = 0.78; a hump released from rest splits
    // into two lower waves, so it may be higher.
    let eps_max = match ivp {
        Ivp::Rest => 2.0,
        Ivp::Exact => mps_cases::solitary_exact::MAX_RATIO,
        _ => 0.8,
    };
    if eps_list.iter().any(|e| !(0.0..=eps_max).contains(e)) {
        return Err(format!("--eps must be in [0, {eps_max}] for this --ivp"));
    }
    if depth <= 0.0 || len <= 0.0 {
        return Err(String::from("--depth and --len must be positive"));
    }
    if !(0.0..=len).contains(&x0) {
        return Err(String::from("--x0 must lie inside the tank"));
    }
    if !(8..=4000).contains(&m) {
        return Err(String::from("--m must be between 8 and 4000"));
    }
    if let Some(d) = dt {
        if d <= 0.0 {
            return Err(String::from("--dt must be positive"));
        }
    }
    if cfl <= 0.0 || tend < 0.0 || print_every <= 0.0 {
        return Err(String::from(
            "--cfl and --print must be positive, --tend non-negative",
        ));
    }
    if gauges.iter().any(|g| !(0.0..=len).contains(g)) {
        return Err(String::from("--gauges must lie inside the tank"));
    }
    Ok(Config {
        mode,
        eps,
        eps_list,
        depth,
        len,
        x0,
        m,
        dt,
        cfl,
        tend,
        smooth_every,
        regrid_every,
        gauges,
        csv,
        print_every,
        dump,
        ivp,
    })
}

/// Time derivatives and diagnostics from one boundary-value solve.
struct Rhs {
    rate: StageRates,
    volume: f64,
    kinetic: f64,
    potential: f64,
}

impl std::borrow::Borrow<StageRates> for Rhs {
    fn borrow(&self) -> &StageRates {
        &self.rate
    }
}

struct Assembled {
    a: Vec<f64>,
    d: Vec<f64>,
    deriv: [Vec<f64>; 4],
    full: [Vec<f64>; 3],
}

struct Bem {
    m: usize,
    n: usize,
    len: f64,
    period: f64,
    depth: f64,
    /// Kress weights W_d for int ln|2 sin(pi (p - p_i)/N)| f dp = sum_j W_{i-j} f_j.
    wkress: Vec<f64>,
    /// ln|2 sin(pi d / N)| for d = 1..N-1 (index 0 unused).
    lsin: Vec<f64>,
}

const FD6: [f64; 3] = [0.75, -0.15, 1.0 / 60.0];

impl Bem {
    fn new(m: usize, len: f64, depth: f64) -> Self {
        let n = 2 * m;
        let nf = n as f64;
        let mut wkress = vec![0.0; n];
        for (d, w) in wkress.iter_mut().enumerate() {
            let mut s = 0.0;
            for mm in 1..n / 2 {
                s += (2.0 * PI * (mm * d) as f64 / nf).cos() / mm as f64;
            }
            let sign = if d % 2 == 0 { 1.0 } else { -1.0 };
            *w = -s - sign / nf;
        }
        let mut lsin = vec![0.0; n];
        for (d, l) in lsin.iter_mut().enumerate().skip(1) {
            *l = (2.0 * (PI * d as f64 / nf).sin()).abs().ln();
        }
        Bem {
            m,
            n,
            len,
            period: 2.0 * len,
            depth,
            wkress,
            lsin,
        }
    }

    /// Full periodic curve (N nodes) from the half state by mirroring about x = L.
    fn full(&self, s: &State) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (m, n) = (self.m, self.n);
        let mut xf = vec![0.0; n];
        let mut zf = vec![0.0; n];
        let mut ff = vec![0.0; n];
        for j in 0..n {
            if j <= m {
                xf[j] = s.x[j];
                zf[j] = s.z[j];
                ff[j] = s.phi[j];
            } else {
                xf[j] = 2.0 * self.len - s.x[n - j];
                zf[j] = s.z[n - j];
                ff[j] = s.phi[n - j];
            }
        }
        (xf, zf, ff)
    }

    /// 6th-order periodic finite-difference d/dp; `jump` is the increment of v over one period.
    fn dp(v: &[f64], jump: f64) -> Vec<f64> {
        let n = v.len();
        (0..n)
            .map(|i| {
                let mut s = 0.0;
                for (k, ck) in FD6.iter().enumerate() {
                    let o = k + 1;
                    let vp = if i + o >= n {
                        v[i + o - n] + jump
                    } else {
                        v[i + o]
                    };
                    let vm = if i < o { v[i + n - o] - jump } else { v[i - o] };
                    s += ck * (vp - vm);
                }
                s
            })
            .collect()
    }

    /// Assemble the folded (M+1) x (M+1) single-layer matrix `a` (coefficients of q) and
    /// double-layer matrix `d` (coefficients of phi, rigid-mode diagonal), so that the BIE
    /// reads  d phi = a q  at the surface nodes 0..=M.
    fn assemble(&self, s: &State) -> Assembled {
        let (m, n) = (self.m, self.n);
        let (xf, zf, ff) = self.full(s);
        let xp = Self::dp(&xf, self.period);
        let zp = Self::dp(&zf, 0.0);
        let fp = Self::dp(&ff, 0.0);
        let sp: Vec<f64> = xp.iter().zip(&zp).map(|(a, b)| a.hypot(*b)).collect();
        let hp = PI / self.period;
        let sxh: Vec<f64> = xf.iter().map(|x| (hp * x).sin()).collect();
        let cxh: Vec<f64> = xf.iter().map(|x| (hp * x).cos()).collect();
        let shz: Vec<f64> = zf.iter().map(|z| (hp * z).sinh()).collect();
        let chz: Vec<f64> = zf.iter().map(|z| (hp * z).cosh()).collect();
        let nu = m + 1;
        let mut a = vec![0.0; nu * nu];
        let mut dmat = vec![0.0; nu * nu];
        let inv2pi = 1.0 / (2.0 * PI);
        let inv4pi = 1.0 / (4.0 * PI);
        let gscale = 2.0 / self.period;
        for i in 0..nu {
            let row = &mut a[i * nu..(i + 1) * nu];
            let drow = &mut dmat[i * nu..(i + 1) * nu];
            let mut diag = 0.0;
            for j in 0..n {
                let col = if j <= m { j } else { n - j };
                let sx = sxh[i] * cxh[j] - cxh[i] * sxh[j];
                let cx = cxh[i] * cxh[j] + sxh[i] * sxh[j];
                let szi = shz[i] * chz[j] + chz[i] * shz[j];
                let czi = chz[i] * chz[j] + shz[i] * shz[j];
                let aimg = 4.0 * (sx * sx + szi * szi);
                let gimg = -inv4pi * aimg.ln();
                let d = (i + n - j) % n;
                let single = if j == i {
                    -inv2pi * (self.wkress[0] + (n as f64 * sp[i] / self.period).ln()) + gimg
                } else {
                    let sz = shz[i] * chz[j] - chz[i] * shz[j];
                    let cz = chz[i] * chz[j] - shz[i] * shz[j];
                    let aper = 4.0 * (sx * sx + sz * sz);
                    let gper = -inv4pi * aper.ln();
                    // grad_y of both kernels, dotted with n s' = (-Z', X')
                    let (nx, nz) = (-zp[j], xp[j]);
                    let gp = gscale / aper;
                    let gi = gscale / aimg;
                    let dk =
                        gp * (sx * cx * nx + sz * cz * nz) + gi * (sx * cx * nx - szi * czi * nz);
                    drow[col] += dk;
                    diag -= dk;
                    -inv2pi * self.wkress[d] + gper + inv2pi * self.lsin[d] + gimg
                };
                row[col] += single * sp[j];
            }
            drow[i] += diag;
        }
        Assembled {
            a,
            d: dmat,
            deriv: [xp, zp, fp, sp],
            full: [xf, zf, ff],
        }
    }

    /// Solve the boundary-value problem for d phi/dn on the surface (nodes 0..=M).
    /// Returns (q, [X', Z', Phi', s'], [X, Z, Phi]) with the arrays over the full period.
    #[allow(clippy::type_complexity)]
    fn solve_q(&self, s: &State) -> Result<(Vec<f64>, [Vec<f64>; 4], [Vec<f64>; 3]), String> {
        let nu = self.m + 1;
        let mut asm = self.assemble(s);
        let mut b: Vec<f64> = (0..nu)
            .map(|i| {
                asm.d[i * nu..(i + 1) * nu]
                    .iter()
                    .zip(&s.phi)
                    .map(|(dd, f)| dd * f)
                    .sum()
            })
            .collect();
        lu_solve(&mut asm.a, nu, &mut b)?;
        Ok((b, asm.deriv, asm.full))
    }

    /// Neumann problem: surface potential (phi_0 = 0) for a given surface normal velocity q.
    fn solve_phi(&self, s: &State, q: &[f64]) -> Result<Vec<f64>, String> {
        let nu = self.m + 1;
        let mut asm = self.assemble(s);
        let mut r: Vec<f64> = (0..nu)
            .map(|i| {
                asm.a[i * nu..(i + 1) * nu]
                    .iter()
                    .zip(q)
                    .map(|(aa, qq)| aa * qq)
                    .sum()
            })
            .collect();
        // the operator annihilates constants: pin phi_0 = 0 in place of equation 0
        for (c, v) in asm.d[..nu].iter_mut().enumerate() {
            *v = if c == 0 { 1.0 } else { 0.0 };
        }
        r[0] = 0.0;
        lu_solve(&mut asm.d, nu, &mut r)?;
        Ok(r)
    }

    fn rhs(&self, s: &State) -> Result<Rhs, String> {
        let m = self.m;
        let (q, [xp, zp, fp, sp], [_xf, zf, ff]) = self.solve_q(s)?;
        let mut dx = vec![0.0; m + 1];
        let mut dz = vec![0.0; m + 1];
        let mut dphi = vec![0.0; m + 1];
        for i in 0..=m {
            let s2 = sp[i] * sp[i];
            let u = fp[i] * xp[i] / s2 - q[i] * zp[i] / sp[i];
            let w = fp[i] * zp[i] / s2 + q[i] * xp[i] / sp[i];
            let u = if i == 0 || i == m { 0.0 } else { u };
            dx[i] = u;
            dz[i] = w;
            dphi[i] = 0.5 * (u * u + w * w) - GRAV * (s.z[i] - self.depth);
        }
        let n = self.n;
        let (mut vol, mut ke, mut pe) = (0.0, 0.0, 0.0);
        for j in 0..n {
            let qj = if j <= m { q[j] } else { q[n - j] };
            vol += zf[j] * xp[j];
            ke += ff[j] * qj * sp[j];
            pe += zf[j] * zf[j] * xp[j];
        }
        Ok(Rhs {
            rate: StageRates { dx, dz, dphi },
            volume: 0.5 * vol,
            kinetic: 0.5 * RHO * 0.5 * ke,
            potential: 0.5 * RHO * GRAV * 0.5 * pe,
        })
    }

    /// Value of node k of the half curve, with mirror ghosts for k < 0 and k > M.
    fn ghost(&self, s: &State, k: isize) -> (f64, f64, f64) {
        let m = self.m as isize;
        if k < 0 {
            let j = (-k) as usize;
            (-s.x[j], s.z[j], s.phi[j])
        } else if k > m {
            let j = (2 * m - k) as usize;
            (2.0 * self.len - s.x[j], s.z[j], s.phi[j])
        } else {
            let j = k as usize;
            (s.x[j], s.z[j], s.phi[j])
        }
    }

    /// Surface elevation above h at abscissa xg (4-point Lagrange in x around the first
    /// bracketing interval).
    fn gauge(&self, s: &State, xg: f64) -> f64 {
        let m = self.m;
        let mut j = 0;
        while j < m - 1 && !(s.x[j] <= xg && xg <= s.x[j + 1]) {
            j += 1;
        }
        let lo = j as isize - 1;
        let pts: Vec<(f64, f64, f64)> = (lo..lo + 4).map(|k| self.ghost(s, k)).collect();
        let mut z = 0.0;
        for a in 0..4 {
            let mut w = 1.0;
            for bb in 0..4 {
                if bb != a {
                    w *= (xg - pts[bb].0) / (pts[a].0 - pts[bb].0);
                }
            }
            z += w * pts[a].1;
        }
        z - self.depth
    }
}

impl MelSurface for Bem {
    type Rates = Rhs;

    fn rates(&self, s: &State) -> Result<Rhs, String> {
        self.rhs(s)
    }

    fn constrain(&self, s: &mut State) {
        s.x[0] = 0.0;
        s.x[self.m] = self.len;
    }

    /// Longuet-Higgins & Cokelet 5-point smoothing of x, z, phi.
    fn smooth(&self, s: &mut State) {
        let m = self.m;
        let c = [
            -1.0 / 16.0,
            4.0 / 16.0,
            10.0 / 16.0,
            4.0 / 16.0,
            -1.0 / 16.0,
        ];
        let mut out = s.clone();
        for i in 0..=m {
            let (mut x, mut z, mut f) = (0.0, 0.0, 0.0);
            for (k, ck) in c.iter().enumerate() {
                let (gx, gz, gf) = self.ghost(s, i as isize + k as isize - 2);
                x += ck * gx;
                z += ck * gz;
                f += ck * gf;
            }
            out.x[i] = x;
            out.z[i] = z;
            out.phi[i] = f;
        }
        out.x[0] = 0.0;
        out.x[m] = self.len;
        *s = out;
    }

    /// Redistribute nodes to equal chord length (6-point Lagrange interpolation in chord length).
    fn regrid(&self, s: &mut State) {
        let m = self.m as isize;
        let pts: Vec<(f64, f64, f64)> = (-3..=m + 3).map(|k| self.ghost(s, k)).collect();
        regrid_equal_chord(s, &pts, 3);
    }
}

/// Eq. 29 at this run's depth, height and crest.
fn eta_profile(cfg: &Config, x: f64) -> (f64, f64) {
    eta29(cfg.depth, cfg.eps * cfg.depth, cfg.x0, x)
}

fn init_state(cfg: &Config) -> State {
    let m = cfg.m;
    let x: Vec<f64> = (0..=m).map(|j| cfg.len * j as f64 / m as f64).collect();
    let z: Vec<f64> = x
        .iter()
        .map(|&xx| cfg.depth + eta_profile(cfg, xx).0)
        .collect();
    let phi = tangential_surface_potential(cfg.depth, cfg.eps * cfg.depth, cfg.x0, &x);
    State { x, z, phi }
}

/// Kinetic energy of the (rotational) MPS initial field, integrated exactly in z and with
/// Gauss-Legendre in x, printed next to the kinetic and potential energy of the BEM state.
fn initial_diagnostics(cfg: &Config, k1: &Rhs) {
    let c = (GRAV * cfg.depth * (1.0 + cfg.eps)).sqrt();
    let h = cfg.depth;
    let nint = 3000;
    let mut ke_mps = 0.0;
    let mut pe = 0.0;
    for j in 0..nint {
        let xm = cfg.len * (j as f64 + 0.5) / nint as f64;
        let dx = cfg.len / nint as f64;
        let (e, ep) = eta_profile(cfg, xm);
        let d = h + e;
        let u = c * e / d;
        let ux = c * h * ep / (d * d);
        ke_mps += 0.5 * RHO * (u * u * d + ux * ux * d.powi(3) / 3.0) * dx;
        pe += 0.5 * RHO * GRAV * (d * d - h * h) * dx;
    }
    let pe_bem = k1.potential - 0.5 * RHO * GRAV * h * h * cfg.len;
    println!(
        "# t = 0: KE(BEM, irrotational) = {:.5e} J/m, KE(MPS field, midpoint rule) = {:.5e} J/m, ratio {:.4}; PE above still level = {:.5e} (BEM) / {:.5e} (midpoint)",
        k1.kinetic,
        ke_mps,
        if ke_mps > 0.0 { k1.kinetic / ke_mps } else { 0.0 },
        pe_bem,
        pe
    );
}

fn spacing_stats(s: &State) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi: f64 = 0.0;
    for i in 1..s.x.len() {
        let d = (s.x[i] - s.x[i - 1]).hypot(s.z[i] - s.z[i - 1]);
        lo = lo.min(d);
        hi = hi.max(d);
    }
    (lo, hi)
}

fn run_bvp_test(cfg: &Config) -> Result<(), String> {
    let bem = Bem::new(cfg.m, cfg.len, cfg.depth);
    for smooth in [false, true] {
        run_bvp_surface(cfg, &bem, smooth)?;
    }
    Ok(())
}

/// BVP accuracy on the initial surface (`smooth = false`, kinked at the walls by the
/// truncation) or on the smooth even surface z = h (1 + 0.3 cos(pi x/L)) + 0.05 cos(3 pi x/L).
fn run_bvp_surface(cfg: &Config, bem: &Bem, smooth: bool) -> Result<(), String> {
    let mut s = init_state(cfg);
    let ls = PI / cfg.len;
    if smooth {
        for i in 0..=cfg.m {
            s.z[i] =
                cfg.depth * (1.0 + 0.3 * (ls * s.x[i]).cos()) + 0.05 * (3.0 * ls * s.x[i]).cos();
        }
    }
    let slope = |x: f64| -> f64 {
        if smooth {
            -0.3 * cfg.depth * ls * (ls * x).sin() - 0.15 * ls * (3.0 * ls * x).sin()
        } else {
            eta_profile(cfg, x).1
        }
    };
    println!(
        "# BVP test: surface = {} (H/h = {}), M = {} panels",
        if smooth {
            "smooth cosine surface"
        } else {
            "initial profile"
        },
        cfg.eps,
        cfg.m
    );
    println!("# phi = cos(k x) cosh(k z), k = j pi / L; errors relative to max |grad phi| on the surface");
    println!("j  max|q err|/max|grad|  max|u err|  max|w err|");
    for jm in [1usize, 2, 4, 8] {
        let k = jm as f64 * PI / cfg.len;
        for i in 0..=cfg.m {
            s.phi[i] = (k * s.x[i]).cos() * (k * s.z[i]).cosh();
        }
        let (q, [xp, zp, fp, sp], _) = bem.solve_q(&s)?;
        let (mut eq, mut eu, mut ew, mut gmax) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for i in 0..=cfg.m {
            let (x, z) = (s.x[i], s.z[i]);
            let ue = -k * (k * x).sin() * (k * z).cosh();
            let we = k * (k * x).cos() * (k * z).sinh();
            let ep = slope(x);
            let nn = (1.0 + ep * ep).sqrt();
            let qe = (-ep * ue + we) / nn;
            let s2 = sp[i] * sp[i];
            let u = fp[i] * xp[i] / s2 - q[i] * zp[i] / sp[i];
            let w = fp[i] * zp[i] / s2 + q[i] * xp[i] / sp[i];
            gmax = gmax.max(ue.hypot(we));
            eq = eq.max((q[i] - qe).abs());
            eu = eu.max((u - ue).abs());
            ew = ew.max((w - we).abs());
        }
        let qex: Vec<f64> = (0..=cfg.m)
            .map(|i| {
                let (x, z) = (s.x[i], s.z[i]);
                let ue = -k * (k * x).sin() * (k * z).cosh();
                let we = k * (k * x).cos() * (k * z).sinh();
                let ep = slope(x);
                (-ep * ue + we) / (1.0 + ep * ep).sqrt()
            })
            .collect();
        let phin = bem.solve_phi(&s, &qex)?;
        let off = s.phi[0] - phin[0];
        let fmax = s.phi.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let ef = s
            .phi
            .iter()
            .zip(&phin)
            .fold(0.0f64, |a, (e, v)| a.max((e - v - off).abs()));
        println!(
            "{jm}  {:.3e}  {:.3e}  {:.3e}   Neumann: max|phi err|/max|phi| = {:.3e}",
            eq / gmax,
            eu / gmax,
            ew / gmax,
            ef / fmax
        );
    }
    Ok(())
}

struct Series {
    t: Vec<f64>,
    contact: Vec<f64>,
    gauges: Vec<Vec<f64>>,
    crest_x: Vec<f64>,
    crest_z: Vec<f64>,
    volume: Vec<f64>,
    energy: Vec<f64>,
}

fn crest(bem: &Bem, s: &State) -> (f64, f64) {
    // interior maximum (excluding the wall nodes), parabola in x through 3 nodes
    let m = bem.m;
    let mut k = 1;
    for i in 1..m {
        if s.z[i] > s.z[k] {
            k = i;
        }
    }
    let (x0, x1, x2) = (s.x[k - 1], s.x[k], s.x[k + 1]);
    let (z0, z1, z2) = (s.z[k - 1], s.z[k], s.z[k + 1]);
    let d01 = (z1 - z0) / (x1 - x0);
    let d12 = (z2 - z1) / (x2 - x1);
    let c2 = (d12 - d01) / (x2 - x0);
    if c2 >= 0.0 {
        return (x1, z1 - bem.depth);
    }
    // z = z1 + d(x - x1) + c2 (x - x1)(x - x... ) ; use Newton form through the three points
    let b1 = d01 + c2 * (x1 - x0); // derivative at x1 of the Newton polynomial
    let xc = x1 - b1 / (2.0 * c2);
    let zc = z0 + d01 * (xc - x0) + c2 * (xc - x0) * (xc - x1);
    (xc, zc - bem.depth)
}

/// How the initial surface potential is set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ivp {
    /// phi_s from the tangential MPS velocity along the surface (the default).
    Tangential,
    /// phi_s from the Neumann problem with the MPS surface normal velocity.
    Normal,
    /// phi_s = 0: the hump is released from rest (the MPS case file's
    /// `initial.velocity = "rest"`), the same irrotational IVP in both codes.
    Rest,
    /// Surface and phi_s of the exact solitary wave (the MPS case file's
    /// `initial.velocity = "exact"`), the same irrotational IVP in both codes.
    Exact,
}

/// Outcome of one time-dependent run.
struct Summary {
    eps: f64,
    r_over_h: f64,
    t_max: f64,
    passed: bool,
    gauges: Vec<f64>,
    stopped: Option<f64>,
}

fn run_time(cfg: &Config) -> Result<Summary, String> {
    let wall = Instant::now();
    let bem = Bem::new(cfg.m, cfg.len, cfg.depth);
    let mut st = init_state(cfg);
    let c = (GRAV * cfg.depth * (1.0 + cfg.eps)).sqrt();
    let kslosh = 2.0 * PI / cfg.len;
    if cfg.mode == Mode::Slosh {
        for i in 0..=cfg.m {
            st.z[i] = cfg.depth * (1.0 + cfg.eps * (kslosh * st.x[i]).cos());
            st.phi[i] = 0.0;
        }
    }
    if cfg.ivp == Ivp::Rest {
        st.phi.iter_mut().for_each(|p| *p = 0.0);
    }
    if cfg.ivp == Ivp::Exact && cfg.eps > 0.0 {
        use mps_cases::solitary_exact::{ExactSolitaryParams, ExactSolitaryWave};
        let w = ExactSolitaryWave::new(
            cfg.depth,
            cfg.eps * cfg.depth,
            cfg.x0,
            GRAV,
            &ExactSolitaryParams::default(),
        )
        .map_err(|e| e.to_string())?;
        println!(
            "# exact solitary wave: F = c/sqrt(g h) = {:.8} (c = {:.5} m/s; sqrt(g (h + H)) = {:.5} m/s), {:?}",
            w.froude2().sqrt(),
            w.celerity(),
            c,
            w.info()
        );
        for i in 0..=cfg.m {
            st.z[i] = cfg.depth + w.eta(st.x[i]);
            st.phi[i] = w.surface_potential(st.x[i]);
        }
    }
    if cfg.ivp == Ivp::Normal {
        let delta = eta_profile(cfg, cfg.len).0 - eta_profile(cfg, 0.0).0;
        let q: Vec<f64> =
            st.x.iter()
                .map(|&x| {
                    let ep = eta_profile(cfg, x).1;
                    -c * (ep - delta / cfg.len) / (1.0 + ep * ep).sqrt()
                })
                .collect();
        st.phi = bem.solve_phi(&st, &q)?;
    }
    let dt = cfg.dt.unwrap_or(cfg.cfl * (cfg.len / cfg.m as f64) / c);
    let nsteps = (cfg.tend / dt).round() as usize;
    println!(
        "# mode {:?}  H/h = {}  h = {} m  L = {} m  x0 = {} m  M = {} panels ({} nodes)  dt = {:.6} s  steps = {}  smooth = {}  regrid = {}",
        cfg.mode, cfg.eps, cfg.depth, cfg.len, cfg.x0, cfg.m, cfg.m + 1, dt, nsteps, cfg.smooth_every, cfg.regrid_every
    );
    let mut ser = Series {
        t: Vec::new(),
        contact: Vec::new(),
        gauges: vec![Vec::new(); cfg.gauges.len()],
        crest_x: Vec::new(),
        crest_z: Vec::new(),
        volume: Vec::new(),
        energy: Vec::new(),
    };
    let mut csv = match &cfg.csv {
        Some(p) => {
            let mut f = std::fs::File::create(p).map_err(|e| format!("cannot create {p}: {e}"))?;
            let mut hdr = String::from("t,contact_eta");
            for g in &cfg.gauges {
                hdr.push_str(&format!(",eta_x{g}"));
            }
            hdr.push_str(",crest_x,crest_eta,volume,energy");
            writeln!(f, "{hdr}").map_err(|e| e.to_string())?;
            Some(f)
        }
        None => None,
    };
    let mut next_print = 0.0;
    let mut failure: Option<String> = None;
    let mut max_dev_still: f64 = 0.0;
    let still_z = cfg.depth;
    let mut step = 0usize;
    let mut dumped = false;
    loop {
        let t = step as f64 * dt;
        let k1 = match bem.rhs(&st) {
            Ok(r) => r,
            Err(e) => {
                failure = Some(format!("solve failed at t = {t:.4}: {e}"));
                break;
            }
        };
        let bad =
            st.z.iter()
                .chain(&st.x)
                .chain(&st.phi)
                .any(|v| !v.is_finite());
        if bad {
            failure = Some(format!("non-finite state at t = {t:.4}"));
            break;
        }
        let (lo, hi) = spacing_stats(&st);
        if lo < 1e-3 * cfg.len / cfg.m as f64 {
            failure = Some(format!(
                "node spacing collapsed at t = {t:.4} (min {lo:.2e} m)"
            ));
            break;
        }
        if step == 0 {
            initial_diagnostics(cfg, &k1);
        }
        let e_tot = k1.kinetic + k1.potential - 0.5 * RHO * GRAV * k1.volume * k1.volume / cfg.len;
        let contact = st.z[cfg.m] - cfg.depth;
        let (cx, cz) = crest(&bem, &st);
        ser.t.push(t);
        ser.contact.push(contact);
        for (gi, g) in cfg.gauges.iter().enumerate() {
            ser.gauges[gi].push(bem.gauge(&st, *g));
        }
        ser.crest_x.push(cx);
        ser.crest_z.push(cz);
        ser.volume.push(k1.volume);
        ser.energy.push(e_tot);
        for v in st.z.iter() {
            max_dev_still = max_dev_still.max((v - still_z).abs());
        }
        if let Some(f) = csv.as_mut() {
            let mut line = format!("{t:.6},{contact:.8}");
            for gi in 0..cfg.gauges.len() {
                line.push_str(&format!(",{:.8}", ser.gauges[gi][ser.t.len() - 1]));
            }
            line.push_str(&format!(",{cx:.6},{cz:.8},{:.12},{:.10}", k1.volume, e_tot));
            writeln!(f, "{line}").map_err(|e| e.to_string())?;
        }
        if let Some((td, path)) = &cfg.dump {
            if !dumped && t + 1e-12 >= *td {
                dumped = true;
                let mut txt = format!("# t = {t:.6}\nx,z,phi\n");
                for i in 0..=cfg.m {
                    txt.push_str(&format!("{:.9},{:.9},{:.9}\n", st.x[i], st.z[i], st.phi[i]));
                }
                std::fs::write(path, txt).map_err(|e| format!("cannot write {path}: {e}"))?;
            }
        }
        if t + 1e-12 >= next_print {
            let e0 = ser.energy[0];
            println!(
                "t = {t:7.4}  contact eta = {contact:.6}  crest x = {cx:.4} eta = {cz:.5}  dV/V = {:+.2e}  dE/E = {:+.2e}  ds min/max = {:.2e}/{:.2e}  wall = {:.1} s",
                (k1.volume - ser.volume[0]) / ser.volume[0],
                if e0 != 0.0 { (e_tot - e0) / e0 } else { e_tot },
                lo,
                hi,
                wall.elapsed().as_secs_f64()
            );
            next_print += cfg.print_every;
        }
        if step >= nsteps {
            break;
        }
        // RK4 (k1 above also feeds the diagnostics); a failed stage stops the run.
        let upkeep = (cfg.smooth_every, cfg.regrid_every);
        if let Err(e) = mel_advance(&bem, &mut st, dt, &k1.rate, step + 1, upkeep) {
            failure = Some(format!("solve failed at t = {t:.4}: {e}"));
            break;
        }
        step += 1;
    }
    let secs = wall.elapsed().as_secs_f64();
    if let Some(f) = &failure {
        println!("# STOPPED: {f}");
    }
    if ser.t.is_empty() {
        return Err(String::from("no time step completed"));
    }
    let v0 = ser.volume[0];
    let wave_vol = v0 - cfg.depth * cfg.len;
    let dv = ser
        .volume
        .iter()
        .map(|v| (v - v0).abs())
        .fold(0.0, f64::max);
    let e0 = ser.energy[0];
    let de = ser
        .energy
        .iter()
        .map(|e| (e - e0).abs())
        .fold(0.0, f64::max);
    let tlast = *ser.t.last().unwrap_or(&0.0);
    println!(
        "# conservation up to t = {tlast:.4}: max|dV| = {dv:.3e} m^2 ({:.2e} of V, {:.2e} of wave volume {wave_vol:.5e}); max|dE| = {de:.3e} J/m ({:.2e} of wave energy {e0:.5e})",
        dv / v0,
        if wave_vol != 0.0 { dv / wave_vol.abs() } else { 0.0 },
        if e0 != 0.0 { de / e0 } else { 0.0 }
    );
    match cfg.mode {
        Mode::Slosh => {
            // downward zero crossings of the contact elevation, linear interpolation
            let mut cross = Vec::new();
            for i in 1..ser.t.len() {
                let (a, b) = (ser.contact[i - 1], ser.contact[i]);
                if a > 0.0 && b <= 0.0 {
                    cross.push(ser.t[i - 1] + (ser.t[i] - ser.t[i - 1]) * a / (a - b));
                }
            }
            let omega2 = GRAV * kslosh * (kslosh * cfg.depth).tanh();
            let tlin = 2.0 * PI / omega2.sqrt();
            if cross.len() >= 2 {
                let tper = (cross[cross.len() - 1] - cross[0]) / (cross.len() - 1) as f64;
                println!(
                    "# sloshing: period from {} downward zero crossings = {tper:.6} s, linear theory 2 pi/sqrt(g k tanh kh) = {tlin:.6} s, ratio {:.6}",
                    cross.len(),
                    tper / tlin
                );
            } else {
                println!("# sloshing: fewer than two zero crossings; run longer (linear period {tlin:.4} s)");
            }
        }
        Mode::Still => {
            println!("# still water: max |z - h| over the run = {max_dev_still:.3e} m");
        }
        Mode::Flume => {
            println!("# crest: t, x_c, eta_c/h");
            let every = (0.25 / dt).round().max(1.0) as usize;
            for i in (0..ser.t.len()).step_by(every) {
                println!(
                    "{:.3}  {:.5}  {:.5}",
                    ser.t[i],
                    ser.crest_x[i],
                    ser.crest_z[i] / cfg.depth
                );
            }
            let fit = |t0: f64, t1: f64| -> Option<f64> {
                let idx: Vec<usize> = (0..ser.t.len())
                    .filter(|&i| ser.t[i] >= t0 - 1e-9 && ser.t[i] <= t1 + 1e-9)
                    .collect();
                if idx.len() < 3 {
                    return None;
                }
                let nn = idx.len() as f64;
                let mt = idx.iter().map(|&i| ser.t[i]).sum::<f64>() / nn;
                let mx = idx.iter().map(|&i| ser.crest_x[i]).sum::<f64>() / nn;
                let sxy: f64 = idx
                    .iter()
                    .map(|&i| (ser.t[i] - mt) * (ser.crest_x[i] - mx))
                    .sum();
                let sxx: f64 = idx.iter().map(|&i| (ser.t[i] - mt).powi(2)).sum();
                Some(sxy / sxx)
            };
            let tend = tlast;
            for (a, b) in [(0.0, 0.5 * tend), (0.5 * tend, tend), (0.25 * tend, tend)] {
                if let Some(v) = fit(a, b) {
                    println!(
                        "# crest speed fit over t in [{a:.2}, {b:.2}] s: {v:.4} m/s = {:.4} sqrt(g(h+H)) (= {c:.4} m/s)",
                        v / c
                    );
                }
            }
        }
        _ => {}
    }
    let kmax = argmax(&ser.contact);
    let (tmax, rmax) = refine_max(&ser.t, &ser.contact, kmax);
    let passed = kmax + 1 < ser.contact.len();
    let mut gstr = String::new();
    for (gi, g) in cfg.gauges.iter().enumerate() {
        let k = argmax(&ser.gauges[gi]);
        let (tg, vg) = refine_max(&ser.t, &ser.gauges[gi], k);
        gstr.push_str(&format!("  gauge{g}_max = {vg:.5} m (t = {tg:.4})"));
    }
    println!(
        "RESULT eps = {}  M = {}  dt = {:.6}  R = {:.6} m  R/h = {:.5}  t_max = {:.4} s{}{}  wall = {:.1} s{}",
        cfg.eps,
        cfg.m,
        dt,
        rmax,
        rmax / cfg.depth,
        tmax,
        if passed { "" } else { " (maximum at last step: not yet passed)" },
        gstr,
        secs,
        if failure.is_some() { "  [STOPPED EARLY]" } else { "" }
    );
    let gauges = ser
        .gauges
        .iter()
        .map(|g| refine_max(&ser.t, g, argmax(g)).1)
        .collect();
    Ok(Summary {
        eps: cfg.eps,
        r_over_h: rmax / cfg.depth,
        t_max: tmax,
        passed,
        gauges,
        stopped: failure.map(|_| tlast),
    })
}

fn print_table(cfg: &Config, rows: &[Summary]) {
    println!();
    println!("# Run-up table (M = {} panels). Su & Mirie (1980), J. Fluid Mech. 98, 509-525, third-order", cfg.m);
    println!("# theory for a symmetric head-on collision, as commonly quoted: R/h = 2e + e^2/2 + 3e^3/4;");
    println!("# Eq. 32 = the MPS paper's own fit R/h = 2.862 e^1.230.");
    let mut hdr = String::from("| H/h | R/h (BEM) | t of max (s) |");
    for g in &cfg.gauges {
        hdr.push_str(&format!(" max eta at x = {g} m (m) |"));
    }
    hdr.push_str(" Su & Mirie | Eq. 32 | note |");
    println!("{hdr}");
    let mut sep = String::from("|---|---|---|");
    for _ in &cfg.gauges {
        sep.push_str("---|");
    }
    sep.push_str("---|---|---|");
    println!("{sep}");
    for r in rows {
        let e = r.eps;
        let mut line = format!("| {e:.2} | {:.5} | {:.4} |", r.r_over_h, r.t_max);
        for g in &r.gauges {
            line.push_str(&format!(" {g:.5} |"));
        }
        let note = match (r.passed, r.stopped) {
            (true, None) => String::from("ok"),
            (true, Some(t)) => format!("stopped at t = {t:.3} s after the maximum"),
            (false, Some(t)) => {
                format!("STOPPED at t = {t:.3} s before the maximum: value is a lower bound")
            }
            (false, None) => String::from("maximum at end time: run longer"),
        };
        if cfg.ivp == Ivp::Rest {
            // Both formulas are for a solitary wave of height e h; a hump of that height at
            // rest makes two lower waves, so they do not apply.
            line.push_str(&format!(" - | - | {note} |"));
        } else {
            line.push_str(&format!(
                " {:.4} | {:.4} | {note} |",
                2.0 * e + 0.5 * e * e + 0.75 * e * e * e,
                2.862 * e.powf(1.230)
            ));
        }
        println!("{line}");
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cfg = match parse_args(&args) {
        Ok(c) => c,
        Err(e) => {
            if e == "help" {
                println!("{}", usage());
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {e}\n{}", usage());
            return ExitCode::from(2);
        }
    };
    let res = match cfg.mode {
        Mode::Bvp => run_bvp_test(&cfg),
        Mode::Runup => {
            let mut rows = Vec::new();
            let mut out = Ok(());
            for &e in &cfg.eps_list {
                let mut c = cfg.clone();
                c.eps = e;
                if cfg.eps_list.len() > 1 {
                    if let Some(p) = &cfg.csv {
                        let stem = p.strip_suffix(".csv").unwrap_or(p);
                        c.csv = Some(format!("{stem}_e{e}.csv"));
                    }
                }
                match run_time(&c) {
                    Ok(r) => rows.push(r),
                    Err(err) => {
                        out = Err(err);
                        break;
                    }
                }
            }
            print_table(&cfg, &rows);
            out
        }
        _ => run_time(&cfg).map(|_| ()),
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
