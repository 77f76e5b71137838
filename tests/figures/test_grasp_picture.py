"""One trial's picture, drawn from a real session's ``.rrd`` and read back as a PNG."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from PIL import Image

from rtgrasp_robot.figures.grasp_picture import OutcomeKind, PictureStyle, reasoning_words, write_trial_png
from rtgrasp_robot.record.grasp_view import grasp_view
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.reader import read_trial_log

WINDOW_PX = 12  # around the grasp centre: inside the drawn rectangle's reach, whatever its size


def colour_count(image: np.ndarray, rgb: tuple[int, int, int]) -> int:
    """Pixels of exactly that colour."""
    return int(np.all(image == np.array(rgb, np.uint8), axis=-1).sum())


def around(image: np.ndarray, u_px: float, v_px: float, half_px: int) -> np.ndarray:
    return image[max(0, round(v_px) - half_px) : round(v_px) + half_px, max(0, round(u_px) - half_px) : round(u_px) + half_px]


def test_the_rectangle_is_drawn_at_the_predicted_grasp_in_the_outcome_s_colour(trial_sessions, tmp_path: Path) -> None:
    scissors, _ = trial_sessions
    records = {r.trial: r for r in SessionDir.open(scissors).journal.records()}
    kinds = set()
    for trial_id, record in records.items():
        view = grasp_view(read_trial_log(scissors / f"{trial_id}.rrd"))
        kind = OutcomeKind.of(record.status, record.reason)
        kinds.add(kind)
        png = write_trial_png(view, tmp_path / f"{trial_id}.png")
        picture = np.asarray(Image.open(png).convert("RGB"))
        style = PictureStyle()
        h, w = view.crop_rgb.shape[:2]
        assert picture.shape[1] == style.width_px + 2 * style.frame_px and picture.shape[0] > h + 2 * style.frame_px
        # the grasp centre, from the journal, in the picture (the crop sits inside the frame, unscaled)
        u, v = style.frame_px + record.prediction.x * w, style.frame_px + record.prediction.y * h
        drawn = colour_count(around(picture, u, v, WINDOW_PX), kind.rgb)
        before = colour_count(around(view.crop_rgb, u - style.frame_px, v - style.frame_px, WINDOW_PX), kind.rgb)
        assert drawn >= 10 and before == 0, (trial_id, drawn, before)
        # the crop itself is there, away from the grasp
        inner = picture[style.frame_px : style.frame_px + h, style.frame_px : style.frame_px + w]
        assert np.array_equal(inner[:20, :20], view.crop_rgb[:20, :20])
        # no other outcome's colour is drawn on the framed crop (the crop may hold it of itself; the caption's
        # anti-aliased text holds greys)
        framed = picture[: h + 2 * style.frame_px]
        assert all(colour_count(framed, other.rgb) == colour_count(view.crop_rgb, other.rgb) for other in OutcomeKind if other is not kind)
    assert kinds == {OutcomeKind.SUCCESS, OutcomeKind.FAILURE}


def test_an_impossible_grasp_has_its_own_colour_and_no_grasp_no_rectangle(trial_sessions, tmp_path: Path) -> None:
    scissors, red_mug = trial_sessions
    view = replace(grasp_view(read_trial_log(scissors / "scissors-1.rrd")), status="failure", reason="impossible_grasp")
    picture = np.asarray(Image.open(write_trial_png(view, tmp_path / "impossible.png")).convert("RGB"))
    u, v = view.jaws.centre_px
    f = PictureStyle().frame_px
    assert colour_count(around(picture, u + f, v + f, WINDOW_PX), OutcomeKind.IMPOSSIBLE_GRASP.rgb) >= 10
    assert colour_count(picture, OutcomeKind.FAILURE.rgb) == 0

    none = grasp_view(read_trial_log(red_mug / "red_mug-1.rrd"))
    picture = np.asarray(Image.open(write_trial_png(none, tmp_path / "none.png")).convert("RGB"))
    h, w = none.crop_rgb.shape[:2]
    inner = picture[f : f + h, f : f + w]
    assert np.array_equal(inner, none.crop_rgb), "a trial without a grasp shows its crop untouched"
    assert colour_count(picture[:f], OutcomeKind.FAILURE.rgb) == f * picture.shape[1], "its frame is the failure's colour"


def test_a_smaller_picture_scales_the_crop_and_the_reasoning_is_cut_to_its_first_words() -> None:
    assert reasoning_words("one two three four", words=2) == "one two …"
    assert reasoning_words("one two", words=2) == "one two"
    assert reasoning_words("  ") == "(no text)"
    small = PictureStyle.for_width(200)
    assert small.width_px == 200 and small.jaw_px >= 3 and small.font_px >= 11
