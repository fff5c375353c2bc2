//! Probes: quantities sampled from a running simulation and returned as tables.
//!
//! A probe never changes the simulation. Each probe produces one [`ProbeTable`] whose columns
//! carry their unit; the harness writes it as `probes/<name>.csv`.
//!
//! Checkpoints: every probe saves what it has accumulated ([`Probe::save_state`]) and a probe
//! freshly built for the same scene restores it ([`Probe::load_state`]), so that a restarted
//! run writes the same tables as an uninterrupted one. Both methods are required: a new probe
//! cannot silently break restarts.

use mps_core::io::checkpoint::{DecodeError, Decoder, Encoder};
use mps_core::math::Real;
use mps_core::{ParticleKind, Simulation};

/// The `finish`, `save_state` and `load_state` of a [`Probe`] whose whole state is its
/// tables (written inside the `impl Probe` block):
/// * `single_table_state!()`: the one table in the field `table`;
/// * `single_table_state!(next_time)`: that table and the next sample time `next: Real`;
/// * `single_table_state!(timed_tables)`: the tables in `tables: Vec<ProbeTable>` and the
///   index `next: usize` of the next sample time.
macro_rules! single_table_state {
    () => {
        fn finish(self: Box<Self>) -> Vec<$crate::probes::ProbeTable> {
            vec![self.table]
        }
        fn save_state(&self, w: &mut mps_core::io::checkpoint::Encoder) {
            self.table.encode(w);
        }
        fn load_state(
            &mut self,
            r: &mut mps_core::io::checkpoint::Decoder,
        ) -> Result<(), mps_core::io::checkpoint::DecodeError> {
            self.table.restore(r)
        }
    };
    (next_time) => {
        fn finish(self: Box<Self>) -> Vec<$crate::probes::ProbeTable> {
            vec![self.table]
        }
        fn save_state(&self, w: &mut mps_core::io::checkpoint::Encoder) {
            w.f64(self.next);
            self.table.encode(w);
        }
        fn load_state(
            &mut self,
            r: &mut mps_core::io::checkpoint::Decoder,
        ) -> Result<(), mps_core::io::checkpoint::DecodeError> {
            self.next = r.f64()?;
            self.table.restore(r)
        }
    };
    (timed_tables) => {
        fn finish(self: Box<Self>) -> Vec<$crate::probes::ProbeTable> {
            self.tables
        }
        fn save_state(&self, w: &mut mps_core::io::checkpoint::Encoder) {
            w.u64(self.next as u64);
            $crate::probes::encode_tables(w, &self.tables);
        }
        fn load_state(
            &mut self,
            r: &mut mps_core::io::checkpoint::Decoder,
        ) -> Result<(), mps_core::io::checkpoint::DecodeError> {
            self.next = r.u64()? as usize;
            self.tables = $crate::probes::decode_tables(r)?;
            Ok(())
        }
    };
}
pub(crate) use single_table_state;

/// A named table of samples with units in the header.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ProbeTable {
    /// File stem, e.g. `bed_pressure`.
    pub name: String,
    /// Column names with units, e.g. `("t", "s")`.
    pub columns: Vec<(String, String)>,
    /// Rows of values, one per sample.
    pub rows: Vec<Vec<Real>>,
}

impl ProbeTable {
    /// An empty table.
    pub fn new(name: &str, columns: &[(&str, &str)]) -> Self {
        Self {
            name: name.into(),
            columns: columns
                .iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect(),
            rows: Vec::new(),
        }
    }

    /// Values of one column.
    pub fn column(&self, name: &str) -> Option<Vec<Real>> {
        let k = self.columns.iter().position(|c| c.0 == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// Appends the table (name, columns, rows) to a checkpoint section.
    pub fn encode(&self, w: &mut Encoder) {
        w.str(&self.name);
        w.u64(self.columns.len() as u64);
        for (n, u) in &self.columns {
            w.str(n);
            w.str(u);
        }
        w.u64(self.rows.len() as u64);
        for r in &self.rows {
            w.f64s(r);
        }
    }

    /// Reads a table written by [`ProbeTable::encode`].
    pub fn decode(r: &mut Decoder) -> Result<Self, DecodeError> {
        let name = r.str()?;
        let nc = r.len(16)?;
        let columns = (0..nc)
            .map(|_| Ok((r.str()?, r.str()?)))
            .collect::<Result<Vec<_>, DecodeError>>()?;
        let nr = r.len(8)?;
        let rows = (0..nr).map(|_| r.f64s()).collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            name,
            columns,
            rows,
        })
    }

