//! The run-up power-law fit of the solitary-wave wall sweep (paper Eq. 32) and the
//! Camfield & Street (1969) reference loader.
//!
//! **Fit.** `R/h = a (H/h)^b` by ordinary least squares of `log(R/h) = log a + b log(H/h)`
//! (a straight line in log-log, as the paper's Fig. 4 suggests; errors are taken as
//! multiplicative). With `n` points, `s^2 = SSE/(n - 2)`, `se(b) = s / sqrt(Sxx)`,
//! `se(log a) = s sqrt(1/n + mean(log x)^2 / Sxx)`; the 95 % intervals are
//! `b +- t_{0.975, n-2} se(b)` and `exp(log a +- t se(log a))` (so the interval of `a` is
//! asymmetric about `a`). `R^2 = 1 - SSE/SST` in log space. The t quantile comes from the
//! regularised incomplete beta function (continued fraction, Numerical Recipes 6.4) and
//! bisection.
//!
//! **Reference data.** `reference-data/camfield_street_1969/runup.csv`, columns
//! `H_over_h,R_over_h,source`, when present; otherwise [`ReferenceError::Missing`], displayed
//! as "reference data missing" (see that directory's `SOURCE.md`).

use mps_cases::solitary_wall::{EQ32_A, EQ32_B, EQ32_SOURCE};
use mps_cases::Metric;
use std::path::Path;

/// A fitted power law `y = a x^b` with 95 % confidence intervals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerLawFit {
    /// Number of points.
    pub n: usize,
    /// Prefactor `a`.
    pub a: f64,
    /// Exponent `b`.
    pub b: f64,
    /// 95 % confidence interval of `a` (from the interval of `log a`).
    pub a_ci95: (f64, f64),
    /// 95 % confidence interval of `b`.
    pub b_ci95: (f64, f64),
    /// Coefficient of determination in log space.
    pub r2: f64,
    /// Residual standard deviation in log space.
    pub s_log: f64,
}

/// Errors of the fit and of the reference loader.
#[derive(thiserror::Error, Debug)]
pub enum FitError {
    /// Fewer than three usable points (n - 2 degrees of freedom are needed).
    #[error("power-law fit needs at least 3 points with x > 0 and y > 0, got {0}")]
    TooFewPoints(usize),
    /// All x equal.
    #[error("power-law fit: all H/h values are equal")]
    Degenerate,
}

/// Reference-data errors.
#[derive(thiserror::Error, Debug)]
pub enum ReferenceError {
    /// The CSV is not there.
    #[error("reference data missing ({0})")]
    Missing(String),
    /// The CSV is malformed.
    #[error("reference data malformed ({0})")]
    Malformed(String),
}

/// Natural log of the gamma function (Lanczos, g = 7, n = 9; ~1e-15 relative).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut s = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        s += c / (x + i as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

/// Continued fraction of the incomplete beta function (modified Lentz).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    let tiny = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < tiny {
        d = tiny;
    }
    d = 1.0 / d;
    let mut h = d;
    // One modified-Lentz update of the continued fraction: returns the factor for h.
    let lentz = |aa: f64, c: &mut f64, d: &mut f64| -> f64 {
        *d = 1.0 + aa * *d;
        if d.abs() < tiny {
            *d = tiny;
        }
        *c = 1.0 + aa / *c;
        if c.abs() < tiny {
            *c = tiny;
        }
        *d = 1.0 / *d;
        *d * *c
    };
    for m in 1..300 {
        let m = m as f64;
        let m2 = 2.0 * m;
        h *= lentz(m * (b - m) * x / ((qam + m2) * (a + m2)), &mut c, &mut d);
        let del = lentz(
            -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)),
            &mut c,
            &mut d,
        );
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// Regularised incomplete beta function `I_x(a, b)`.
fn inc_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_cf(a, b, x) / a
    } else {
        1.0 - ln_front.exp() * beta_cf(b, a, 1.0 - x) / b
    }
}

