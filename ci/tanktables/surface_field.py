#!/usr/bin/python3
"""The field of a jet run near its free surface (the paper's Fig. 10 for §4.3, as numbers).

Run by Debian's /usr/bin/python3 (numpy and meshio), as roughness.py:

    /usr/bin/python3 ci/tanktables/surface_field.py RUN_DIR T0 T1 T [T ...]

prints one JSON object: "window" for the mean over every snapshot with T0 <= t <= T1 (and
"snapshots", how many), and "at", for each T, the snapshot nearest it, each with

- near_surface_roughness: roughness.py's pressure residual r_i (p_i less its fluid and wall
  neighbours' mean, weighted by re/r - 1, re = 2.4 d0), root mean square over the fluid
  particles off the free surface that have a free-surface fluid particle within re: the
  layer where the paper sees HL's "unphysical pressure oscillations" (Fig. 10a2);
- interior_roughness: the same over the other fluid particles off the surface;
- scattered: the number of fluid particles with fewer than SCATTERED_BELOW fluid neighbours
  within re (particles thrown off the surface: the "instabilities" of Fig. 10a1).
"""

import json
import re
import sys
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from roughness import FLUID, WALL, snapshot

SCATTERED_BELOW = 5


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
    near_surface, interior = [], []
    scattered = 0
    for i, (near, distance) in enumerate(_neighbour_lists(x, support)):
        if not fluid[i]:
            continue
        if np.count_nonzero(fluid[near]) < SCATTERED_BELOW:
            scattered += 1
        if surface[i]:
            continue
        use = solved[near]
        if not use.any():
            continue
        weight = support / distance[use] - 1
        residual = p[i] - weight @ p[near[use]] / weight.sum()
        at_surface = ((surface[near] != 0) & fluid[near]).any()
        (near_surface if at_surface else interior).append(residual)

    def rms(values):
        return float(np.sqrt(np.mean(np.square(values)))) if values else 0.0

    return {"time": time, "near_surface_roughness": rms(near_surface),
            "interior_roughness": rms(interior), "scattered": scattered,
            "near_surface_particles": len(near_surface), "interior_particles": len(interior)}


def main():
    run, t0, t1, times_at = Path(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), sys.argv[4:]
    d0 = float(re.search(r"^d0 = ([0-9.eE+-]+)", (run / "case.toml").read_text(), re.M).group(1))
    times = sorted(float(ds.get("timestep"))
                   for ds in ElementTree.parse(run / "snapshots.pvd").getroot().iter("DataSet"))
    in_window = [s for s in times if t0 - 1e-9 <= s <= t1 + 1e-9]
    if not in_window:
        sys.exit(f"surface_field: {run} has no snapshot in {t0}-{t1} s")
    window = [measure(run, s, d0) for s in in_window]
    keys = ("near_surface_roughness", "interior_roughness", "scattered")
    print(json.dumps({"at": {t: measure(run, float(t), d0) for t in times_at},
                      "snapshots": len(window),
                      "window": {k: float(np.mean([m[k] for m in window])) for k in keys}}))


if __name__ == "__main__":
    main()
