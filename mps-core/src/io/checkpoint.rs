//! Checkpoints: everything a run needs to continue bit-identically, in one binary file.
//!
//! What a step reads from the previous one (audited in `step.rs`, issue "Case files,
//! ParaView output and restart"):
//! * time `t` and step index (error messages, output schedule);
//! * positions, velocities and pressures in their current order (the pressure is the warm
//!   start of the iterative PPE solvers and holds the dummy pressures); `nu_t`, kinds and body
//!   membership (checked against the case on load);
//! * the previous step's largest eddy viscosity (`StepReport::closure.max_nu_t`), which sets
//!   the diffusion limit of the next time step (Eq. 31 and `clock.rs`);
//! * the closure's transported state ([`crate::turbulence::TurbulenceClosure::state`]: k and
//!   epsilon for k-epsilon; algebraic closures have none);
//! * the **Verlet reference positions** of the neighbour list. The list is rebuilt only
//!   when a particle has moved more than half the skin since the last build, and between
//!   builds its pair order is the cell order of the build positions. A list rebuilt from the
//!   current positions holds the same pairs within `re` but in a different order, and MPS
//!   sums are order-dependent in floating point, so a restart that rebuilt from scratch would
//!   drift from the uninterrupted run in the last bits within a step (measured: the test
//!   `restart_without_verlet_positions_is_not_bit_identical` in `mps-cases`). Storing the
//!   `2 N` reals of the build positions and rebuilding the list from them reproduces the
//!   list exactly; the list itself, the cell grid, number densities, surface flags and the
//!   PPE matrix are derived state, rebuilt on load and never stored;
//! * the **AMG hierarchy's source** while the hierarchy may serve the next solve
//!   ([`crate::linalg::AmgParams::reuse`]): the unknowns of the last PPE (particle of each)
//!   and the filtered finest operator the hierarchy was built from, from which the same
//!   hierarchy is rebuilt on load (empty when no hierarchy is live);
//! * the fluid particles removed for leaving the domain ([`crate::domain::Escapes`]: their
//!   indices in the initial particle set and the time and step of the first removal). On
//!   load they are removed from the freshly built scene first, which brings its particle
//!   arrays, bodies and closure to the stored count (format version 3).
//!
//! Moving bodies need no state: their motion is a function of time (`body.rs`). The time step
//! needs no memory beyond `max_nu_t` (`clock.rs`). There is no random number generator.
//!
//! File layout (little endian), format version [`VERSION`]:
//! ```text
//! 0   8  magic "MPSCKPT\0"
//! 8   4  format version (u32)
//! 12  4  reserved (0)
//! 16  8  payload length in bytes (u64)
//! 24  8  FNV-1a 64 checksum of the payload (u64)
//! 32  .. payload: case key, run fingerprint, t, steps, last-step values, particle arrays,
//!        closure name and state arrays, Verlet build positions, AMG reuse state,
//!        removed particles, caller sections
//! ```
//! Strings and arrays are length-prefixed (u64). Reals are stored as their IEEE-754 bits.
//! A wrong magic, version, length or checksum, or a payload that does not decode, is a typed
//! [`IoError`]. The *case key* (a readable string chosen by the caller, e.g. case, closure,
//! variant and resolution) and the *run fingerprint* (FNV-1a of the solver parameters, the
//! body motions and the particle kinds) must both match the run that loads the file.

pub use super::codec::{fnv1a, DecodeError, Decoder, Encoder};
use super::{write_atomic, IoError};
use crate::domain::Escapes;
use crate::linalg::{AmgReuseState, CsrMatrix};
use crate::math::{Real, Vec2};
use crate::particles::ParticleKind;
use crate::step::{Simulation, StepReport};
use crate::turbulence::ClosureInfo;
use std::path::{Path, PathBuf};

/// The magic bytes that open every checkpoint.
pub const MAGIC: [u8; 8] = *b"MPSCKPT\0";
/// The checkpoint format version this build writes and reads.
pub const VERSION: u32 = 3;
const HEADER_LEN: usize = 32;

/// Fingerprint of what makes two runs "the same run": the solver parameters (their full
/// `Debug` text, which prints every real with round-trip precision), the motion law of
/// every body, and each particle's kind and body. Positions and velocities are not part
/// of it: they are the state.
pub fn run_fingerprint(sim: &Simulation) -> u64 {
    let mut text = format!("{:?}", sim.params);
    for b in &sim.bodies {
        text.push_str(&format!("|body {} {:?}", b.particles.len(), b.motion));
    }
    let mut bytes = text.into_bytes();
    bytes.extend(sim.particles.kind.iter().map(|&k| super::kind_code(k)));
    for b in &sim.particles.body {
        bytes.extend_from_slice(&b.to_le_bytes());
    }
    fnv1a(&bytes)
}

