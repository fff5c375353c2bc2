//! Measurements on the particle state shared by the cases and the case-file probes: the
//! connected fluid, the surface elevation in bins, and the crest and its speed.
//!
//! * **Connected fluid** ([`connected_fluid`]): the fluid particles reached by a flood fill
//!   from the lowest fluid particle with `n_i >= 0.5 n0` (deep water at the bed) through links
//!   `|r_ij| <= 1.5 l0`, each with `n_i >= 0.5 n0`; this drops splash, droplets and isolated
//!   particles, so that run-up, surface and crest measurements see the water body only.
//! * **Surface bins** ([`surface_bins`]): per bin of width l0 from `x = 0`, the highest
//!   connected centre + l0/2 - h (the surface elevation eta(x) above still water h).
//! * **Crest fit** ([`crest_fit`]): the crest position and height from the surface bins, the
//!   vertex of a least-squares parabola `e(s) = c0 + c1 s + c2 s^2` through the bins near the
//!   highest one, recentred until it stops moving.
//! * **Celerity fit** ([`celerity_fit`]): the least-squares slope `dx_crest/dt` of the crest
//!   track in a window of crest positions.
//!
//! The connected fluid and the surface bins serve the solitary-wall, solitary-slope and
//! landslide cases and the probes of [`crate::casefile`]; the crest and celerity fits serve the
//! solitary-wall tank and flume. `solitary_wall` re-exports all four.

use mps_core::math::{Real, Vec2};
use mps_core::{ParticleKind, Simulation};

/// Surface elevation above still water (m) of the connected fluid ([`connected_fluid`]) in
/// `nb` bins of width `l0` from `x = 0`: the highest particle centre + `l0/2` - `depth` per bin
/// (NaN for an empty bin).
pub fn surface_bins(sim: &Simulation, ok: &[bool], nb: usize, depth: Real) -> Vec<Real> {
    let p = &sim.particles;
    let l0 = sim.params.l0;
    let mut top = vec![Real::NAN; nb];
    for i in (0..p.len()).filter(|&i| ok[i]) {
        let r = p.pos[i];
        let b = ((r.x / l0).floor().max(0.0) as usize).min(nb - 1);
        let t = r.y + 0.5 * l0 - depth;
        if !(top[b] >= t) {
            top[b] = t;
        }
    }
    top
}

/// Flood fill of the connected fluid (see the module doc). Returns a flag per particle.
///
/// The candidates of each particle are its pairs in the simulation's neighbour list when that
/// list holds every pair within the link length at the current positions
/// ([`mps_core::grid::Neighbours::complete_within`]); otherwise a cell grid of its own
/// ([`connected_fluid_by_grid`], the naive twin). The reached set is the connected component
/// of the seed either way, whatever the order of the candidates.
pub fn connected_fluid(sim: &Simulation) -> Vec<bool> {
    let (p, nb) = (&sim.particles, &sim.neighbours);
    if !nb.complete_within(&p.pos, 1.5 * sim.params.l0) {
        return connected_fluid_by_grid(sim);
    }
    flood_fill(sim, |i, visit| {
        nb.j[nb.range(i)].iter().for_each(|&j| visit(j as usize))
    })
}

/// [`connected_fluid`] with a cell grid of link length built from the positions.
pub fn connected_fluid_by_grid(sim: &Simulation) -> Vec<bool> {
    let p = &sim.particles;
    let link = 1.5 * sim.params.l0;
    let fluid: Vec<usize> = (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid)
        .collect();
    if fluid.is_empty() {
        return vec![false; p.len()];
    }
    let (mut x_lo, mut y_lo) = (Real::INFINITY, Real::INFINITY);
    let (mut x_hi, mut y_hi) = (Real::NEG_INFINITY, Real::NEG_INFINITY);
    for &i in &fluid {
        let r = p.pos[i];
        x_lo = x_lo.min(r.x);
        y_lo = y_lo.min(r.y);
        x_hi = x_hi.max(r.x);
        y_hi = y_hi.max(r.y);
    }
    let nx = ((x_hi - x_lo) / link).floor() as usize + 1;
    let ny = ((y_hi - y_lo) / link).floor() as usize + 1;
    let cell = |r: Vec2| {
        (
            ((r.x - x_lo) / link).floor() as usize,
            ((r.y - y_lo) / link).floor() as usize,
        )
    };
    let mut head = vec![usize::MAX; nx * ny];
    let mut next = vec![usize::MAX; p.len()];
    for &i in &fluid {
        let (cx, cy) = cell(p.pos[i]);
        next[i] = head[cy * nx + cx];
        head[cy * nx + cx] = i;
    }
    flood_fill(sim, |i, visit| {
        let (cx, cy) = cell(p.pos[i]);
        for gy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
            for gx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                let mut j = head[gy * nx + gx];
                while j != usize::MAX {
                    visit(j);
                    j = next[j];
                }
            }
        }
    })
}

