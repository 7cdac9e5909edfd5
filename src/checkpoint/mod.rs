//! Checkpoints of a flow run, and restarting from one (`chlmps run CASE --restart FILE`).
//!
//! What is in a checkpoint ([`FlowState`]): everything the next step depends on, so that a
//! restart on the same rank count continues bit for bit: every field of every particle
//! (gathered to rank 0, sorted by global id), t, the step count, the next probe, snapshot
//! and dump times, the probe series so far (probes.csv is complete after a restart), the
//! snapshot list of the PVD, the open-boundary state of a jet (the inflow's nominal row
//! height, id counter, rows released, the particle ledger), a dam break's front series or
//! an elliptical drop's comparison so far (front.csv and drop.csv are complete after a
//! restart, as probes.csv is), the cuts of the
//! decomposition, and the run's counters for summary.json. The projection step keeps
//! nothing else between steps: its buffers are refilled every step, and the KSP's initial
//! guess is the particles' pressure. On another rank count the particles are redistributed
//! by a fresh balance (the solves then agree to the solver tolerance, not bitwise).
//!
//! The file ([`write`](fn@write), [`read`]): the magic `CHLMPSCK`, the format version, the code's
//! identity ([`BuildIdentity`]: the package version and a hash of the executable, so it
//! does not depend on git), the case's identity ([`CaseIdentity`]), the rank count, the
//! state ([`codec`], little-endian), and an FNV-1a checksum of all that. Rank 0 writes it to
//! `FILE.tmp` and renames it over `FILE`, so a crash never leaves a torn checkpoint.
//! A restart refuses a checkpoint of another case or another build, naming both.
//!
//! At a restart rank 0 alone reads the file and checks it; the other ranks get from it the
//! checkpoint without its particles ([`Checkpoint::to_bytes_without_particles`], checked
//! again by [`from_bytes`]), and every rank its particles as in a fresh start, sent by rank
//! 0 (`MpiDomain::lay_out`). So one rank, not every rank, holds the whole state, and only
//! rank 0 needs to see the file.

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
pub const FORMAT_VERSION: u64 = 5;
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

/// The case a checkpoint belongs to: name, file, its canonical form (the parsed case as JSON
/// with sorted keys, defaults filled in, without `time.end`, `[output]`, `case.description`
/// and `[petsc]`: a restart may run further, write other outputs and solve with other PETSc
/// options, as it may on the command line; nothing else may differ) and that form's
/// fingerprint. The form is kept in the checkpoint, so that a refusal names what differs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CaseIdentity {
    pub name: String,
    pub file: String,
    pub fingerprint: u64,
    pub canonical: String,
}

impl CaseIdentity {
    pub fn of(case: &Case, file: &Path) -> CaseIdentity {
        let mut value = serde_json::to_value(case).expect("a case serialises");
        if let Some(object) = value.as_object_mut() {
            object.remove("output");
            object.remove("petsc");
            if let Some(header) = object.get_mut("case").and_then(|c| c.as_object_mut()) {
                header.remove("description");
            }
            if let Some(time) = object.get_mut("time").and_then(|t| t.as_object_mut()) {
                time.remove("end");
            }
        }
        let canonical = value.to_string();
        CaseIdentity {
            name: case.case.name.clone(),
            file: file.display().to_string(),
            fingerprint: fnv1a(canonical.as_bytes()),
            canonical,
        }
    }

    /// The settings (dotted paths, with both values) in which `self` and `other` differ, in
    /// sorted order.
    pub fn differences(&self, other: &CaseIdentity) -> Vec<String> {
        let parse = |text: &str| serde_json::from_str(text).unwrap_or(serde_json::Value::Null);
        let mut found = Vec::new();
        differing_paths(
            "",
            &parse(&self.canonical),
            &parse(&other.canonical),
            &mut found,
        );
        found
    }
}

/// The first `shown` of `differences`, joined by "; ", and how many more there are.
fn list_of_differences(differences: &[String], shown: usize) -> String {
    let listed = differences[..differences.len().min(shown)].join("; ");
    match differences.len().saturating_sub(shown) {
        0 => listed,
        more => format!("{listed}; and {more} more"),
    }
}