    /// Replaces the rows with those of an encoded table, which must have this table's name
    /// and columns (it was saved by the same probe).
    pub fn restore(&mut self, r: &mut Decoder) -> Result<(), DecodeError> {
        let t = Self::decode(r)?;
        if t.name != self.name || t.columns != self.columns {
            return Err(r.error(format!(
                "probe table '{}' does not match the saved table '{}'",
                self.name, t.name
            )));
        }
        self.rows = t.rows;
        Ok(())
    }

    /// CSV header: `t [s],p [Pa]`.
    pub fn header(&self) -> Vec<String> {
        self.columns
            .iter()
            .map(|(n, u)| format!("{n} [{u}]"))
            .collect()
    }
}

/// A probe sampled after every step.
pub trait Probe: Send {
    /// Times (s) at which the run must land exactly (e.g. a profile time).
    fn stop_times(&self) -> Vec<Real> {
        Vec::new()
    }
    /// Records a sample of the current state.
    fn sample(&mut self, sim: &Simulation);
    /// The finished table(s).
    fn finish(self: Box<Self>) -> Vec<ProbeTable>;
    /// Writes everything the probe has accumulated (tables, counters, lazily chosen
    /// particles) to a checkpoint section.
    fn save_state(&self, w: &mut Encoder);
    /// Restores what [`Probe::save_state`] wrote, into a probe freshly built for the same
    /// scene.
    fn load_state(&mut self, r: &mut Decoder) -> Result<(), DecodeError>;
}

/// Encodes a list of tables (probes with one table per sample time).
pub fn encode_tables(w: &mut Encoder, tables: &[ProbeTable]) {
    w.u64(tables.len() as u64);
    tables.iter().for_each(|t| t.encode(w));
}

/// Decodes what [`encode_tables`] wrote.
pub fn decode_tables(r: &mut Decoder) -> Result<Vec<ProbeTable>, DecodeError> {
    let n = r.len(8)?;
    (0..n).map(|_| ProbeTable::decode(r)).collect()
}

/// Encodes an optional index.
pub fn encode_opt_index(w: &mut Encoder, v: Option<usize>) {
    w.bool(v.is_some());
    w.u64(v.unwrap_or(0) as u64);
}

/// Decodes an optional index.
pub fn decode_opt_index(r: &mut Decoder) -> Result<Option<usize>, DecodeError> {
    let some = r.bool()?;
    let v = r.u64()? as usize;
    Ok(some.then_some(v))
}

/// Pressure of the solid wall particle nearest to a point, over time (e.g. the bed pressure
/// at x = 0.1 m of paper Fig. 2). The particle is chosen once, at the first sample, and kept
/// by its index in the scene as built, which fluid particles removed for leaving the domain
/// do not change (`mps_core::domain`).
pub struct WallPressure {
    x: Real,
    y: Real,
    particle: Option<usize>,
    table: ProbeTable,
}

impl WallPressure {
    /// Probe at `(x, y)` (m), written to `probes/<name>.csv`.
    pub fn new(name: &str, x: Real, y: Real) -> Self {
        Self {
            x,
            y,
            particle: None,
            table: ProbeTable::new(name, &[("t", "s"), ("p", "Pa"), ("x", "m"), ("y", "m")]),
        }
    }
}