/// The decoded content of a checkpoint file.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// Caller's description of the run (e.g. `still-water closure=none ...`).
    pub case_key: String,
    /// [`run_fingerprint`] of the run that wrote it.
    pub fingerprint: u64,
    /// Simulated time (s).
    pub t: Real,
    /// Steps taken.
    pub steps: u64,
    /// Size of the last step (s).
    pub last_dt: Real,
    /// Largest fluid speed after the last step (m/s).
    pub last_max_speed: Real,
    /// The last step's closure report (its `max_nu_t` sets the next step's diffusion limit).
    pub last_closure: ClosureInfo,
    /// Positions (m).
    pub pos: Vec<Vec2>,
    /// Velocities (m/s).
    pub vel: Vec<Vec2>,
    /// Pressures (Pa).
    pub pressure: Vec<Real>,
    /// Eddy viscosities of the last step (m^2/s).
    pub nu_t: Vec<Real>,
    /// Particle kinds.
    pub kind: Vec<ParticleKind>,
    /// Body membership.
    pub body: Vec<u16>,
    /// Closure slug.
    pub closure: String,
    /// Closure state arrays by name.
    pub closure_state: Vec<(String, Vec<Real>)>,
    /// Positions at the last neighbour-list build (m).
    pub verlet_positions: Vec<Vec2>,
    /// Neighbour-list rebuilds so far (diagnostic).
    pub rebuilds: u64,
    /// Unknowns of the last PPE and the AMG hierarchy's source, while it may be reused.
    pub amg_reuse: Option<(Vec<u32>, AmgReuseState)>,
    /// Fluid particles removed for leaving the domain.
    pub escapes: Escapes,
    /// Caller sections (name, bytes), e.g. probe state and output schedule.
    pub sections: Vec<(String, Vec<u8>)>,
    /// Where it was read from (not stored; for error messages).
    pub source: PathBuf,
}

impl Checkpoint {
    /// Captures the state of `sim` with the caller's run description and sections.
    pub fn capture(sim: &Simulation, case_key: &str, sections: Vec<(String, Vec<u8>)>) -> Self {
        let p = &sim.particles;
        Self {
            case_key: case_key.into(),
            fingerprint: run_fingerprint(sim),
            t: sim.t,
            steps: sim.steps,
            last_dt: sim.last.dt,
            last_max_speed: sim.last.max_speed,
            last_closure: sim.last.closure,
            pos: p.pos.clone(),
            vel: p.vel.clone(),
            pressure: p.pressure.clone(),
            nu_t: p.nu_t.clone(),
            kind: p.kind.clone(),
            body: p.body.clone(),
            closure: sim.closure.name().into(),
            closure_state: sim
                .closure
                .state()
                .into_iter()
                .map(|(n, v)| (n.to_string(), v.to_vec()))
                .collect(),
            verlet_positions: sim.neighbours.build_positions().to_vec(),
            rebuilds: sim.neighbours.rebuilds as u64,
            amg_reuse: sim.ppe.reuse_state(),
            escapes: sim.escapes.clone(),
            sections,
            source: PathBuf::new(),
        }
    }

