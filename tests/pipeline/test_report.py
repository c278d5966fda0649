"""The report's HTML on synthetic results: the table of contents and its anchors, claim rows that show
the deciding margin and link to the files that hold it, no raw None/nan cells, the figures as SVG.

The browser checks (every anchor scrolls into view, the page fits a 1400 px window) run on the smoke
pipeline's report in tests/integration/test_pipeline.py.
"""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from irs_lib.analysis.claims import fig3_claims
from irs_lib.analysis.vocabulary import METRIC, M
from irs_lib.figures.style import save_figure
from irs_lib.io.results import lower_bound_column
from irs_lib.pipeline.report import FIGURES, ClaimLinks, build_report, claims_table
from tests.conftest import ROOT
from tests.helpers.claims_tables import FIG4_L, FIG4_SERIES, fig3_base, fig3_summary

GAP = 0.001      # the synthetic certified bracket: lower bound = rate - GAP


def _fig4_rows(series: dict) -> pd.DataFrame:
    """A Fig. 4 summary with the columns a sweep writes first, a lower bound GAP below each rate, and
    columns that are missing for some points (NaN events, a None SDR gap)."""
    rows = []
    for (label, radius), values in series.items():
        for n, v in zip(FIG4_L if len(values) > 1 else [0], values):
            scheme, _, dep = label.partition("@")
            rows.append({"point": f"{scheme}-{dep or 'none'}_D{radius:g}_L{n}", "label": label, "scheme": scheme,
                         "deployment": dep, "jammer_radius_m": radius, "jammer_power_dbm": 30.0,
                         "irs_lx": int(np.sqrt(n)), "irs_lz": int(np.sqrt(n)), "n_elements": n, "status": "converged",
                         METRIC: v, lower_bound_column(METRIC): v - GAP, "ao_iterations": 3,
                         "sdr_gap_db_max": None, "events": np.nan})
    return pd.DataFrame(rows)


@pytest.fixture()
def site(tmp_path):
    """results/ (fig4.csv and its point folders), reports/figures (every figure, saved by save_figure),
    reports/notebooks (placeholders); the report goes to reports/report.html."""
    results, figures, notebooks = tmp_path / "results", tmp_path / "reports" / "figures", tmp_path / "reports" / "nb"
    for d in (results, figures, notebooks):
        d.mkdir(parents=True)
    fig, ax = plt.subplots(figsize=(2, 1.5))
    ax.plot([0, 1], [1, 0])
    for name, _ in FIGURES:
        save_figure(fig, figures, name)
        (notebooks / f"{name}.ipynb").write_text("{}")
    plt.close(fig)
    return tmp_path, results, figures, notebooks


def _write(results: Path, df: pd.DataFrame) -> None:
    df.to_csv(results / "fig4.csv", index=False)
    for point in df["point"]:
        (results / "fig4" / point).mkdir(parents=True, exist_ok=True)
        (results / "fig4" / point / "metrics.json").write_text(json.dumps({"point": point}))


def _report(site) -> tuple[str, Path]:
    root, results, figures, notebooks = site
    out = root / "reports" / "report.html"
    text = build_report(results, figures, ROOT / "params", ROOT / "DEVIATIONS.md", notebooks, out_path=out)
    out.write_text(text)
    return text, out


def _row(text: str, claim_id: str) -> str:
    m = re.search(rf'<tr id="claim-{claim_id}">.*?</td></tr>(?=<tr id="claim-|</tbody></table></div>)', text, re.S)
    assert m, claim_id
    return m.group(0)


def test_every_anchor_exists_and_the_contents_list_each_section_claim_and_figure(site):
    _write(site[1], _fig4_rows(FIG4_SERIES))
    text, _ = _report(site)
    ids = re.findall(r'\bid="([^"]+)"', text)
    assert len(ids) == len(set(ids)), "an anchor is not unique"
    toc = re.search(r'<nav id="toc">(.*?)</nav>', text, re.S).group(1)
    targets = re.findall(r'href="#([^"]+)"', toc)
    assert {f"claim-{c}" for c in ("4a", "4b", "4c", "4d")} <= set(targets)
    assert {f"figure-{name}" for name, _ in FIGURES} <= set(targets)
    assert {"section-claims", "section-figures", "section-assumptions", "section-runs", "section-environment"} <= set(
        targets)
    assert set(re.findall(r'href="#([^"]+)"', text)) <= set(ids)       # every in-page link has its target
    # the contents come before the first section, in page order
    assert text.index('<nav id="toc">') < text.index('id="section-claims"')
    assert [t for t in targets if t.startswith("section-")] == [i for i in ids if i.startswith("section-")]


