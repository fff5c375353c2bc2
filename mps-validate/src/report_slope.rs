//! The report's section on the solitary wave on the 45-degree slope (paper section 5.3,
//! Figs. 8-10): Fig. 8 (run-up against depth, Mueller's Eq. 33 with Eq. 34's L), Fig. 9
//! (toe pressure), Fig. 10 (velocity snapshots) and the slope table.

use crate::doc::{Block, Doc};
use crate::output::MetricRow;
use crate::plots::{closure_color, xy_plot, Series};
use crate::report::{fluid_pressure_profile, table, velocity_figure, RunKey};
use anyhow::Result;
use mps_cases::RunOutput;
use mps_core::ClosureSpec;
use plotters::style::RGBColor;
use std::path::Path;

const SLOPE_DEPTHS: [f64; 6] = [0.5, 0.6, 0.7, 0.8, 0.9, 1.0];

pub(crate) fn slope_figures(
    out: &Path,
    runs: &[(RunKey, RunOutput)],
    rows: &[MetricRow],
) -> Result<()> {
    let mut fig8 = Vec::new();
    let mut mueller = Vec::new();
    for (k, _) in runs.iter().filter(|(k, _)| k.case == "solitary-slope") {
        let mut pts = Vec::new();
        for h in SLOPE_DEPTHS {
            let name = format!("slope_runup_R_over_h[h={h:.2}]");
            if let Some(r) = rows.iter().find(|r| {
                r.case == "solitary-slope"
                    && r.closure == k.closure.slug()
                    && r.metric.metric == name
            }) {
                pts.push((h, r.metric.value));
                if k.closure == ClosureSpec::None {
                    if let Some(m) = r.metric.reference {
                        mueller.push((h, m));
                    }
                }
            }
        }
        fig8.push(Series::markers(
            &format!("MPS, {}", k.closure.slug()),
            closure_color(k.closure.slug()),
            pts,
        ));
    }
    if !mueller.is_empty() {
        fig8.push(Series::reference("Mueller Eq. 33 (L from Eq. 34)", mueller));
        use mps_cases::solitary_slope::{potential_flow_exact_r_over_h, WAVE_HEIGHT};
        let pf: Vec<(f64, f64)> = SLOPE_DEPTHS
            .iter()
            .filter_map(|&h| potential_flow_exact_r_over_h(h, WAVE_HEIGHT).map(|r| (h, r)))
            .collect();
        fig8.push(Series::line(
            "potential flow, exact wave (inviscid)",
            RGBColor(120, 120, 120),
            pf,
        ));
    }
    if !fig8.is_empty() {
        xy_plot(
            &out.join("fig8_runup_slope.svg"),
            "Fig. 8: run-up on the 45-degree slope, H = 0.2 m",
            "h [m]",
            "R/h [-]",
            &fig8,
        )?;
    }
    let mut fig9 = Vec::new();
    for (k, o) in runs.iter().filter(|(k, _)| k.case == "solitary-slope") {
        if let Some(t) = table(o, "toe_profile_h0.50") {
            let pts = fluid_pressure_profile(t);
            fig9.push(Series::markers(
                k.closure.slug(),
                closure_color(k.closure.slug()),
                pts,
            ));
        }
    }
    if let Some(eta) = rows
        .iter()
        .find(|r| r.case == "solitary-slope" && r.closure == "none" && r.metric.metric == "toe_eta")
        .map(|r| r.metric.value)
    {
        // Eq. 35 with Kp = 1: P = rho g (eta - z), z measured from the still water level.
        let (h, rg) = (0.5, 1000.0 * 9.81);
        fig9.push(Series::reference(
            "Eq. 35, Kp = 1, simulated eta",
            vec![(0.0, h + eta), (rg * (h + eta), 0.0)],
        ));
    }
    if !fig9.is_empty() {
        xy_plot(
            &out.join("fig9_toe_pressure.svg"),
            "Fig. 9: pressure at the slope toe, h = 0.5 m (H/h = 0.4), t = 0.5 s",
            "p [Pa]",
            "y [m]",
            &fig9,
        )?;
    }
    if let Some((_, o)) = runs
        .iter()
        .find(|(k, _)| k.case == "solitary-slope" && k.closure.slug() == "k-epsilon")
    {
        for t in ["0.40", "1.00"] {
            if let Some(tab) = table(o, &format!("snapshot_t{t}_h0.50")) {
                velocity_figure(
                    &out.join(format!("fig10_slope_velocity_t{t}.svg")),
                    &format!("Fig. 10: velocity, h = 0.5 m, t = {t} s (k-epsilon)"),
                    tab,
                )?;
            }
        }
    }
    Ok(())
}

