//! What a run records of itself: `summary.json`'s `provenance` (command line, executable and
//! its hash, hosts, library versions, start time) and `case-as-run.toml`, the case file as it
//! was run, from which the run can be made again in its own directory.

mod common;

use common::{chlmps_binary, mpirun, read_summary, repo_root, scratch_dir, Finished};
use std::path::Path;
use std::time::{Duration, SystemTime};

const LIMIT: Duration = Duration::from_secs(60);

fn ok(finished: &Finished) {
    assert!(!finished.timed_out, "{}", finished.describe());
    assert!(finished.survivors.is_empty(), "{}", finished.describe());
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
}

/// FNV-1a, 64 bits, written out here independently of the code's.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |hash, &b| {
        (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn strings(value: &serde_json::Value) -> Vec<String> {
    value
        .as_array()
        .unwrap_or_else(|| panic!("{value} is not an array"))
        .iter()
        .map(|v| v.as_str().expect("a string").to_string())
        .collect()
}

fn text(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn a_run_records_its_command_build_hosts_and_case_and_reruns_from_its_copy() {
    let dir = scratch_dir("provenance");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // a file of the user's that happens to live in the output directory is left alone
    std::fs::write(out.join("case.toml"), "# the user's own notes\n").unwrap();
    let case_path = repo_root().join("cases/diffusion-L10.toml");
    // a copy elsewhere, so that the test can tell the two files apart by content
    let original = text(&case_path) + "# copied for the provenance test\n";
    let case = dir.join("diffusion.toml");
    std::fs::write(&case, &original).unwrap();
    let (case_arg, out_arg) = (case.display().to_string(), out.display().to_string());
    let before = SystemTime::now();
    let args = ["run", &case_arg, "--out", &out_arg, "-ppe_ksp_rtol", "1e-9"];
    ok(&mpirun(2, &args, LIMIT));

    let summary = read_summary(&out);
    let provenance = &summary["provenance"];
    let mut expected = vec![chlmps_binary().to_string()];
    expected.extend(args.iter().map(|a| a.to_string()));
    assert_eq!(strings(&provenance["command_line"]), expected);
    let binary = std::fs::read(chlmps_binary()).unwrap();
    assert_eq!(
        provenance["executable_hash"].as_str().unwrap(),
        format!("{:016x}", fnv1a(&binary))
    );
    let started = humantime::parse_rfc3339(provenance["started_utc"].as_str().unwrap())
        .expect("started_utc is RFC 3339");
    let slack = Duration::from_secs(2);
    assert!(started + slack >= before && started <= SystemTime::now());
    // both ranks run on this machine: one host, named once
    let hosts = strings(&provenance["hosts"]);
    assert_eq!(hosts.len(), 1, "{hosts:?}");
    assert!(!hosts[0].is_empty());
    let petsc = provenance["petsc"].as_str().unwrap();
    assert!(petsc.starts_with("Petsc Release Version 3."), "{petsc}");
    let hypre: Vec<&str> = provenance["hypre"].as_str().unwrap().split('.').collect();
    assert!(hypre.len() == 3 && hypre.iter().all(|p| p.parse::<u32>().is_ok()));
    let mpi = provenance["mpi_library"].as_str().unwrap();
    assert!(
        mpi.starts_with("Open MPI v") && !mpi.contains('\0'),
        "{mpi:?}"
    );

    let copy = out.join(provenance["case_copy"].as_str().unwrap());
    assert_eq!(copy, out.join("case-as-run.toml"));
    assert_eq!(text(&copy), original);
    assert_eq!(text(&out.join("case.toml")), "# the user's own notes\n");

    // the case file changes; the run is made again from its copy, in its own directory
    std::fs::write(&case, "this is no longer a case file\n").unwrap();
    let first_solution = text(&out.join("solution.csv"));
    let copy_arg = copy.display().to_string();
    ok(&mpirun(
        2,
        &["run", &copy_arg, "--out", &out_arg, "-ppe_ksp_rtol", "1e-9"],
        LIMIT,
    ));
    assert_eq!(text(&copy), original);
    assert_eq!(text(&out.join("solution.csv")), first_solution);
    assert_eq!(read_summary(&out)["case_file"].as_str().unwrap(), copy_arg);
}