def test_a_claim_row_shows_its_smallest_margin_and_where_it_occurs(site):
    series = dict(FIG4_SERIES)
    series[(M, 20.0)] = [0.8, 0.7, 0.6, 1.0, 0.4]          # IRS-M above w/o IRS (0.9) at L = 64: 4d fails there
    df = _fig4_rows(series)
    _write(site[1], df)
    text, out = _report(site)
    row = _row(text, "4d")
    # the deciding comparison: at L = 64 IRS-M lies 0.2 above its rate at the smallest L (and 0.1 above w/o
    # IRS, the other condition's smallest margin), both certified by the brackets
    assert re.search(r"fails by: IRS-M below its rate at the smallest L: margin <b>-0\.2 bit/s/Hz</b> at L = 64, "
                     r"D_m = 20 m \(1\.000 \(&gt;= 0\.999\) vs 0\.800 \(&gt;= 0\.799\) bit/s/Hz; fails, certified\)",
                     row), row
    assert re.search(r'<ul class="others"><li>IRS-M &lt; w/o IRS: margin <b>-0\.1 bit/s/Hz</b> at L = 64', row)
    # every point folds out (2 conditions: 5 + 4 comparisons)
    assert "<details><summary>every point (9 comparisons at 5 points)</summary>" in row
    assert row.count("<tr><td>") == 9
    # links: the figure, the notebook, the deciding points' metrics and their lines in the summary
    assert 'href="#figure-fig4_rate_vs_L"' in row and 'href="nb/fig4_rate_vs_L.ipynb"' in row
    deciding = ["proposed-irs_m_D20_L64", "proposed-irs_m_D20_L4"]
    hrefs = re.findall(r'href="([^"#]+)"', row)
    assert [h for h in hrefs if h.endswith("metrics.json")] == [f"../results/fig4/{p}/metrics.json"
                                                                 for p in deciding]
    lines = (site[1] / "fig4.csv").read_text().splitlines()
    m = re.search(r'fig4\.csv</a> lines (\d+), (\d+)', row)
    assert m and [lines[int(n) - 1].split(",")[0] for n in m.groups()] == deciding
    for href in re.findall(r'href="([^"#]+)"', text):
        assert (out.parent / href).is_file(), href
    # where every condition holds, the row names the smallest margin instead
    assert re.search(r"smallest margin: IRS-G &gt; both others: margin <b>\+0\.1 bit/s/Hz</b> at L = 4, D_m = 20 m",
                     _row(text, "4c"))


def test_no_table_cell_shows_a_raw_none_or_nan(site):
    df = _fig4_rows(FIG4_SERIES)
    assert df["sdr_gap_db_max"].isna().all() and df["events"].isna().all()
    _write(site[1], df)
    text, _ = _report(site)
    assert not re.search(r"<td>\s*(None|nan|NaN|NaT|null)?\s*</td>", text)
    runs = text[text.index('id="section-runs"'):text.index('id="section-deviations"')]
    assert runs.count("<td>\u2014</td>") >= 2 * len(df)              # no SDR gap and no events on any run
    # every table of the page scrolls in its own box (the claims' fold-out tables inside the claims' box)
    top_level = re.sub(r"<details>.*?</details>", "", text, flags=re.S)
    assert top_level.count("<table") == len(re.findall(r'<div class="wide( long)?"><table', top_level))


def test_the_figures_are_embedded_as_svg_beside_their_pdf(site):
    _write(site[1], _fig4_rows(FIG4_SERIES))
    text, out = _report(site)
    figures = site[2]
    uris = re.findall(r'src="data:image/svg\+xml;base64,([^"]+)"', text)
    assert [base64.b64decode(u) for u in uris] == [(figures / f"{name}.svg").read_bytes() for name, _ in FIGURES]
    assert "image/png" not in text
    for name, _ in FIGURES:
        assert f'href="figures/{name}.pdf"' in text
    (figures / "ablations.svg").unlink()
    assert "missing figure: " + str(figures / "ablations.svg") in _report(site)[0]


def test_the_crossover_claim_names_how_its_points_decide_it(tmp_path):
    claims = fig3_claims(fig3_summary(fig3_base(), bound_gap=GAP))
    text = claims_table(claims, ClaimLinks(tmp_path, None, tmp_path))
    row = _row(text, "3b")
    assert "IRS-G ahead of IRS-M, decided at the first point, and negated at the last." in row
    # at p_m = -40 dBm IRS-G leads by 0.5; at 40 dBm IRS-M leads by 0.6: the smaller margin decides
    assert re.search(r"smallest margin: IRS-G &gt; IRS-M: margin <b>\+0\.5 bit/s/Hz</b> at p_m = -40 dBm, "
                     r"D_m = 0 m", row), row
    assert re.search(r"not \(IRS-G &gt; IRS-M\): margin <b>\+0\.6 bit/s/Hz</b> at p_m = 40 dBm", row)
    # 3c compares the two radii: its place names both
    assert "D_m = 0 against 20 m" in _row(text, "3c")
    # without a results folder nothing is linked but the figures' anchors
    assert set(re.findall(r'href="([^"]+)"', text)) <= {"#figure-fig3_rate_vs_pm", "#figure-claims_map"} | {
        f"#claim-{c.claim_id}" for c in claims}
