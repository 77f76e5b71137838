"""A session's contact sheet: every trial's crop with its grasp, one row per object.

The trials are those the journal names (each by its last record), in the order it first names
them, and each picture comes from the trial's ``.rrd``
(:mod:`rtgrasp_robot.figures.grasp_picture`). A damaged file can make Rerun's reader abort the
process that reads it, so the pictures are drawn in a child process
(``python -m rtgrasp_robot.figures.contact_sheet OUT_DIR WIDTH FILE...``) that writes one tile per
file; where it dies, that file gets a tile saying so and a new child goes on with the next.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from rtgrasp_robot.errors import TrialLogError
from rtgrasp_robot.figures.grasp_picture import OUTCOME_RGB, TEXT_RGB, OutcomeKind, PictureStyle, draw_trial
from rtgrasp_robot.record.grasp_view import GraspView

if TYPE_CHECKING:
    from PIL import Image

    from rtgrasp_robot.record.journal import SessionDir

TILE_PX = 200
GAP_PX = 8
HEADER_PX = 56
CHILD_BASE_TIMEOUT_S = 60.0
CHILD_PER_FILE_TIMEOUT_S = 30.0
ERROR_SUFFIX = ".err"


@dataclass(frozen=True)
class SheetTrial:
    """One trial on the sheet.

    Attributes:
        trial_id: ``<object>-<placement>``.
        object_name: Its object, which names its row.
        rrd: Its log.
    """

    trial_id: str
    object_name: str
    rrd: Path


def session_trials(session: SessionDir) -> list[SheetTrial]:
    """The trials the journal names, each by its last record, in the order it first names them."""
    return [SheetTrial(trial_id, r.object_name, session.path / r.rrd_name) for trial_id, r in session.journal.read().last().items()]


def _tile_name(index: int) -> str:
    return f"{index:05d}.png"


def render_tiles(files: list[Path], folder: Path, width_px: int) -> None:
    """Draw each file's picture into ``folder`` as ``<index>.png``, or write ``<index>.err`` with why
    it cannot be read (the child's work; see the module's docstring)."""
    from rtgrasp_robot.record.grasp_view import grasp_view
    from rtgrasp_robot.record.reader import read_trial_log

    style = PictureStyle.for_width(width_px)
    for index, path in enumerate(files):
        try:
            view = grasp_view(read_trial_log(path))
        except (TrialLogError, OSError) as err:
            (folder / _tile_name(index)).with_suffix(ERROR_SUFFIX).write_text(str(err), encoding="utf-8")
            continue
        partial = folder / f"{_tile_name(index)}.part"  # a child killed mid-write leaves no half tile
        draw_trial(view, style).save(partial, format="PNG")
        os.replace(partial, folder / _tile_name(index))


@dataclass(frozen=True)
class Tile:
    """One trial's picture on the sheet.

    Attributes:
        image: The picture.
        problem: Why its log could not be drawn (the picture says so), or ``None``.
    """

    image: Image.Image
    problem: str | None = None


def _error_tile(trial: SheetTrial, why: str, width_px: int) -> Tile:
    view = GraspView(trial.trial_id, trial.object_name, None, None, None, None, f"log unreadable: {why}")
    return Tile(draw_trial(view, PictureStyle.for_width(width_px)), why)


def _run_child(batch: list[SheetTrial], folder: Path, width_px: int) -> str:
    """Draw a batch's tiles in one child process; returns why it died early, or ``""``."""
    timeout_s = CHILD_BASE_TIMEOUT_S + CHILD_PER_FILE_TIMEOUT_S * len(batch)
    command = [sys.executable, "-m", __name__, str(folder), str(width_px), *(str(t.rrd) for t in batch)]
    try:
        result = subprocess.run(command, capture_output=True, check=False, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return f"the reader did not get through it within {timeout_s:.0f} s"
    return "" if result.returncode == 0 else f"Rerun's reader crashed on it (exit {result.returncode}{_last_words(result.stderr)})"


def _collect(batch: list[SheetTrial], folder: Path, width_px: int) -> list[Tile]:
    """The tiles the child wrote for a batch, in order, up to the first file it did not finish."""
    from PIL import Image

    tiles = []
    for offset, trial in enumerate(batch):
        png = folder / _tile_name(offset)
        error = png.with_suffix(ERROR_SUFFIX)
        if png.is_file():
            with Image.open(png) as image:
                tiles.append(Tile(image.convert("RGB")))
        elif error.is_file():
            tiles.append(_error_tile(trial, error.read_text(encoding="utf-8"), width_px))
        else:
            break
        png.unlink(missing_ok=True)
        error.unlink(missing_ok=True)
    return tiles


def draw_tiles(trials: list[SheetTrial], width_px: int = TILE_PX) -> list[Tile]:
    """Each trial's picture, drawn in child processes: where one dies on a file, that file gets a
    tile saying why and a new child goes on with the next."""
    tiles: list[Tile] = []
    with tempfile.TemporaryDirectory(prefix="contact-sheet-") as tmp:
        while len(tiles) < len(trials):
            batch = trials[len(tiles) :]
            died = _run_child(batch, Path(tmp), width_px)
            done = _collect(batch, Path(tmp), width_px)
            tiles.extend(done)
            if len(done) < len(batch):
                tiles.append(_error_tile(batch[len(done)], died or "the reader stopped before it", width_px))
    return tiles


def _last_words(stderr: str) -> str:
    lines = [line.strip() for line in stderr.splitlines() if line.strip()]
    return f": {lines[-1][:120]}" if lines else ""


def compose_sheet(title: str, trials: list[SheetTrial], tiles: list[Image.Image]) -> Image.Image:
    """Lay the tiles out, one row per object (in the order of its first trial), under a title and
    the outcome colours' legend."""
    from PIL import Image, ImageDraw, ImageFont

    rows: dict[str, list[Image.Image]] = {}
    for trial, tile in zip(trials, tiles):
        rows.setdefault(trial.object_name, []).append(tile)
    tile_w = max((t.width for t in tiles), default=TILE_PX)
    tile_h = max((t.height for t in tiles), default=TILE_PX)
    columns = max((len(r) for r in rows.values()), default=1)
    font = ImageFont.load_default(size=16)
    legend_font = ImageFont.load_default(size=13)
    legend = [(k.label, OUTCOME_RGB[k]) for k in OutcomeKind]
    legend_w = sum(28 + legend_font.getlength(label) for label, _ in legend)
    width = max(GAP_PX + columns * (tile_w + GAP_PX), int(font.getlength(title)) + 2 * GAP_PX, int(legend_w) + 2 * GAP_PX)
    height = HEADER_PX + max(1, len(rows)) * (tile_h + GAP_PX)
    sheet = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    draw.text((GAP_PX, 8), title, fill=TEXT_RGB, font=font)
    x = GAP_PX
    for label, rgb in legend:
        draw.rectangle([x, 34, x + 14, 48], fill=rgb)
        draw.text((x + 19, 34), label, fill=TEXT_RGB, font=legend_font)
        x += 28 + int(legend_font.getlength(label))
    for r, row in enumerate(rows.values()):
        for c, tile in enumerate(row):
            sheet.paste(tile, (GAP_PX + c * (tile_w + GAP_PX), HEADER_PX + r * (tile_h + GAP_PX)))
    return sheet


def write_contact_sheet(session: SessionDir, path: Path, method: str = "", width_px: int = TILE_PX) -> Path:
    """Write a session's contact sheet as a PNG.

    Args:
        session: The session folder.
        path: The PNG file.
        method: The predictor, for the title.
        width_px: Each trial's picture width [px].

    Returns:
        ``path``.

    Raises:
        OSError: The file cannot be written.
    """
    trials = session_trials(session)
    tiles = [tile.image for tile in draw_tiles(trials, width_px)]
    kinds = [OutcomeKind.of(r.status, r.reason) for r in session.journal.read().last().values()]
    lifted = sum(k is OutcomeKind.SUCCESS for k in kinds)
    title = f"{session.name}{' - ' + method if method else ''}: {len(trials)} trials, {lifted} lifted"
    compose_sheet(title, trials, tiles).save(path, format="PNG", optimize=True)
    return path


def main(argv: list[str] | None = None) -> int:
    """The child: ``python -m rtgrasp_robot.figures.contact_sheet OUT_DIR WIDTH_PX FILE...``."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) < 2 or not args[1].isdigit():
        print("usage: python -m rtgrasp_robot.figures.contact_sheet OUT_DIR WIDTH_PX FILE.rrd...", file=sys.stderr)
        return 2
    render_tiles([Path(a) for a in args[2:]], Path(args[0]), int(args[1]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
