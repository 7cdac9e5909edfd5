"""The results at a glance (`ci/tables overview`): one row per claim of the paper's section 4,
its figure against ours and whether we reproduce it, every figure read from the generated
tables further down the README (none typed in), so it is made last, from the tables as they
stand once the others have been regenerated.

A claim counts as reproduced when ours goes the paper's way by the measure stated in its row:
- Table 2 (§4.5): every RMSE within 0.1 % of the paper's;
- Table 1 (§4.2): our HL / CHL at least half the paper's ratio at every resolution;
- Fig. 4 (§4.1): HL's PND error at B above 10 % and CHL's within 2 %;
- §4.3 at C: the steady pressure within 3 % of rho U^2 / 2 (issue 6), HL and CHL;
- Fig. 10 (§4.3), Figs. 12-13 (§4.4): CHL's roughness below 0.9 of HL's at every resolution;
- Fig. 14 (§4.4): CHL's noise at D below HL's (at 2.0 mm, and over the five draws at 2.5 mm);
- §4.4 at D: the steady pressure within 10 % of 500 Pa.
"""

import re

MARKERS = re.compile(r"<!-- table:([a-z0-9-]+) -->\n(.*?)<!-- /table:\1 -->", re.DOTALL)


class MissingRow(Exception):
    pass


def tables_of(text, name):
    """The Markdown tables between `name`'s markers in `text`: a list of tables, each a list
    of rows (header first, the separator left out), each a list of stripped cells."""
    blocks = {m.group(1): m.group(2) for m in MARKERS.finditer(text)}
    if name not in blocks:
        raise MissingRow(f"README.md has no table {name}")
    tables, current = [], None
    for line in blocks[name].split("\n"):
        if line.startswith("|"):
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            if current is None:
                current = []
                tables.append(current)
            if not all(re.fullmatch(r"-*:?-+:?", c) for c in cells):
                current.append(cells)
        else:
            current = None
    return tables


def row(table, *leading):
    """The first data row of `table` whose leading cells start with `leading`."""
    for cells in table[1:]:
        if all(cells[k].startswith(v) for k, v in enumerate(leading)):
            return dict(zip(table[0], cells))
    raise MissingRow(f"no row {' | '.join(leading)}")


