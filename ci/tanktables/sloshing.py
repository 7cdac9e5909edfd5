"""A swaying tank against linear sloshing theory, HL and CHL: `ci/tables sloshing`.

Runs cases/sloshing.toml (0.6 x 0.3 m of water, swayed by X = A sin(2 pi t / T), A = 10 mm,
T = 1.3 s, 4 s) with the Laplacian and d0 substituted, and reads the wall gauges
(`surface-height`: the case's kernel gauges, and in the runs as shipped and at 0.8 d0 also
top-particle gauges at the same places) of probes.csv against the linear solution from rest it carries beside
them (src/scenarios/sloshing.rs): RMSE and correlation of the elevation over the first sway
period and over the whole run, and the largest crest and deepest trough of each against the
linear ones. The 5 mm rows (7200 fluid particles) need --full."""
import csv
import math

from . import jets, runs

CASE = "cases/sloshing.toml"
DEPTH = 0.3
PERIOD = 1.3
RESOLUTIONS = ((0.01, False), (0.005, True))


def _at_0_8_with_top_gauges(text):
    edited = runs._one(text, *runs.collision_distance_edit(0.8), "`[scheme.collision]`")
    return _with_top_gauges(edited)


# (what the row says, an edit of the case text, the schemes run): as shipped, at the paper's
# operator scale (the jets'), with the collisions at 0.9 d0; with them at the other cases'
# 0.8 d0 (as the case shipped before); with the tanks' lattice normalisation; and, CHL only
# (HL has no C_i), with C_i at its lattice value where the support is partial, which lowered
# CHL's pressure noise in one-off runs (docs/sloshing.md)
VARIANTS = (("as shipped", None, ("hl", "chl")),
            ("collisions at 0.8 d0", _at_0_8_with_top_gauges, ("hl", "chl")),
            ("lattice normalisation", lambda text: runs.set_normalisation(text, "lattice"),
             ("hl", "chl")),
            ("C_i lattice where partial",
             lambda text: runs.set_correction_support(text, "lattice-where-partial"), ("chl",)))
# the case's kernel gauges (sampling = "kernel-average"); the runs as shipped and at 0.8 d0
# also carry the top-particle gauges at the same places, for comparison
GAUGES = ("left", "right")
TOP_GAUGES = ("left-top", "right-top")
_TOP_PROBES = "".join(
    f'[[probes]]\nname = "{name}-top"\nposition = [{x}, 0.3]\nquantity = "surface-height"\n\n'
    for name, x in (("left", 0.0), ("right", 0.6)))


def with_probes_before_a(text, probes):
    """The case text with the `[[probes]]` tables `probes` inserted before its probe A."""
    anchor = '[[probes]]\nname = "A"'
    assert anchor in text, "cases/sloshing.toml's probe A"
    return text.replace(anchor, probes + anchor)


def _with_top_gauges(text):
    """The case text with top-particle gauges beside its kernel ones, before probe A."""
    return with_probes_before_a(text, _TOP_PROBES)


def _columns(run_dir):
    with (runs.ROOT / run_dir / "probes.csv").open() as f:
        records = list(csv.DictReader(f))
    return {key: [float(r[key]) for r in records] for key in records[0]}


def _fit(times, run, exact, until):
    """(RMSE in mm, correlation) of the elevations over t <= until."""
    pairs = [(r - DEPTH, e - DEPTH) for t, r, e in zip(times, run, exact) if t <= until]
    rmse = math.sqrt(sum((r - e) ** 2 for r, e in pairs) / len(pairs))
    dot = sum(r * e for r, e in pairs)
    norm = math.sqrt(sum(r * r for r, _ in pairs) * sum(e * e for _, e in pairs))
    return 1000 * rmse, dot / norm


def _scatter(times, values, start, end, width=0.05):
    """The rms of `values` about their centred moving mean over `width` s, for start <= t <=
    end: the pressure's noise from sample to sample, blind to the sloshing's own swing."""
    deviations = []
    low = high = 0
    total = 0.0
    for i, t in enumerate(times):
        while high < len(times) and times[high] <= t + width / 2:
            total += values[high]
            high += 1
        while times[low] < t - width / 2:
            total -= values[low]
            low += 1
        if start <= t <= end:
            deviations.append(values[i] - total / (high - low))
    return math.sqrt(sum(d * d for d in deviations) / len(deviations))


