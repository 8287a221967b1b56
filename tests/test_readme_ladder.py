"""The README's ladder against real grains is the committed run's (assets/fidelity.md).

``benchmarks/ladder.py --write`` writes its tables into assets/fidelity.md; the README
quotes them. Each figure the README quotes is read from both and compared, level by
level and column by column, so that a new run without a new README (or the reverse)
fails here.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
REPORT = (ROOT / "assets" / "fidelity.md").read_text(encoding="utf-8")
HEADING = "## Against real grains: the DEM at the top of the ladder"
LADDER = REPORT.split(HEADING, 1)[1].split("\n## ", 1)[0]
#: A ratio with its error bar, as both files write it.
RATIO = r"\d+\.\d\d ± \d+\.\d\d"


def rows(text: str, first_cell: str) -> list[list[str]]:
    """The body rows of the markdown table whose header starts with ``first_cell``."""
    lines = text[text.index(f"| {first_cell} |"):].splitlines()
    body = []
    for line in lines[2:]:
        if not line.startswith("|"):
            break
        body.append([c.strip() for c in line.strip().strip("|").split("|")])
    return body


def report_2d() -> dict[tuple[int, str], list[str]]:
    """(m, level) -> [last fill over pymunk, over LAMMPS, saturation over pymunk, over
    LAMMPS], from the committed 2-D tables."""
    out = {}
    for part in LADDER.split("### 2-D, m = ")[1:]:
        m = int(part.split(",", 1)[0])
        for cells in rows(part, "level"):
            out[m, cells[0]] = cells[3:7]
    return out


def test_every_ratio_of_the_readme_table_is_the_committed_one():
    committed = report_2d()
    assert {m for m, _ in committed} == {10, 20}
    quoted = rows(README, "level | m = 10, last fill")
    assert len(quoted) == 4
    for cells in quoted:
        level = re.sub(r" \(.*\)$", "", cells[0])  # "Janssen, K from Jaky (0.74)"
        pairs = [cell.split(" / ") for cell in cells[1:]]
        assert all(len(p) == 2 and all(re.fullmatch(RATIO, x) for x in p) for p in pairs)
        for m, (last, sat) in ((10, pairs[:2]), (20, pairs[2:])):
            assert [*last, *sat] == committed[m, level], (m, level)


def test_the_3d_range_quoted_is_the_committed_tables():
    table = rows(LADDER, "D / d")
    assert [int(c[0]) for c in table] == [7, 10, 13, 17]
    eq19_last = [c[7] for c in table]
    eq19_sat = [c[8] for c in table]
    lowest = min(eq19_last, key=lambda c: float(c.split()[0]))
    highest = max(eq19_last, key=lambda c: float(c.split()[0]))
    prose = re.sub(r"\s+", " ", README)
    assert (f"eq. (19) carries {lowest} to {highest} times the grains' base pressure at the "
            "last fill") in prose
    low = min(eq19_sat, key=lambda c: float(c.split()[0]))
    high = max(eq19_sat, key=lambda c: float(c.split()[0]))
    assert f"{low} to {high} times their saturation" in prose


def test_the_engines_distance_quoted_is_the_committed_one():
    prose = re.sub(r"\s+", " ", README)
    apart = re.findall(r"differ by ([\d.]+) %, (within|outside) their combined bar of "
                       r"([\d.]+) %", LADDER)
    assert len(apart) == 2
    (near, side10, bar10), (far, side20, bar20) = apart
    # The README says both widths agree within the bars, each engine converged.
    assert (side10, side20) == ("within", "within")
    assert (f"lies {near} % from the rigid one's, within their combined bar of {bar10} %"
            in prose)
    assert (f"At m = 20 (202 rows) they agree too, {far} % apart within their combined bar "
            f"of {bar20} %") in prose
    # The soft engine's stiffness at m = 20: each stiffness's seed mean against the
    # rigid engine's, which is why its row runs with the stiffest grains.
    stiff = re.search(r"overlap ([\d., ]+?) of a radius at the base put ([\d., ]+?) of the "
                      r"weight on the base at the last fill over seeds 0, 1 and 2 \(the rigid "
                      r"engine's: ([\d.]+)\); its default grains are too soft at this depth, "
                      r"and its row is measured with its stiffest \(([\d.]+)\), its bar taking "
                      r"in their last halving \(([\d.]+) % on seed 0\)", LADDER)
    assert stiff is not None

    def listed(text: str) -> str:  # "20, 40, 80, 160" as prose says it: "20, 40, 80 and 160"
        *first, last = text.split(", ")
        return f"{', '.join(first)} and {last}"

    assert (f"stiff enough to overlap {listed(stiff[1])} of a radius at the base, its three "
            f"seeds put {listed(stiff[2])} of the weight on the base at the last fill on "
            f"average (the rigid engine's: {stiff[3]})") in prose
    assert stiff[4] == listed(stiff[1]).split(" and ")[-1]  # the stiffest of the sweep
    # The bars at m = 20 are that column's own, as the README says.
    m20 = LADDER.split("### 2-D, m = 20")[1]
    assert "measured on this column, on seed 0" in m20
    (rigid, r_num, r_proto), (soft, s_num, s_proto) = re.findall(
        r"bar ([\d.]+) % at the last fill \(seeds, numerics ([\d.]+) %, protocol ([\d.]+) %, "
        r"measured on this column's seed 0\)", m20)
    assert (f"the rigid engine's {rigid} %, its iterations, time step, slide speed and slide "
            f"time moving its seed 0 by {max(r_num, r_proto, key=float)} % at most; the soft "
            f"engine's {soft} %, its stiffness's last halving {stiff[5]} % and its slide's "
            f"speed and time {s_proto} %") in prose
    assert s_num == stiff[5]  # its numerics part is the last halving
    assert f"LAMMPS with grains overlapping {stiff[4]} of a radius" in m20


def test_the_poured_3d_stiffness_quoted_is_the_committed_sweep():
    sweep = REPORT.split("### 3-D poured, LAMMPS (", 1)[1].split("\n### ", 1)[0]
    young = re.findall(r"^\| numerics \| YOUNG = ([\de+.]+) \| ([\d.]+) ± [\d.]+", sweep,
                       re.MULTILINE)
    assert [float(e) for e, _ in young] == [1e6, 1e7, 3e7]
    means = [m for _, m in young]
    prose = re.sub(r"\s+", " ", README)
    assert f"({means[0]}, {means[1]}, {means[2]} of it at 1, 10 and 30 MPa" in prose
    assert sorted(means, key=float) == means  # the stiffer, the more on the base
    # The poured table says it is not a reference, and its bars take the stiffness in.
    assert "as poured (no wall slid): not a reference" in LADDER
    poured = rows(LADDER.split("as poured (no wall slid): not a reference", 1)[1], "D / d")
    assert [int(c[0]) for c in poured] == [7, 10, 13, 17]
    at_saturation = sorted((c[8] for c in poured), key=lambda c: float(c.split()[0]))
    numerics = re.search(r"^\| 3-D poured, LAMMPS \| ([\d.]+)% ±", REPORT, re.MULTILINE)
    assert numerics is not None
    assert (f"moves {float(numerics[1]):.0f} % with its grains' stiffness), the same beads "
            f"reach their saturation at about 4 D, and eq. (19) carries {at_saturation[0]} to "
            f"{at_saturation[-1]} times it") in prose


def test_the_poured_pile_against_stiffer_grains_quoted_is_the_committed_run():
    """The stiffness sweep of the poured pile (``benchmarks/poured_stiffness.py``): the
    README's figures are its table's, and the table shows what the README says of it:
    the stiffer the grains, the more on the base and the less of the wall's friction."""
    table = REPORT.split("## Poured 3-D piles against the grains' stiffness", 1)[1]
    found = rows(table, "Young's modulus")
    moduli = [float(c[0].split()[0]) for c in found]
    means = [c[2].split()[0] for c in found]
    mobilised = [c[3].split()[0] for c in found]
    assert moduli == [1, 10, 100, 1000, 3000]  # MPa
    assert sorted(means, key=float) == means and sorted(mobilised, key=float)[::-1] == mobilised
    prose = re.sub(r"\s+", " ", README)
    assert (f"{means[2]}, {means[3]} and {means[4]} of it at 100 MPa, 1 GPa and 3 GPa"
            in prose)
    assert f"falling from {mobilised[0]} to {mobilised[-1]} of its limit" in prose
    sweep = REPORT.split("### 3-D poured, LAMMPS (", 1)[1].split("\n### ", 1)[0]
    young = dict(re.findall(r"^\| numerics \| YOUNG = ([\de+.]+) \| ([\d.]+) ± ", sweep,
                            re.MULTILINE))
    # Its softest two are the convergence sweep's: the same pile, seeds and engine.
    assert [young["1e+06"], young["1e+07"]] == means[:2]
