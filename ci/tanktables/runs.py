"""Tank runs for the README tables: case-file edits and a cache of run outcomes.

Every table runs a case file of cases/ with only what it varies substituted (the Laplacian,
d0, the disorder line, a [scheme] switch): the edits below fail loudly when the line they
change is not there exactly once, so a case file cannot drift away from the tables silently.

A run's outcome is cached under target/tables/cache/ by the SHA-256 of the binary, the rank
count, the command line and the case text, so regenerating one table does not redo runs that
another table (or an earlier call) already made, and any rebuild of the binary or edit of a
case file reruns what it touches. The run directories (case.toml, stdout, stderr,
summary.json, probes.csv, dumps) are kept in target/tables/runs/ (git-ignored).

An outcome is either {"status": "done", "summary": ...} or, for a run that blew up (exit 4
with "step N, t = T s: reason" on stderr), {"status": "blew-up", "step", "time", "reason"}:
a blow-up is a result, not an error. Anything else (bad input, a PETSc error) stops the table.
"""

import csv
import hashlib
import json
import os
import re
import statistics
import subprocess
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent
BINARY = ROOT / "target" / "release" / "chlmps"
WORK = ROOT / "target" / "tables"
RANKS = 2
# as ci/env.sh: OpenMPI refuses to run as root without these (this machine and CI run as root)
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
TRANSIENT_END = 0.01   # s, as summary.json's "after transient" figures
BLOW_UP = re.compile(r"step (\d+), t = ([-+0-9.eE]+) s: ([^;\n]*)")


def fail(message):
    sys.exit(f"ci/tables: {message}")


# ---- case-file edits -------------------------------------------------------------------------

def case_text(case_path):
    return (ROOT / case_path).read_text()


def _one(text, pattern, replacement, what):
    edited, count = re.subn(pattern, replacement, text, flags=re.MULTILINE)
    if count != 1:
        fail(f"expected exactly one {what} line in the case text, found {count}")
    return edited


def set_laplacian(text, scheme):
    return _one(text, r'^laplacian = "[a-z0-9-]+"', f'laplacian = "{scheme}"', "`laplacian = ...`")


def set_d0(text, d0):
    return _one(text, r"^d0 = [0-9.eE+-]+", f"d0 = {d0!r}", "`d0 = ...`")


def set_disorder(text, disorder):
    """Replaces the `disorder = { ... }` line of [initial] with `disorder = DISORDER`."""
    return _one(text, r"^disorder = \{[^}\n]*\}", f"disorder = {disorder}", "`disorder = {...}`")


def set_normalisation(text, value):
    return _one(text, r'^laplacian_normalisation = "[a-z-]+"',
                f'laplacian_normalisation = "{value}"', "`laplacian_normalisation = ...`")


def correction_support_edit(value):
    """The line edit (pattern, replacement) that sets `correction_support = "VALUE"`: a line
    added before `laplacian_normalisation` (the case files leave it at its default,
    `with-dummies`)."""
    return (r"^laplacian_normalisation = ",
            f'correction_support = "{value}"\nlaplacian_normalisation = ')


def set_correction_support(text, value):
    return _one(text, *correction_support_edit(value), "`laplacian_normalisation = ...`")


# The second free-surface criterion (the neighbour count) off, as a line edit (pattern,
# replacement) for the tables that take lists of them
NO_NEIGHBOUR_CRITERION = (r"^surface_neighbour_ratio = .*\n", "")


def drop_neighbour_criterion(text):
    """Removes `surface_neighbour_ratio = ...` (the second free-surface criterion: off)."""
    return _one(text, *NO_NEIGHBOUR_CRITERION, "`surface_neighbour_ratio = ...`")


def drop_shifting(text):
    """Removes the [scheme.shifting] table (its header up to the next table header)."""
    return _one(text, r"^\[scheme\.shifting\].*\n(?:(?!\[).*\n)*", "", "`[scheme.shifting]`")


# The mirror wall: dummy particles at the pressure of their nearest wall particle (plus the
# hydrostatic difference), in the Laplacian and the gradient (src/fluid/dummies.rs); as a line
# edit (pattern, replacement) for the tables that take lists of them
DUMMIES_AT_WALL_PRESSURE = (r'^gradient = "gc"', 'gradient = "gc"\ndummy_pressure = "nearest-wall"')


def set_dummies_at_wall_pressure(text):
    return _one(text, *DUMMIES_AT_WALL_PRESSURE, '`gradient = "gc"`')


