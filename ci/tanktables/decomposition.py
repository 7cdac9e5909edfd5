"""The decomposition over ranks: recursive coordinate bisection against slabs along x
(docs/decomposition.md; `chlmps run --decomposition`).

Each configuration is a shipped case at a size where the halo matters (the dam break at
d0 = a/224, 107 090 particles, bench's 10^5 size; the elliptical drop at R/d0 = 100, a square
domain; the §4.3 jet at d0 = 2.5 mm, restarted from its developed state at t = 0.45 s, as
`ci/bench --jet` does, here from a checkpoint written on 1 rank, so that every rank count
balances it afresh), run for a few steps on 2, 4, 8 and 16 ranks (oversubscribed: this machine has 2
cores, so the table reports what the decomposition does, counts, not times) with
`--decomposition bisection` and `--decomposition slabs`. From summary.json's `domain` report:
the cuts' axes, the imbalance, the halo copies of the largest rank and of all ranks, and the
largest ratio of a rank's halo to its owned particles. The last column compares the two
decompositions' recorded series (probes.csv and front.csv or drop.csv) at the same rank
count: the largest difference relative to its column's largest magnitude, which the
solver's tolerance (rtol 1e-12) and the summation order bound.

Not cached: the 24 runs and the jet's developed state take about 5 minutes.
"""

import csv
import json
import math
import re
import shutil
import subprocess
import sys

from . import runs

STEPS = 5
RANK_COUNTS = [2, 4, 8, 16]
RULES = ["bisection", "slabs"]
PETSC = ["-ppe_ksp_rtol", "1e-12"]
COLUMN_WIDTH = 0.146   # a, as cases/dambreak.toml
# (label, case file, d0, recorded CSVs)
CASES = [
    ("dam break (`dambreak.toml`, d0 = a/224)", "cases/dambreak.toml", COLUMN_WIDTH / 224,
     ["probes.csv", "front.csv"]),
    ("elliptical drop (`elliptical-drop.toml`, R/d0 = 100)", "cases/elliptical-drop.toml", 0.01,
     ["probes.csv", "drop.csv"]),
]


JET_DEVELOPED = 0.45   # s, as ci/bench_jet.py


def run(case, ranks, rule, out, restart=None):
    """`STEPS` steps of `case` (after the checkpoint `restart` = (file, step), if given)."""
    if out.exists():
        shutil.rmtree(out)
    first = restart[1] if restart else 0
    command = ["mpirun", "--oversubscribe", "-n", str(ranks), "--bind-to", "none",
               str(runs.BINARY), "run", str(case), "--out", str(out), "--quiet",
               "--max-steps", str(first + STEPS), "--decomposition", rule, *PETSC]
    if restart:
        command += ["--restart", str(restart[0])]
    print(f"ci/tables:   {out.name}: running", file=sys.stderr, flush=True)
    result = subprocess.run(command, cwd=runs.ROOT, env=runs.ENV, capture_output=True, text=True)
    if result.returncode != 0:
        runs.fail(f"`{' '.join(command)}` exited {result.returncode}\n"
                  f"{result.stdout[-2000:]}{result.stderr[-4000:]}")
    return json.loads((out / "summary.json").read_text())["results"]["domain"]


def columns(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) if v else math.nan for v in row] for row in rows[1:]]


def largest_difference(one, other, files):
    """The largest |a - b| over the recorded CSVs, relative to its column's largest |a|."""
    worst = 0.0
    for name in files:
        (head_a, rows_a), (head_b, rows_b) = columns(one / name), columns(other / name)
        if head_a != head_b or len(rows_a) != len(rows_b):
            runs.fail(f"{name} of {one} and {other} differ in shape")
        for k in range(len(head_a)):
            pairs = [(a[k], b[k]) for a, b in zip(rows_a, rows_b)
                     if not (math.isnan(a[k]) and math.isnan(b[k]))]
            if any(math.isnan(a) or math.isnan(b) for a, b in pairs):
                return math.inf   # a NaN on one side only
            scale = max((abs(a) for a, _ in pairs), default=0.0) or 1.0
            worst = max([worst] + [abs(a - b) / scale for a, b in pairs])
    return worst


