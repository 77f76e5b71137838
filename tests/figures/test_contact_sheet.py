"""A session's contact sheet, drawn in a child process from the session's real ``.rrd`` files."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from PIL import Image

from rtgrasp_robot.figures.contact_sheet import GAP_PX, HEADER_PX, TILE_PX, draw_tiles, session_trials, write_contact_sheet
from rtgrasp_robot.figures.grasp_picture import OutcomeKind, PictureStyle
from rtgrasp_robot.record.journal import SessionDir
from tests.figures.test_grasp_picture import around, colour_count
from tests.record.test_reader import write_log


def test_every_trial_is_a_tile_in_its_object_s_row_with_its_grasp_in_its_outcome_s_colour(trial_sessions, tmp_path: Path) -> None:
    scissors, _ = trial_sessions
    session = SessionDir.open(scissors)
    records = {r.trial: r for r in session.journal.records()}
    png = write_contact_sheet(session, tmp_path / "sheet.png", "geometric")
    sheet = np.asarray(Image.open(png).convert("RGB"))
    trials = session_trials(session)
    assert [t.trial_id for t in trials] == ["scissors-1", "scissors-2", "scissors-3"]
    style = PictureStyle.for_width(TILE_PX)
    tile_w = TILE_PX + 2 * style.frame_px
    assert sheet.shape[1] == GAP_PX + 3 * (tile_w + GAP_PX), "one row of three tiles"
    for column, trial in enumerate(trials):
        record = records[trial.trial_id]
        kind = OutcomeKind.of(record.status, record.reason)
        scale = TILE_PX / 400  # the crop is 400 px wide
        u = GAP_PX + column * (tile_w + GAP_PX) + style.frame_px + record.prediction.x * 400 * scale
        v = HEADER_PX + style.frame_px + record.prediction.y * 400 * scale
        assert colour_count(around(sheet, u, v, 8), kind.rgb) >= 6, trial.trial_id
        # the tile's frame is the outcome's colour
        x0 = GAP_PX + column * (tile_w + GAP_PX)
        assert colour_count(sheet[HEADER_PX : HEADER_PX + style.frame_px, x0 : x0 + tile_w], kind.rgb) == style.frame_px * tile_w


def test_a_file_that_kills_the_reader_gets_a_tile_saying_so_and_the_others_are_drawn(trial_sessions, tmp_path: Path) -> None:
    from tests.cli.test_replay import panicking_flip

    scissors, _ = trial_sessions
    session = tmp_path / scissors.name
    shutil.copytree(scissors, session)
    broken = session / "scissors-2.rrd"
    write_log(broken, samples=50)
    data = bytearray(broken.read_bytes())
    data[panicking_flip(bytes(data), tmp_path)] ^= 0xFF
    broken.write_bytes(bytes(data))
    (session / "scissors-3.rrd").write_text("this is not a recording\n")
    trials = session_trials(SessionDir.open(session))
    tiles = draw_tiles(trials)
    assert len(tiles) == 3
    assert tiles[0].problem is None
    assert "Rerun's reader crashed on it" in tiles[1].problem and "is not a readable Rerun file" in tiles[2].problem
    first, crashed, unreadable = (np.asarray(t.image) for t in tiles)
    grey = OutcomeKind.UNFINISHED.rgb
    frame = PictureStyle.for_width(TILE_PX).frame_px
    assert colour_count(first[:frame], OutcomeKind.FAILURE.rgb) == frame * first.shape[1]  # scissors-1 slipped
    assert colour_count(crashed[:frame], grey) == frame * crashed.shape[1]
    assert colour_count(unreadable[:frame], grey) == frame * unreadable.shape[1]