def sloshing():
    lines = [
        "| d0 (mm) | variant | scheme | gauge | RMSE, first period (mm) | correlation | RMSE, 0-4 s (mm) "
        "| correlation | highest (mm) (linear) | lowest (mm) (linear) "
        "| p at A: scatter, 0.05-1 s / 1-4 s (Pa) |",
        "|---:|---|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    blank = " |" * 7
    for d0, full_only in RESOLUTIONS:
        for (variant, edit), scheme in ((v[:2], s) for v in VARIANTS for s in v[2]):
            label = f"| {1000 * d0:g} | {variant} | {scheme.upper()}"
            if full_only and not jets.FULL:
                lines.append(f"{label} | both | not run (`ci/tables sloshing --full`) |" + blank)
                continue
            text = runs.set_d0(runs.set_laplacian(runs.case_text(CASE), scheme), d0)
            if edit is not None:
                text = edit(text)
            else:
                text = _with_top_gauges(text)
            tag = f"sloshing-d{1000 * d0:g}mm-{variant.replace(' ', '-')}-{scheme}"
            outcome = runs.run(text, tag)
            if outcome["status"] != "done":
                lines.append(f"{label} | both | blew up at t = {outcome['time']} s: "
                             f"{outcome['reason']} |" + blank)
                continue
            columns = _columns(outcome["run_dir"])
            times = columns["time"]
            pressure = columns["A.pressure"]
            scatter = (f"{_scatter(times, pressure, 0.05, 1.0):.0f} / "
                       f"{_scatter(times, pressure, 1.0, times[-1]):.0f}")
            tops = tuple(g for g in TOP_GAUGES if f"{g}.surface-height" in columns)
            for gauge in GAUGES + tops:
                run = columns[f"{gauge}.surface-height"]
                exact = columns[f"{gauge}.analytic"]
                first = _fit(times, run, exact, PERIOD)
                whole = _fit(times, run, exact, times[-1])
                crest = 1000 * (max(run) - DEPTH), 1000 * (max(exact) - DEPTH)
                trough = 1000 * (min(run) - DEPTH), 1000 * (min(exact) - DEPTH)
                lines.append(
                    f"{label} | {gauge} | {first[0]:.2f} | {first[1]:.3f} | {whole[0]:.2f} "
                    f"| {whole[1]:.3f} | {crest[0]:+.1f} ({crest[1]:+.1f}) "
                    f"| {trough[0]:+.1f} ({trough[1]:+.1f}) "
                    f"| {scatter if gauge == GAUGES[0] else ''} |")
    lines += ["", "`cases/sloshing.toml` (a tank 0.6 m long with 0.3 m of water, swayed by "
              "X = A sin(2 pi t / T), A = 10 mm, T = 1.3 s = 1.42 T_1, from rest, 4 s; the "
              "tanks' stabilisers but their lattice normalisation, at the paper's operator "
              "scale, the collisions at 0.9 d0) with the Laplacian and d0 substituted, with the "
              "collisions at the other cases' 0.8 d0 (as the case shipped before), with the tanks' "
              "`laplacian_normalisation = \"lattice\"`, and (CHL) with `correction_support = "
              "\"lattice-where-partial\"`; wave gauges on the "
              "left and right walls (`surface-height`, the case's kernel gauges, "
              "`sampling = \"kernel-average\"`: the height where the water summed along the "
              "wall's face falls to what the tank's lattice has at its surface; as shipped and "
              "at 0.8 d0 also the top-particle gauges, `-top`: the top of the highest fluid particle "
              "within d0 of the wall) against the linear potential-flow solution from rest "
              "(src/scenarios/sloshing.rs), elevation above the still level: RMSE and "
              "correlation over the first sway period (t <= 1.3 s) and the whole run, the "
              "highest and lowest elevation of the run and of the linear solution; the pressure "
              "at A, the floor's centre (its wall particle, `nearest-wall`; rho g h = 2943 Pa "
              "at rest): the rms of its samples (every 5 ms) about their centred 50 ms moving "
              "mean. 2 ranks. "
              "Regenerated by `ci/tables sloshing` (5 mm: `--full`)."]
    return "\n".join(lines) + "\n"
