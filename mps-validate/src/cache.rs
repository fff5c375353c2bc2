//! Run results and their reuse: every run of the matrix is stored in its own directory
//! `<out>/runs/<run>/` (metrics.csv, probes/*.csv, tables.txt, error.txt, key) and is not
//! repeated while its key is unchanged.
//!
//! The run id is a SHA-256 of everything that determines the run: case (and sweep member),
//! closure (all its constants), variant, resolution, end time, the full solver parameters of
//! the built scene and its particle count. The cache key adds the identity of this
//! executable (the SHA-256 of its bytes), so a rebuilt solver never reuses results of an
//! older one, while a copy of the same executable on another machine does.

use crate::output::{metrics_csv, probe_csv, read_metrics_csv, write_atomic, MetricRow};
use anyhow::{Context, Result};
use mps_cases::probes::ProbeTable;
use mps_cases::RunOutput;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// The id of a run (hex SHA-256 of its defining parameters, independent of the executable).
pub fn run_id(parts: &[String]) -> String {
    let mut h = Sha256::new();
    for p in parts {
        h.update(p.as_bytes());
        h.update([0u8]);
    }
    hex(&h.finalize())
}

/// SHA-256 of the running executable's bytes (`unknown` if it cannot be read).
pub fn exe_identity() -> &'static str {
    static ID: OnceLock<String> = OnceLock::new();
    ID.get_or_init(|| {
        std::env::current_exe()
            .and_then(std::fs::read)
            .map(|b| hex(&Sha256::digest(&b)))
            .unwrap_or_else(|_| "unknown".into())
    })
}

/// The cache key of a run: its id and the executable identity.
pub fn key(run_id: &str) -> String {
    format!("{run_id} {}", exe_identity())
}

/// Directory of the run named `name` in the report directory `out`.
pub fn dir(out: &Path, name: &str) -> PathBuf {
    out.join("runs").join(name)
}

/// Parses a probe CSV written by [`probe_csv`] (header `name [unit]`).
fn read_probe(path: &Path) -> Result<ProbeTable> {
    let mut rd = csv::Reader::from_path(path)?;
    let columns = rd
        .headers()?
        .iter()
        .map(|h| match (h.find(" ["), h.ends_with(']')) {
            (Some(k), true) => (h[..k].to_string(), h[k + 2..h.len() - 1].to_string()),
            _ => (h.to_string(), String::new()),
        })
        .collect();
    let mut rows = Vec::new();
    for r in rd.records() {
        rows.push(
            r?.iter()
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                .collect(),
        );
    }
    let name = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or_default()
        .to_string();
    Ok(ProbeTable {
        name,
        columns,
        rows,
    })
}

/// Loads a stored run if it is complete and, when `key` is given, was stored under `key`.
pub fn load(d: &Path, key: Option<&str>) -> Option<RunOutput> {
    if !d.join("complete").exists() {
        return None;
    }
    if let Some(k) = key {
        if std::fs::read_to_string(d.join("key")).ok()?.trim() != k {
            return None;
        }
    }
    let rows = read_metrics_csv(&d.join("metrics.csv")).ok()?;
    let mut tables = Vec::new();
    let order = std::fs::read_to_string(d.join("tables.txt")).ok()?;
    for n in order.lines() {
        tables.push(read_probe(&d.join("probes").join(format!("{n}.csv"))).ok()?);
    }
    let error = std::fs::read_to_string(d.join("error.txt")).ok();
    Some(RunOutput {
        tables,
        metrics: rows.into_iter().map(|r| r.metric).collect(),
        error,
        ..Default::default()
    })
}

/// Stores a finished run under `key`, replacing whatever `d` held; the `complete` marker is
/// written last.
pub fn store(d: &Path, key: &str, rows: &[MetricRow], o: &RunOutput) -> Result<()> {
    if d.exists() {
        std::fs::remove_dir_all(d).with_context(|| format!("clearing {}", d.display()))?;
    }
    write_atomic(&d.join("key"), key.as_bytes())?;
    write_atomic(&d.join("metrics.csv"), &metrics_csv(rows)?)?;
    for t in &o.tables {
        write_atomic(
            &d.join("probes").join(format!("{}.csv", t.name)),
            &probe_csv(t)?,
        )?;
    }
    let order: Vec<&str> = o.tables.iter().map(|t| t.name.as_str()).collect();
    write_atomic(&d.join("tables.txt"), order.join("\n").as_bytes())?;
    if let Some(e) = &o.error {
        write_atomic(&d.join("error.txt"), e.as_bytes())?;
    }
    write_atomic(&d.join("complete"), b"ok").context("cache marker")
}
