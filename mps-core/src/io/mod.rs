//! Output and restart: ParaView snapshots, CSV snapshots and checkpoints.
//!
//! * [`vtu`]: VTK XML UnstructuredGrid snapshots (`.vtu`, one `VTK_VERTEX` cell per
//!   particle; VTK file-format documentation, "VTK XML Formats", Kitware 2005-2024) and the
//!   `.pvd` time collection that lets ParaView step through them.
//! * [`csv`]: the same snapshot as plain CSV (`t,x,y,u,v,p,kind`), for Python users.
//! * [`checkpoint`]: a versioned, checksummed binary image of the state a run needs to
//!   continue bit-identically (time, step index, particle arrays in their current order,
//!   closure state, the Verlet reference positions of the neighbour list), plus opaque
//!   sections for the caller (probe state, output schedule), written with the binary
//!   [`codec`].
//!
//! Every file is written to a temporary sibling and renamed into place ([`write_atomic`]),
//! so an interrupted run never leaves a half-written snapshot, collection or checkpoint.
//! Writing is done between steps, never inside one, and never changes the simulation.

pub mod checkpoint;
pub mod codec;
pub mod csv;
pub mod vtu;

use std::fs;
use std::path::{Path, PathBuf};

/// Errors of writing and reading output and checkpoint files.
#[derive(thiserror::Error, Debug)]
pub enum IoError {
    /// The operating system refused a read or write.
    #[error("{action} {path}: {source}")]
    Os {
        /// What was attempted (`writing`, `reading`, `creating directory`, ...).
        action: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file does not start with the checkpoint magic bytes.
    #[error("{path} is not an mps checkpoint (missing 'MPSCKPT' header)")]
    NotACheckpoint {
        /// The file.
        path: PathBuf,
    },
    /// The checkpoint was written by a format version this build does not read.
    #[error(
        "{path}: checkpoint format version {found}, this build reads version {supported} only"
    )]
    UnsupportedVersion {
        /// The file.
        path: PathBuf,
        /// Version found in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// The file is shorter than its header says.
    #[error("{path} is truncated: {found} bytes, the header announces {expected}")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Bytes present.
        found: u64,
        /// Bytes announced.
        expected: u64,
    },
    /// The content does not match its checksum.
    #[error("{path} is corrupt: checksum mismatch")]
    ChecksumMismatch {
        /// The file.
        path: PathBuf,
    },
    /// The content could not be decoded.
    #[error("{path} is corrupt: {source}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What could not be decoded.
        #[source]
        source: checkpoint::DecodeError,
    },
    /// The checkpoint belongs to a different run (case, parameters or particle set).
    #[error("{path} does not belong to this run: {detail}")]
    WrongRun {
        /// The file.
        path: PathBuf,
        /// What differs.
        detail: String,
    },
}

/// Writes `bytes` to `path` atomically: to `path.tmp` first, then renamed into place.
/// Creates the parent directory when needed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(|source| IoError::Os {
            action: "creating directory",
            path: dir.to_path_buf(),
            source,
        })?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    fs::write(&tmp, bytes).map_err(|source| IoError::Os {
        action: "writing",
        path: tmp.clone(),
        source,
    })?;
    fs::rename(&tmp, path).map_err(|source| IoError::Os {
        action: "renaming into place",
        path: path.to_path_buf(),
        source,
    })
}

/// Integer code of a particle kind in every output format: 0 fluid, 1 wall, 2 dummy.
pub fn kind_code(k: crate::ParticleKind) -> u8 {
    match k {
        crate::ParticleKind::Fluid => 0,
        crate::ParticleKind::Wall => 1,
        crate::ParticleKind::Dummy => 2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("mps-io-atomic-{}", std::process::id()));
        let path = dir.join("sub").join("a.txt");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"two");
        assert!(!dir.join("sub").join("a.txt.tmp").exists());
        fs::remove_dir_all(&dir).unwrap();
    }
}
