#!/usr/bin/env python3
"""Regenerates the README's plots (docs/img/NAME.png), one per test of the paper, from real
runs of the release binary drawn by `chlmps plot`.

The flow runs (§4.1-§4.4, HL and CHL, the case files as shipped but for the Laplacian) go
through ci/tanktables/runs.py: cached under target/tables/ by the binary's hash and the case
text, so they are the very runs of ci/tables' Table 1 and jets table (one regenerates the
other's for free) and a rerun with the same binary draws without running. The §4.5 diffusion
runs take about a second and are not cached (runs.py reads probes.csv, which they have not).

A run that blows up stops the script: a plot of an unfinished run would pass for a result.

Usage: ci/plots.py [NAME ...]  (default: every plot; names: see PLOTS)
Called by ci/plots (which builds the binary and sets the MPI environment first).
"""

import subprocess
import sys

from tanktables import runs
from tanktables import tables as tank_tables

ROOT = runs.ROOT
IMAGES = ROOT / "docs" / "img"
DIFFUSION_RUNS = ROOT / "target" / "plots" / "runs"


def fail(message):
    sys.exit(f"ci/plots: {message}")


def finished(outcome):
    if outcome["status"] != "done":
        fail(f"{outcome['label']}: blew up at t = {outcome['time']} s: {outcome['reason']}")
    return ROOT / outcome["run_dir"]


def tank(case_path):
    """HL and CHL runs of a tank case at its own d0 (10 mm): Table 1's 10 mm runs."""
    return [finished(tank_tables.outcome(case_path, scheme)) for scheme in ("hl", "chl")]


def jet(case_path):
    """HL and CHL runs of a jet case (the jets table's runs), or of the elliptical drop (the
    drop table's)."""
    stem = case_path.split("/")[-1][:-5]
    return [finished(runs.run(runs.set_laplacian(runs.case_text(case_path), scheme),
                              f"{stem}-{scheme}"))
            for scheme in ("hl", "chl")]


def diffusion():
    """The case files of §4.5 as shipped (CHL); each run's summary holds the steady solves of
    every Laplacian, HL and CHL among them, so one run per L/D is enough."""
    dirs = []
    for divisions in (10, 100):
        case = ROOT / f"cases/diffusion-L{divisions}.toml"
        out = DIFFUSION_RUNS / f"diffusion-L{divisions}"
        print(f"ci/plots:   {case.name}: running", file=sys.stderr, flush=True)
        result = subprocess.run(runs.command(case, out), cwd=ROOT, env=runs.ENV,
                                capture_output=True, text=True)
        if result.returncode != 0:
            fail(f"`{' '.join(runs.command(case, out))}` exited {result.returncode}\n"
                 f"{result.stdout[-2000:]}{result.stderr[-4000:]}")
        dirs.append(out)
    return dirs


# name -> (the run directories, extra `chlmps plot` arguments)
PLOTS = {
    # Figs. 3-4: the last 0.1 s (ten periods of g_d) keep the 100 Hz oscillation readable.
    "sinusoidal": (lambda: tank("cases/sinusoidal.toml"), ["--from", "0.3"]),
    "exponential": (lambda: tank("cases/exponential.toml"), []),
    # Figs. 9 and 14: the samples' noise (about 350 Pa, the jets table) would hide HL against
    # CHL; their moving mean over 0.02 s (100 samples) does not.
    "jet": (lambda: jet("cases/jet-coarse.toml"), ["--smooth", "0.02"]),
    "perturbed-jet": (lambda: jet("cases/perturbed-jet-coarse.toml"), ["--smooth", "0.02"]),
    "diffusion": (diffusion, []),
    # the elliptical drop's centre pressure against the exact one (the drop table's runs)
    "elliptical-drop": (lambda: jet("cases/elliptical-drop.toml"), []),
    # the swaying tank's wall gauges against linear theory (the sloshing table's 10 mm runs)
    "sloshing": (lambda: jet("cases/sloshing.toml"), []),
}


def main(argv):
    unknown = [n for n in argv if n not in PLOTS]
    if unknown:
        fail(f"no plot named {', '.join(unknown)}; known: {', '.join(PLOTS)}")
    IMAGES.mkdir(parents=True, exist_ok=True)
    for name in argv or list(PLOTS):
        print(f"ci/plots: {name}", file=sys.stderr, flush=True)
        make_runs, extra = PLOTS[name]
        dirs = make_runs()
        out = IMAGES / f"{name}.png"
        command = [str(runs.BINARY), "plot", *map(str, dirs), "--out", str(out), *extra]
        result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
        if result.returncode != 0:
            fail(f"`{' '.join(command)}` exited {result.returncode}\n{result.stderr}")
        print(f"ci/plots:   wrote {out.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