DEFAULT_COLLISION_DISTANCE = 0.8   # `[scheme.collision] distance_over_d0`'s default (d0)


def collision_distance_edit(distance_over_d0):
    """The line edit (pattern, replacement) that sets `[scheme.collision] distance_over_d0`:
    the table's header and the `distance_over_d0` line right under it where the case has one
    (cases/sloshing.toml's 0.9; the others leave it at its default). The default is set by
    leaving the key out, so that such a run is the same, and the same cache entry, as that of
    a case that never set it."""
    setting = ("" if distance_over_d0 == DEFAULT_COLLISION_DISTANCE
               else f"\ndistance_over_d0 = {distance_over_d0:g}")
    return (r"^\[scheme\.collision\].*(?:\ndistance_over_d0\s*=.*)?$",
            f"[scheme.collision]{setting}")


def drop_collision(text):
    """Removes the [scheme.collision] table (its header and the comment lines under it)."""
    return _one(text, r"^\[scheme\.collision\].*\n(?:#.*\n)*", "", "`[scheme.collision]`")


# ---- cached runs -----------------------------------------------------------------------------

_binary_hash = None


def binary_hash():
    global _binary_hash
    if _binary_hash is None:
        if not BINARY.exists():
            fail(f"{BINARY} does not exist; run ci/tables (it builds it) or cargo build --release")
        _binary_hash = hashlib.sha256(BINARY.read_bytes()).hexdigest()
    return _binary_hash


def command(case, out):
    return ["mpirun", "-n", str(RANKS), "--bind-to", "none", str(BINARY), "run", str(case),
            "--out", str(out), "--quiet"]


def run_key(text):
    """The cache key of a run: the binary, the ranks, the command and the case's content (its
    parsed TOML, so that editing a case file's comments does not invalidate its runs)."""
    try:
        content = json.dumps(tomllib.loads(text), sort_keys=True, default=str)
    except tomllib.TOMLDecodeError:
        content = text
    h = hashlib.sha256()
    for part in (binary_hash(), str(RANKS), " ".join(command("CASE", "OUT")), content):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()


def run(text, label):
    """The outcome of running case text `text` (cached); `label` names it in progress lines."""
    key = run_key(text)
    cache = WORK / "cache" / f"{key}.json"
    if cache.exists():
        print(f"ci/tables:   {label}: cached", file=sys.stderr)
        return derived(json.loads(cache.read_text()), cache)
    out = WORK / "runs" / f"{re.sub(r'[^A-Za-z0-9.-]+', '-', label)}-{key[:10]}"
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("dump-*.csv"):
        old.unlink()
    (out / "summary.json").unlink(missing_ok=True)
    case = out / "case.toml"
    case.write_text(text)
    print(f"ci/tables:   {label}: running ({out.relative_to(ROOT)})", file=sys.stderr, flush=True)
    start = time.monotonic()
    result = subprocess.run(command(case, out), cwd=ROOT, env=ENV, capture_output=True, text=True)
    wall = time.monotonic() - start
    (out / "stdout").write_text(result.stdout)
    (out / "stderr").write_text(result.stderr)
    blow_up = BLOW_UP.search(result.stderr)
    if result.returncode == 0 and (out / "summary.json").exists():
        outcome = {"status": "done", "summary": json.loads((out / "summary.json").read_text())}
    elif result.returncode != 0 and blow_up:
        # exit 4 from chlmps; mpirun may report a rank's MPI_Abort with its own code
        step, t, reason = blow_up.groups()
        outcome = {"status": "blew-up", "step": int(step), "time": float(t),
                   "reason": reason.strip()}
    else:
        fail(f"{label}: `{' '.join(command(case, out))}` exited {result.returncode} without a "
             f"result or a blow-up message\n{result.stdout[-2000:]}{result.stderr[-4000:]}")
    outcome["label"] = label
    outcome["wall_seconds"] = round(wall, 1)
    outcome["run_dir"] = str(out.relative_to(ROOT))
    print(f"ci/tables:   {label}: {describe(outcome)} ({wall:.0f} s)", file=sys.stderr)
    return derived(outcome, cache)


def store(outcome, cache):
    cache.parent.mkdir(parents=True, exist_ok=True)
    partial = cache.with_suffix(".tmp")
    partial.write_text(json.dumps(outcome, indent=1) + "\n")
    partial.replace(cache)


