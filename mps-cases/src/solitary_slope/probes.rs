//! The probes of the solitary-slope case (see the parent module's doc for what they
//! measure): [`SlopeProbe`] (run-up on the slope and the surface at the toe, every step),
//! [`SlopeHydrostatics`] (the still-water check over the slope) and [`NoStops`].

use super::*;

/// Run-up on the slope and the surface at the toe: table `runup` with t [s], z_contact [m],
/// z_contact_2 [m] (see the module doc) and eta_toe [m] (highest connected centre of the toe
/// column minus h, NaN if the column is empty).
pub struct SlopeProbe {
    channel: SlopeChannel,
    l0: Real,
    depth: Real,
    table: ProbeTable,
}

impl SlopeProbe {
    /// A probe for the channel `channel` at spacing `l0` (m), still depth `depth` (m).
    pub fn new(channel: SlopeChannel, l0: Real, depth: Real) -> Self {
        Self {
            channel,
            l0,
            depth,
            table: ProbeTable::new(
                "runup",
                &[
                    ("t", "s"),
                    ("z_contact", "m"),
                    ("z_contact_2", "m"),
                    ("eta_toe", "m"),
                ],
            ),
        }
    }

    /// Measures a state (also the initial one). Returns `[t, z_contact, z_contact_2,
    /// y_toe]` with `y_toe` the highest connected centre of the toe column (m, not minus h).
    pub fn measure(sim: &Simulation, channel: &SlopeChannel) -> [Real; 4] {
        let p = &sim.particles;
        let l0 = sim.params.l0;
        let x_toe = channel.x_toe(l0);
        let ok = connected_fluid(sim);
        let s2 = (2.0 as Real).sqrt();
        // (index, normal distance q, tangential coordinate s) of the connected fluid over the
        // slope within 2.5 l0 of it.
        let band: Vec<(usize, Real, Real)> = (0..p.len())
            .filter(|&i| ok[i] && p.pos[i].x > x_toe)
            .map(|i| {
                let r = p.pos[i];
                (i, channel.slope_distance(r, l0), (r.x + r.y) / s2)
            })
            .filter(|&(_, q, _)| q <= (CONTACT_BAND + 1.0) * l0)
            .collect();
        let (mut z1, mut z2) = (Real::NAN, Real::NAN);
        for &(i, q, s) in &band {
            if q > CONTACT_BAND * l0 {
                continue;
            }
            let z = p.pos[i].y + 0.5 * l0;
            if !(z1 >= z) {
                z1 = z;
            }
            let second = band
                .iter()
                .any(|&(j, qj, sj)| j != i && qj - q > 0.5 * l0 && (sj - s).abs() <= 0.75 * l0);
            if second && !(z2 >= z) {
                z2 = z;
            }
        }
        let mut y_toe = Real::NAN;
        for i in 0..p.len() {
            if ok[i] && (p.pos[i].x - x_toe).abs() < 0.5 * l0 && !(y_toe >= p.pos[i].y) {
                y_toe = p.pos[i].y;
            }
        }
        [sim.t, z1, z2, y_toe]
    }
}

impl Probe for SlopeProbe {
    fn sample(&mut self, sim: &Simulation) {
        debug_assert!((sim.params.l0 - self.l0).abs() < 1e-12);
        let [t, z1, z2, y_toe] = Self::measure(sim, &self.channel);
        self.table.rows.push(vec![t, z1, z2, y_toe - self.depth]);
    }
    crate::probes::single_table_state!();
}

/// A probe with its stop times removed: it samples at the first regular step at or after
/// them (see the module doc on shortened steps).
pub struct NoStops<P: Probe>(pub P);

impl<P: Probe> Probe for NoStops<P> {
    fn sample(&mut self, sim: &Simulation) {
        self.0.sample(sim)
    }
    fn finish(self: Box<Self>) -> Vec<ProbeTable> {
        Box::new(self.0).finish()
    }
    fn save_state(&self, w: &mut Encoder) {
        self.0.save_state(w)
    }
    fn load_state(&mut self, r: &mut Decoder) -> Result<(), DecodeError> {
        self.0.load_state(r)
    }
}