/// Student-t CDF with `nu` degrees of freedom.
pub fn t_cdf(t: f64, nu: f64) -> f64 {
    let x = nu / (nu + t * t);
    let tail = 0.5 * inc_beta(0.5 * nu, 0.5, x);
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// Student-t quantile `t_p` with `nu` degrees of freedom (`0.5 < p < 1`), by bisection.
pub fn t_quantile(p: f64, nu: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    while t_cdf(hi, nu) < p {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_cdf(mid, nu) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Least-squares fit of `log y = log a + b log x` (see the module doc). Points with
/// `x <= 0`, `y <= 0` or non-finite values are skipped.
pub fn fit_power_law(x: &[f64], y: &[f64]) -> Result<PowerLawFit, FitError> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(x, y)| x.is_finite() && y.is_finite() && **x > 0.0 && **y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = pts.len();
    if n < 3 {
        return Err(FitError::TooFewPoints(n));
    }
    let nf = n as f64;
    let xm = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let ym = pts.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = pts.iter().map(|p| (p.0 - xm).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - xm) * (p.1 - ym)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - ym).powi(2)).sum();
    if sxx <= 1e-300 {
        return Err(FitError::Degenerate);
    }
    let b = sxy / sxx;
    let la = ym - b * xm;
    let sse: f64 = pts.iter().map(|p| (p.1 - la - b * p.0).powi(2)).sum();
    let s2 = sse / (nf - 2.0);
    let se_b = (s2 / sxx).sqrt();
    let se_la = (s2 * (1.0 / nf + xm * xm / sxx)).sqrt();
    let t = t_quantile(0.975, nf - 2.0);
    let r2 = if syy > 0.0 { 1.0 - sse / syy } else { 1.0 };
    Ok(PowerLawFit {
        n,
        a: la.exp(),
        b,
        a_ci95: ((la - t * se_la).exp(), (la + t * se_la).exp()),
        b_ci95: (b - t * se_b, b + t * se_b),
        r2,
        s_log: s2.sqrt(),
    })
}

/// Parses `name[H/h=0.40]` into `0.40` when `name` matches.
pub fn parse_key(metric: &str, name: &str) -> Option<f64> {
    metric
        .strip_prefix(name)?
        .strip_prefix("[H/h=")?
        .strip_suffix(']')?
        .parse()
        .ok()
}

