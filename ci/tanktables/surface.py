"""The jets-surface table: the paper's §4.3 claim as its Fig. 10 makes it. At t = 4.55 s the
HL jet shows "instabilities" (Fig. 10a1) and "unphysical pressure oscillations" near the free
surface (Fig. 10a2) that CHL improves (Fig. 10b), while at C the two agree (Fig. 9).

cases/jet.toml (HL and CHL, only the Laplacian substituted) is run to END, past the figure's
time, and its snapshots (every 0.05 s) are measured by ci/tanktables/surface_field.py: the
pressure roughness (roughness.py's residual) of the fluid layer just under the free surface
away from the plate, of the fluid on the plate and of the rest of the jet, and the sparse
particles (few fluid neighbours, away from the plate: thrown off the jet), at TIMES and over
WINDOW.

At d0 = 5 mm by default (half the paper's resolution: about 14 min per run on 2 ranks); at the
paper's 2.5 mm with `--full` (52-60 min per run).
"""

import json
import subprocess

from . import jets, runs

CASE = "cases/jet.toml"
END = 4.6            # s: the run's end, just past Fig. 10's time
FIGURE_TIME = 4.55   # s: Fig. 10
# s: the layer under the surface at earlier times too (does HL's field degrade as the run goes?)
TIMES = (1.5, 3.0, FIGURE_TIME)
WINDOW = (4.0, 4.6)  # s: every snapshot in it, for a figure less at the mercy of one instant
INTERVAL = 0.05      # s: jet.toml's output.interval
# s: the window's upper bound as handed to surface_field.py. The scheduled snapshots only: since
# 2026-12-20 a run also writes one at its end (4.6 s), which this bound leaves out, so that the
# window holds the snapshots it held before. The schedule puts the last one before END at most
# 91 steps' drift (dt <= dt_max = 2e-4 s each, 0.018 s) after 0.0002 + 91 x 0.05 = 4.5502 s,
# well below this bound, and the next one past END.
WINDOW_UPPER_BOUND = WINDOW[1] - INTERVAL / 2
RESOLUTIONS = (("5 mm", 0.005, False), ("2.5 mm (the paper's)", 0.0025, True))
HELPER = runs.ROOT / "ci" / "tanktables" / "surface_field.py"
DEBIAN_PYTHON = "/usr/bin/python3"   # has numpy and meshio (python3-meshio, ci/deps)
SPARSE_BELOW = 5   # surface_field.py's (not imported: it needs numpy, which this need not have)


def surface_outcome(scheme, d0):
    """The (cached) run of jet.toml to END with `scheme`'s Laplacian at `d0`."""
    text = runs.set_laplacian(runs.case_text(CASE), scheme)
    text = runs.set_d0(text, d0)
    text = runs._one(text, r"^end = [0-9.eE+-]+", f"end = {END}", "`end = ...`")
    return runs.run(text, f"surface-d0-{d0}-{scheme}")


def _measure(outcome):
    result = subprocess.run([DEBIAN_PYTHON, str(HELPER), str(runs.ROOT / outcome["run_dir"]),
                             str(WINDOW[0]), str(WINDOW_UPPER_BOUND), *map(str, TIMES)],
                            capture_output=True, text=True)
    if result.returncode != 0:
        runs.fail(f"{HELPER.name} on {outcome['run_dir']}: {result.stderr.strip()}")
    return json.loads(result.stdout)


def jets_surface():
    """§4.3 to t = 4.6 s, HL and CHL: the field near the free surface (Fig. 10)."""
    at = " | ".join(f"at {t} s" for t in TIMES)
    lines = [f"| d0 | scheme | under the free surface (Pa): {at} "
             f"| mean over {WINDOW[0]}-{WINDOW[1]} s | CHL / HL (mean) "
             "| on the plate, mean (Pa) | interior, mean (Pa) | sparse particles, mean "
             "| steady p at C (Pa) | fluid particles at the end |",
             "|---|---|" + "---:|" * (len(TIMES) + 7)]
    blank = " |" * (len(TIMES) + 6)
    for label, d0, full_only in RESOLUTIONS:
        hl_mean = None
        for scheme in ("hl", "chl"):
            if full_only and not jets.FULL:
                lines.append(f"| {label} | {scheme.upper()} | not run (`ci/tables jets-surface "
                             "--full`) |" + blank)
                continue
            outcome = surface_outcome(scheme, d0)
            if outcome["status"] != "done":
                lines.append(f"| {label} | {scheme.upper()} | blew up at t = "
                             f"{outcome['time']} s: {outcome['reason']} |" + blank)
                continue
            field = _measure(outcome)
            window = field["window"]
            mean = window["near_surface_roughness"]
            ratio = f"{mean / hl_mean:.2f}" if scheme == "chl" and hl_mean else ""
            if scheme == "hl":
                hl_mean = mean
            results = outcome["summary"]["results"]
            probe = runs.steady_probe(outcome)
            lines.append(
                f"| {label} | {scheme.upper()} "
                + "".join(f"| {field['at'][str(float(t))]['near_surface_roughness']:.1f} "
                          for t in TIMES)
                + f"| {mean:.1f} | {ratio} | {window['plate_roughness']:.1f} "
                f"| {window['interior_roughness']:.1f} | {window['sparse']:.1f} "
                f"| {probe['steady']['steady_value']:.0f} | {results['fluid_particles']} |")
    lines += ["", f"`{CASE}` (§4.3) run to t = {END} s with only the Laplacian (and d0) "
              "substituted; from its snapshots (every 0.05 s; ci/tanktables/surface_field.py): "
              "the pressure roughness, sqrt(mean r_i^2) with r_i = p_i less its fluid and wall "
              "neighbours' mean weighted by re/r - 1 (as in `jets-impact`), over the fluid "
              "particles off the free surface, split by what lies within re of them: a "
              "free-surface fluid particle and no wall or dummy particle (under the free "
              "surface), a wall or dummy particle (on the plate), neither (interior); at the "
              "snapshots nearest " + ", ".join(f"{t}" for t in TIMES[:-1])
              + f" and {TIMES[-1]} s (Fig. 10's time) and averaged over the scheduled snapshots of "
              f"{WINDOW[0]}-{WINDOW[1]} s; sparse particles: fluid particles with fewer than "
              f"{SPARSE_BELOW} fluid neighbours and no wall or dummy particle within re "
              "(thrown off the jet), averaged the same way; steady p at C: summary.json's "
              f"mean over the last 30 % of the run. {runs.RANKS} ranks. Regenerated by "
              "`ci/tables jets-surface` (2.5 mm: `--full`)."]
    return "\n".join(lines) + "\n"