pub(crate) fn slope_section(d: &mut Doc, rows: &[MetricRow]) {
    d.push(Block::Heading(
        2,
        "Solitary-wave run-up on a 45-degree slope (paper section 5.3, Figs. 7-10, Eqs. 33-35)"
            .into(),
    ));
    d.push(Block::Para(
        "Channel 3 m, lattice staircase slope (toe at 3 m - l0/2), H = 0.2 m, h = 0.5-1.0 m, l0 = 1/30 m. Run-up against \
         Mueller's formula (Eq. 33, slope angle in radians, L from Eq. 34); toe pressure at t = 0.5 s for h = 0.5 m against \
         Eq. 35 with Kp = 1 (the shallow-water limit of linear theory) and the simulated eta at the toe. The paper reports \
         run-up errors of 5.5% (constant), 10% (mixing length), 3% (k-epsilon) and toe-pressure mean errors of 45%, 21%, 4%. \
         For these waves Eq. 33 with Eq. 34's L lies below the vertical-wall run-up (at 90 degrees it gives 0.55 h at \
         H/h = 0.4, below the linear 2H = 0.8 h and Eq. 32's 0.93 h), so it is not a reachable target for a solver that \
         reproduces the wall case; metrics.csv also scores R against Synolakis (1987), against Eq. 33 with twice \
         Eq. 34's L (Eq. 34 is the half-length holding 95% of the area) and against Eq. 32 at the same H/h \
         (mps-cases/src/solitary_slope/). The last row is not a simulation of this case: it is the inviscid \
         run-up of the exact solitary wave of the same H on the same slope (fully nonlinear potential flow, \
         converged to 5e-4 in R/h; section \"Verification: the exact solitary wave on the 45-degree slope\" \
         below), scored against Eq. 33 like the closures. It lies far above Eq. 33 too, so the gap is the \
         formula's for these waves, not the MPS's; metrics.csv scores every closure against it as \
         slope_runup_R_over_h_potential_flow_exact_ref (docs/slope-runup-potential-flow.md)."
            .into(),
    ));
    let mut header = vec!["closure".to_string()];
    header.extend(SLOPE_DEPTHS.iter().map(|h| format!("R err h={h:.1}")));
    header.extend(
        [
            "toe_pressure_mean_rel_error",
            "paper run-up err",
            "paper toe err",
        ]
        .map(String::from),
    );
    let paper = |c: &str| match c {
        "constant" => ("5.5%", "45%"),
        "mixing-length" => ("10%", "21%"),
        "k-epsilon" => ("3%", "4%"),
        _ => ("-", "-"),
    };
    let body = ["none", "constant", "mixing-length", "k-epsilon"]
        .iter()
        .map(|cl| {
            let get = |m: &str| {
                rows.iter()
                    .find(|r| {
                        r.case == "solitary-slope" && r.closure == *cl && r.metric.metric == m
                    })
                    .map(|r| r.metric.value)
            };
            let mut row = vec![cl.to_string()];
            for h in SLOPE_DEPTHS {
                row.push(
                    get(&format!("slope_runup_rel_error[h={h:.2}]"))
                        .map(|e| format!("{:+.1}%", 100.0 * e))
                        .unwrap_or_else(|| "-".into()),
                );
            }
            row.push(
                get("toe_pressure_mean_rel_error")
                    .map(|e| format!("{:+.1}%", 100.0 * e))
                    .unwrap_or_else(|| "-".into()),
            );
            let (a, b) = paper(cl);
            row.push(a.into());
            row.push(b.into());
            row
        })
        .collect::<Vec<_>>();
    let mut body = body;
    // The inviscid yardstick: the exact wave's potential-flow run-up against the same Eq. 33.
    let mut pf = vec!["potential flow, exact wave (not MPS)".to_string()];
    for h in SLOPE_DEPTHS {
        use mps_cases::solitary_slope::{
            mueller_r_over_h, potential_flow_exact_r_over_h, WAVE_HEIGHT,
        };
        pf.push(
            potential_flow_exact_r_over_h(h, WAVE_HEIGHT)
                .map(|r| {
                    let m = mueller_r_over_h(h, WAVE_HEIGHT, std::f64::consts::FRAC_PI_4);
                    format!("{:+.1}%", 100.0 * (r / m - 1.0))
                })
                .unwrap_or_else(|| "-".into()),
        );
    }
    pf.extend(["-", "-", "-"].map(String::from));
    body.push(pf);
    d.push(Block::Table(header, body));
    d.push(Block::Figure(
        "fig8_runup_slope.svg".into(),
        "Fig. 8: R/h against h for every closure, with Mueller's Eq. 33".into(),
    ));
    d.push(Block::Figure(
        "fig9_toe_pressure.svg".into(),
        "Fig. 9: pressure at the toe, t = 0.5 s, every closure, with Eq. 35".into(),
    ));
    for t in ["0.40", "1.00"] {
        d.push(Block::Figure(
            format!("fig10_slope_velocity_t{t}.svg"),
            format!("Fig. 10: velocity vectors before/after run-up, t = {t} s"),
        ));
    }
}
