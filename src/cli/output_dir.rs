//! The output directory of `chlmps run`: what a run clears of an earlier run before it starts,
//! and how it finishes its results (the probe plot, then `summary.json`, last).
//!
//! A fresh run (no `--restart`, or a restart into another directory) removes every result file
//! that chlmps writes, by name or pattern, and nothing else: `summary.json`, `probes.csv`,
//! `probes.png`, `plot.png` (`ci/demo`'s plot), `front.csv`, `drop.csv`, `solution.csv`,
//! `final-state.csv`, `snapshots.pvd`, `dump-step-N-rank-R.csv`, and in
//! `snapshots/` the `step-NNNNNNN.pvtu` and `step-NNNNNNN-rank-R.vtu` pieces (the directory
//! itself only if that empties it), with the `.tmp` files of their atomic writes. A restart
//! into the directory of its checkpoint keeps what it continues (the checkpoint, the probe
//! history in `probes.csv`, the snapshots and their PVD) and removes the rest: the summary,
//! the plots, dumps and the final state of the earlier run.
//!
//! Nor does a run remove `case-as-run.toml`, the copy of its case file: every run rewrites it
//! before it starts (src/cli/provenance.rs), and it may be the case file being run.
//!
//! No run removes a `checkpoint.bin` (only a torn `checkpoint.bin.tmp`): it may hold hours of
//! computation, and a rerun that forgot `--restart` must not destroy it. A run that writes
//! checkpoints replaces it at its first one; until then it is an earlier run's, still checked
//! against the case and the build by any restart from it, and rank 0 says it was kept.

use super::Failure;
use crate::summary::Summary;
use std::path::{Path, PathBuf};

/// Files of the output directory that a restart into it continues.
const CONTINUED: &[&str] = &["probes.csv", "snapshots.pvd"];

/// The checkpoint, which no run removes (module docs).
pub const CHECKPOINT: &str = "checkpoint.bin";

/// Files of the output directory that every run writes afresh (or not at all).
const REWRITTEN: &[&str] = &[
    "summary.json",
    "probes.png",
    "plot.png",
    "front.csv",
    "drop.csv",
    "solution.csv",
    "final-state.csv",
    // only its torn temporary file: the checkpoint itself is never stale
    CHECKPOINT,
];

/// `text` without a trailing `.tmp` (the temporary file of an atomic write).
fn without_tmp(name: &str) -> &str {
    name.strip_suffix(".tmp").unwrap_or(name)
}

fn all_digits(text: &str) -> bool {
    !text.is_empty() && text.bytes().all(|b| b.is_ascii_digit())
}

/// `dump-step-N-rank-R.csv`.
fn is_dump(name: &str) -> bool {
    let Some(middle) = name
        .strip_prefix("dump-step-")
        .and_then(|rest| rest.strip_suffix(".csv"))
    else {
        return false;
    };
    middle
        .split_once("-rank-")
        .is_some_and(|(step, rank)| all_digits(step) && all_digits(rank))
}

/// The step of `step-NNNNNNN.pvtu` or `step-NNNNNNN-rank-R.vtu` (a snapshot piece), `None`
/// for any other name.
fn snapshot_piece_step(name: &str) -> Option<usize> {
    let rest = without_tmp(name).strip_prefix("step-")?;
    let step = match rest.strip_suffix(".pvtu") {
        Some(step) => step,
        None => {
            let (step, rank) = rest.strip_suffix(".vtu")?.split_once("-rank-")?;
            all_digits(rank).then_some(step)?
        }
    };
    all_digits(step).then(|| step.parse().ok()).flatten()
}

/// Whether `name`, a file of the output directory, is a result of an earlier run that this
/// run removes: every result file, except, in a restart into this directory (`continuing`),
/// those it continues.
fn is_stale(name: &str, continuing: bool) -> bool {
    if name == CHECKPOINT {
        return false;
    }
    let base = without_tmp(name);
    if CONTINUED.contains(&base) {
        return !continuing;
    }
    REWRITTEN.contains(&base) || is_dump(name)
}

