"""The one guard of every command that moves a real robot: someone must answer its prompts."""

from __future__ import annotations

import io

import pytest

from rtgrasp_robot.drivers.bridge.config_bridge import BridgeDriverConfig
from rtgrasp_robot.drivers.mock.config_mock import MockDriverConfig
from rtgrasp_robot.errors import UsageError
from rtgrasp_robot.trials.operator import Operator, require_attended


@pytest.fixture
def no_terminal(monkeypatch):
    """Standard input is a pipe, as under cron or CI: nobody can type an answer."""
    monkeypatch.setattr("sys.stdin", io.StringIO(""))


def test_a_real_robot_with_nobody_to_answer_is_refused_with_the_fix(no_terminal) -> None:
    with pytest.raises(UsageError) as info:
        require_attended(BridgeDriverConfig(), Operator(assume_yes=False))
    assert str(info.value) == "this driver moves a real robot and needs an operator at a terminal; pass --yes for an unattended run"


def test_a_command_that_yes_cannot_answer_for_names_itself_and_no_fix(no_terminal) -> None:
    with pytest.raises(UsageError) as info:
        require_attended(BridgeDriverConfig(), Operator(assume_yes=False), mover="calibrate check", fix=None)
    assert str(info.value) == "calibrate check moves a real robot and needs an operator at a terminal"


@pytest.mark.parametrize(
    "driver, assume_yes",
    [(BridgeDriverConfig(), True), (MockDriverConfig(), False)],
    ids=["a real robot with --yes", "a simulated robot with nobody"],
)
def test_yes_or_a_simulated_robot_goes_ahead(no_terminal, driver, assume_yes) -> None:
    require_attended(driver, Operator(assume_yes=assume_yes))