impl Probe for WallPressure {
    fn sample(&mut self, sim: &Simulation) {
        let p = &sim.particles;
        let initial = *self.particle.get_or_insert_with(|| {
            let i = (0..p.len())
                .filter(|&i| p.kind[i] == ParticleKind::Wall)
                .min_by(|&a, &b| {
                    let da = (p.pos[a].x - self.x).powi(2) + (p.pos[a].y - self.y).powi(2);
                    let db = (p.pos[b].x - self.x).powi(2) + (p.pos[b].y - self.y).powi(2);
                    da.total_cmp(&db)
                })
                .unwrap_or(0);
            sim.escapes.initial_index(i)
        });
        // Only fluid particles are ever removed, so a wall particle is always found.
        let Some(i) = sim.escapes.current_index(initial) else {
            return;
        };
        self.table
            .rows
            .push(vec![sim.t, p.pressure[i], p.pos[i].x, p.pos[i].y]);
    }
    fn finish(self: Box<Self>) -> Vec<ProbeTable> {
        vec![self.table]
    }
    fn save_state(&self, w: &mut Encoder) {
        encode_opt_index(w, self.particle);
        self.table.encode(w);
    }
    fn load_state(&mut self, r: &mut Decoder) -> Result<(), DecodeError> {
        self.particle = decode_opt_index(r)?;
        self.table.restore(r)
    }
}

/// Pressure of fluid (and wall) particles in the column `|x_i - x| < l0/2` at given times
/// (paper Fig. 3), sorted by height.
pub struct ColumnProfile {
    x: Real,
    times: Vec<Real>,
    next: usize,
    table: ProbeTable,
}

impl ColumnProfile {
    /// Profile along the vertical line `x` (m) at each of `times` (s).
    pub fn new(name: &str, x: Real, times: Vec<Real>) -> Self {
        Self {
            x,
            times,
            next: 0,
            table: ProbeTable::new(
                name,
                &[
                    ("t", "s"),
                    ("y", "m"),
                    ("p", "Pa"),
                    ("kind", "0=fluid,1=wall"),
                ],
            ),
        }
    }
}

impl Probe for ColumnProfile {
    fn stop_times(&self) -> Vec<Real> {
        self.times.clone()
    }
    fn sample(&mut self, sim: &Simulation) {
        while self.next < self.times.len() && sim.t >= self.times[self.next] - 1e-9 {
            let p = &sim.particles;
            let half = 0.5 * sim.params.l0;
            let mut rows: Vec<Vec<Real>> = (0..p.len())
                .filter(|&i| p.kind[i] != ParticleKind::Dummy && (p.pos[i].x - self.x).abs() < half)
                .map(|i| {
                    let k = if p.kind[i] == ParticleKind::Fluid {
                        0.0
                    } else {
                        1.0
                    };
                    vec![sim.t, p.pos[i].y, p.pressure[i], k]
                })
                .collect();
            rows.sort_by(|a, b| a[1].total_cmp(&b[1]));
            self.table.rows.extend(rows);
            self.next += 1;
        }
    }
    fn finish(self: Box<Self>) -> Vec<ProbeTable> {
        vec![self.table]
    }
    fn save_state(&self, w: &mut Encoder) {
        w.u64(self.next as u64);
        self.table.encode(w);
    }
    fn load_state(&mut self, r: &mut Decoder) -> Result<(), DecodeError> {
        self.next = r.u64()? as usize;
        self.table.restore(r)
    }
}

/// Per-step solver diagnostics: dt, PPE iterations and residual, speed, surface count.
pub struct Diagnostics {
    table: ProbeTable,
}

impl Default for Diagnostics {
    fn default() -> Self {
        Self {
            table: ProbeTable::new(
                "diagnostics",
                &[
                    ("t", "s"),
                    ("dt", "s"),
                    ("max_speed", "m/s"),
                    ("ppe_iterations", "1"),
                    ("ppe_rel_residual", "1"),
                    ("surface_particles", "1"),
                    ("max_nu_t", "m^2/s"),
                    ("nu_t_capped", "1"),
                    ("collisions", "1"),
                ],
            ),
        }
    }
}

impl Probe for Diagnostics {
    fn sample(&mut self, sim: &Simulation) {
        let r = &sim.last;
        self.table.rows.push(vec![
            r.t,
            r.dt,
            r.max_speed,
            r.ppe.iterations as Real,
            r.ppe.rel_residual,
            r.n_surface as Real,
            r.closure.max_nu_t,
            r.closure.capped as Real,
            r.collisions as Real,
        ]);
    }
    single_table_state!();
}

