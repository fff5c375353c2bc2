//! Run cache: a finished run is stored under `<out>/.cache/<key>/` and not repeated.
//!
//! The key is a SHA-256 of everything that determines the run: case, closure (all its
//! constants), variant, resolution, end time, the full solver parameters of the built scene,
//! and the identity of this executable (size and modification time), so a rebuilt solver
//! never reuses results of an older one.

use crate::output::{metrics_csv, probe_csv, read_metrics_csv, write_atomic, MetricRow};
use anyhow::{Context, Result};
use mps_cases::probes::ProbeTable;
use mps_cases::RunOutput;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The cache key of a run (hex SHA-256).
pub fn key(parts: &[String]) -> String {
    let mut h = Sha256::new();
    for p in parts {
        h.update(p.as_bytes());
        h.update([0u8]);
    }
    if let Ok(exe) = std::env::current_exe() {
        if let Ok(m) = std::fs::metadata(exe) {
            h.update(format!("{}:{:?}", m.len(), m.modified().ok()).as_bytes());
        }
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Directory of a key.
pub fn dir(out: &Path, key: &str) -> PathBuf {
    out.join(".cache").join(key)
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

/// Loads a cached run, if complete.
pub fn load(d: &Path) -> Option<RunOutput> {
    if !d.join("complete").exists() {
        return None;
    }
    let rows = read_metrics_csv(&d.join("metrics.csv")).ok()?;
    let mut tables = Vec::new();
    let mut names: Vec<PathBuf> = std::fs::read_dir(d.join("probes"))
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    names.sort();
    let order = std::fs::read_to_string(d.join("tables.txt")).ok()?;
    for n in order.lines() {
        tables.push(read_probe(&d.join("probes").join(format!("{n}.csv"))).ok()?);
    }
    let error = std::fs::read_to_string(d.join("error.txt")).ok();
    Some(RunOutput {
        tables,
        metrics: rows.into_iter().map(|r| r.metric).collect(),
        error,
    })
}

/// Stores a finished run; the `complete` marker is written last.
pub fn store(d: &Path, rows: &[MetricRow], o: &RunOutput) -> Result<()> {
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
