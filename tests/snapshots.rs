//! Snapshots read back by an independent reader: meshio (Debian's python3-meshio, installed
//! by ci/deps) reads every rank's VTU (raw binary appended data); the PVD and PVTU are
//! parsed as XML by Python's ElementTree (meshio does not read PVTU). A 2-rank run of the
//! coarse tank at rest, a few steps, a snapshot after every step: every PVD entry must list
//! one piece per rank and their points must add up to the run's particle count; the last
//! snapshot's pressure, position, kind and owner must equal the final state the run writes
//! (CHLMPS_FINAL_STATE), particle by particle.

mod common;

use common::{mpirun_with_env, read_summary, scratch_dir, write_case};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(300);

/// Reads the snapshot series of an output directory and prints, as JSON, every entry's
/// time, piece count and point total, and the last entry's fields by global id.
const READER: &str = r#"
import json, os, sys
import xml.etree.ElementTree as ET
import meshio
out = sys.argv[1]
pvd = ET.parse(os.path.join(out, "snapshots.pvd")).getroot()
assert pvd.get("type") == "Collection", pvd.get("type")
entries = []
last = None
for ds in pvd.iter("DataSet"):
    pvtu_path = os.path.join(out, ds.get("file"))
    pvtu = ET.parse(pvtu_path).getroot()
    assert pvtu.get("type") == "PUnstructuredGrid", pvtu.get("type")
    declared = sorted(a.get("Name") for a in pvtu.find("PUnstructuredGrid/PPointData"))
    pieces = [p.get("Source") for p in pvtu.iter("Piece")]
    points = 0
    fields = {"global_id": [], "pressure": [], "x": [], "y": [], "kind": [], "rank": [], "surface": []}
    for k, source in enumerate(pieces):
        mesh = meshio.read(os.path.join(os.path.dirname(pvtu_path), source))
        assert sorted(mesh.point_data) == declared, (sorted(mesh.point_data), declared)
        assert mesh.cells[0].type == "vertex" and len(mesh.cells[0].data) == len(mesh.points)
        points += len(mesh.points)
        d = mesh.point_data
        fields["global_id"] += [int(v) for v in d["global_id"]]
        fields["pressure"] += [float(v) for v in d["pressure"]]
        fields["x"] += [float(v) for v in mesh.points[:, 0]]
        fields["y"] += [float(v) for v in mesh.points[:, 1]]
        fields["kind"] += [int(v) for v in d["kind"]]
        fields["rank"] += [int(v) for v in d["rank"]]
        fields["surface"] += [int(v) for v in d["free_surface"]]
        assert all(int(r) == k for r in d["rank"]), "piece %d holds another rank's particles" % k
    entries.append({"time": float(ds.get("timestep")), "pieces": len(pieces), "points": points})
    last = fields
print(json.dumps({"entries": entries, "last": last}))
"#;

/// The Python that has meshio: Debian's (`/usr/bin/python3`, where ci/deps installs
/// python3-meshio) first, then `python3` on the PATH.
fn python_with_meshio() -> String {
    for python in ["/usr/bin/python3", "python3"] {
        let ok = Command::new(python)
            .args(["-c", "import meshio"])
            .status()
            .is_ok_and(|s| s.success());
        if ok {
            return python.to_string();
        }
    }
    panic!("no python3 with meshio: run ci/deps (it installs python3-meshio)");
}

/// The coarse tank at rest, `steps` steps of 2^-10 s, a snapshot after every step.
fn coarse_tank(steps: usize) -> String {
    let text = std::fs::read_to_string(common::repo_root().join("cases/hydrostatic.toml"))
        .expect("read case");
    text.replace("d0 = 0.005", "d0 = 0.01")
        .replace("dt_max = 1e-4", "dt_max = 0.0009765625")
        .replace(
            "end = 0.5",
            &format!("end = {}", steps as f64 * 0.0009765625),
        )
        .replace("interval = 0.01", "interval = 1e-9")
}

#[test]
fn snapshots_read_back_with_meshio_match_the_run() {
    let python = python_with_meshio();
    let dir = scratch_dir("snapshots");
    let case = write_case(&dir, "case.toml", &coarse_tank(3));
    let out = dir.join("out").display().to_string();
    let finished = mpirun_with_env(
        2,
        &[("CHLMPS_FINAL_STATE", "1")],
        &["run", &case, "--out", &out, "--quiet"],
        LIMIT,
    );
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    let summary = read_summary(Path::new(&out));
    let particles = summary["results"]["particles"].as_u64().unwrap() as usize;
    assert_eq!(summary["results"]["snapshots"], 3);

    let read = Command::new(&python)
        .args(["-c", READER, &out])
        .output()
        .expect("run python");
    assert!(
        read.status.success(),
        "the reader failed:\n{}",
        String::from_utf8_lossy(&read.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&read.stdout).expect("reader JSON");
    let entries = report["entries"].as_array().unwrap();
    assert_eq!(entries.len(), 3, "{report}");
    for (k, entry) in entries.iter().enumerate() {
        assert_eq!(entry["pieces"], 2, "{entry}");
        assert_eq!(
            entry["points"].as_u64().unwrap() as usize,
            particles,
            "{entry}"
        );
        let expected = (k + 1) as f64 * 0.0009765625;
        assert!(
            (entry["time"].as_f64().unwrap() - expected).abs() < 1e-12,
            "{entry}"
        );
    }

    // the last snapshot against the final state, particle by particle
    let state = std::fs::read_to_string(Path::new(&out).join("final-state.csv")).unwrap();
    let mut expected: BTreeMap<u64, (String, f64, f64, f64)> = BTreeMap::new();
    for line in state.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let number = |k: usize| f[k].parse::<f64>().unwrap();
        expected.insert(
            f[0].parse().unwrap(),
            (f[1].to_string(), number(2), number(3), number(6)),
        );
    }
    let last = &report["last"];
    let column = |name: &str| last[name].as_array().unwrap().clone();
    let (ids, pressure, x, y, kind) = (
        column("global_id"),
        column("pressure"),
        column("x"),
        column("y"),
        column("kind"),
    );
    assert_eq!(ids.len(), expected.len());
    let kinds = ["Fluid", "Wall", "Dummy", "Inflow", "Dirichlet"];
    let mut p_max = 0.0f64;
    for k in 0..ids.len() {
        let id = ids[k].as_u64().unwrap();
        let (ref kind_name, ex, ey, ep) = expected[&id];
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        assert!(close(pressure[k].as_f64().unwrap(), ep), "pressure of {id}");
        assert!(close(x[k].as_f64().unwrap(), ex) && close(y[k].as_f64().unwrap(), ey));
        assert_eq!(
            kinds[kind[k].as_u64().unwrap() as usize],
            kind_name,
            "kind of {id}"
        );
        p_max = p_max.max(ep);
    }
    // a tank at rest: the bottom pressure is near rho g h = 981 Pa, and a free surface exists
    assert!(p_max > 500.0, "max pressure {p_max}");
    let surface = column("surface")
        .iter()
        .filter(|v| v.as_u64() == Some(1))
        .count();
    let ranks: std::collections::BTreeSet<u64> =
        column("rank").iter().map(|v| v.as_u64().unwrap()).collect();
    assert!(surface > 0, "no free-surface particle flagged");
    assert_eq!(ranks.len(), 2);
    eprintln!(
        "{} snapshots of {particles} points on 2 ranks; max p {p_max:.1} Pa; {surface} surface",
        entries.len()
    );
}