    /// A caller section by name.
    pub fn section(&self, name: &str) -> Option<&[u8]> {
        self.sections
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, b)| b.as_slice())
    }

    /// The file image: header and payload.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut e = Encoder::new();
        e.str(&self.case_key);
        e.u64(self.fingerprint);
        e.f64(self.t);
        e.u64(self.steps);
        e.f64(self.last_dt);
        e.f64(self.last_max_speed);
        e.f64(self.last_closure.max_nu_t);
        e.u64(self.last_closure.capped as u64);
        e.vec2s(&self.pos);
        e.vec2s(&self.vel);
        e.f64s(&self.pressure);
        e.f64s(&self.nu_t);
        e.u64(self.kind.len() as u64);
        self.kind.iter().for_each(|&k| e.u8(super::kind_code(k)));
        e.u64(self.body.len() as u64);
        self.body.iter().for_each(|&b| e.u32(b as u32));
        e.str(&self.closure);
        e.u64(self.closure_state.len() as u64);
        for (n, v) in &self.closure_state {
            e.str(n);
            e.f64s(v);
        }
        e.vec2s(&self.verlet_positions);
        e.u64(self.rebuilds);
        e.bool(self.amg_reuse.is_some());
        if let Some((unknowns, s)) = &self.amg_reuse {
            e.u64(unknowns.len() as u64);
            unknowns.iter().for_each(|&u| e.u32(u));
            e.u64(s.age as u64);
            e.u64(s.fresh_iterations as u64);
            let m = &s.level0;
            e.u64(m.n as u64);
            e.u64(m.row_ptr.len() as u64);
            m.row_ptr.iter().for_each(|&p| e.u64(p as u64));
            e.u64(m.col.len() as u64);
            m.col.iter().for_each(|&c| e.u32(c));
            e.f64s(&m.val);
        }
        let removed = self.escapes.removed();
        e.u64(removed.len() as u64);
        removed.iter().for_each(|&r| e.u32(r));
        let first = self.escapes.first();
        e.bool(first.is_some());
        e.f64(first.map_or(0.0, |f| f.0));
        e.u64(first.map_or(0, |f| f.1));
        e.u64(self.sections.len() as u64);
        for (n, b) in &self.sections {
            e.str(n);
            e.bytes(b);
        }
        let payload = e.into_bytes();
        let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&0u32.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&fnv1a(&payload).to_le_bytes());
        out.extend_from_slice(&payload);
        out
    }

    /// Decodes a file image; `path` names the file in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self, IoError> {
        let path_buf = path.to_path_buf();
        if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
            return Err(IoError::NotACheckpoint { path: path_buf });
        }
        if bytes.len() < HEADER_LEN {
            return Err(IoError::Truncated {
                path: path_buf,
                found: bytes.len() as u64,
                expected: HEADER_LEN as u64,
            });
        }
        let word = |a: usize| u64::from_le_bytes(bytes[a..a + 8].try_into().unwrap());
        let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
        if version != VERSION {
            return Err(IoError::UnsupportedVersion {
                path: path_buf,
                found: version,
                supported: VERSION,
            });
        }
        let len = word(16);
        let expected = HEADER_LEN as u64 + len;
        if (bytes.len() as u64) < expected {
            return Err(IoError::Truncated {
                path: path_buf,
                found: bytes.len() as u64,
                expected,
            });
        }
        let payload = &bytes[HEADER_LEN..expected as usize];
        if fnv1a(payload) != word(24) || bytes.len() as u64 != expected {
            return Err(IoError::ChecksumMismatch { path: path_buf });
        }
        Self::decode(payload, path_buf.clone()).map_err(|source| IoError::Corrupt {
            path: path_buf,
            source,
        })
    }

    fn decode(payload: &[u8], source: PathBuf) -> Result<Self, DecodeError> {
        let mut d = Decoder::new(payload);
        let case_key = d.str()?;
        let fingerprint = d.u64()?;
        let t = d.f64()?;
        let steps = d.u64()?;
        let last_dt = d.f64()?;
        let last_max_speed = d.f64()?;
        let max_nu_t = d.f64()?;
        let capped = d.u64()? as usize;
        let pos = d.vec2s()?;
        let vel = d.vec2s()?;
        let pressure = d.f64s()?;
        let nu_t = d.f64s()?;
        let nk = d.len(1)?;
        let kind = (0..nk)
            .map(|_| match d.u8()? {
                0 => Ok(ParticleKind::Fluid),
                1 => Ok(ParticleKind::Wall),
                2 => Ok(ParticleKind::Dummy),
                c => Err(d.error(format!("invalid particle kind code {c}"))),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let nb = d.len(4)?;
        let body = (0..nb)
            .map(|_| {
                let b = d.u32()?;
                u16::try_from(b).map_err(|_| d.error(format!("invalid body index {b}")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let closure = d.str()?;
        let ns = d.len(16)?;
        let closure_state = (0..ns)
            .map(|_| Ok((d.str()?, d.f64s()?)))
            .collect::<Result<Vec<_>, DecodeError>>()?;
        let verlet_positions = d.vec2s()?;
        let rebuilds = d.u64()?;
        let amg_reuse = if d.bool()? {
            let nu = d.len(4)?;
            let unknowns = (0..nu).map(|_| d.u32()).collect::<Result<Vec<_>, _>>()?;
            let age = d.u64()? as usize;
            let fresh_iterations = d.u64()? as usize;
            let n = d.u64()? as usize;
            let np = d.len(8)?;
            let row_ptr = (0..np)
                .map(|_| d.u64().map(|v| v as usize))
                .collect::<Result<Vec<_>, _>>()?;
            let nc = d.len(4)?;
            let col = (0..nc).map(|_| d.u32()).collect::<Result<Vec<_>, _>>()?;
            let val = d.f64s()?;
            let level0 = CsrMatrix {
                n,
                row_ptr,
                col,
                val,
            };
            if !level0.is_well_formed() || unknowns.len() != n {
                return Err(d.error("malformed AMG reuse state"));
            }
            Some((
                unknowns,
                AmgReuseState {
                    age,
                    fresh_iterations,
                    level0,
                },
            ))
        } else {
            None
        };
        let nr = d.len(4)?;
        let removed = (0..nr).map(|_| d.u32()).collect::<Result<Vec<_>, _>>()?;
        let has_first = d.bool()?;
        let first = (d.f64()?, d.u64()?);
        let escapes = Escapes::from_parts(removed, has_first.then_some(first))
            .map_err(|e| d.error(format!("removed particles: {e}")))?;
        let nsec = d.len(16)?;
        let sections = (0..nsec)
            .map(|_| Ok((d.str()?, d.bytes()?.to_vec())))
            .collect::<Result<Vec<_>, DecodeError>>()?;
        if !d.is_at_end() {
            return Err(d.error("trailing bytes after the last section"));
        }
        let n = pos.len();
        for (name, len) in [
            ("velocity", vel.len()),
            ("pressure", pressure.len()),
            ("nu_t", nu_t.len()),
            ("kind", kind.len()),
            ("body", body.len()),
            ("Verlet positions", verlet_positions.len()),
        ] {
            if len != n {
                return Err(DecodeError {
                    at: 0,
                    what: format!("{name} array has {len} entries for {n} particles"),
                });
            }
        }
        Ok(Self {
            case_key,
            fingerprint,
            t,
            steps,
            last_dt,
            last_max_speed,
            last_closure: ClosureInfo { max_nu_t, capped },
            pos,
            vel,
            pressure,
            nu_t,
            kind,
            body,
            closure,
            closure_state,
            verlet_positions,
            rebuilds,
            amg_reuse,
            escapes,
            sections,
            source,
        })
    }

    /// Writes the checkpoint to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<(), IoError> {
        write_atomic(path, &self.to_bytes())
    }

    /// Reads and checks a checkpoint file.
    pub fn read(path: &Path) -> Result<Self, IoError> {
        let bytes = std::fs::read(path).map_err(|source| IoError::Os {
            action: "reading",
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes, path)
    }

    /// Loads the state into `sim`, a simulation freshly built from the same case (same
    /// parameters, bodies and particle kinds; `case_key` as at capture). Rebuilds the
    /// neighbour list from the stored Verlet positions, then the number density and surface
    /// flags at the stored positions.
    pub fn restore(&self, sim: &mut Simulation, case_key: &str) -> Result<(), IoError> {
        let wrong = |detail: String| IoError::WrongRun {
            path: self.source.clone(),
            detail,
        };
        if self.case_key != case_key {
            return Err(wrong(format!(
                "it was written by '{}', this run is '{case_key}'",
                self.case_key
            )));
        }
        if self.escapes.count() > 0 {
            sim.adopt_escapes(self.escapes.clone())
                .map_err(|e| wrong(format!("removed particles: {e}")))?;
        }
        let p = &sim.particles;
        if self.pos.len() != p.len() {
            return Err(wrong(format!(
                "{} particles in the file, {} in this run",
                self.pos.len(),
                p.len()
            )));
        }
        if self.kind != p.kind || self.body != p.body {
            return Err(wrong("particle kinds or body membership differ".into()));
        }
        if self.closure != sim.closure.name() {
            return Err(wrong(format!(
                "closure '{}' in the file, '{}' in this run",
                self.closure,
                sim.closure.name()
            )));
        }
        let fp = run_fingerprint(sim);
        if self.fingerprint != fp {
            return Err(wrong(format!(
                "solver parameters differ (fingerprint {:016x} in the file, {fp:016x} here)",
                self.fingerprint
            )));
        }
        for (name, v) in &self.closure_state {
            if v.len() != self.pos.len() {
                return Err(wrong(format!(
                    "closure state '{name}' has {} entries for {} particles",
                    v.len(),
                    self.pos.len()
                )));
            }
            sim.closure
                .set_state(name, v)
                .map_err(|e| wrong(format!("closure state '{name}': {e}")))?;
        }
        let p = &mut sim.particles;
        p.pos.clone_from(&self.pos);
        p.vel.clone_from(&self.vel);
        p.pressure.clone_from(&self.pressure);
        p.nu_t.clone_from(&self.nu_t);
        sim.t = self.t;
        sim.steps = self.steps;
        sim.last = StepReport {
            t: self.t,
            dt: self.last_dt,
            max_speed: self.last_max_speed,
            closure: self.last_closure,
            ..StepReport::default()
        };
        sim.neighbours.restore(
            &self.verlet_positions,
            &sim.particles.pos,
            self.rebuilds as usize,
        );
        sim.refresh_derived();
        sim.ppe.clear_reuse_state();
        if let Some((unknowns, s)) = &self.amg_reuse {
            if unknowns.iter().any(|&u| u as usize >= self.pos.len()) {
                return Err(wrong(
                    "AMG reuse state names a particle out of range".into(),
                ));
            }
            sim.ppe
                .restore_reuse_state(unknowns, s, &sim.params.ppe)
                .map_err(|e| wrong(format!("AMG reuse state: {e}")))?;
        }
        Ok(())
    }
}
