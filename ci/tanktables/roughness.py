#!/usr/bin/python3
"""The pressure roughness of a jet run's snapshots: how far each particle's pressure stands from
its neighbours' (the "spurious pressures" of the paper's Figs. 12-13, as one number).

Run by Debian's /usr/bin/python3 (numpy and meshio from python3-meshio, installed by ci/deps),
not by the tables' interpreter, which need not have numpy:

    /usr/bin/python3 ci/tanktables/roughness.py RUN_DIR T [T ...]

prints one JSON object: for each T, the snapshot nearest to it (its time), the number of
particles measured, the roughness and the largest residual (Pa).

For every fluid particle i that is not on the free surface (a surface particle holds p = 0 by
its Dirichlet row, a jump that is not noise), the residual is

    r_i = p_i - sum_j w_ij p_j / sum_j w_ij,   w_ij = re / |r_ij| - 1,  |r_ij| < re = 2.4 d0,

over its fluid and wall neighbours (the PPE's unknowns; dummies and the inflow carry no
solved pressure of their own), and the roughness is sqrt(mean r_i^2). The weight is MPS's
(Koshizuka & Oka 1996) and re the cases' 2.4 d0; both are this table's choices, the paper gives
its figures as pictures only. A smooth field leaves r_i of order (re^2 / 4) |lap p|, well under
1 Pa for the steady stagnation flow here, so the figure measures the particle-to-particle
scatter that the paper reads off its snapshots.
"""

import json
import re
import sys
from pathlib import Path
from xml.etree import ElementTree

import meshio
import numpy as np

FLUID, WALL = 0, 1   # src/output/vtk.rs KINDS


def run_d0(run):
    """The particle spacing d0 of a run, from the case.toml in its directory."""
    return float(re.search(r"^d0 = ([0-9.eE+-]+)", (run / "case.toml").read_text(),
                           re.M).group(1))


def snapshot_entries(run):
    """The run's snapshots as the PVD lists them: (time, PVTU file name), in its order."""
    entries = [(float(ds.get("timestep")), ds.get("file"))
               for ds in ElementTree.parse(run / "snapshots.pvd").getroot().iter("DataSet")]
    if not entries:
        sys.exit(f"roughness: {run}/snapshots.pvd lists no snapshots")
    return entries


def snapshot(run, t):
    """The snapshot nearest to time t: its time, positions and fields over every rank's piece
    (the PVD lists the snapshots, each PVTU its pieces; meshio reads the VTU pieces only)."""
    time, name = min(snapshot_entries(run), key=lambda entry: abs(entry[0] - t))
    pvtu = run / name
    meshes = [meshio.read(pvtu.parent / piece.get("Source"))
              for piece in ElementTree.parse(pvtu).getroot().iter("Piece")]
    return (time, np.vstack([m.points[:, :2] for m in meshes]),
            *(np.concatenate([m.point_data[field] for m in meshes])
              for field in ("pressure", "kind", "free_surface")))


def roughness(run, t, d0):
    time, x, p, kind, surface = snapshot(run, t)
    support = 2.4 * d0
    solved = (kind == FLUID) | (kind == WALL)
    cells = {}
    for i, cell in enumerate(map(tuple, np.floor(x / support).astype(int))):
        if solved[i]:
            cells.setdefault(cell, []).append(i)
    residuals = []
    for i in np.flatnonzero((kind == FLUID) & (surface == 0)):
        cx, cy = np.floor(x[i] / support).astype(int)
        near = np.array([j for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                         for j in cells.get((cx + dx, cy + dy), ()) if j != i], dtype=int)
        if near.size == 0:
            continue
        distance = np.hypot(*(x[near] - x[i]).T)
        inside = distance < support
        if not inside.any():
            continue
        weight = support / distance[inside] - 1
        residuals.append(p[i] - weight @ p[near[inside]] / weight.sum())
    residuals = np.array(residuals)
    return {"time": time, "particles": int(residuals.size),
            "roughness": float(np.sqrt(np.mean(residuals ** 2))) if residuals.size else 0.0,
            "largest": float(np.max(np.abs(residuals))) if residuals.size else 0.0}


def main():
    run, times = Path(sys.argv[1]), [float(t) for t in sys.argv[2:]]
    d0 = run_d0(run)
    print(json.dumps({str(t): roughness(run, t, d0) for t in times}))


if __name__ == "__main__":
    main()