/// Still water over the slope: the last regular sample (steps shortened to land on the end
/// time are skipped) of the slope-wall particles and of the fluid particles within 1.5 l0 of
/// the slope, below `y_s - l0` (`y_s` = the initial highest fluid
/// centre): table `slope_hydrostatics` with t, x, y, kind (0 fluid, 1 wall), p and
/// `p_rel_error = (p - rho g (y_s - y))/(rho g (y_s + l0/2))`.
pub struct SlopeHydrostatics {
    channel: SlopeChannel,
    l0: Real,
    y_s: Option<Real>,
    table: ProbeTable,
    band_speed: ProbeTable,
}

impl SlopeHydrostatics {
    /// The probe for `channel` at spacing `l0` (m).
    pub fn new(channel: SlopeChannel, l0: Real) -> Self {
        Self {
            channel,
            l0,
            y_s: None,
            table: ProbeTable::new(
                "slope_hydrostatics",
                &[
                    ("t", "s"),
                    ("x", "m"),
                    ("y", "m"),
                    ("kind", "0=fluid,1=wall"),
                    ("p", "Pa"),
                    ("p_rel_error", "1"),
                ],
            ),
            band_speed: ProbeTable::new("slope_band_speed", &[("t", "s"), ("max_speed", "m/s")]),
        }
    }
}

impl Probe for SlopeHydrostatics {
    fn sample(&mut self, sim: &Simulation) {
        let p = &sim.particles;
        let l0 = self.l0;
        let y_s = *self.y_s.get_or_insert_with(|| {
            (0..p.len())
                .filter(|&i| p.kind[i] == ParticleKind::Fluid)
                .map(|i| p.pos[i].y)
                .fold(Real::NEG_INFINITY, Real::max)
        });
        let rho_g = sim.params.rho * -sim.params.gravity.y;
        let x_toe = self.channel.x_toe(l0);
        if sim.steps > 0 && sim.last.dt_limit == DtLimit::Output {
            // A step shortened to land on the end time has a wrong PPE pressure (module doc).
            return;
        }
        self.table.rows.clear();
        let mut band_max: Real = 0.0;
        for i in 0..p.len() {
            if p.kind[i] == ParticleKind::Fluid
                && p.pos[i].x > x_toe
                && self.channel.slope_distance(p.pos[i], l0) <= 3.0 * l0
            {
                band_max = band_max.max(p.vel[i].norm());
            }
            let r = p.pos[i];
            let q = self.channel.slope_distance(r, l0);
            let keep = match p.kind[i] {
                ParticleKind::Wall => r.x > x_toe + l0 && q < 0.0,
                ParticleKind::Fluid => r.x > x_toe && q <= CONTACT_BAND * l0,
                _ => false,
            };
            if keep && r.y < y_s - l0 {
                let p_ref = rho_g * (y_s - r.y);
                let k = if p.kind[i] == ParticleKind::Fluid {
                    0.0
                } else {
                    1.0
                };
                self.table.rows.push(vec![
                    sim.t,
                    r.x,
                    r.y,
                    k,
                    p.pressure[i],
                    (p.pressure[i] - p_ref) / (rho_g * (y_s + 0.5 * l0)),
                ]);
            }
        }
        self.band_speed.rows.push(vec![sim.t, band_max]);
    }
    fn finish(self: Box<Self>) -> Vec<ProbeTable> {
        vec![self.table, self.band_speed]
    }
    fn save_state(&self, w: &mut Encoder) {
        w.opt_f64(self.y_s);
        self.table.encode(w);
        self.band_speed.encode(w);
    }
    fn load_state(&mut self, r: &mut Decoder) -> Result<(), DecodeError> {
        self.y_s = r.opt_f64()?;
        self.table.restore(r)?;
        self.band_speed.restore(r)
    }
}
