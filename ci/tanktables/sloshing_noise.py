"""The swaying tank's pressure noise against the PPE Laplacian and its scale:
`ci/tables sloshing-noise` (README "Sloshing", "Where CHL's pressure noise comes from").

Runs cases/sloshing.toml at d0 = 10 mm (4 s) with only the Laplacian, and its scale
(`laplacian_normalisation`), substituted (in three rows also the collision distance: CHL's
pair coefficient and HL's part below it), and a pressure probe B added at mid-depth in the
middle of the tank (x = 0.3 m, y = 0.15 m, the nearest fluid particle) beside the case's probe
A (the floor's centre, its wall particle). The noise is the scatter of the samples (every
5 ms) about their centred 50 ms moving mean (as the sloshing table's): blind to the sloshing's
own swing, it is the pressure's jitter from sample to sample. It is read after the first
second (1-4 s, the sloshing table's window) and, separately, up to the first large run-up on
the walls (0.05-1.4 s), where the noise sets in. c is each operator's lattice scale (the
noise-scale table's), read from ci/tanktables/noise_scale.py.
"""

from . import noise_scale, runs, sloshing

D0 = 0.01
PROBE_B = '[[probes]]\nname = "B"\nposition = [0.3, 0.15]\nquantity = "pressure"\n\n'
# Pairs kept 0.9 d0 apart (0.8 as shipped): where CHL's pair coefficient (C_i at its lattice
# value) is within 2 % of HL's (the jets-collisions table's second column), while closer in
# HL's falls to 0 and CHL's does not (README "Do the collisions hide CHL's advantage?").
def _collisions_at_0_9(text):
    return runs._one(text, *runs.collision_distance_edit(0.9), "`[scheme.collision]`")


# (label, Laplacian, laplacian_normalisation, scale key for c, another edit or None)
CONFIGURATIONS = [
    ("HL (as shipped)", "hl", "none", "hl", None),
    ("CHL (as shipped)", "chl", "none", "chl", None),
    ("CHL without eq. 25 (`chl-no-eq25`)", "chl-no-eq25", "none", "chl-no-eq25", None),
    ("CHL's Hessian term alone (`chl-hessian-only`)", "chl-hessian-only", "none",
     "chl-hessian-only", None),
    ("standard MPS (`mps`)", "mps", "none", "mps", None),
    ("CHL at HL's scale (`hl-scale`)", "chl", "hl-scale", "hl", None),
    ("CHL without eq. 25 at HL's scale", "chl-no-eq25", "hl-scale", "hl", None),
    ("HL, collisions at 0.9 d0", "hl", "none", "hl", _collisions_at_0_9),
    ("CHL, collisions at 0.9 d0", "chl", "none", "chl", _collisions_at_0_9),
    ("CHL at HL's scale, collisions at 0.9 d0", "chl", "hl-scale", "hl", _collisions_at_0_9),
]
WINDOWS = ((0.05, 1.4), (1.0, None))   # None: the run's end


def sloshing_noise():
    _, scales = noise_scale.lattice_scales()
    lines = [
        "| PPE Laplacian (and what else is changed) | scale c on the lattice | scatter at A, 0.05-1.4 s (Pa) "
        "| at B, 0.05-1.4 s (Pa) | at A, 1-4 s (Pa) | at B, 1-4 s (Pa) "
        "| RMSE of the wall gauges, 0-4 s (mm) |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for label, scheme, normalisation, key, edit in CONFIGURATIONS:
        text = runs.set_d0(runs.set_laplacian(runs.case_text(sloshing.CASE), scheme), D0)
        text = sloshing.with_probes_before_a(runs.set_normalisation(text, normalisation), PROBE_B)
        if edit is not None:
            text = edit(text)
        tag = f"sloshing-noise-{scheme}-{normalisation}" + ("-collisions-0.9" if edit else "")
        outcome = runs.run(text, tag)
        if outcome["status"] != "done":
            lines.append(f"| {label} | {scales[key]:.3f} | blew up at t = {outcome['time']} s: "
                         f"{outcome['reason']} | | | | |")
            continue
        columns = sloshing._columns(outcome["run_dir"])
        times = columns["time"]
        scatters = [sloshing._scatter(times, columns[f"{probe}.pressure"], start,
                                      times[-1] if end is None else end)
                    for start, end in WINDOWS for probe in ("A", "B")]
        gauges = [sloshing._fit(times, columns[f"{g}.surface-height"], columns[f"{g}.analytic"],
                                times[-1])[0] for g in sloshing.GAUGES]
        lines.append(f"| {label} | {scales[key]:.3f} | "
                     + " | ".join(f"{s:.0f}" for s in scatters)
                     + f" | {gauges[0]:.2f} / {gauges[1]:.2f} |")
    lines += ["", f"`{sloshing.CASE}` at d0 = {1000 * D0:g} mm (4 s) with only the Laplacian "
              "and its scale substituted (`laplacian_normalisation = \"hl-scale\"`: the "
              "operator at HL's lattice scale, 3.04 times the exact Laplacian, not the "
              "paper's), in the last three rows also the collision distance (0.9 d0 for the "
              "shipped 0.8), and a probe B added at mid-depth in the middle (x = 0.3 m, "
              "y = 0.15 m, the nearest fluid particle); A is the floor's centre (its wall "
              "particle; rho g h = 2943 Pa at rest). Scatter: the rms of the samples (every "
              "5 ms) about their centred 50 ms moving mean, up to the first large run-up on "
              "the walls (0.05-1.4 s) and after the first second (1-4 s, the sloshing "
              "table's window); c: the operator's sum_j a_ij |r_ij|^2 / 4 on the full lattice "
              "(the noise-scale table's); the wall gauges' RMSE against linear theory over "
              f"the run, left / right. {runs.RANKS} ranks. Regenerated by "
              "`ci/tables sloshing-noise`."]
    return "\n".join(lines) + "\n"

