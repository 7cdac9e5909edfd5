"""The results at a glance (`ci/tables overview`): one row per claim of the paper's section 4,
its figure against ours and whether we reproduce it, every figure read from the generated
tables further down the README and in docs/ (none typed in), so it is made last, from the tables as they
stand once the others have been regenerated.

A claim counts as reproduced when ours goes the paper's way by the measure stated in its row:
- Table 2 (§4.5): every RMSE within 0.1 % of the paper's;
- Table 1 (§4.2): our HL / CHL at least half the paper's ratio at every resolution;
- Fig. 4 (§4.1): HL's PND error at B above 10 % and CHL's within 2 %;
- §4.3 at C: the steady pressure within 3 % of rho U^2 / 2 (issue 6), HL and CHL;
- Fig. 10 (§4.3), Figs. 12-13 (§4.4): CHL's roughness below 0.9 of HL's at every resolution
  (Figs. 12-13: and over the five draws at 2.0 mm);
- Fig. 14 (§4.4): CHL's noise at D below HL's over the five draws at 2.0 and at 2.5 mm;
- §4.4 at D: the steady pressure within 10 % of 500 Pa.
"""

import re
import sys

# what counts as reproduced (the module docs): named once
TABLE2_RELATIVE = 1e-3          # Table 2: every RMSE within 0.1 %
TABLE1_FRACTION = 0.5           # Table 1: our HL / CHL at least half the paper's
FIG4_HL_ABOVE, FIG4_CHL_WITHIN = 10.0, 2.0   # Fig. 4: PND error at B, %
STEADY_C_PERCENT = 3.0          # §4.3: steady pressure at C (issue 6)
FIELD_RATIO = 0.9               # Figs. 10, 12-13: CHL / HL roughness
STEADY_D_PERCENT = 10.0         # §4.4: steady pressure at D
# the tables the overview reads (ci/tables.py remakes the overview after any of them)
SOURCES = ("diffusion", "table1", "stabilisers", "jets-fine", "jets-surface", "jets-impact",
           "jets-fine-seeds", "jets-fig14-seeds", "jets-impact-seeds")

MARKERS = re.compile(r"<!-- table:([a-z0-9-]+) -->\n(.*?)<!-- /table:\1 -->", re.DOTALL)


class MissingRow(Exception):
    pass


def tables_of(text, name):
    """The Markdown tables between `name`'s markers in `text`: a list of tables, each a list
    of rows (header first, the separator left out), each a list of stripped cells."""
    blocks = {m.group(1): m.group(2) for m in MARKERS.finditer(text)}
    if name not in blocks:
        raise MissingRow(f"neither README.md nor docs/*.md has table {name}")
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
    if not tables:
        raise MissingRow(f"table {name} has no Markdown table (not run?)")
    return tables


class Prefix(str):
    """A leading cell matched by its start (the long case names)."""


def row(table, *leading):
    """The first data row of `table` whose leading cells are `leading` (a [`Prefix`]: start
    with it), as a dict by header; an error naming the row when it is absent or was not run
    or blew up."""
    def matches(cell, wanted):
        return cell.startswith(wanted) if isinstance(wanted, Prefix) else cell == wanted

    for cells in table[1:]:
        if all(matches(cells[k], v) for k, v in enumerate(leading)):
            rest = " ".join(cells[len(leading):])
            for word in ("not run", "blew up"):
                if word in rest:
                    raise MissingRow(f"row {' / '.join(leading)} {word}")
            return dict(zip(table[0], cells))
    raise MissingRow(f"no row {' / '.join(leading)}")


def column(cells, header):
    """`cells[header]`, or an error naming the header."""
    if header not in cells:
        raise MissingRow(f"no column {header!r}")
    return cells[header]


