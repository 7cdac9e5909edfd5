"""The noise at D against the scale of the PPE Laplacian (README "The noise at D, HL against CHL").

A scalar reading of the projection, tested here. Write the PPE operator as c times the exact
Laplacian on the lattice (c = 1 + method.md's relative error for |r|^2: HL 3.04, CHL 2.49, CHL
without eq. 25 1.99, CHL's Hessian term alone 0.99, MPS and any lattice-normalised operator 1)
and the source's divergence, the PND rate -(1/n0) Dn/Dt, as d times the exact divergence; the
GC gradient that corrects the velocity is exact. A step's pressure p = L^-1 (rho/dt) e then
answers a measured divergence error e with 1/c of the exact projection's pressure, removes d/c
of e and leaves (1 - d/c) e for the next step. With a fresh error of spread sigma from the
particles' rearrangement at every step, the error carried settles at
sigma / sqrt(1 - (1 - d/c)^2) and the pressure's noise at

    sigma_p ~ (rho/dt) |L_exact^-1| sigma / (c sqrt(1 - (1 - d/c)^2)) = ... / sqrt(d (2 c - d)):

a smaller scale bias gives a noisier pressure and the same steady value. Two readings of d:
1 (the divergence of exact scale, its continuum value) and the PND rate's value on the lattice,
1/c0 = 1.53 for a linear velocity field. Relative to HL the first predicts CHL x 1.13, CHL
without eq. 25 x 1.31, c = 1 x 2.26; the second x 1.15, 1.36 and 3.10. The table sets both
against the noise of §4.4 at d0 = 10 mm, each configuration over the five seeds of jets-seeds.
A scalar model of a particle-scale noise is a reading, not a derivation: the table says how
far it holds.

c and d are computed here from the kernel on the lattice (an independent check of `chlmps
operators`' table), not read from the binary.
"""

import math

from . import jets, runs

RE_OVER_D0 = 2.4   # the cases' re (eq. 26)

# (label, Laplacian, case-file edits, scale key for c)
CONFIGURATIONS = [
    ("HL (as shipped)", "hl", [], "hl"),
    ("CHL (as shipped)", "chl", [], "chl"),
    ("CHL without eq. 25 (`chl-no-eq25`)", "chl-no-eq25", [], "chl-no-eq25"),
    ("CHL's Hessian term alone (`chl-hessian-only`)", "chl-hessian-only", [],
     "chl-hessian-only"),
    ("standard MPS (`mps`)", "mps", [], "mps"),
    ("HL, lattice normalisation", "hl", jets.LATTICE_NORMALISATION[1], "normalised"),
    ("CHL, lattice normalisation", "chl", jets.LATTICE_NORMALISATION[1], "normalised"),
    ("CHL at HL's scale (`hl-scale`)", "chl", jets.HL_SCALE[1], "hl"),
    ("CHL without eq. 25 at HL's scale", "chl-no-eq25", jets.HL_SCALE[1], "hl"),
]


def lattice_scales():
    """d, the PND rate's scale on the lattice (-(1/n0) sum_j w' (r_ij . A r_ij) / r = d tr A for
    a linear velocity u = A r: d = 1/c0), and c of each operator: sum_j a_ij |r_ij|^2 / 4 at the
    centre of the full square lattice (d0 = 1), re = 2.4, Wendland kernel (method.md;
    lap |r|^2 = 4 in 2-D)."""
    re = RE_OVER_D0
    m = math.ceil(re)
    pairs = [(i, j) for i in range(-m, m + 1) for j in range(-m, m + 1)
             if 0 < math.hypot(i, j) < re]

    def kernel(r):
        s = r / re
        return ((1 - s) ** 4 * (1 + 4 * s), 20 * (1 - s) ** 2 * (4 * s - 1) / re ** 2,
                -20 * (1 - s) ** 3 / re ** 2)   # w, w'', w'/r

    n0 = sum(kernel(math.hypot(i, j))[0] for i, j in pairs)
    # C0 = [-(1/n0) sum (w'/r) r r^T]^-1 = c0 I by the lattice's symmetry
    c0 = 1.0 / (-sum(kernel(math.hypot(i, j))[2] * i * i for i, j in pairs) / n0)
    lam = sum(math.hypot(i, j) ** 2 * kernel(math.hypot(i, j))[0] for i, j in pairs) / n0

    def c(pair_coefficient):
        return sum(pair_coefficient(math.hypot(i, j)) * math.hypot(i, j) ** 2
                   for i, j in pairs) / 4

    def chl(k):   # [(w'' - k w'/r) Q + (w'/r) tr C] / n0 with C = c0 I: Q = c0, tr C = 2 c0
        return lambda r: ((kernel(r)[1] - k * kernel(r)[2]) * c0 + kernel(r)[2] * 2 * c0) / n0

    return 1.0 / c0, {
        "hl": c(lambda r: (kernel(r)[1] - kernel(r)[2]) / n0),
        "chl": c(chl(4)),
        "chl-no-eq25": c(chl(3)),
        "chl-hessian-only": c(chl(1)),
        "mps": c(lambda r: 2 * 2 * kernel(r)[0] / (lam * n0)),
        "normalised": 1.0,
    }


