"""Every workcell value of the wrong kind or range is refused at load time with a ConfigError
that names the key (issue 28): never a TypeError, OverflowError or ValueError from deeper down."""

from __future__ import annotations

import copy
import json
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from rtgrasp_robot.config.loader import Tagged, load_enum, to_plain
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.objects.object_set import InstructionSource
from rtgrasp_robot.workcell.schema import WorkcellConfig, build_raw, default_raw, load_workcell

HUGE = 10**400


@pytest.mark.parametrize(
    ("overrides", "key", "words"),
    [
        (["camera.type=[sim]"], "camera.type", "expected the name of a camera (text), got list"),
        (["camera={type: {a: 1}}"], "camera.type", "got dict"),
        (["driver.type=[mock]"], "driver.type", "expected the name of a driver"),
        (["predictor.type=7"], "predictor.type", "expected the name of a predictor"),
        ([f"motion.speed_scale={HUGE}"], "motion.speed_scale", "401-digit number is too large"),
        ([f"motion.speed_scale=-{HUGE}"], "motion.speed_scale", "too large"),
        ([f"grasp.depth_window_px={HUGE}"], "grasp.depth_window_px", "401-digit number is out of range: it must be <= 50"),
        ([f"robot.home_q_rad=[{HUGE}, 0, 0, 0, 0, 0, 0]"], "robot.home_q_rad[0]", "too large"),
        (["motion.speed_scale=.nan"], "motion.speed_scale", "finite"),
        (["motion.speed_scale=5e+1"], "motion.speed_scale", "50 is out of range"),
    ],
)
def test_a_wrong_kind_of_value_is_a_config_error_naming_the_key(overrides: list[str], key: str, words: str) -> None:
    with pytest.raises(ConfigError) as caught:
        load_workcell(build_raw(None, overrides, {}), "<command line>")
    assert caught.value.key == key
    assert words in caught.value.problem


@pytest.mark.parametrize(("text", "number"), [("5e-1", 0.5), ("1E-1", 0.1), ("+2.5e-1", 0.25), (".5", 0.5)])
def test_yaml_1_1_text_that_is_a_yaml_1_2_number_is_read_as_one(text: str, number: float) -> None:
    cell = load_workcell(build_raw(None, [f"motion.speed_scale={text}"], {}), "<command line>")
    assert cell.motion.speed_scale == number


def test_text_that_is_no_number_stays_refused() -> None:
    with pytest.raises(ConfigError, match="expected a number, got str '5e'"):
        load_workcell(build_raw(None, ["motion.speed_scale=5e"], {}), "<command line>")


@pytest.mark.parametrize("value", ["bogus", ["task"], {"a": 1}, 3, None])
def test_an_enum_value_not_in_its_choices_names_them(value: Any) -> None:
    with pytest.raises(ConfigError, match="choose one of: task, object") as caught:
        load_enum(InstructionSource, value, "s/session.json", "instruction_source")
    assert caught.value.key == "instruction_source"


def _leaves(node: Any, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    if isinstance(node, dict):
        return [leaf for k, v in node.items() for leaf in _leaves(v, prefix + (k,))]
    return [prefix]


def _every_backend_raw() -> list[dict[str, Any]]:
    """The built-in workcell, and one copy per registered backend of each pluggable section."""
    raws = [default_raw()]
    config = WorkcellConfig()
    for name in ("camera", "driver", "predictor"):
        kind = type(getattr(config, name)).__mro__
        base = next(c for c in kind if isinstance(c, type) and issubclass(c, Tagged) and "kind" in c.__dict__)
        for backend in base.choices():
            try:
                section = to_plain(base.lookup(backend)())
            except (TypeError, ValueError):  # a backend with required settings: its defaults are not enough
                continue
            raw = default_raw()
            raw[name] = section
            raws.append(raw)
    return raws


RAWS = _every_backend_raw()
SLOTS = [(i, leaf) for i, raw in enumerate(RAWS) for leaf in _leaves(raw) if leaf != ("base_dir",)]

WRONG = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**500), max_value=10**500),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.lists(st.one_of(st.integers(), st.text(max_size=4), st.none()), max_size=4),
    st.dictionaries(st.text(max_size=4), st.one_of(st.integers(), st.text(max_size=4)), max_size=3),
)


@given(slot=st.sampled_from(SLOTS), value=WRONG)
def test_any_value_at_any_workcell_key_loads_or_is_a_config_error(slot: tuple[int, tuple[str, ...]], value: Any) -> None:
    index, path = slot
    raw = copy.deepcopy(RAWS[index])
    node = raw
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    try:
        load_workcell(raw, "<test>")
    except ConfigError as err:
        assert err.key, err


@given(slot=st.sampled_from(SLOTS), value=WRONG)
def test_any_value_through_set_loads_or_is_a_config_error(slot: tuple[int, tuple[str, ...]], value: Any) -> None:
    index, path = slot
    section = path[0]
    backends = {section: RAWS[index][section]["type"]} if isinstance(RAWS[index][section], dict) and "type" in RAWS[index][section] else {}
    try:
        load_workcell(build_raw(None, [f"{'.'.join(path)}={json.dumps(value)}"], backends), "<command line>")
    except ConfigError as err:
        assert err.key, err