/// The `(H/h, R/h)` points of the `R_over_h[H/h=..]` metrics, sorted by H/h.
pub fn runup_points(metrics: &[Metric]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = metrics
        .iter()
        .filter_map(|m| parse_key(&m.metric, "R_over_h").map(|hh| (hh, m.value)))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// The sweep-level fit metrics (`fit_a`, `fit_b`, their CIs, `fit_r2`, `fit_n`), or nothing
/// when the metrics hold fewer than 3 usable `R_over_h[H/h=..]` points.
pub fn fit_metrics(metrics: &[Metric]) -> Vec<Metric> {
    let pts = runup_points(metrics);
    let (x, y): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
    let Ok(f) = fit_power_law(&x, &y) else {
        return Vec::new();
    };
    let src = "OLS of log(R/h) = log a + b log(H/h) over the sweep, 95 % t intervals (n-2 dof)";
    vec![
        Metric::against("fit_a", f.a, EQ32_A, "1", EQ32_SOURCE),
        Metric::against("fit_b", f.b, EQ32_B, "1", EQ32_SOURCE),
        Metric::plain("fit_a_ci95_low", f.a_ci95.0, "1", src),
        Metric::plain("fit_a_ci95_high", f.a_ci95.1, "1", src),
        Metric::plain("fit_b_ci95_low", f.b_ci95.0, "1", src),
        Metric::plain("fit_b_ci95_high", f.b_ci95.1, "1", src),
        Metric::plain("fit_r2", f.r2, "1", src),
        Metric::plain("fit_n", f.n as f64, "1", src),
    ]
}

/// One measured point of a reference run-up data set.
#[derive(Clone, Debug, PartialEq)]
pub struct RunupPoint {
    /// Wave height over depth.
    pub h_over_h: f64,
    /// Run-up over depth.
    pub r_over_h: f64,
    /// Provenance of the row.
    pub source: String,
}

/// Reads `dir/runup.csv` (columns `H_over_h,R_over_h,source`).
pub fn load_runup_reference(dir: &Path) -> Result<Vec<RunupPoint>, ReferenceError> {
    let path = dir.join("runup.csv");
    if !path.is_file() {
        return Err(ReferenceError::Missing(path.display().to_string()));
    }
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(&path)
        .map_err(|e| ReferenceError::Malformed(format!("{}: {e}", path.display())))?;
    let hdr = rd
        .headers()
        .map_err(|e| ReferenceError::Malformed(e.to_string()))?
        .clone();
    let col = |name: &str| {
        hdr.iter()
            .position(|h| h == name)
            .ok_or_else(|| ReferenceError::Malformed(format!("column {name} missing")))
    };
    let (ch, cr, cs) = (col("H_over_h")?, col("R_over_h")?, col("source")?);
    let mut out = Vec::new();
    for (k, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| ReferenceError::Malformed(e.to_string()))?;
        let num = |c: usize| -> Result<f64, ReferenceError> {
            rec.get(c)
                .unwrap_or("")
                .parse()
                .map_err(|e| ReferenceError::Malformed(format!("row {}: {e}", k + 2)))
        };
        out.push(RunupPoint {
            h_over_h: num(ch)?,
            r_over_h: num(cr)?,
            source: rec.get(cs).unwrap_or("").to_string(),
        });
    }
    if out.is_empty() {
        return Err(ReferenceError::Malformed(format!(
            "{}: no rows",
            path.display()
        )));
    }
    Ok(out)
}

