"""The elliptical drop (Monaghan 1994) against its exact solution, HL and CHL: `ci/tables drop`.

Reads each run's drop.csv (semi-axes from the fluid's second moments, the pressure error over
every particle; src/scenarios/elliptical_drop.rs) and probes.csv (the centre particle) at the
sample nearest each of TIMES (in A0 t)."""
import csv

from . import runs

# (case file, R/d0, an edit of the case text, what the row says of it)
CASES = [
    ("cases/elliptical-drop-coarse.toml", 20, None, "as shipped"),
    ("cases/elliptical-drop.toml", 50, None, "as shipped"),
    # refinement: R/d0 = 100 (31 417 particles)
    ("cases/elliptical-drop.toml", 100, lambda text: runs.set_d0(text, 0.01), "d0 changed"),
    ("cases/elliptical-drop-coarse.toml", 20, runs.drop_shifting, "no shifting"),
    ("cases/elliptical-drop.toml", 50, runs.drop_shifting, "no shifting"),
    ("cases/elliptical-drop-coarse.toml", 20,
     lambda text: runs.drop_collision(runs.drop_shifting(text)), "no shifting, no collisions"),
    # both Laplacians scaled to be exact on the lattice (the tanks' setting): does the
    # operators' scale, which sets the jets' noise at D, change the drop's pressure?
    ("cases/elliptical-drop-coarse.toml", 20,
     lambda text: runs.set_normalisation(text, "lattice"), "the tanks' lattice normalisation"),
    ("cases/elliptical-drop.toml", 50,
     lambda text: runs.set_normalisation(text, "lattice"), "the tanks' lattice normalisation"),
    # the source's reading of the stretch: HS with div u* from the corrected velocity
    # gradient (exact for the linear field on the stretched lattice) instead of the PND rate
    ("cases/elliptical-drop-coarse.toml", 20, lambda text: corrected_divergence(text),
     "HS from the corrected div u"),
    ("cases/elliptical-drop.toml", 50, lambda text: corrected_divergence(text),
     "HS from the corrected div u"),
    # the repulsive gradient instead of GC and the collisions (the jets' `mps-pmin` row)
    ("cases/elliptical-drop-coarse.toml", 20, lambda text: pmin_without_collisions(text),
     "mps-pmin gradient, no collisions"),
    ("cases/elliptical-drop.toml", 50, lambda text: pmin_without_collisions(text),
     "mps-pmin gradient, no collisions"),
    # the paper's irregular start (§4.1-4.2: every fluid particle displaced by up to 0.05 d0 in
    # x and y, uniform, seeded), where its CHL gains most over HL
    ("cases/elliptical-drop-coarse.toml", 20, lambda text: irregular(text, 0.05),
     "irregular start, +-0.05 d0"),
    ("cases/elliptical-drop.toml", 50, lambda text: irregular(text, 0.05),
     "irregular start, +-0.05 d0"),
]


def corrected_divergence(text):
    """The case with `hs_divergence = "corrected-velocity"` (src/operators/divergence.rs)."""
    return runs._one(text, r"^hs = true", 'hs = true\nhs_divergence = "corrected-velocity"',
                     "`hs = true`")


def pmin_without_collisions(text):
    """The case with the `mps-pmin` gradient instead of GC and no `[scheme.collision]`."""
    text = runs._one(text, r'^gradient = "gc"', 'gradient = "mps-pmin"', '`gradient = "gc"`')
    return runs.drop_collision(text)


def irregular(text, amplitude):
    """The case with every fluid particle displaced at t = 0 by up to `amplitude` d0 in x and
    y (uniform, seed 2015: the tanks' `[initial] disorder`), added before `[[probes]]`."""
    return runs._one(text, r"^\[\[probes\]\]",
                     f'[initial]\ndisorder = {{ amplitude_over_d0 = {amplitude}, '
                     f'distribution = "uniform", direction = "both", seed = 2015 }}\n\n'
                     "[[probes]]", "`[[probes]]`")
TIMES = (0.1, 0.2, 0.4, 0.76)


def _wendland(r, re):
    """The kernel of eq. 26, w = (1 - r/re)^4 (1 + 4 r/re) for 0 < r < re."""
    s = r / re
    return (1 - s) ** 4 * (1 + 4 * s) if 0 < s < 1 else 0.0


