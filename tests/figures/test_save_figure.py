"""save_figure writes the PNG, the PDF and the SVG the report embeds, each byte-stable."""

import matplotlib.pyplot as plt

from irs_lib.figures.style import save_figure


def test_save_figure_writes_png_pdf_and_svg_with_the_same_bytes_twice(tmp_path):
    runs = []
    for run in range(2):
        fig, ax = plt.subplots()
        ax.plot([0, 1, 2], [0, 1, 4], label="a")
        ax.legend()
        paths = save_figure(fig, tmp_path / str(run), "fig")
        plt.close(fig)
        assert [p.name for p in paths] == ["fig.png", "fig.pdf", "fig.svg"]
        runs.append([p.read_bytes() for p in paths])
    assert runs[0] == runs[1]                    # no timestamps, no random element ids
    svg = runs[0][2]
    assert svg.lstrip().startswith(b"<?xml") and b"<svg" in svg and b"<path" in svg
