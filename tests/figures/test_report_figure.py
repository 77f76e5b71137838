"""The report's figure: its bars and error bars are the report's counts and Wilson intervals, and
the PNG, SVG and PDF it writes read back."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rtgrasp_robot.figures.report_figure import PALETTE, PNG_DPI, comparison_figure, write_figure
from rtgrasp_robot.reports.comparison import ALL_OBJECTS, compare, wilson_interval
from tests.conftest import write_objects
from tests.reports.test_comparison import every_trial, make_session


@pytest.fixture
def comparison(tmp_path: Path, household_doc: dict):
    """geometric: screwdriver 5/5, red_mug 1/2; grconvnet: screwdriver 0/5, no red_mug trial."""
    objects = write_objects(tmp_path / "pair.yaml", household_doc, ["screwdriver", "red_mug"])
    first = make_session(
        tmp_path, objects, "geometric", every_trial("success", "screwdriver") | {"red_mug-1": "success", "red_mug-2": "failure"}
    )
    second = make_session(tmp_path, objects, "grconvnet", every_trial("failure", "screwdriver"))
    return compare([first, second])


def bars(figure) -> list[tuple[str, float, float]]:
    """``(colour, x, height)`` of every bar, left to right."""
    from matplotlib.colors import to_hex

    (ax,) = figure.axes
    return sorted(
        ((to_hex(p.get_facecolor()).upper(), p.get_x() + p.get_width() / 2, p.get_height()) for p in ax.patches), key=lambda b: b[1]
    )


def test_the_bars_are_each_method_s_success_per_object_with_wilson_error_bars(comparison) -> None:
    figure = comparison_figure(comparison)
    (ax,) = figure.axes
    assert [t.get_text() for t in ax.get_xticklabels()] == ["screwdriver", "red_mug", ALL_OBJECTS]
    assert "success [%]" in ax.get_ylabel() and "Wilson" in ax.get_ylabel() and ax.get_xlabel() == "object"
    drawn = bars(figure)
    blue, orange = PALETTE[0].upper(), PALETTE[1].upper()
    # screwdriver: 100% and 0%; red_mug: 50% and no bar (grconvnet never tried it); all: 6/7 and 0/5
    assert [(c, round(h, 6)) for c, _, h in drawn] == [(blue, 100.0), (orange, 0.0), (blue, 50.0), (blue, round(600 / 7, 6)), (orange, 0.0)]
    assert sorted(t.get_text() for t in ax.texts) == sorted(["5/5", "0/5", "1/2", "6/7", "0/5"]), "each bar's count"
    legend = figure.legends[0]
    assert [t.get_text() for t in legend.get_texts()] == ["geometric", "grconvnet"]
    # the error bars span the Wilson intervals the report prints
    spans = sorted(
        (round(float(seg[0][0]), 6), round(float(seg[0][1]), 4), round(float(seg[1][1]), 4))
        for collection in ax.collections
        for seg in collection.get_segments()
    )
    expected = sorted(
        (round(x, 6), round(100 * lo, 4), round(100 * hi, 4))
        for (_, x, _), (lo, hi) in zip(
            drawn, [wilson_interval(5, 5), wilson_interval(0, 5), wilson_interval(1, 2), wilson_interval(6, 7), wilson_interval(0, 5)]
        )
    )
    assert spans == expected


def test_the_figure_is_as_wide_as_its_bars_need(tmp_path: Path, household_doc: dict, comparison) -> None:
    names = [o["name"] for o in household_doc["objects"]][:8]
    objects = write_objects(tmp_path / "eight.yaml", household_doc, names)
    wide = comparison_figure(compare([make_session(tmp_path, objects, "geometric", every_trial("success", *names))]))
    narrow = comparison_figure(comparison)
    assert wide.get_size_inches()[0] > narrow.get_size_inches()[0]
    assert len(bars(wide)) == len(names) + 1


def test_the_png_svg_and_pdf_read_back(tmp_path: Path, comparison) -> None:
    figure = comparison_figure(comparison)
    paths = write_figure(figure, {fmt: tmp_path / f"figure-{fmt}.partial" for fmt in ("png", "svg", "pdf")})
    image = np.asarray(Image.open(paths["png"]).convert("RGB"))
    w_in, h_in = figure.get_size_inches()
    assert image.shape[:2] == (round(h_in * PNG_DPI), round(w_in * PNG_DPI))
    blue = tuple(int(PALETTE[0][i : i + 2], 16) for i in (1, 3, 5))
    assert np.all(image == blue, axis=-1).sum() > 0.02 * image.shape[0] * image.shape[1], "the plot area holds the bars"
    root = ET.parse(paths["svg"]).getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    texts = " ".join(t.text or "" for t in root.iter("{http://www.w3.org/2000/svg}text"))
    assert "screwdriver" in texts and "grconvnet" in texts
    pdf = paths["pdf"].read_bytes()
    assert pdf.startswith(b"%PDF-") and pdf.rstrip().endswith(b"%%EOF") and b"/Type /Page" in pdf