def predicted_noise(c, d):
    """The pressure noise of an operator of scale c with a divergence of scale d, up to a factor
    common to all: 1/sqrt(d (2c - d))."""
    return 1.0 / math.sqrt(d * (2 * c - d))


def noise_scale():
    lattice_divergence, scales = lattice_scales()
    lines = [
        "| PPE Laplacian | scale c on the lattice | predicted noise / HL's, d = 1 "
        f"| predicted, d = {lattice_divergence:.2f} "
        "| noise at D, mean of 5 seeds (Pa) | measured / HL's | per seed (Pa) | steady p (Pa) |",
        "|---|---:|---:|---:|---:|---:|---|---:|",
    ]
    reference = None
    for label, scheme, edits, key in CONFIGURATIONS:
        c = scales[key]
        noises, steadies, blown = [], [], []
        for seed in jets.SEEDS:
            outcome = jets.seed_outcome(jets.NOISE_CASE, None, scheme, seed, key, edits)
            if outcome["status"] != "done":
                blown.append(outcome["time"])
                continue
            probe = runs.steady_probe(outcome)
            noises.append(probe["steady"]["noise"])
            steadies.append(probe["steady"]["steady_value"])
        if not noises:
            lines.append(f"| {label} | {c:.3f} | | | blew up in every seed, at t = "
                         f"{min(blown):.3f}-{max(blown):.3f} s | | | |")
            continue
        mean = sum(noises) / len(noises)
        if reference is None:
            reference = (c, mean)   # HL, the first row
        per_seed = (", ".join(f"{n:.0f}" for n in noises)
                    + (f" ({len(blown)} blew up)" if blown else ""))
        lines.append(
            f"| {label} | {c:.3f} "
            + "".join(f"| {predicted_noise(c, d) / predicted_noise(reference[0], d):.2f} "
                      for d in (1.0, lattice_divergence))
            + f"| {mean:.0f} | {mean / reference[1]:.2f} | {per_seed} "
            f"| {sum(steadies) / len(steadies):.0f} |")
    lines += ["", f"`{jets.NOISE_CASE}` (§4.4, d0 = 10 mm, to 0.8 s) with only the Laplacian (and "
              "its scale: `laplacian_normalisation = \"lattice\"`, every operator exact on the "
              "lattice, or `\"hl-scale\"`, every operator at HL's lattice scale, not the paper's) "
              "substituted, over "
              f"the seeds {', '.join(map(str, jets.SEEDS))} of its perturbation; noise: standard "
              "deviation of the pressure at D about its steady value (0.56-0.8 s). c: the "
              "operator's sum_j a_ij |r_ij|^2 / 4 at the centre of the full lattice "
              "(re = 2.4 d0); predicted: 1 / sqrt(d (2 c - d)) relative to HL's, with the source's "
              "divergence of exact scale (d = 1) or at the PND rate's lattice scale for a "
              f"linear velocity (d = {lattice_divergence:.3f}) (ci/tanktables/noise_scale.py). "
              f"{runs.RANKS} ranks. Regenerated by `ci/tables noise-scale`."]
    return "\n".join(lines) + "\n"