def number(cell):
    """The first number in a cell (a sign, digits, a decimal point, an exponent)."""
    match = re.search(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", cell.replace("**", ""))
    if not match:
        raise MissingRow(f"no number in {cell!r}")
    return float(match.group(0))


def verdict(ok):
    return "**yes**" if ok else "**no**"


def diffusion(text):
    table = tables_of(text, "diffusion")[0]
    differences = [abs(number(r[5])) for r in table[1:]] + [abs(number(r[6])) for r in table[1:]]
    ratios = []
    for ld in ("10", "100"):
        hl, chl = row(table, ld, "HL"), row(table, ld, "CHL")
        ratios.append((ld, number(chl["ours, steady solve"]) / number(hl["ours, steady solve"]),
                       number(chl["paper (Table 2)"]) / number(hl["paper (Table 2)"])))
    largest = max(differences)
    return ("§4.5 diffusion, Table 2",
            "RMSE of the steady state; CHL / HL " + ", ".join(f"{p:.3f} at L/D = {ld}"
                                                         for ld, _, p in ratios),
            "every RMSE within {:.1e} of the paper's; CHL / HL ".format(largest)
            + ", ".join(f"{o:.3f}" for _, o, _ in ratios),
            verdict(largest < 1e-3), "`diffusion`")


def table1(text):
    ratios = tables_of(text, "table1")[1]
    ours, paper, resolutions = [], [], []
    for cells in ratios[1:]:
        if "not run" in cells[1]:
            continue
        resolutions.append(cells[0])
        ours.append(cells[1])
        paper.append(cells[3])
    ok = all(number(o) >= number(p) / 2 for o, p in zip(ours, paper))
    return ("§4.2 tank, Table 1",
            "RMSE at A over the run, HL / CHL " + ", ".join(paper)
            + f" at d0 = {', '.join(resolutions)} mm",
            "HL / CHL " + ", ".join(ours),
            verdict(ok), "`table1`")


def pnd_at_b(text):
    table = tables_of(text, "stabilisers")[0]
    column = "max \\|n/n0 - 1\\| at B"
    figures = {}
    for label, stabilisers in (("case files", "all four"), ("paper's scale",
                                                            "no lattice normalisation")):
        hl = number(row(table, "§4.1, regular", stabilisers, "HL")[column])
        chl = number(row(table, "§4.1, regular", stabilisers, "CHL")[column])
        figures[label] = (hl, chl)
    ok = all(hl > 10 and chl <= 2 for hl, chl in figures.values())
    return ("§4.1 tank, Fig. 4",
            "largest PND error at B: HL above 10 %, CHL within about 2 %",
            "; ".join(f"HL {hl:g} %, CHL {chl:g} % ({label})"
                      for label, (hl, chl) in figures.items()),
            verdict(ok), "`stabilisers`")


def steady_at_c(text):
    table = tables_of(text, "jets-fine")[0]
    errors = [number(row(table, "`jet.toml`", s)["error"]) for s in ("HL", "CHL")]
    return ("§4.3 jet, Fig. 9",
            "steady pressure at C tends to rho U^2 / 2 = 871 Pa, HL and CHL alike",
            f"d0 = 2.5 mm: HL {errors[0]:+.1f} %, CHL {errors[1]:+.1f} %",
            verdict(all(abs(e) <= 3 for e in errors)), "`jets-fine`")


def surface_field(text):
    table = tables_of(text, "jets-surface")[0]
    ratios = [(cells[0], number(cells[6])) for cells in table[1:]
              if cells[1] == "CHL" and "not run" not in cells[2]]
    return ("§4.3 jet, Fig. 10",
            "near the free surface at t = 4.55 s HL's pressure oscillates, CHL's is improved",
            "roughness under the free surface, CHL / HL "
            + ", ".join(f"{r:.2f} at {d}" for d, r in ratios),
            verdict(all(r < 0.9 for _, r in ratios)), "`jets-surface`")


def impact_field(text):
    table = tables_of(text, "jets-impact")[0]
    ratios = []
    for cells in table[1:]:
        if cells[1] == "CHL" and "not run" not in cells[2]:
            d0 = re.search(r"d0 = ([\d.]+) mm", cells[0]).group(1)
            ratios.append((d0, number(cells[6])))
    return ("§4.4 perturbed jet, Figs. 12-13",
            "at t = 0.20 s HL's field has spurious pressures, clearly fewer with CHL",
            "roughness at 0.20 s, CHL / HL "
            + ", ".join(f"{r:.2f} at {d} mm" for d, r in ratios),
            verdict(all(r < 0.9 for _, r in ratios)), "`jets-impact`")


def noise_at_d(text):
    fine = tables_of(text, "jets-fine")[0]
    case = "`perturbed-jet.toml` (§4.4, d0 = 2.0 mm"
    hl, chl = (number(row(fine, case, s)["noise (Pa)"]) for s in ("HL", "CHL"))
    seeds = tables_of(text, "jets-fine-seeds")[0]
    mean = row(seeds, "none (as shipped)", "**mean of 5**")
    hl5, chl5 = number(mean["HL noise (Pa)"]), number(mean["CHL noise (Pa)"])
    return ("§4.4 perturbed jet, Fig. 14",
            "CHL's pressure at D is quieter than HL's (d0 = 2.0 mm)",
            f"noise at D, CHL / HL: {chl / hl:.2f} at 2.0 mm ({chl:g} / {hl:g} Pa), "
            f"{chl5 / hl5:.2f} over five draws at 2.5 mm",
            verdict(chl < hl and chl5 < hl5), "`jets-fine`, `jets-fine-seeds`")


def steady_at_d(text):
    table = tables_of(text, "jets-fine")[0]
    case = "`perturbed-jet.toml` (§4.4, d0 = 2.0 mm"
    errors = [number(row(table, case, s)["error"]) for s in ("HL", "CHL")]
    return ("§4.4 perturbed jet, Fig. 14",
            "steady pressure at D tends to rho U^2 / 2 = 500 Pa",
            f"d0 = 2.0 mm: HL {errors[0]:+.1f} %, CHL {errors[1]:+.1f} %",
            verdict(all(abs(e) <= 10 for e in errors)), "`jets-fine`")


CLAIMS = [diffusion, table1, pnd_at_b, steady_at_c, surface_field, impact_field, noise_at_d,
          steady_at_d]


def overview(text):
    """The overview table, from the README text `text` (its other tables up to date)."""
    lines = ["| test | the paper | ours | reproduced | from the table |",
             "|---|---|---|---|---|"]
    for claim in CLAIMS:
        try:
            cells = claim(text)
        except (MissingRow, IndexError, AttributeError) as error:
            cells = (claim.__name__, "", f"cannot be read: {error}", "", "")
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "One row per claim of the paper's section 4, read from the tables below "
              "(ci/tanktables/overview.py says what counts as reproduced). Regenerated by "
              "`ci/tables overview`, after the tables it reads."]
    return "\n".join(lines) + "\n"
