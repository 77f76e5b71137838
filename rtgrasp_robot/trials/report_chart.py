"""The per-object grouped bar chart of a comparison, as PNG (OpenCV) and SVG (written directly).

Both files come from one list of drawing primitives, so they show the same chart.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from rtgrasp_robot.trials.report import Comparison

PALETTE_RGB = ((66, 133, 244), (234, 67, 53), (52, 168, 83), (251, 188, 5), (142, 68, 173), (0, 172, 193), (121, 85, 72))
GRID_RGB = (220, 220, 220)
TEXT_RGB = (40, 40, 40)
BAR_W_PX, GROUP_GAP_PX, LEFT_PX, TOP_PX, PLOT_H_PX, BOTTOM_PX = 9, 12, 60, 56, 260, 150
LEGEND_ROW_PX, LEGEND_FONT_PX = 18, 12
ZERO_BAR_H_PX = 2  # a session that tried an object and never lifted it gets a sliver, one that did not try it nothing
CHAR_W = 0.6  # average glyph width per font size, to lay out the legend
CV_FONT_PX = 28.0  # font size [px] that OpenCV's Hershey simplex font has at scale 1


@dataclass(frozen=True)
class Rect:
    """A filled rectangle [px]."""

    x: int
    y: int
    w: int
    h: int
    rgb: tuple[int, int, int]


@dataclass(frozen=True)
class Line:
    """A 1 px line [px]."""

    x0: int
    y0: int
    x1: int
    y1: int
    rgb: tuple[int, int, int]


@dataclass(frozen=True)
class Text:
    """Text whose baseline starts at (x, y) [px]; vertical text runs downwards from there."""

    x: int
    y: int
    text: str
    size_px: int
    vertical: bool = False
    anchor_end: bool = False


Primitive = Rect | Line | Text


def layout(comparison: Comparison) -> tuple[int, int, list[Primitive]]:
    """Lay the chart out: one group per object, one bar per session, success in % of finished trials.

    Returns:
        ``(width_px, height_px, primitives)``.
    """
    columns = comparison.columns
    names = comparison.object_names()
    group_w = len(columns) * BAR_W_PX + GROUP_GAP_PX
    legend_w = max(int(CHAR_W * LEGEND_FONT_PX * len(c.label)) for c in columns) + 18
    width = max(560, LEFT_PX + len(names) * group_w + 40, LEFT_PX + legend_w + 20)
    top = TOP_PX + LEGEND_ROW_PX * len(columns)
    height = top + PLOT_H_PX + BOTTOM_PX
    base_y = top + PLOT_H_PX
    shapes: list[Primitive] = [Text(LEFT_PX, 30, "Grasp success per object (% of finished trials)", 16)]
    for k, column in enumerate(columns):
        y = 46 + k * LEGEND_ROW_PX
        shapes.append(Rect(LEFT_PX, y, 12, 12, PALETTE_RGB[k % len(PALETTE_RGB)]))
        shapes.append(Text(LEFT_PX + 18, y + 11, column.label, LEGEND_FONT_PX))
    for percent in range(0, 101, 20):
        y = base_y - PLOT_H_PX * percent // 100
        shapes.append(Line(LEFT_PX - 5, y, width - 20, y, GRID_RGB))
        shapes.append(Text(LEFT_PX - 10, y + 4, str(percent), 11, anchor_end=True))
    for i, name in enumerate(names):
        x0 = LEFT_PX + GROUP_GAP_PX // 2 + i * group_w
        for k, column in enumerate(columns):
            rate = comparison.per_object(column, name).rate
            if rate is None:
                continue
            h = max(ZERO_BAR_H_PX, round(PLOT_H_PX * rate))
            shapes.append(Rect(x0 + k * BAR_W_PX, base_y - h, BAR_W_PX - 1, h, PALETTE_RGB[k % len(PALETTE_RGB)]))
        shapes.append(Text(x0 + (group_w - GROUP_GAP_PX) // 2 - 5, base_y + 8, name[:20], 12, vertical=True))
    return width, height, shapes


def to_svg(width: int, height: int, shapes: list[Primitive]) -> str:
    """The primitives as an SVG document."""
    def colour(rgb: tuple[int, int, int]) -> str:
        return "#%02x%02x%02x" % rgb

    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" '
        'font-family="DejaVu Sans, Arial, sans-serif">',
        f'<rect width="{width}" height="{height}" fill="#ffffff"/>',
    ]
    for s in shapes:
        if isinstance(s, Rect):
            out.append(f'<rect x="{s.x}" y="{s.y}" width="{s.w}" height="{s.h}" fill="{colour(s.rgb)}"/>')
        elif isinstance(s, Line):
            out.append(f'<line x1="{s.x0}" y1="{s.y0}" x2="{s.x1}" y2="{s.y1}" stroke="{colour(s.rgb)}" stroke-width="1"/>')
        else:
            place = f'transform="translate({s.x},{s.y}) rotate(90)"' if s.vertical else f'x="{s.x}" y="{s.y}"'
            anchor = ' text-anchor="end"' if s.anchor_end else ""
            out.append(f'<text {place} font-size="{s.size_px}" fill="{colour(TEXT_RGB)}"{anchor}>{escape(s.text)}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def to_image(width: int, height: int, shapes: list[Primitive]) -> np.ndarray:
    """The primitives drawn with OpenCV, as an RGB image."""
    import cv2

    image = np.full((height, width, 3), 255, np.uint8)
    font = cv2.FONT_HERSHEY_SIMPLEX
    for s in shapes:
        if isinstance(s, Rect):
            cv2.rectangle(image, (s.x, s.y), (s.x + s.w - 1, s.y + s.h - 1), s.rgb, -1)
        elif isinstance(s, Line):
            cv2.line(image, (s.x0, s.y0), (s.x1, s.y1), s.rgb, 1)
        elif s.vertical:
            scale = s.size_px / CV_FONT_PX
            (text_w, text_h), descent = cv2.getTextSize(s.text, font, scale, 1)
            strip = np.full((text_h + descent + 2, text_w + 2, 3), 255, np.uint8)
            cv2.putText(strip, s.text, (1, text_h + 1), font, scale, TEXT_RGB, 1, cv2.LINE_AA)
            rotated = cv2.rotate(strip, cv2.ROTATE_90_CLOCKWISE)
            x0 = max(0, s.x - (rotated.shape[1] - text_h))
            rows, cols = min(rotated.shape[0], height - s.y), min(rotated.shape[1], width - x0)
            image[s.y : s.y + rows, x0 : x0 + cols] = rotated[:rows, :cols]
        else:
            scale = s.size_px / CV_FONT_PX
            x = s.x - cv2.getTextSize(s.text, font, scale, 1)[0][0] if s.anchor_end else s.x
            cv2.putText(image, s.text, (x, s.y), font, scale, TEXT_RGB, 2 if s.size_px >= 16 else 1, cv2.LINE_AA)
    return image


def plot_comparison(comparison: Comparison, png_path: Path, svg_path: Path) -> tuple[Path, Path]:
    """Write the grouped bar chart as PNG and SVG.

    Args:
        comparison: The sessions side by side.
        png_path: The PNG file.
        svg_path: The SVG file.

    Returns:
        ``(png_path, svg_path)``.
    """
    import cv2

    width, height, shapes = layout(comparison)
    svg_path.write_text(to_svg(width, height, shapes), encoding="utf-8")
    if not cv2.imwrite(str(png_path), cv2.cvtColor(to_image(width, height, shapes), cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {png_path}")
    return png_path, svg_path
