"""The person at the robot: places objects, confirms outcomes and reviews predictions.

Operators are pluggable: :class:`BaseOperator` is the contract the trial loop talks to;
:class:`Operator` asks at the terminal (or answers yes for ``--yes``), and
:class:`~rtgrasp_robot.trials.operator_script.ScriptedOperator` answers from a file
(``run --operator-script``), so a refinement session runs unattended.
"""

from __future__ import annotations

import abc
import math
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING

from rtgrasp_robot.errors import UsageError
from rtgrasp_robot.objects.object_set import TrialSpec
from rtgrasp_robot.stops import interruptible

if TYPE_CHECKING:
    from rtgrasp_robot.drivers.driver import DriverConfig

ACCEPT = ""
"""The review answer that accepts the prediction."""
SKIP = "s"
"""The review answer that skips the trial."""


class BaseOperator(abc.ABC):
    """Who places objects, confirms lifts on real hardware and reviews predictions.

    Args:
        say: Prints a line (to stderr by default).
    """

    def __init__(self, *, say: Callable[[str], None] | None = None) -> None:
        self._say = say or (lambda text: print(text, file=sys.stderr, flush=True))

    @abc.abstractmethod
    def confirm(self, question: str, default: bool = False) -> bool:
        """Answer a yes/no question."""

    @abc.abstractmethod
    def review(self, trial: TrialSpec, text: str) -> str:
        """Review a prediction of ``trial`` shown as ``text``.

        Returns:
            :data:`ACCEPT`, :data:`SKIP`, or a refinement text such as "grasp the handle instead".
        """

    @abc.abstractmethod
    def place(self, trial: TrialSpec) -> None:
        """Have the trial's object placed (on hardware), and wait until it is."""

    def can_answer(self) -> bool:
        """Whether someone (or something) answers the prompts of a session on a real robot."""
        return True

    def instruction(self, trial: TrialSpec) -> str:
        """The instruction the predictor gets in ``trial``; asked once, as the trial starts."""
        return trial.instruction

    def say(self, text: str) -> None:
        """Tell the operator something."""
        self._say(text)

    def placement_text(self, trial: TrialSpec) -> str:
        """Where the trial's object goes, in words."""
        p = trial.placement
        return (
            f"Place '{trial.obj.name}' at placement {trial.placement_index}: x={p.x:+.3f} m, "
            f"y={p.y:+.3f} m (table frame), yaw={math.degrees(p.yaw):+.0f} deg"
        )


UNATTENDED_FIX = "pass --yes for an unattended run"
"""How to run a command on a real robot with nobody at the terminal, when ``--yes`` answers all it asks."""


def require_attended(driver: DriverConfig, operator: BaseOperator, *, mover: str = "this driver", fix: str | None = UNATTENDED_FIX) -> None:
    """Refuse to move a real robot when nobody answers the operator's prompts.

    Args:
        driver: The workcell's driver; a simulated one needs nobody.
        operator: Who would answer.
        mover: What moves the robot, as the message names it (``"calibrate check"``).
        fix: How to go on without an operator, or ``None`` where nothing can answer for one.

    Raises:
        UsageError: A real robot, and ``operator`` cannot answer.
    """
    if driver.simulated or operator.can_answer():
        return
    raise UsageError(f"{mover} moves a real robot and needs an operator at a terminal" + (f"; {fix}" if fix else ""))


class Operator(BaseOperator):
    """Asks the operator at the terminal, or answers yes for unattended runs.

    Args:
        assume_yes: Answer every prompt in the affirmative (``--yes``).
        ask: Reads one answer after printing a prompt (``input`` by default).
        say: Prints a line (to stderr by default).
    """

    def __init__(
        self,
        *,
        assume_yes: bool,
        ask: Callable[[str], str] | None = None,
        say: Callable[[str], None] | None = None,
    ) -> None:
        super().__init__(say=say)
        self.assume_yes = assume_yes
        self._ask = ask or _read_answer

    def can_answer(self) -> bool:
        """``--yes`` answers, or an operator at a terminal."""
        return self.assume_yes or sys.stdin.isatty()

    def confirm(self, question: str, default: bool = False) -> bool:
        """Ask a yes/no question; ``--yes`` answers yes."""
        if self.assume_yes:
            self._say(f"{question} [y/n] y (--yes)")
            return True
        hint = "[Y/n]" if default else "[y/N]"
        while True:
            answer = self._ask(f"{question} {hint} ").strip().lower()
            if not answer:
                return default
            if answer in ("y", "yes"):
                return True
            if answer in ("n", "no"):
                return False
            self._say("please answer y or n")

    def ask(self, prompt: str) -> str:
        """Ask for a typed answer (a number, a pixel box) at the terminal; ``--yes`` cannot answer it."""
        return self._ask(prompt).strip()

    def review(self, trial: TrialSpec, text: str) -> str:
        """Show a prediction; returns ``""`` to accept, ``"s"`` to skip, or a refinement text."""
        self._say(text)
        if self.assume_yes:
            self._say("accepted (--yes)")
            return ACCEPT
        return self._ask("[Enter] accept, [s] skip, or type a refinement: ").strip()

    def place(self, trial: TrialSpec) -> None:
        """Ask the operator to place the trial's object, and wait for Enter."""
        text = self.placement_text(trial)
        if self.assume_yes:
            self._say(f"{text} (--yes: not waiting)")
            return
        self._ask(f"{text}, then press Enter ")


def _read_answer(prompt: str) -> str:
    """``input(prompt)``, where a stop signal ends the wait at once (:func:`rtgrasp_robot.stops.interruptible`)."""
    with interruptible():
        return input(prompt)
