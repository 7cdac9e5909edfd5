#!/usr/bin/env python3
"""Regenerates the results tables of README.md and docs/*.md from real runs of the release
binary.

Each table lives between two marker comments, in README.md or in one of docs/*.md:

    <!-- table:NAME -->
    ...generated, do not edit...
    <!-- /table:NAME -->

and is produced by the function registered under NAME in TABLES below. To add a table, write a
function that runs what it needs and returns Markdown, register it, and put its markers in the
README or a docs/ page (once: the same table in two places is refused). Called by ci/tables
(which builds the binary and sets the MPI environment first).

The tank tables (table1, scheme-study, stabilisers) live in the package ci/tanktables/; their
runs are cached under target/tables/ (see ci/tanktables/runs.py), so --check only reruns what
changed (the binary or a case file).

Usage: ci/tables.py [--check] [--full] [NAME ...]  (default: every table with markers)
  --check   regenerate, but only report whether README.md and docs/ are up to date (exit 1
            if not)
  --full    also the slow runs: table1's d0 = 2.5 mm rows, the jets-fine, jets-fine-noise,
            jets-fine-seeds, jets-fine-scale, jets-fine-collisions, jets-fig14-seeds,
            jets-impact and jets-impact-seeds tables, jets-surface's and sloshing's finer
            rows (off by default). Without --full these rows are
            not run: each keeps its document's row at its place (if their leading cells
            agree; a table made only with --full is kept whole), so neither a rewrite nor
            --check touches them, and both say how many rows and tables they left as they
            were
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

from tanktables import collisions as collision_tables
from tanktables import decomposition as decomposition_table
from tanktables import drop as drop_table
from tanktables import impact as impact_tables
from tanktables import jets as jet_tables
from tanktables import noise_scale as noise_scale_tables
from tanktables import overview as overview_table
from tanktables import sloshing as sloshing_table
from tanktables import sloshing_noise as sloshing_noise_table
from tanktables import surface as surface_tables
from tanktables import tables as tank_tables

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
BINARY = ROOT / "target" / "release" / "chlmps"
RUNS = ROOT / "runs" / "tables"
RANKS = 2
# tight enough that the tables do not depend on the rank count (tests/diffusion.rs: 1e-6)
PETSC_OPTIONS = ["-ppe_ksp_rtol", "1e-12"]
# as ci/env.sh: OpenMPI refuses to run as root without these (this machine and CI run as root)
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}


def run(command, **kwargs):
    """Runs `command` from the repository root; fails loudly with its output."""
    result = subprocess.run(command, cwd=ROOT, env=ENV, capture_output=True, text=True, **kwargs)
    if result.returncode != 0:
        sys.exit(
            f"ci/tables: `{' '.join(map(str, command))}` exited {result.returncode}\n"
            f"{result.stdout}{result.stderr}"
        )
    return result.stdout


def run_case(case_text, tag):
    """Writes `case_text` to runs/tables/TAG.toml, runs it on RANKS ranks, returns its summary."""
    RUNS.mkdir(parents=True, exist_ok=True)
    case = RUNS / f"{tag}.toml"
    case.write_text(case_text)
    out = RUNS / tag
    run(
        ["mpirun", "-n", str(RANKS), "--bind-to", "none", BINARY, "run", case, "--out", out,
         "--quiet", *PETSC_OPTIONS]
    )
    return json.loads((out / "summary.json").read_text())


def with_scheme(case_path, scheme):
    """The text of `case_path` with its Laplacian replaced by `scheme`."""
    text = (ROOT / case_path).read_text()
    edited, count = re.subn(r'(?m)^laplacian = "[a-z0-9-]+"', f'laplacian = "{scheme}"', text)
    if count != 1:
        sys.exit(f"ci/tables: {case_path}: expected one `laplacian = ...` line")
    return edited


def diffusion_table():
    """§4.5 Table 2: RMSE of the steady state, HL and CHL at L/D = 10 and 100."""
    lines = [
        "| L/D | scheme | ours, steady solve | ours, time march | paper (Table 2) "
        "| rel. difference (steady) | rel. difference (march) |",
        "|---:|---|---:|---:|---:|---:|---:|",
    ]
    for divisions in (10, 100):
        for scheme in ("hl", "chl"):
            case_path = f"cases/diffusion-L{divisions}.toml"
            summary = run_case(with_scheme(case_path, scheme), f"diffusion-L{divisions}-{scheme}")
            results = summary["results"]
            if not results["march_reached_steady"]:
                sys.exit(f"ci/tables: {case_path} ({scheme}): the march did not reach steady state")
            steady = next(r for r in results["steady"] if r["scheme"] == scheme)
            paper = steady["paper_rmse"]
            march = results["march_rmse"]
            lines.append(
                f"| {divisions} | {scheme.upper()} | {steady['rmse']:.8f} | {march:.8f} "
                f"| {paper:.8f} | {steady['relative_difference']:+.2e} "
                f"| {(march - paper) / paper:+.2e} |"
            )
    lines += [
        "",
        f"Steady solve and backward-Euler march to |dphi/dt| < 1e-8, {RANKS} ranks, "
        f"`{' '.join(PETSC_OPTIONS)}`; RMSE over the interior unknowns against the exact series. "
        "Regenerated by `ci/tables`.",
    ]
    return "\n".join(lines) + "\n"


def operators_table():
    """`chlmps operators --markdown`: method.md's lattice table and the accuracy report."""
    return run([BINARY, "operators", "--markdown"])