/// Bulk state of the fluid after every step: the rms speed of the fluid particles and the
/// height of their centre of mass. In still water both should stay at their initial values;
/// the rms complements the (noisy) maximum speed, and a rising centre of mass shows the
/// fluid expanding (particle disorder at the reference number density occupies more area).
pub struct FluidState {
    table: ProbeTable,
}

impl FluidState {
    /// A probe whose first row (t = 0) is the initial state of `particles`.
    pub fn new(particles: &mps_core::ParticleSet) -> Self {
        let mut table = ProbeTable::new(
            "fluid_state",
            &[("t", "s"), ("rms_speed", "m/s"), ("com_y", "m")],
        );
        table.rows.push(Self::row(0.0, particles));
        Self { table }
    }

    fn row(t: Real, p: &mps_core::ParticleSet) -> Vec<Real> {
        let (mut n, mut u2, mut y) = (0usize, 0.0, 0.0);
        for i in 0..p.len() {
            if p.kind[i] == ParticleKind::Fluid {
                n += 1;
                u2 += p.vel[i].norm_squared();
                y += p.pos[i].y;
            }
        }
        let n = n.max(1) as Real;
        vec![t, (u2 / n).sqrt(), y / n]
    }
}

impl Probe for FluidState {
    fn sample(&mut self, sim: &Simulation) {
        self.table.rows.push(Self::row(sim.t, &sim.particles));
    }
    single_table_state!();
}

/// Fluid particle snapshots (x, y, u, v, p) at given times, one table per time named
/// `snapshot_t<t>` (for the paper's field figures: Figs. 5, 6, 10, 13).
pub struct Snapshots {
    times: Vec<Real>,
    next: usize,
    tables: Vec<ProbeTable>,
}

impl Snapshots {
    /// Snapshots at each of `times` (s).
    pub fn new(times: Vec<Real>) -> Self {
        Self {
            times,
            next: 0,
            tables: Vec::new(),
        }
    }
}

impl Probe for Snapshots {
    fn stop_times(&self) -> Vec<Real> {
        self.times.clone()
    }
    fn sample(&mut self, sim: &Simulation) {
        while self.next < self.times.len() && sim.t >= self.times[self.next] - 1e-9 {
            let t0 = self.times[self.next];
            let mut t = ProbeTable::new(
                &format!("snapshot_t{t0:.2}"),
                &[
                    ("x", "m"),
                    ("y", "m"),
                    ("u", "m/s"),
                    ("v", "m/s"),
                    ("p", "Pa"),
                ],
            );
            let p = &sim.particles;
            for i in (0..p.len()).filter(|&i| p.kind[i] == ParticleKind::Fluid) {
                t.rows.push(vec![
                    p.pos[i].x,
                    p.pos[i].y,
                    p.vel[i].x,
                    p.vel[i].y,
                    p.pressure[i],
                ]);
            }
            self.tables.push(t);
            self.next += 1;
        }
    }
    single_table_state!(timed_tables);
}

#[cfg(test)]
mod tests {
    use super::*;
    use mps_core::math::Vec2;
    use mps_core::ParticleSet;

    /// The bulk state counts fluid particles only: two fluid particles with speeds 3 and 4
    /// give an rms of sqrt((9 + 16)/2), and their mean height; the wall particle moving at
    /// 100 m/s at y = 10 must not enter either number.
    #[test]
    fn fluid_state_counts_fluid_only() {
        let mut p = ParticleSet::new();
        p.push(
            Vec2::new(0.0, 1.0),
            Vec2::new(3.0, 0.0),
            ParticleKind::Fluid,
        );
        p.push(
            Vec2::new(1.0, 2.0),
            Vec2::new(0.0, -4.0),
            ParticleKind::Fluid,
        );
        p.push(
            Vec2::new(2.0, 10.0),
            Vec2::new(100.0, 0.0),
            ParticleKind::Wall,
        );
        let fs = FluidState::new(&p);
        let row = &fs.table.rows[0];
        assert_eq!(row[0], 0.0);
        assert!((row[1] - 12.5f64.sqrt()).abs() < 1e-12);
        assert!((row[2] - 1.5).abs() < 1e-12);
    }
}
