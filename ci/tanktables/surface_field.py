#!/usr/bin/python3
"""The field of a jet run near its free surface (the paper's Fig. 10 for §4.3, as numbers).

Run by Debian's /usr/bin/python3 (numpy and meshio), as roughness.py:

    /usr/bin/python3 ci/tanktables/surface_field.py RUN_DIR T0 T1 T [T ...]

prints one JSON object: "window" for the mean over every snapshot with T0 <= t <= T1 (and
"snapshots", how many, "window_times", their first and last time), and "at", for each T (keyed
by str(float(T))), the snapshot nearest it (an error if none is within half the snapshots'
spacing). Each holds, over the fluid particles off the free surface (a surface particle holds
p = 0 by its Dirichlet row), split three ways by what lies within re = 2.4 d0 of them:

- near_surface_roughness: roughness.py's pressure residual r_i (p_i less its fluid and wall
  neighbours' mean, weighted by re/r - 1), root mean square over the particles with a
  free-surface fluid particle within re and no wall or dummy particle: the layer under the
  jet's free surface, where the paper sees HL's "unphysical pressure oscillations" (Fig. 10a2);
- plate_roughness: the same over the particles with a wall or dummy particle within re (the
  fluid on the plate, whose residual is set by the wall's pressure as much as the fluid's);
- interior_roughness: the same over the others;
- sparse: fluid particles (on the surface or not) with fewer than SPARSE_BELOW fluid neighbours
  and no wall or dummy particle within re: particles thrown off the jet (the "instabilities"
  of Fig. 10a1; those on the plate, at its ends where the sheets leave, are not counted).
"""

import json
import sys
from pathlib import Path

import numpy as np

from roughness import FLUID, WALL, run_d0, snapshot, snapshot_entries

DUMMY = 2   # src/output/vtk.rs KINDS, as roughness.py's FLUID and WALL
SPARSE_BELOW = 5


def _neighbour_lists(x, support):
    """For each particle, the indices of the others within `support` (cell lists)."""
    cells = {}
    keys = np.floor(x / support).astype(int)
    for i, cell in enumerate(map(tuple, keys)):
        cells.setdefault(cell, []).append(i)
    lists = []
    for i, (cx, cy) in enumerate(keys):
        near = np.array([j for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                         for j in cells.get((cx + dx, cy + dy), ()) if j != i], dtype=int)
        if near.size:
            distance = np.hypot(*(x[near] - x[i]).T)
            keep = distance < support
            lists.append((near[keep], distance[keep]))
        else:
            lists.append((near, np.zeros(0)))
    return lists


def measure(run, t, d0):
    time, x, p, kind, surface = snapshot(run, t)
    support = 2.4 * d0
    fluid = kind == FLUID
    solved = fluid | (kind == WALL)
    solid = (kind == WALL) | (kind == DUMMY)
    residuals = {"near_surface": [], "plate": [], "interior": []}
    sparse = 0
    for i, (neighbours, distance) in enumerate(_neighbour_lists(x, support)):
        if not fluid[i]:
            continue
        by_plate = solid[neighbours].any()
        if not by_plate and np.count_nonzero(fluid[neighbours]) < SPARSE_BELOW:
            sparse += 1
        with_pressure = solved[neighbours]
        if surface[i] or not with_pressure.any():
            continue
        weight = support / distance[with_pressure] - 1
        residual = p[i] - weight @ p[neighbours[with_pressure]] / weight.sum()
        if by_plate:
            group = "plate"
        elif ((surface[neighbours] != 0) & fluid[neighbours]).any():
            group = "near_surface"
        else:
            group = "interior"
        residuals[group].append(residual)

    def rms(values):
        return float(np.sqrt(np.mean(np.square(values)))) if values else 0.0

    figures = {"time": time, "sparse": sparse}
    for group, values in residuals.items():
        figures[f"{group}_roughness"] = rms(values)
        figures[f"{group}_particles"] = len(values)
    return figures


def main():
    run, t0, t1 = Path(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
    requested = [float(a) for a in sys.argv[4:]]
    d0 = run_d0(run)
    times = sorted(time for time, _ in snapshot_entries(run))
    window_times = [s for s in times if t0 - 1e-9 <= s <= t1 + 1e-9]
    if not window_times:
        sys.exit(f"surface_field: {run} has no snapshot in {t0}-{t1} s")
    spacing = float(np.median(np.diff(times))) if len(times) > 1 else 0.0
    nearest = {}
    for t in requested:
        nearest[t] = min(times, key=lambda s: abs(s - t))
        if abs(nearest[t] - t) > spacing / 2 + 1e-9:
            sys.exit(f"surface_field: {run}: the snapshot nearest {t} s is "
                     f"{abs(nearest[t] - t):.3f} s from it")
    # each snapshot read and measured once (a requested time may fall in the window)
    measured = {s: measure(run, s, d0) for s in {*window_times, *nearest.values()}}
    window = [measured[s] for s in window_times]
    keys = ("near_surface_roughness", "plate_roughness", "interior_roughness", "sparse")
    print(json.dumps({"at": {str(t): measured[s] for t, s in nearest.items()},
                      "snapshots": len(window),
                      "window_times": [window_times[0], window_times[-1]],
                      "window": {k: float(np.mean([m[k] for m in window])) for k in keys}}))


if __name__ == "__main__":
    main()