TABLES = {
    "diffusion": diffusion_table,
    "operators": operators_table,
    "table1": tank_tables.table1,
    "scheme-study": tank_tables.scheme_study,
    "stabilisers": tank_tables.stabilisers,
    "wall-model": tank_tables.wall_model,
    "correction-support": tank_tables.correction_support,
    "jets": jet_tables.jets,
    "jets-fine": jet_tables.jets_fine,
    "jets-noise": jet_tables.jets_noise,
    "jets-fine-noise": jet_tables.jets_fine_noise,
    "jets-seeds": jet_tables.jets_seeds,
    "jets-fine-seeds": jet_tables.jets_fine_seeds,
    "jets-fine-scale": jet_tables.jets_fine_scale,
    "jets-fig14-seeds": jet_tables.jets_fig14_seeds,
    "noise-scale": noise_scale_tables.noise_scale,
    "jets-collisions": collision_tables.jets_collisions,
    "jets-fine-collisions": collision_tables.jets_fine_collisions,
    "jets-impact": impact_tables.jets_impact,
    "jets-impact-seeds": impact_tables.jets_impact_seeds,
    "jets-surface": surface_tables.jets_surface,
    "drop": drop_table.drop,
    "sloshing": sloshing_table.sloshing,
    "sloshing-noise": sloshing_noise_table.sloshing_noise,
    "decomposition": decomposition_table.decomposition,
    # made last, from the README's other tables as they stand then (see main)
    "overview": overview_table.overview,
}
FLAGS = ("--check", "--full")

MARKERS = re.compile(r"<!-- table:([a-z0-9-]+) -->\n.*?<!-- /table:\1 -->", re.DOTALL)
# What a table generator writes in place of a row (or a whole table) it ran without --full.
NOT_RUN = re.compile(r"[Nn]ot run \(`ci/tables [a-z0-9-]+ --full`\)")


def table_body(text, name):
    """The text between the markers of table `name` in `text` ("" without them)."""
    name = re.escape(name)
    match = re.search(rf"<!-- table:{name} -->\n(.*?)<!-- /table:{name} -->", text, re.DOTALL)
    return match.group(1) if match else ""


def masked_not_run(generated, current, name):
    """`generated` (a table made without --full) with each "not run" row replaced by the
    README's row (in `current`) that has the same cells before the "not run" (the first such
    row not yet taken); with the count of rows so kept. A table generated as a whole "Not
    run" is `current` itself. A "not run" row without its README row stays, with a warning
    (naming table `name`): the check then sees the difference."""
    if NOT_RUN.fullmatch(generated.strip().rstrip(".")):
        return (current, 1, True) if current.strip() else (generated, 0, False)
    lines, current_lines = generated.split("\n"), current.split("\n")
    taken = set()
    kept = 0
    for k, line in enumerate(lines):
        match = NOT_RUN.search(line)
        if not match:
            continue
        leading = line[:match.start()]
        found = next((j for j, old in enumerate(current_lines)
                      if j not in taken and old.startswith(leading)), None)
        if found is None:
            print(f"ci/tables: {name}: no README row to keep for {leading.strip()} "
                  "(run it with --full)", file=sys.stderr)
            continue
        taken.add(found)
        lines[k] = current_lines[found]
        kept += 1
    return "\n".join(lines), kept, False


def documents():
    """{path: text} of README.md and docs/*.md, the files that may hold table markers."""
    paths = [README] + sorted((ROOT / "docs").glob("*.md"))
    return {path: path.read_text() for path in paths if path.exists()}