/// Whether the restart checkpoint `checkpoint` lies in `dir` (the same directory, however
/// spelt): the restart then continues the run there.
pub fn restart_continues_in(checkpoint: Option<&Path>, dir: &Path) -> bool {
    let Some(parent) = checkpoint.and_then(Path::parent) else {
        return false;
    };
    let parent = if parent.as_os_str().is_empty() {
        Path::new(".")
    } else {
        parent
    };
    match (parent.canonicalize(), dir.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

fn io_failure(path: &Path, what: &str, error: std::io::Error) -> Failure {
    Failure::Io(format!("{}: {what}: {error}", path.display()))
}

fn remove_file(path: &Path) -> Result<(), Failure> {
    std::fs::remove_file(path)
        .map_err(|e| io_failure(path, "cannot remove an earlier run's file", e))
}

/// Creates the output directory (rank 0) and removes the results of an earlier run in it
/// (module docs): a fresh run, or a restart from a checkpoint elsewhere, removes all of them;
/// a restart into the checkpoint's directory (`continuing_from`: the checkpoint's step) keeps
/// what it continues, and of the snapshots only those up to that step (an earlier attempt's
/// later ones are not this run's). So the directory never holds another run's files beside
/// this run's, and never looks complete (`summary.json`) before this run has finished.
/// Returns what was removed, for a note.
pub fn prepare(dir: &Path, continuing_from: Option<usize>) -> Result<Vec<String>, Failure> {
    let continuing = continuing_from.is_some();
    std::fs::create_dir_all(dir)
        .map_err(|e| io_failure(dir, "cannot create the output directory", e))?;
    let mut removed = Vec::new();
    let entries = std::fs::read_dir(dir)
        .map_err(|e| io_failure(dir, "cannot list the output directory", e))?;
    let mut names: Vec<String> = entries
        .filter_map(|entry| entry.ok())
        .filter(|entry| entry.file_type().is_ok_and(|t| t.is_file()))
        .filter_map(|entry| entry.file_name().into_string().ok())
        .collect();
    names.sort();
    for name in names {
        if is_stale(&name, continuing) {
            remove_file(&dir.join(&name))?;
            removed.push(name);
        }
    }
    let snapshots = dir.join(crate::output::vtk::SNAPSHOT_DIR);
    if snapshots.is_dir() {
        let entries = std::fs::read_dir(&snapshots)
            .map_err(|e| io_failure(&snapshots, "cannot list the snapshots", e))?;
        let mut pieces = 0;
        for entry in entries.filter_map(|entry| entry.ok()) {
            let is_file = entry.file_type().is_ok_and(|t| t.is_file());
            if let (true, Ok(name)) = (is_file, entry.file_name().into_string()) {
                let step = snapshot_piece_step(&name);
                if step.is_some_and(|step| continuing_from.is_none_or(|last| step > last)) {
                    remove_file(&entry.path())?;
                    pieces += 1;
                }
            }
        }
        // only if that emptied it: anything else in it is not ours
        let emptied = !continuing && std::fs::remove_dir(&snapshots).is_ok();
        if pieces > 0 || emptied {
            removed.push(format!(
                "{}/ ({pieces} files{})",
                crate::output::vtk::SNAPSHOT_DIR,
                if emptied { "" } else { "; other files kept" }
            ));
        }
    }
    Ok(removed)
}

/// Finishes the results in `dir` (rank 0): the probe plot of a flow run (`with_plot`; a
/// failure to draw it is a warning, the results are complete without it), drawn from the
/// summary in memory, then `summary.json`, last, so that a directory with a summary holds a
/// finished result. Returns the plot's path, if drawn.
pub fn finish(dir: &Path, summary: &Summary, with_plot: bool) -> Result<Option<PathBuf>, Failure> {
    let plot = if with_plot {
        let drawn = serde_json::to_value(summary)
            .map_err(|e| format!("cannot serialise the summary: {e}"))
            .and_then(|json| {
                crate::output::plot::write_run_plot(dir, json).map_err(|e| e.to_string())
            });
        match drawn {
            Ok(path) => Some(path),
            Err(error) => {
                eprintln!("warning: no probe plot: {error}");
                None
            }
        }
    } else {
        None
    };
    summary
        .write(dir)
        .map_err(|e| io_failure(dir, "cannot write summary.json", e))?;
    Ok(plot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_our_result_files_are_stale() {
        for name in [
            "summary.json",
            "summary.json.tmp",
            "probes.png",
            "plot.png",
            "front.csv",
            "drop.csv",
            "solution.csv",
            "final-state.csv",
            "dump-step-12-rank-1.csv",
            "checkpoint.bin.tmp",
        ] {
            assert!(is_stale(name, false), "{name}");
            assert!(is_stale(name, true), "{name} (restart)");
        }
        assert!(!is_stale(CHECKPOINT, false) && !is_stale(CHECKPOINT, true));
        for name in ["probes.csv", "snapshots.pvd"] {
            assert!(is_stale(name, false), "{name}");
            assert!(!is_stale(name, true), "{name} is continued by a restart");
        }
        for name in [
            "notes.txt",
            "probes.csv.bak",
            "my-summary.json",
            "dump-step-x-rank-1.csv",
            "dump-step-1.csv",
            "case.toml",
        ] {
            assert!(!is_stale(name, false), "{name} is not ours");
        }
    }

    #[test]
    fn snapshot_pieces_by_pattern() {
        for (name, step) in [
            ("step-0000001.pvtu", 1),
            ("step-0000001-rank-0.vtu", 1),
            ("step-0012345-rank-11.vtu.tmp", 12345),
        ] {
            assert_eq!(snapshot_piece_step(name), Some(step), "{name}");
        }
        for name in [
            "step-1.png",
            "step-.pvtu",
            "mystep-0000001.pvtu",
            "step-0000001-rank-.vtu",
        ] {
            assert_eq!(snapshot_piece_step(name), None, "{name}");
        }
    }
}