/// The fit table: ours (with CI) beside the paper's Eq. 32.
pub fn fit_table(f: &PowerLawFit) -> String {
    format!(
        "{:<6} {:>10} {:>24} {:>10}\n\
         {:<6} {:>10.4} {:>24} {:>10.3}\n\
         {:<6} {:>10.4} {:>24} {:>10.3}\n\
         {:<6} {:>10.4} {:>24} {:>10}\n\
         (n = {}, OLS in log-log, 95 % t intervals with {} dof; paper = Eq. 32, its own MPS fit)\n",
        "param",
        "fit",
        "95 % CI",
        "paper",
        "a",
        f.a,
        format!("[{:.4}, {:.4}]", f.a_ci95.0, f.a_ci95.1),
        EQ32_A,
        "b",
        f.b,
        format!("[{:.4}, {:.4}]", f.b_ci95.0, f.b_ci95.1),
        EQ32_B,
        "R^2",
        f.r2,
        "",
        "",
        f.n,
        f.n - 2
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_tables() {
        // Two-sided 95 % critical values.
        for (nu, t) in [(1.0, 12.7062), (2.0, 4.3027), (5.0, 2.5706), (30.0, 2.0423)] {
            let q = t_quantile(0.975, nu);
            assert!((q - t).abs() < 1e-3, "nu {nu}: {q} vs {t}");
        }
    }

    #[test]
    fn exact_power_law_is_recovered() {
        let x: Vec<f64> = (0..7).map(|i| 0.30 + 0.05 * i as f64).collect();
        let y: Vec<f64> = x.iter().map(|x| 2.862 * x.powf(1.230)).collect();
        let f = fit_power_law(&x, &y).expect("fit");
        assert!((f.a - 2.862).abs() < 1e-12 && (f.b - 1.230).abs() < 1e-12);
        assert!((f.r2 - 1.0).abs() < 1e-12);
        assert!((f.a_ci95.1 - f.a_ci95.0).abs() < 1e-9);
    }

    /// xorshift64* uniform in (0, 1) and Box-Muller normals: a deterministic noise source.
    fn normals(seed: u64, n: usize) -> Vec<f64> {
        let mut s = seed;
        let mut u = || {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            ((s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let (a, b) = (u(), u());
                (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
            })
            .collect()
    }

    #[test]
    fn noisy_data_ci_contains_the_truth_at_about_95_percent() {
        let x: Vec<f64> = (0..7).map(|i| 0.30 + 0.05 * i as f64).collect();
        let trials = 400;
        let (mut a_in, mut b_in) = (0, 0);
        for k in 0..trials {
            let e = normals(0x9E37_79B9_7F4A_7C15 ^ (k as u64 + 1), x.len());
            let y: Vec<f64> = x
                .iter()
                .zip(&e)
                .map(|(x, e)| 2.862 * x.powf(1.230) * (0.03 * e).exp())
                .collect();
            let f = fit_power_law(&x, &y).expect("fit");
            if k == 0 {
                // One realisation: the truth inside, an interval of sensible width.
                assert!(f.a_ci95.0 < 2.862 && 2.862 < f.a_ci95.1, "{f:?}");
                assert!(f.b_ci95.0 < 1.230 && 1.230 < f.b_ci95.1, "{f:?}");
            }
            a_in += (f.a_ci95.0 < 2.862 && 2.862 < f.a_ci95.1) as usize;
            b_in += (f.b_ci95.0 < 1.230 && 1.230 < f.b_ci95.1) as usize;
        }
        // Coverage 95 %; with 400 trials the binomial sd is 1.1 %.
        for (name, c) in [("a", a_in), ("b", b_in)] {
            let r = c as f64 / trials as f64;
            assert!((0.91..=0.99).contains(&r), "coverage of {name}: {r}");
        }
    }

    #[test]
    fn too_few_points_is_an_error() {
        assert!(fit_power_law(&[0.3, 0.4], &[0.6, 0.9]).is_err());
        assert!(fit_power_law(&[0.3, 0.3, 0.3], &[0.6, 0.7, 0.8]).is_err());
    }

    #[test]
    fn fit_metrics_read_the_keyed_runup_rows() {
        let ms: Vec<Metric> = [0.3, 0.4, 0.5, 0.6]
            .iter()
            .map(|&hh: &f64| {
                Metric::plain(
                    &format!("R_over_h[H/h={hh:.2}]"),
                    2.0 * hh.powf(1.5),
                    "1",
                    "t",
                )
            })
            .chain([Metric::plain("R_over_h_2layers[H/h=0.40]", 9.0, "1", "t")])
            .collect();
        let f = fit_metrics(&ms);
        let get = |n: &str| f.iter().find(|m| m.metric == n).expect(n).value;
        assert!((get("fit_a") - 2.0).abs() < 1e-12 && (get("fit_b") - 1.5).abs() < 1e-12);
        assert_eq!(get("fit_n"), 4.0);
        assert!(fit_metrics(&ms[..2]).is_empty());
    }

    #[test]
    fn reference_loader_reads_a_csv_or_reports_missing() {
        let dir = std::env::temp_dir().join(format!("mps-fit-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("tmp dir");
        let e = load_runup_reference(&dir).expect_err("missing");
        assert!(e.to_string().starts_with("reference data missing"), "{e}");
        std::fs::write(
            dir.join("runup.csv"),
            "H_over_h,R_over_h,source\n0.30,0.68,synthetic row 1\n0.45, 1.10 ,\"synthetic, row 2\"\n",
        )
        .expect("write");
        let pts = load_runup_reference(&dir).expect("load");
        assert_eq!(pts.len(), 2);
        assert_eq!(pts[1].h_over_h, 0.45);
        assert_eq!(pts[1].r_over_h, 1.10);
        assert_eq!(pts[1].source, "synthetic, row 2");
        std::fs::write(dir.join("runup.csv"), "H_over_h,source\n0.3,x\n").expect("write");
        assert!(matches!(
            load_runup_reference(&dir),
            Err(ReferenceError::Malformed(_))
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