def number(cell):
    """The first number in a cell (a sign, digits, a decimal point, an exponent)."""
    match = re.search(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", cell.replace("**", ""))
    if not match:
        raise MissingRow(f"no number in {cell!r}")
    return float(match.group(0))


def some(values, what):
    """`values`, or an error when there are none (`all([])` would call a claim met)."""
    if not values:
        raise MissingRow(f"{what}: none has been run")
    return values


def verdict(ok):
    return "**yes**" if ok else "**no**"


def diffusion(text):
    table = tables_of(text, "diffusion")[0]
    steady, march = "rel. difference (steady)", "rel. difference (march)"
    differences = some([abs(number(column(dict(zip(table[0], r)), h)))
                        for r in table[1:] for h in (steady, march)], "the diffusion rows")
    ratios = []
    for ld in ("10", "100"):
        hl, chl = row(table, ld, "HL"), row(table, ld, "CHL")
        ours = number(column(chl, "ours, steady solve")) / number(column(hl, "ours, steady solve"))
        paper = number(column(chl, "paper (Table 2)")) / number(column(hl, "paper (Table 2)"))
        ratios.append((ld, ours, paper))
    largest = max(differences)
    return ("RMSE of the steady state; CHL / HL "
            + ", ".join(f"{p:.3f} at L/D = {ld}" for ld, _, p in ratios),
            f"every RMSE within {100 * largest:.3f} % of the paper's; CHL / HL "
            + ", ".join(f"{o:.3f}" for _, o, _ in ratios),
            verdict(largest < TABLE2_RELATIVE), "`diffusion`")


def table1(text):
    ratios = tables_of(text, "table1")[1]
    ours, paper, resolutions, skipped = [], [], [], []
    for cells in ratios[1:]:
        if "not run" in cells[1]:
            skipped.append(cells[0])
            continue
        resolutions.append(cells[0])
        ours.append(cells[1])
        paper.append(cells[3])
    some(ours, "Table 1's resolutions")
    ok = all(number(o) >= TABLE1_FRACTION * number(p) for o, p in zip(ours, paper))
    return ("RMSE at A over the run, HL / CHL " + ", ".join(paper)
            + f" at d0 = {', '.join(resolutions)} mm",
            "HL / CHL " + ", ".join(ours)
            + (f" ({', '.join(skipped)} mm not run)" if skipped else ""),
            verdict(ok), "`table1`")


def pnd_at_b(text):
    table = tables_of(text, "stabilisers")[0]
    header = "max \\|n/n0 - 1\\| at B"
    figures = {}
    for label, stabilisers in (("case files", "all four (the case file)"),
                               ("paper's scale", "no lattice normalisation")):
        hl = number(column(row(table, "§4.1, regular", stabilisers, "HL"), header))
        chl = number(column(row(table, "§4.1, regular", stabilisers, "CHL"), header))
        figures[label] = (hl, chl)
    ok = all(hl > FIG4_HL_ABOVE and chl <= FIG4_CHL_WITHIN for hl, chl in figures.values())
    return ("largest PND error at B: HL above 10 %, CHL within about 2 %",
            "; ".join(f"HL {hl:g} %, CHL {chl:g} % ({label})"
                      for label, (hl, chl) in figures.items()),
            verdict(ok), "`stabilisers`")


def steady_at_c(text):
    table = tables_of(text, "jets-fine")[0]
    case = Prefix("`jet.toml`")
    errors = [number(column(row(table, case, s), "error")) for s in ("HL", "CHL")]
    return ("steady pressure at C tends to rho U^2 / 2 = 871 Pa, HL and CHL alike",
            f"d0 = 2.5 mm: HL {errors[0]:+.1f} %, CHL {errors[1]:+.1f} %",
            verdict(all(abs(e) <= STEADY_C_PERCENT for e in errors)), "`jets-fine`")


def surface_field(text):
    table = tables_of(text, "jets-surface")[0]
    header = "CHL / HL (mean)"
    ratios = some([(cells["d0"], number(column(cells, header)))
                   for cells in (dict(zip(table[0], c)) for c in table[1:])
                   if cells.get("scheme") == "CHL" and "not run" not in " ".join(cells.values())],
                  "jets-surface's CHL rows")
    return ("near the free surface at t = 4.55 s HL's pressure oscillates, CHL's is improved",
            "roughness under the free surface, CHL / HL "
            + ", ".join(f"{r:.2f} at {d}" for d, r in ratios),
            verdict(all(r < FIELD_RATIO for _, r in ratios)), "`jets-surface`")


def impact_field(text):
    table = tables_of(text, "jets-impact")[0]
    header = "CHL / HL at 0.20 s"
    ratios = []
    for cells in (dict(zip(table[0], c)) for c in table[1:]):
        if cells.get("scheme") == "CHL" and "not run" not in " ".join(cells.values()):
            d0 = re.search(r"d0 = ([\d.]+) mm", cells["case"])
            ratios.append((d0.group(1) if d0 else cells["case"], number(column(cells, header))))
    some(ratios, "jets-impact's CHL rows")
    seeds = tables_of(text, "jets-impact-seeds")[0]
    mean = number(column(row(seeds, Prefix("**mean of")), "CHL / HL, roughness at 0.20 s"))
    return ("at t = 0.20 s HL's field has spurious pressures, clearly fewer with CHL",
            "roughness at 0.20 s, CHL / HL "
            + ", ".join(f"{r:.2f} at {d} mm" for d, r in ratios)
            + f"; {mean:.2f} over five draws at 2.0 mm",
            verdict(all(r < FIELD_RATIO for _, r in ratios) and mean < FIELD_RATIO),
            "`jets-impact`, `jets-impact-seeds`")


FIG14_CASE = Prefix("`perturbed-jet.toml` (§4.4, d0 = 2.0 mm")


def _seed_means(text, name):
    """(HL, CHL) mean noise at D over the draws of seed table `name`, as shipped."""
    mean = row(tables_of(text, name)[0], "none (as shipped)", Prefix("**mean of"))
    return tuple(number(column(mean, f"{s} noise (Pa)")) for s in ("HL", "CHL"))


def noise_at_d(text):
    fine = tables_of(text, "jets-fine")[0]
    hl, chl = (number(column(row(fine, FIG14_CASE, s), "noise (Pa)")) for s in ("HL", "CHL"))
    hl2, chl2 = _seed_means(text, "jets-fig14-seeds")
    hl5, chl5 = _seed_means(text, "jets-fine-seeds")
    return ("CHL's pressure at D is quieter than HL's (d0 = 2.0 mm)",
            f"noise at D, CHL / HL: {chl / hl:.2f} at 2.0 mm with the case file's draw "
            f"({chl:g} / {hl:g} Pa), {chl2 / hl2:.2f} over five draws at 2.0 mm, "
            f"{chl5 / hl5:.2f} over five at 2.5 mm",
            verdict(chl2 < hl2 and chl5 < hl5),
            "`jets-fine`, `jets-fig14-seeds`, `jets-fine-seeds`")


def steady_at_d(text):
    table = tables_of(text, "jets-fine")[0]
    errors = [number(column(row(table, FIG14_CASE, s), "error")) for s in ("HL", "CHL")]
    return ("steady pressure at D tends to rho U^2 / 2 = 500 Pa (issue 6's reading of Fig. 14; "
            "the text gives no figure for it)",
            f"d0 = 2.0 mm: HL {errors[0]:+.1f} %, CHL {errors[1]:+.1f} %",
            verdict(all(abs(e) <= STEADY_D_PERCENT for e in errors)), "`jets-fine`")


CLAIMS = [
    ("§4.5 diffusion, Table 2", diffusion),
    ("§4.2 tank, Table 1", table1),
    ("§4.1 tank, Fig. 4", pnd_at_b),
    ("§4.3 jet, Fig. 9", steady_at_c),
    ("§4.3 jet, Fig. 10", surface_field),
    ("§4.4 perturbed jet, Figs. 12-13", impact_field),
    ("§4.4 perturbed jet, Fig. 14 (noise)", noise_at_d),
    ("§4.4 perturbed jet, Fig. 14 (steady)", steady_at_d),
]


def cell(text):
    """`text` as one Markdown table cell (its pipes escaped)."""
    return re.sub(r"(?<!\\)\|", r"\\|", text)


def overview(text):
    """The overview table, from the text `text` of README.md and docs/*.md (its other tables up
    to date). A claim
    whose figures cannot be read says why in its row and on stderr."""
    lines = ["| test | the paper | ours | reproduced | from the table |",
             "|---|---|---|---|---|"]
    for title, claim in CLAIMS:
        try:
            cells = claim(text)
        except (MissingRow, KeyError, IndexError) as error:
            print(f"ci/tables: overview: {title}: cannot be read: {error}", file=sys.stderr)
            cells = ("", f"cannot be read: {error}", "", "")
        lines.append("| " + " | ".join(cell(c) for c in (title,) + tuple(cells)) + " |")
    lines += ["", "One row per claim of the paper's section 4, read from the tables below and in docs/ "
              "(ci/tanktables/overview.py says what counts as reproduced). Regenerated by "
              "`ci/tables overview`, and with any of the tables it reads."]
    return "\n".join(lines) + "\n"
