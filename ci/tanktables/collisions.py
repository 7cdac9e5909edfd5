"""The noise at D against the collision distance (README "The noise at D, HL against CHL").

Our jets need the collision model (README "Jets"); the paper's method has none. Its pairs may
then come closer than ours, where the two Laplacians part: HL's pair coefficient
(w'' - w'/r) / n0 = 60 s (1 - s)^2 / (re^2 n0), s = r/re, falls to 0 as a pair closes in, CHL's,
[(w'' - 4 w'/r) Q + (w'/r) tr C] / n0 = c0 (1 - s)^2 (20 + 40 s) / (re^2 n0) with the lattice
C = c0 I, keeps 20 c0 / (re^2 n0) (method.md's kernel and CHL). If that were where CHL's
advantage at D lies, letting pairs come closer (a shorter collision distance) would bring CHL's
noise below HL's. The table runs §4.4 at d0 = 10 mm over the five seeds of jets-seeds with the
collision distance changed, and gives beside it the two coefficients' ratio at that distance.
"""

from . import jets, runs

RE_OVER_D0 = 2.4          # the cases' re (eq. 26)
SHIPPED = runs.DEFAULT_COLLISION_DISTANCE   # the jet cases leave it at the default (d0)
DISTANCES = (0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9)
# at the paper's d0 = 2.5 mm (`--full`; 6-12 min per run on 2 ranks), the distance where 10 mm
# came nearest to CHL below HL, over the same five seeds; as shipped there is jets-fine-seeds'
FINE_D0 = 0.0025
FINE_DISTANCES = (0.7,)
FINE_SEEDS = jets.SEEDS


def lattice_c0():
    """C_i on the full square lattice, c0 I: c0 = 1 / (-(1/n0) sum_j (w'/r) x_ij^2), d0 = 1."""
    re, m = RE_OVER_D0, 3
    pairs = [(i, j) for i in range(-m, m + 1) for j in range(-m, m + 1)
             if 0 < (i * i + j * j) ** 0.5 < re]
    s = [((i * i + j * j) ** 0.5 / re, i) for i, j in pairs]
    n0 = sum((1 - t) ** 4 * (1 + 4 * t) for t, _ in s)
    return n0 / sum(20 * (1 - t) ** 3 / re ** 2 * i * i for t, i in s)


def pair_coefficient_ratio(distance_over_d0):
    """CHL's pair coefficient over HL's at r = distance (C_i at its lattice value)."""
    s = distance_over_d0 / RE_OVER_D0
    return lattice_c0() * (20 + 40 * s) / (60 * s)


def _edits(distance):
    if distance == SHIPPED:
        return "as-shipped", []
    return f"collision-{distance:g}", [runs.collision_distance_edit(distance)]


def _rows(case, d0, distances, seeds):
    """A row per distance: HL and CHL noise at D, means over `seeds`, and their ratios."""
    lines = []
    for distance in distances:
        tag, edits = _edits(distance)
        figures, ratios = [], []
        for seed in seeds:
            hl, chl = (jets._seed_run(case, d0, scheme, seed, tag, edits)
                       for scheme in ("hl", "chl"))
            if hl is None or chl is None:
                ratios.append("blew up")
                continue
            figures.append((hl, chl))
            ratios.append(f"{chl[0] / hl[0]:.2f}")
        label = (f"{distance:g} d0" + (" (as shipped)" if distance == SHIPPED else "")
                 + ("" if d0 is None else f", d0 = {d0 * 1000:g} mm")
                 + ("" if len(seeds) > 1 else f", seed {seeds[0]} only"))
        coefficient = f"{pair_coefficient_ratio(distance):.2f}"
        if not figures:
            lines.append(f"| {label} | {coefficient} | blew up in every seed | | | | | | | |")
            continue
        hl_noise, hl_robust, chl_noise, chl_robust = (
            sum(f[s][k] for f in figures) / len(figures) for s in (0, 1) for k in (0, 1))
        below = sum(1 for hl, chl in figures if chl[0] < hl[0])
        lines.append(
            f"| {label} | {coefficient} | {hl_noise:.0f} | {chl_noise:.0f} "
            f"| {chl_noise / hl_noise:.2f} | {below} of {len(figures)} | {hl_robust:.0f} "
            f"| {chl_robust:.0f} | {chl_robust / hl_robust:.2f} | {', '.join(ratios)} |")
    return lines