def marker_homes(texts):
    """{table name: the document holding its markers}; a table's markers in two places (or
    twice in one) stop the script: the README and docs/ must not disagree."""
    homes = {}
    for path, text in texts.items():
        for name in MARKERS.findall(text):
            if name in homes:
                sys.exit(f"ci/tables: the markers of table {name} are in "
                         f"{homes[name].relative_to(ROOT)} and {path.relative_to(ROOT)}")
            homes[name] = path
    return homes


def joined(texts):
    """Every document's text, one after the other (what the overview reads its tables from)."""
    return "\n".join(texts.values())


def main(argv):
    if "-h" in argv or "--help" in argv:
        print(__doc__.split("Usage:", 1)[1].join(["Usage:", ""]))
        print("Tables: " + ", ".join(TABLES))
        return 0
    check = "--check" in argv
    tank_tables.FULL = "--full" in argv
    jet_tables.FULL = tank_tables.FULL
    flags = [a for a in argv if a.startswith("-")]
    if any(f not in FLAGS for f in flags):
        sys.exit(f"ci/tables: unknown option {', '.join(f for f in flags if f not in FLAGS)}; "
                 f"known: {', '.join(FLAGS)}")
    names = [a for a in argv if not a.startswith("-")]
    if not README.exists():
        sys.exit(f"ci/tables: {README} does not exist")
    texts = documents()
    homes = marker_homes(texts)
    present = list(homes)
    unknown = [n for n in names + present if n not in TABLES]
    if unknown:
        sys.exit(f"ci/tables: no table named {', '.join(sorted(set(unknown)))}; "
                 f"known: {', '.join(TABLES)}")
    missing = [n for n in names if n not in present]
    if missing:
        sys.exit(f"ci/tables: neither README.md nor docs/*.md has markers for "
                 f"{', '.join(missing)}")
    if os.environ.get("CHLMPS_TABLES_CHECK_ARGUMENTS"):
        return 0  # ci/tables: the arguments are good; it builds before the real call
    selected = names or present
    # the overview reads other tables: made after them, from the documents as they leave
    # them, and remade whenever one of them is
    reads = "overview" in present and any(n in overview_table.SOURCES for n in selected)
    selected = [n for n in selected if n != "overview"] + (
        ["overview"] if "overview" in selected or reads else [])
    generated = {}

    def replace(match):
        name = match.group(1)
        if name not in generated:
            return match.group(0)
        return f"<!-- table:{name} -->\n{generated[name]}<!-- /table:{name} -->"

    def updated(texts):
        return {path: MARKERS.sub(replace, text) for path, text in texts.items()}

    kept_rows, kept_tables = 0, []
    for name in selected:
        home = homes[name]
        print(f"ci/tables: {name}", file=sys.stderr)
        if name == "overview":
            # from the tables as they now stand: in the documents already, or in memory for
            # --check
            generated[name] = TABLES[name](joined(updated(texts) if check else documents()))
        else:
            generated[name] = TABLES[name]()
        if not tank_tables.FULL:
            # rows (or tables) made only with --full keep the document's
            current = table_body(home.read_text() if not check else texts[home], name)
            generated[name], rows, whole = masked_not_run(generated[name], current, name)
            kept_rows += 0 if whole else rows
            kept_tables += [name] if whole else []
        if not check:
            # each table lands as soon as it is made, into its document as it is now (read
            # afresh: a long --full run neither loses the tables made before an interruption
            # nor overwrites edits made to the prose meanwhile)
            home.write_text(MARKERS.sub(replace, home.read_text()))
            print(f"ci/tables: updated {name} in {home.relative_to(ROOT)}", file=sys.stderr)
    kept = ""
    if kept_rows or kept_tables:
        kept = (f" ({'not checked' if check else 'kept as they were'} without --full: "
                f"{kept_rows} row(s)"
                + (f" and the tables {', '.join(kept_tables)}" if kept_tables else "") + ")")
    if check:
        stale = [path for path, text in updated(texts).items() if text != texts[path]]
        if stale:
            print(f"ci/tables: {', '.join(str(p.relative_to(ROOT)) for p in stale)} out of "
                  f"date; run ci/tables{kept}", file=sys.stderr)
            return 1
        print(f"ci/tables: README.md and docs/ are up to date{kept}", file=sys.stderr)
        return 0
    if kept:
        print(f"ci/tables: done{kept}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