def derived(outcome, cache):
    """Adds what summary.json does not hold, from the run's probes.csv, and caches the outcome:
    max and mean |n/n0 - 1| at B after the start transient (t > TRANSIENT_END; the whole-run
    maximum of an irregular start is its first sample, set by the disorder near B)."""
    if outcome["status"] == "done" and "pnd_after_transient" not in outcome:
        series = ROOT / outcome["run_dir"] / "probes.csv"
        if not series.exists():
            fail(f"{outcome['label']}: {series} is gone; delete {cache} to rerun")
        with series.open() as f:
            deviations = [abs(float(r["B.pnd-ratio"]) - 1) for r in csv.DictReader(f)
                          if float(r["time"]) > TRANSIENT_END and "B.pnd-ratio" in r]
        if deviations:  # tanks only: the jets have no probe B
            outcome["pnd_after_transient"] = {"max": max(deviations),
                                              "mean": sum(deviations) / len(deviations)}
    spread = outcome.get("steady_spread")
    stale = spread is None or any("moving_mean_scatter" not in v for v in spread.values())
    if outcome["status"] == "done" and stale:
        outcome["steady_spread"] = steady_spread(outcome, cache)
    if not cache.exists() or json.loads(cache.read_text()) != outcome:
        store(outcome, cache)
    return outcome


def steady_spread(outcome, cache):
    """For each probe with a steady window (the jets): the robust noise of its samples in that
    window, 1.4826 x the median absolute deviation from their median (the standard deviation
    of normal noise, blind to a few outliers), their median, and the largest sample."""
    windows = {p["name"]: p["steady"] for p in outcome["summary"]["results"].get("probes", [])
               if p.get("steady")}
    if not windows:
        return {}
    series = ROOT / outcome["run_dir"] / "probes.csv"
    if not series.exists():
        fail(f"{outcome['label']}: {series} is gone; delete {cache} to rerun")
    with series.open() as f:
        records = list(csv.DictReader(f))
    spread = {}
    for name, window in windows.items():
        rows = [(float(r["time"]), float(r[f"{name}.pressure"])) for r in records
                if window["window_start"] <= float(r["time"]) <= window["window_end"]]
        series_values = [v for _, v in rows]
        values = sorted(series_values)
        median = statistics.median(values)
        deviation = statistics.median(abs(v - median) for v in values)
        # the scatter of 10 ms moving means: what is left of the noise once it is averaged
        # over 10 ms (50 steps at dt = 2e-4 s)
        step = (rows[-1][0] - rows[0][0]) / max(len(rows) - 1, 1)
        width = max(1, round(0.01 / step)) if step > 0 else 1
        sums = [0.0]
        for v in series_values:
            sums.append(sums[-1] + v)
        means = [(sums[k + width] - sums[k]) / width for k in range(len(series_values) - width + 1)]
        spread[name] = {"median": median, "robust_noise": 1.4826 * deviation,
                        "largest": values[-1], "samples": len(values),
                        "moving_mean_scatter": statistics.pstdev(means) if len(means) > 1 else 0.0}
    return spread


# ---- reading an outcome ----------------------------------------------------------------------

def describe(outcome):
    if outcome["status"] == "blew-up":
        return f"blew up at t = {outcome['time']:.4f} s"
    return "done"


def steady_probe(outcome):
    """The first probe of a done run with a steady window (a jet's stagnation point)."""
    return next(p for p in outcome["summary"]["results"]["probes"] if p.get("steady"))


def probe(outcome, name):
    probes = outcome["summary"]["results"]["probes"]
    found = [p for p in probes if p["name"] == name]
    if len(found) != 1:
        fail(f"{outcome['label']}: summary.json has no single probe named {name}")
    return found[0]


def figures(outcome):
    """The figures the tank tables show, or None for a run that blew up."""
    if outcome["status"] != "done":
        return None
    a, b = probe(outcome, "A"), probe(outcome, "B")
    results = outcome["summary"]["results"]
    return {
        "rmse": a["rmse_vs_analytic"],
        "rmse_after": a["rmse_vs_analytic_after_transient"],
        "pnd_max": b["max_abs_deviation_from_one"],
        "pnd_mean": b["mean_abs_deviation_from_one"],
        "pnd_max_after": outcome["pnd_after_transient"]["max"],
        "max_speed": results["max_speed"],
        "all_inside": results["all_inside"],
        "particles": results["particles"],
        "steps": results["steps"],
    }