def jets_collisions():
    lines = [
        "| collision distance | CHL / HL pair coefficient there | HL noise (Pa) | CHL noise (Pa) "
        "| CHL / HL | CHL below HL in | HL robust (Pa) | CHL robust (Pa) | CHL / HL (robust) "
        "| CHL / HL per seed |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    lines += _rows(jets.NOISE_CASE, None, DISTANCES, jets.SEEDS)
    if jets.FULL:
        lines += _rows(jets.FINE_NOISE_CASE, FINE_D0, FINE_DISTANCES, FINE_SEEDS)
    else:
        lines += [f"| {d:g} d0, d0 = {FINE_D0 * 1000:g} mm "
                  "| Not run (`ci/tables jets-collisions --full`) | | | | | | | | |"
                  for d in FINE_DISTANCES]
    lines += ["", f"`{jets.NOISE_CASE}` (§4.4, d0 = 10 mm, to 0.8 s) with `[scheme.collision] "
              "distance_over_d0` changed (restitution 0.2 as shipped), over the seeds "
              f"{', '.join(map(str, jets.SEEDS))} of its perturbation, and (`--full`) "
              f"`{jets.FINE_NOISE_CASE}` at d0 = {FINE_D0 * 1000:g} mm over the same seeds (to 1 "
              "s; steady window 0.7-1.0 s; as shipped there: `jets-fine-seeds`); noise at D over "
              "the steady window (0.56-0.8 s at 10 mm): standard deviation about the steady value "
              "and 1.4826 x the median absolute deviation (robust), means over the seeds; the pair "
              "coefficient: "
              "CHL's over HL's at r = the collision distance, with C_i at its lattice value "
              f"c0 I, c0 = {lattice_c0():.4f} (ci/tanktables/collisions.py). {runs.RANKS} ranks. "
              "Regenerated by `ci/tables jets-collisions`."]
    return "\n".join(lines) + "\n"


# The swaying tank's collision distance (cases/sloshing.toml: 0.9 d0) at the paper's
# d0 = 2.5 mm over the five seeds, with the Laplacians at their own scales and with CHL at HL's
# (`hl-scale`, not the paper's): does the tank's gain carry to the jet, and does it with both
# operators at one scale? HL runs with the collisions at 0.9 d0 in both (HL under `hl-scale` is
# HL as it is).
CLOSE_DISTANCE = 0.9
_CLOSE_TAG, _CLOSE_EDITS = _edits(CLOSE_DISTANCE)   # jets-collisions' tag and edit
CLOSE_VARIANTS = [
    (f"collisions at {CLOSE_DISTANCE:g} d0", _CLOSE_TAG, _CLOSE_EDITS, ""),
    (f"collisions at {CLOSE_DISTANCE:g} d0, CHL at HL's scale (`hl-scale`)",
     f"hl-scale-{_CLOSE_TAG}", list(jets.HL_SCALE[1]) + _CLOSE_EDITS, ""),
]


def jets_fine_collisions():
    """The §4.4 noise at D, d0 = 2.5 mm, over the five seeds, with the collisions at 0.9 d0
    (`ci/tables jets-fine-collisions --full`)."""
    if not jets.FULL:
        return "Not run (`ci/tables jets-fine-collisions --full`).\n"
    lines = jets._seed_rows(jets.FINE_NOISE_CASE, FINE_D0, CLOSE_VARIANTS,
                            hl_run=CLOSE_VARIANTS[0][1:3])
    lines += ["", f"`{jets.FINE_NOISE_CASE}` at d0 = {FINE_D0 * 1000:g} mm (to 1 s) with "
              f"`[scheme.collision] distance_over_d0 = {CLOSE_DISTANCE:g}` (as "
              "`cases/sloshing.toml`; the jets ship 0.8) and the seed of its perturbation "
              "changed as in jets-fine-seeds; in the second variant CHL also with "
              "`laplacian_normalisation = \"hl-scale\"` (its operator times 1.22, not the "
              "paper's), HL with the collisions alone in both; pressure at D over the steady "
              f"window 0.7-1.0 s. {runs.RANKS} ranks. Regenerated by "
              "`ci/tables jets-fine-collisions --full`."]
    return "\n".join(lines) + "\n"
