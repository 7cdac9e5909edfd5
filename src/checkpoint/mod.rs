//! Checkpoints of a flow run, and restarting from one (`chlmps run CASE --restart FILE`).
//!
//! What is in a checkpoint ([`FlowState`]): everything the next step depends on, so that a
//! restart on the same rank count continues bit for bit: every field of every particle
//! (gathered to rank 0, sorted by global id), t, the step count, the next probe, snapshot
//! and dump times, the probe series so far (probes.csv is complete after a restart), the
//! snapshot list of the PVD, the open-boundary state of a jet (the inflow's nominal row
//! height, id counter, rows released, the particle ledger), the slab cuts of the
//! decomposition, and the run's counters for summary.json. The projection step keeps
//! nothing else between steps: its buffers are refilled every step, and the KSP's initial
//! guess is the particles' pressure. On another rank count the particles are redistributed
//! in balanced slabs (the solves then agree to the solver tolerance, not bitwise).
//!
//! The file ([`write`], [`read`]): the magic `CHLMPSCK`, the format version, the code's
//! identity ([`BuildIdentity`]: the package version and a hash of the executable, so it
//! does not depend on git), the case's identity ([`CaseIdentity`]), the rank count, the
//! state ([`codec`], little-endian), and an FNV-1a checksum of all that. Rank 0 writes it to
//! `FILE.tmp` and renames it over `FILE`, so a crash never leaves a torn checkpoint.
//! A restart refuses a checkpoint of another case or another build, naming both.

pub mod codec;
pub mod signals;
mod state;

pub use state::{FlowState, ProbeState};

use crate::case::Case;
use codec::{Decoder, Encoder};
use std::path::Path;
use std::sync::OnceLock;

/// The first bytes of a checkpoint file.
const MAGIC: &[u8; 8] = b"CHLMPSCK";
/// The layout version of the file (bump it when [`FlowState`] changes).
pub const FORMAT_VERSION: u64 = 2;
/// The checkpoint's file name in the output directory.
pub const FILE_NAME: &str = "checkpoint.bin";

/// FNV-1a, 64 bits: a stable hash (the standard library's is not promised to be stable).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

/// The code that wrote a checkpoint: `CARGO_PKG_VERSION` and the FNV-1a hash of the running
/// executable (any rebuild that changes the binary changes it; no git needed).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BuildIdentity {
    pub version: String,
    pub executable_hash: u64,
}

impl BuildIdentity {
    /// This process's identity (computed once).
    pub fn current() -> &'static BuildIdentity {
        static IDENTITY: OnceLock<BuildIdentity> = OnceLock::new();
        IDENTITY.get_or_init(|| BuildIdentity {
            version: env!("CARGO_PKG_VERSION").to_string(),
            executable_hash: std::env::current_exe()
                .and_then(std::fs::read)
                .map(|bytes| fnv1a(&bytes))
                .unwrap_or(0),
        })
    }
}

impl std::fmt::Display for BuildIdentity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "chlmps {} (executable {:016x})",
            self.version, self.executable_hash
        )
    }
}

/// The case a checkpoint belongs to: name, file and the fingerprint of its canonical form
/// (the parsed case as JSON with sorted keys, defaults filled in, without `time.end`,
/// `[output]` and `case.description`: a restart may run further and write other outputs,
/// nothing else may differ).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CaseIdentity {
    pub name: String,
    pub file: String,
    pub fingerprint: u64,
}

impl CaseIdentity {
    pub fn of(case: &Case, file: &Path) -> CaseIdentity {
        let mut value = serde_json::to_value(case).expect("a case serialises");
        if let Some(object) = value.as_object_mut() {
            object.remove("output");
            if let Some(header) = object.get_mut("case").and_then(|c| c.as_object_mut()) {
                header.remove("description");
            }
            if let Some(time) = object.get_mut("time").and_then(|t| t.as_object_mut()) {
                time.remove("end");
            }
        }
        CaseIdentity {
            name: case.case.name.clone(),
            file: file.display().to_string(),
            fingerprint: fnv1a(value.to_string().as_bytes()),
        }
    }
}

impl std::fmt::Display for CaseIdentity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "case '{}' ({}, fingerprint {:016x})",
            self.name, self.file, self.fingerprint
        )
    }
}

/// A checkpoint as read back.
pub struct Checkpoint {
    pub build: BuildIdentity,
    pub case: CaseIdentity,
    /// The rank count of the run that wrote it.
    pub ranks: usize,
    pub state: FlowState,
}

/// Writes `state` to `path` through `path.tmp` and a rename (call on rank 0 only).
pub fn write(
    path: &Path,
    case: &CaseIdentity,
    ranks: usize,
    state: &FlowState,
) -> std::io::Result<()> {
    let build = BuildIdentity::current();
    let mut e = Encoder::default();
    e.bytes.extend_from_slice(MAGIC);
    e.u64(FORMAT_VERSION);
    e.str(&build.version);
    e.u64(build.executable_hash);
    e.str(&case.name);
    e.str(&case.file);
    e.u64(case.fingerprint);
    e.usize(ranks);
    state.encode(&mut e);
    let checksum = fnv1a(&e.bytes);
    e.u64(checksum);
    let mut temporary = path.as_os_str().to_owned();
    temporary.push(".tmp");
    let temporary = std::path::PathBuf::from(temporary);
    {
        use std::io::Write;
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(&e.bytes)?;
        file.sync_all()?;
    }
    std::fs::rename(&temporary, path)
}

/// Reads the checkpoint at `path` and checks that it belongs to `case` and to this build.
/// Errors name the file and, for a mismatch, both sides.
pub fn read(path: &Path, case: &CaseIdentity) -> Result<Checkpoint, String> {
    let name = path.display();
    let bytes =
        std::fs::read(path).map_err(|e| format!("{name}: cannot read the checkpoint: {e}"))?;
    if bytes.len() < MAGIC.len() + 16 || &bytes[..MAGIC.len()] != MAGIC {
        return Err(format!("{name}: not a chlmps checkpoint"));
    }
    let (body, tail) = bytes.split_at(bytes.len() - 8);
    let stored = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
    if fnv1a(body) != stored {
        return Err(format!(
            "{name}: the checkpoint is damaged (its checksum does not match)"
        ));
    }
    let bad = |e: String| format!("{name}: malformed checkpoint: {e}");
    let mut d = Decoder::new(&body[MAGIC.len()..]);
    let format = d.u64().map_err(bad)?;
    if format != FORMAT_VERSION {
        return Err(format!(
            "{name}: checkpoint format {format}, this build reads format {FORMAT_VERSION}"
        ));
    }
    let build = BuildIdentity {
        version: d.str().map_err(bad)?,
        executable_hash: d.u64().map_err(bad)?,
    };
    let current = BuildIdentity::current();
    if &build != current {
        return Err(format!(
            "{name}: the checkpoint was written by {build}, this is {current}; \
             restart with the build that wrote it"
        ));
    }
    let written_for = CaseIdentity {
        name: d.str().map_err(bad)?,
        file: d.str().map_err(bad)?,
        fingerprint: d.u64().map_err(bad)?,
    };
    if written_for.fingerprint != case.fingerprint {
        return Err(format!(
            "{name}: the checkpoint belongs to {written_for}, not to {case} \
             (only time.end, [output] and the description may change on a restart)"
        ));
    }
    let ranks = d.usize().map_err(bad)?;
    let state = FlowState::decode(&mut d).map_err(bad)?;
    d.finish().map_err(bad)?;
    Ok(Checkpoint {
        build,
        case: written_for,
        ranks,
        state,
    })
}