/// The flood fill of [`connected_fluid`] from its seed (the lowest eligible fluid particle,
/// the first by index on a tie); `candidates(i, visit)` calls `visit(j)` for a superset of the
/// particles within the link length of `i`, in any order (the reached set does not depend on
/// it).
fn flood_fill(sim: &Simulation, candidates: impl Fn(usize, &mut dyn FnMut(usize))) -> Vec<bool> {
    let p = &sim.particles;
    let link = 1.5 * sim.params.l0;
    let n0 = sim.reference.number_density.n0;
    let eligible =
        |i: usize| p.kind[i] == ParticleKind::Fluid && p.n.get(i).map_or(true, |&n| n >= 0.5 * n0);
    let mut ok = vec![false; p.len()];
    let seed = (0..p.len())
        .filter(|&i| eligible(i))
        .min_by(|&a, &b| p.pos[a].y.total_cmp(&p.pos[b].y).then(a.cmp(&b)));
    let Some(seed) = seed else { return ok };
    let mut stack = vec![seed];
    ok[seed] = true;
    while let Some(i) = stack.pop() {
        candidates(i, &mut |j| {
            if !ok[j] && eligible(j) && (p.pos[j] - p.pos[i]).norm() <= link {
                ok[j] = true;
                stack.push(j);
            }
        });
    }
    ok
}

/// Least-squares slope (m/s) of the crest position `xc` over time `time` in the celerity
/// window: from the first sample with `xc >= lo` to the last before the first with `xc > hi`
/// (m). Returns `(c, first, last)` (sample indices), or `None` with fewer than 6 samples.
pub fn celerity_fit(
    time: &[Real],
    xc: &[Real],
    lo: Real,
    hi: Real,
) -> Option<(Real, usize, usize)> {
    let a = xc.iter().position(|&x| x >= lo)?;
    let b = xc.iter().position(|&x| x > hi)?.checked_sub(1)?;
    if b <= a + 4 || b >= time.len() {
        return None;
    }
    let ts = &time[a..=b];
    let xs = &xc[a..=b];
    let n = ts.len() as Real;
    let tm = ts.iter().sum::<Real>() / n;
    let xm = xs.iter().sum::<Real>() / n;
    let sxy: Real = ts.iter().zip(xs).map(|(t, x)| (t - tm) * (x - xm)).sum();
    let sxx: Real = ts.iter().map(|t| (t - tm) * (t - tm)).sum();
    Some((sxy / sxx, a, b))
}

/// Solves the 3x3 system `m x = v` by Gaussian elimination with partial pivoting.
fn solve3(mut m: [[Real; 3]; 3], mut v: [Real; 3]) -> Option<[Real; 3]> {
    for c in 0..3 {
        let piv = (c..3).max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))?;
        if m[piv][c].abs() < 1e-300 {
            return None;
        }
        m.swap(c, piv);
        v.swap(c, piv);
        for r in c + 1..3 {
            let f = m[r][c] / m[c][c];
            for k in c..3 {
                m[r][k] -= f * m[c][k];
            }
            v[r] -= f * v[c];
        }
    }
    let mut x = [0.0; 3];
    for r in (0..3).rev() {
        let s: Real = (r + 1..3).map(|k| m[r][k] * x[k]).sum();
        x[r] = (v[r] - s) / m[r][r];
    }
    Some(x)
}

/// Least-squares parabola `e(s) = c0 + c1 s + c2 s^2` through the finite samples `top[b]` at
/// `x_b = (b + 1/2) l0` within `half_width` of `centre`; returns the vertex `(s, e)` relative
/// to `centre`, or `None` (fewer than 5 samples, not concave, vertex outside the window).
fn parabola_vertex(top: &[Real], l0: Real, centre: Real, half_width: Real) -> Option<(Real, Real)> {
    let mut m = [[0.0 as Real; 3]; 3];
    let mut v = [0.0 as Real; 3];
    let mut used = 0;
    for (b, &e) in top.iter().enumerate() {
        let x = (b as Real + 0.5) * l0;
        let s = x - centre;
        if e.is_finite() && s.abs() <= half_width {
            let phi = [1.0, s, s * s];
            for r in 0..3 {
                v[r] += phi[r] * e;
                for c in 0..3 {
                    m[r][c] += phi[r] * phi[c];
                }
            }
            used += 1;
        }
    }
    if used < 5 {
        return None;
    }
    let [c0, c1, c2] = solve3(m, v)?;
    let s = -c1 / (2.0 * c2);
    if !(c2 < 0.0 && s.abs() <= half_width) {
        return None;
    }
    Some((s, c0 + c1 * s + c2 * s * s))
}

/// Crest position and height `(x_crest, eta_crest)` (m) from the surface bins `top[b]`
/// (elevation above still water of bin `[b l0, (b+1) l0)`, NaN when empty: [`surface_bins`]).
///
/// Start: the highest bin whose centre lies left of `x_search` (m; `L - CREST_SEARCH_GAP` in
/// the wall tank of [`crate::solitary_wall`], so the water piled up at the wall by the reflected front is not the crest); then a
/// least-squares parabola through the bins within `half_width` of the estimate, recentred on
/// its vertex until it stops moving (a window off-centre on the stepped profile pulls the
/// vertex toward the window centre).
pub fn crest_fit(top: &[Real], l0: Real, half_width: Real, x_search: Real) -> (Real, Real) {
    let bmax = (0..top.len())
        .filter(|&b| top[b].is_finite() && (b as Real + 0.5) * l0 <= x_search)
        .max_by(|&a, &b| top[a].total_cmp(&top[b]).then(b.cmp(&a)));
    let Some(bm) = bmax else {
        return (Real::NAN, Real::NAN);
    };
    let (mut xc, mut emax) = ((bm as Real + 0.5) * l0, top[bm]);
    let mut centre = xc;
    for _ in 0..4 {
        let Some((s, e)) = parabola_vertex(top, l0, centre, half_width) else {
            break;
        };
        centre += s;
        xc = centre;
        emax = e;
        if s.abs() < 1e-3 * l0 {
            break;
        }
    }
    (xc, emax)
}