def jet_cases(work):
    """The jet's case text and its developed state: a checkpoint at JET_DEVELOPED s written on
    1 rank (the run for it takes about 1.5 min)."""
    text = runs.case_text("cases/jet.toml")
    developed = runs._one(text, r"^end = [0-9.eE+-]+", f"end = {JET_DEVELOPED!r}", "`end = ...`")
    developed = runs._one(developed, r"^\[output\]\n", "[output]\ncheckpoint_steps = 100000000\n",
                          "`[output]`")
    case = work / "jet-developed.toml"
    case.write_text(developed)
    out = work / "jet-developed"
    if out.exists():
        shutil.rmtree(out)
    print(f"ci/tables:   {out.name}: running (1 rank)", file=sys.stderr, flush=True)
    result = subprocess.run([str(runs.BINARY), "run", str(case), "--out", str(out), "--quiet"],
                            cwd=runs.ROOT, env=runs.ENV, capture_output=True, text=True)
    summary = out / "summary.json"
    if result.returncode != 0 or not (out / "checkpoint.bin").exists():
        runs.fail(f"the jet's developed state: exit {result.returncode}\n{result.stderr[-4000:]}")
    steps = json.loads(summary.read_text())["steps"]
    return text, (out / "checkpoint.bin", steps)


def decomposition():
    work = runs.WORK / "decomposition"
    work.mkdir(parents=True, exist_ok=True)
    lines = [
        "| case | ranks | decomposition | cuts (axes, tree order) | imbalance | halo, largest"
        " rank | halo, all ranks | largest halo / owned | series against slabs |",
        "|---|---:|---|---|---:|---:|---:|---:|---:|",
    ]
    configurations = [(label, runs.set_d0(runs.case_text(case_file), d0), files, None,
                       re.sub(r"[^a-z]+", "-", case_file.split("/")[-1][:-5]))
                      for label, case_file, d0, files in CASES]
    jet_text, developed = jet_cases(work)
    configurations.append((f"§4.3 jet (`jet.toml`, d0 = 2.5 mm, from t = {JET_DEVELOPED} s)",
                           jet_text, ["probes.csv"], developed, "jet"))
    for label, text, files, restart, stem in configurations:
        case = work / f"{stem}.toml"
        case.write_text(text)
        for ranks in RANK_COUNTS:
            reports, dirs = {}, {}
            for rule in RULES:
                dirs[rule] = work / f"{case.stem}-{ranks}-{rule}"
                reports[rule] = run(case, ranks, rule, dirs[rule], restart)
            for rule in RULES:
                d = reports[rule]
                owned, halo = d["particles_per_rank"], d["halo_per_rank"]
                axes = "".join(cut["axis"] for cut in d["cuts"])
                ratio = max(h / o for h, o in zip(halo, owned) if o > 0)
                if rule == "slabs":
                    against = "-"
                else:
                    worst = largest_difference(dirs[rule], dirs["slabs"], files)
                    against = ("identical" if worst == 0 else "NaN on one side"
                               if math.isinf(worst) else f"{worst:.0e}")
                lines.append(
                    f"| {label} | {ranks} | {rule} | {axes} | {d['imbalance']:.3f} | "
                    f"{max(halo)} | {sum(halo)} | {ratio:.2f} | {against} |")
    lines += [
        "",
        f"{STEPS} steps from t = 0 of each case at the size named (the jet's from its state at "
        f"t = {JET_DEVELOPED} s, checkpointed on 1 rank), with `--decomposition "
        f"bisection` (the default) or `slabs`, `{' '.join(PETSC)}`, on "
        f"{', '.join(map(str, RANK_COUNTS))} "
        "ranks (oversubscribed on this machine's 2 cores: counts, not times); from summary.json's "
        "`domain` report at the last step: the cuts' axes in the tree's pre-order, max / mean "
        "owned particles, halo copies (within re + d0 of a rank's box) of the largest rank and of "
        "all, the largest ratio of a rank's halo to its owned particles; series against slabs: "
        "the largest difference of probes.csv and front.csv / drop.csv from the slab run at the "
        "same rank count, relative to its column's largest magnitude (identical: the same to the "
        "9 significant digits the files hold). Regenerated by "
        "`ci/tables decomposition`.",
    ]
    return "\n".join(lines) + "\n"