/// Appends to `found` each path under `prefix` where `a` and `b` differ (`path: a -> b`),
/// descending into objects; arrays and scalars are compared whole.
fn differing_paths(
    prefix: &str,
    a: &serde_json::Value,
    b: &serde_json::Value,
    found: &mut Vec<String>,
) {
    use serde_json::Value;
    if let (Value::Object(a), Value::Object(b)) = (a, b) {
        let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
        keys.sort();
        keys.dedup();
        let none = Value::Null;
        for key in keys {
            let path = if prefix.is_empty() {
                key.clone()
            } else {
                format!("{prefix}.{key}")
            };
            let (x, y) = (a.get(key).unwrap_or(&none), b.get(key).unwrap_or(&none));
            differing_paths(&path, x, y, found);
        }
    } else if a != b {
        found.push(format!("{prefix}: {a} -> {b}"));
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
    let bytes = to_bytes(case, ranks, state);
    let mut temporary = path.as_os_str().to_owned();
    temporary.push(".tmp");
    let temporary = std::path::PathBuf::from(temporary);
    {
        use std::io::Write;
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(&bytes)?;
        file.sync_all()?;
    }
    std::fs::rename(&temporary, path)
}

/// The file's bytes for `state` of `case` on `ranks` ranks, written by this build.
fn to_bytes(case: &CaseIdentity, ranks: usize, state: &FlowState) -> Vec<u8> {
    let build = BuildIdentity::current();
    let mut e = Encoder::default();
    e.bytes.extend_from_slice(MAGIC);
    e.u64(FORMAT_VERSION);
    e.str(&build.version);
    e.u64(build.executable_hash);
    e.str(&case.name);
    e.str(&case.file);
    e.u64(case.fingerprint);
    e.str(&case.canonical);
    e.usize(ranks);
    state.encode(&mut e);
    let checksum = fnv1a(&e.bytes);
    e.u64(checksum);
    e.bytes
}

impl Checkpoint {
    /// This checkpoint without its particles, in the file's form ([`from_bytes`] reads it
    /// back): what rank 0, which alone reads the file at a restart, sends the other ranks,
    /// whose particles come as their shares (`MpiDomain::lay_out`).
    pub fn to_bytes_without_particles(&mut self) -> Vec<u8> {
        let particles = std::mem::take(&mut self.state.particles);
        let bytes = to_bytes(&self.case, self.ranks, &self.state);
        self.state.particles = particles;
        bytes
    }
}

/// Reads the checkpoint at `path` and checks that it belongs to `case` and to this build.
/// Errors name the file and, for a mismatch, both sides.
pub fn read(path: &Path, case: &CaseIdentity) -> Result<Checkpoint, String> {
    let bytes = std::fs::read(path)
        .map_err(|e| format!("{}: cannot read the checkpoint: {e}", path.display()))?;
    from_bytes(&bytes, path, case)
}

/// [`read`] for the bytes of the file at `path` (named in the errors).
pub fn from_bytes(bytes: &[u8], path: &Path, case: &CaseIdentity) -> Result<Checkpoint, String> {
    let name = path.display();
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
        canonical: d.str().map_err(bad)?,
    };
    if written_for.fingerprint != case.fingerprint {
        let differences = list_of_differences(&written_for.differences(case), 8);
        return Err(format!(
            "{name}: the checkpoint belongs to {written_for}, not to {case}: it differs in \
             {differences} (only time.end, [output], [petsc] and the description may change \
             on a restart)"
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{ParticleKind, Particles, Vector};
    use std::path::PathBuf;

    fn hydrostatic_text() -> String {
        std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/hydrostatic.toml"),
        )
        .expect("case file")
    }

    fn identity_of(text: &str) -> CaseIdentity {
        let path = Path::new("hydrostatic.toml");
        CaseIdentity::of(&Case::from_str(text, path).expect("valid case"), path)
    }

    /// `text` with `from` replaced by `to`, `from` appearing exactly once.
    fn edit(text: &str, from: &str, to: &str) -> String {
        assert_eq!(text.matches(from).count(), 1, "`{from}`");
        text.replacen(from, to, 1)
    }

    /// A small state, written as a checkpoint of the hydrostatic case into a fresh file.
    fn written(name: &str) -> (PathBuf, CaseIdentity) {
        let dir = std::env::temp_dir().join(format!("chlmps-checkpoint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join(name);
        let mut particles = Particles::new();
        particles.push(
            Vector::new(0.1, 0.2),
            Vector::new(0.0, -0.5),
            ParticleKind::Fluid,
            7,
        );
        let state = FlowState {
            step: 3,
            t: 3e-4,
            iterations: vec![5, 6, 7],
            particles,
            ..FlowState::default()
        };
        let case = identity_of(&hydrostatic_text());
        write(&path, &case, 2, &state).expect("write checkpoint");
        (path, case)
    }

    /// The checkpoint at `path` with `change` applied to its bytes and, if `reseal`, its
    /// checksum recomputed (so that only the change itself is wrong).
    fn altered(path: &Path, reseal: bool, change: impl FnOnce(&mut Vec<u8>)) -> PathBuf {
        let mut bytes = std::fs::read(path).expect("read checkpoint");
        change(&mut bytes);
        if reseal {
            let body = bytes.len() - 8;
            let checksum = fnv1a(&bytes[..body]);
            bytes[body..].copy_from_slice(&checksum.to_le_bytes());
        }
        let out = path.with_extension("altered");
        std::fs::write(&out, &bytes).expect("write altered checkpoint");
        out
    }

    fn error_of(path: &Path, case: &CaseIdentity) -> String {
        match read(path, case) {
            Ok(_) => panic!("{} was accepted", path.display()),
            Err(error) => error,
        }
    }

    #[test]
    fn a_checkpoint_reads_back() {
        let (path, case) = written("good.bin");
        let back = read(&path, &case).expect("reads back");
        assert_eq!((back.ranks, back.state.step), (2, 3));
        assert_eq!(back.state.iterations, vec![5, 6, 7]);
        assert_eq!(back.state.particles.global_id[..], [7]);
        assert_eq!(&back.build, BuildIdentity::current());
        assert_eq!(back.case, case);
    }

    #[test]
    fn a_damaged_byte_is_caught_by_the_checksum() {
        let (path, case) = written("damaged.bin");
        // a bit of the state, of the checksum itself, of the case's name
        let len = std::fs::metadata(&path).unwrap().len() as usize;
        for at in [len - 20, len - 1, 40] {
            let bad = altered(&path, false, |b| b[at] ^= 0x10);
            let error = error_of(&bad, &case);
            assert!(
                error.contains("damaged (its checksum does not match)"),
                "byte {at}: {error}"
            );
        }
        // a truncated file (the last 8 bytes no longer its checksum)
        let bad = altered(&path, false, |b| b.truncate(b.len() - 3));
        assert!(error_of(&bad, &case).contains("damaged"));
    }

    #[test]
    fn another_file_is_not_a_checkpoint() {
        let (path, case) = written("magic.bin");
        for change in [
            (|b: &mut Vec<u8>| b[0] = b'X') as fn(&mut Vec<u8>),
            |b| b.truncate(MAGIC.len() + 15),
            |b| *b = b"[case]\nname = \"hydrostatic\"\n".to_vec(),
        ] {
            let bad = altered(&path, false, change);
            let error = error_of(&bad, &case);
            assert!(error.ends_with(": not a chlmps checkpoint"), "{error}");
        }
        let missing = path.with_file_name("missing.bin");
        assert!(error_of(&missing, &case).contains("cannot read the checkpoint"));
    }

    #[test]
    fn another_format_version_is_refused_naming_both() {
        let (path, case) = written("format.bin");
        let at = MAGIC.len();
        let bad = altered(&path, true, |b| {
            b[at..at + 8].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes())
        });
        let error = error_of(&bad, &case);
        assert!(
            error.contains(&format!(
                "checkpoint format {}, this build reads format {FORMAT_VERSION}",
                FORMAT_VERSION + 1
            )),
            "{error}"
        );
    }

    #[test]
    fn another_build_is_refused_naming_both() {
        let (path, case) = written("build.bin");
        let version = &BuildIdentity::current().version;
        // magic, format, the version string (length + bytes), then the executable's hash
        let at = MAGIC.len() + 8 + 8 + version.len();
        let bad = altered(&path, true, |b| b[at] ^= 0x01);
        let error = error_of(&bad, &case);
        let current = BuildIdentity::current();
        let other = BuildIdentity {
            version: version.clone(),
            executable_hash: current.executable_hash ^ 0x01,
        };
        assert!(
            error.contains(&format!("written by {other}, this is {current}")),
            "{error}"
        );
        // another package version, same executable hash
        let bad = altered(&path, true, |b| b[MAGIC.len() + 16] ^= 0x02);
        assert!(error_of(&bad, &case).contains("restart with the build that wrote it"));
    }

    #[test]
    fn another_case_is_refused_and_a_malformed_body_named() {
        let (path, _) = written("case.bin");
        let denser = identity_of(&edit(
            &hydrostatic_text(),
            "density = 1000.0",
            "density = 1000.5",
        ));
        let error = error_of(&path, &denser);
        assert!(
            error.contains("belongs to case 'hydrostatic'") && error.contains("not to case"),
            "{error}"
        );
        assert!(
            error.contains("it differs in physics.density: 1000.0 -> 1000.5 ("),
            "{error}"
        );
        // a checksum that matches a cut-short body: the decoder says where it ran out
        let (path, case) = written("short.bin");
        let bad = altered(&path, true, |b| {
            let keep = b.len() - 8 - 12;
            b.drain(keep..b.len() - 8);
        });
        let error = error_of(&bad, &case);
        assert!(error.contains("malformed checkpoint"), "{error}");
    }

    /// The fingerprint ignores what a restart may change (time.end, [output], the
    /// description) and nothing else: a density, a spacing, a scheme switch, the start time
    /// step or a probe change it.
    #[test]
    fn the_case_fingerprint_ignores_only_end_output_and_description() {
        let text = hydrostatic_text();
        let base = identity_of(&text).fingerprint;
        for (from, to) in [
            ("end = 0.5 ", "end = 2.5 "),
            (
                "description = \"Fig. 1 tank at rest",
                "description = \"another description of the tank at rest",
            ),
            (
                "[output]\ninterval = 0.01\nsnapshots = true\n",
                "[output]\ninterval = 0.02\nsnapshots = false\ncheckpoint_steps = 7\n",
            ),
            ("options = \"\"", "options = \"-ppe_ksp_rtol 1e-10\""),
        ] {
            let changed = edit(&text, from, to);
            assert_eq!(identity_of(&changed).fingerprint, base, "`{to}`");
        }
        for (from, to) in [
            ("density = 1000.0", "density = 1000.5"),
            ("d0 = 0.005 ", "d0 = 0.01 "),
            ("ecs = true", "ecs = false"),
            ("dt_max = 1e-4 ", "dt_max = 2e-4 "),
            ("position = [0.3, 0.0]", "position = [0.31, 0.0]"),
        ] {
            let changed = edit(&text, from, to);
            assert_ne!(identity_of(&changed).fingerprint, base, "`{to}`");
        }
    }

    #[test]
    fn the_differences_of_two_cases_name_each_setting_with_both_values() {
        let text = hydrostatic_text();
        let changed = edit(
            &edit(&text, "d0 = 0.005 ", "d0 = 0.01 "),
            "laplacian = \"chl\"",
            "laplacian = \"hl\"",
        );
        let (a, b) = (identity_of(&text), identity_of(&changed));
        let differences = a.differences(&b);
        assert_eq!(
            differences,
            [
                "particles.d0: 0.005 -> 0.01",
                "scheme.laplacian: \"chl\" -> \"hl\""
            ]
        );
        assert!(a.differences(&a).is_empty());
        assert_eq!(
            super::list_of_differences(&differences, 1),
            "particles.d0: 0.005 -> 0.01; and 1 more"
        );
        assert_eq!(
            super::list_of_differences(&differences, 2),
            "particles.d0: 0.005 -> 0.01; scheme.laplacian: \"chl\" -> \"hl\""
        );
    }
}