def stretched_lattice_pnd(a_over_r, re_over_d0=2.4):
    """n/n0 - 1 at a node of the square lattice stretched by a/R along x and squeezed by
    b/R = R/a along y (the exact flow's map, area kept): what the PND of a drop whose
    particles kept their lattice reads at that stretch."""
    reach = range(-8, 9)

    def pnd(sx, sy):
        return sum(_wendland(((i * sx) ** 2 + (j * sy) ** 2) ** 0.5, re_over_d0)
                   for i in reach for j in reach)

    return pnd(a_over_r, 1 / a_over_r) / pnd(1.0, 1.0) - 1


def _records(run_dir, name):
    """The rows of the csv file `name` of the run in `run_dir`."""
    with (runs.ROOT / run_dir / name).open() as f:
        records = list(csv.DictReader(f))
    return records


def _nearest(records, key, value):
    return min(records, key=lambda r: abs(float(r[key]) - value))


def drop():
    """One row per case, scheme and time of TIMES."""
    lines = [
        "| case | scheme | A0 t | a / R (exact) | b / R (exact) | error of a, b | pressure error "
        "| centre p (Pa) (exact) | stretched lattice: n/n0 - 1 |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for case, ratio, edit, what in CASES:
        for scheme in ("hl", "chl"):
            text = runs.set_laplacian(runs.case_text(case), scheme)
            if edit is not None:
                text = edit(text)
            tag = f"drop-r{ratio}-{what.replace(' ', '-').replace(',', '').replace(chr(39), '').replace('+-', '')}-{scheme}"
            outcome = runs.run(text, tag)
            label = f"R/d0 = {ratio}, {what}"
            if outcome["status"] != "done":
                lines.append(f"| {label} | {scheme.upper()} | blew up at t = "
                             f"{outcome['time']:.3f} s | | | | | | |")
                continue
            shape = _records(outcome["run_dir"], "drop.csv")
            probes = _records(outcome["run_dir"], "probes.csv")
            stretch = float(shape[0]["A0_t"]) / float(shape[0]["time"])
            for a0_t in TIMES:
                row = _nearest(shape, "A0_t", a0_t)
                probe = _nearest(probes, "time", a0_t / stretch)
                a, a_exact = float(row["a_over_R"]), float(row["a_over_R_exact"])
                b, b_exact = float(row["b_over_R"]), float(row["b_over_R_exact"])
                lines.append(
                    f"| {label} | {scheme.upper()} | {float(row['A0_t']):.2f} "
                    f"| {a:.4f} ({a_exact:.4f}) | {b:.4f} ({b_exact:.4f}) "
                    f"| {100 * (a / a_exact - 1):+.2f} %, {100 * (b / b_exact - 1):+.2f} % "
                    f"| {100 * float(row['pressure_error']):.1f} % "
                    f"| {float(probe['centre.pressure']):.0f} ({float(probe['centre.analytic']):.0f}) "
                    f"| {100 * stretched_lattice_pnd(a_exact):+.2f} % |")
    lines += ["", "Monaghan's (1994) elliptical drop, R = 1 m, A0 = 1 1/s, no walls or gravity "
              "(`cases/elliptical-drop-coarse.toml`, R/d0 = 20, 1257 particles; "
              "`cases/elliptical-drop.toml`, R/d0 = 50, 7845 particles; to A0 t = 0.76), the "
              "d0 changed: `cases/elliptical-drop.toml` with `d0 = 0.01` (31417 particles); the "
              "sample nearest each A0 t: the semi-axes from the fluid's second moments against "
              "the exact ellipse, the pressure error (rms over the fluid particles of p less "
              "the exact field at their positions, over the exact centre pressure) and the "
              "centre particle's pressure; stretched lattice: the PND at a node of the square lattice "
              "(re = 2.4 d0) stretched by the exact a/R and b/R, against n0; no shifting: `[scheme.shifting]` removed, no "
              "collisions: `[scheme.collision]` removed, the tanks' lattice normalisation: "
              "`laplacian_normalisation = \"lattice\"`, HS from the corrected div u: "
              "`hs_divergence = \"corrected-velocity\"` (the source reads div u* from GC's "
              "velocity gradient, not from the PND rate), mps-pmin gradient, no collisions: "
              "`gradient = \"mps-pmin\"` and `[scheme.collision]` removed, irregular start: every particle displaced at "
              "t = 0 by up to 0.05 d0 in x and y (uniform, seed 2015, as `cases/exponential.toml`). "
              f"{runs.RANKS} ranks. Regenerated by `ci/tables drop`."]
    return "\n".join(lines) + "\n"
