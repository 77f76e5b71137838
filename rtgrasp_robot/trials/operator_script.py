"""An operator that answers from a file: ``run --operator-script FILE``.

The file gives, per trial (``trial: red_mug-3``) or per object for all its placements
(``object: red_mug``), the instruction the predictor gets, the refinements typed after each
answer, and whether the last answer is then accepted or the trial skipped; ``confirm`` answers
every yes/no prompt. A trial entry wins over its object's; a trial with neither is accepted
as first answered, with its own instruction::

    confirm: true
    trials:
      - object: red_mug
        refinements: [grasp the handle instead]
      - trial: screwdriver-2
        instruction: Pick up the screwdriver.
        refinements: [grasp the handle instead, rotate the grasp by 90 degrees]
        then: skip
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from rtgrasp_robot.config.loader import load, load_yaml_file, setting
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.objects.object_set import TrialSpec
from rtgrasp_robot.trials.operator import ACCEPT, SKIP, BaseOperator


def _non_empty(text: str) -> bool:
    return bool(text.strip())


@dataclass(frozen=True, kw_only=True)
class ScriptedTrial:
    """The operator's answers in one trial, or in every placement of one object."""

    trial: str | None = setting(None, help="a trial id, <object>-<placement>, e.g. red_mug-3")
    object: str | None = setting(None, help="an object name: the entry holds for all its placements")
    instruction: str | None = setting(
        None, help="the instruction the predictor gets (default: the trial's own)", pattern=_non_empty, pattern_help="a non-empty text"
    )
    refinements: tuple[str, ...] = setting(
        (), help="typed after each answer, in order, e.g. 'grasp the handle instead'", pattern=_non_empty, pattern_help="a non-empty text"
    )
    then: Literal["accept", "skip"] = setting("accept", help="after the refinements: accept the last answer, or skip the trial")

    def __post_init__(self) -> None:
        if (self.trial is None) == (self.object is None):
            raise ValueError("give exactly one of 'trial' (e.g. red_mug-3) and 'object' (e.g. red_mug)")


@dataclass(frozen=True, kw_only=True)
class OperatorScript:
    """The whole file."""

    confirm: bool = setting(True, help="the answer to every yes/no prompt")
    trials: tuple[ScriptedTrial, ...] = setting((), help="the answers per trial or per object")

    def __post_init__(self) -> None:
        seen: set[tuple[str, str]] = set()
        for entry in self.trials:
            name = ("trial", entry.trial) if entry.trial is not None else ("object", str(entry.object))
            if name in seen:
                raise ValueError(f"trials: {name[0]} '{name[1]}' has two entries")
            seen.add(name)

    def entry(self, trial: TrialSpec) -> ScriptedTrial | None:
        """The entry that holds for ``trial``: its own, else its object's, else ``None``."""
        by_trial = {e.trial: e for e in self.trials if e.trial is not None}
        by_object = {e.object: e for e in self.trials if e.object is not None}
        return by_trial.get(trial.trial_id) or by_object.get(trial.obj.name)


def load_operator_script(path: Path, trials: Sequence[TrialSpec]) -> OperatorScript:
    """Read and check an operator script against the session's trials.

    Args:
        path: The YAML file.
        trials: Every trial of the object file (an entry may name any of them).

    Raises:
        ConfigError: Naming the file and key: unknown keys, wrong types, an entry with both or
            neither of ``trial`` and ``object``, or a trial or object the object file lacks.
    """
    script = load(OperatorScript, load_yaml_file(path), str(path))
    trial_ids = {t.trial_id for t in trials}
    objects = {t.obj.name for t in trials}
    for index, entry in enumerate(script.trials):
        if entry.trial is not None and entry.trial not in trial_ids:
            raise ConfigError(
                str(path),
                f"trials[{index}].trial",
                f"no trial '{entry.trial}' in the object file; "
                f"trial ids are <object>-<placement>, e.g. {next(iter(sorted(trial_ids)), 'red_mug-1')}",
            )
        if entry.object is not None and entry.object not in objects:
            raise ConfigError(
                str(path), f"trials[{index}].object", f"no object '{entry.object}' in the object file; it has: {', '.join(sorted(objects))}"
            )
    return script


class ScriptedOperator(BaseOperator):
    """Answers from an :class:`OperatorScript`, unattended; says each answer as it gives it.

    Args:
        script: The answers.
        say: Prints a line (to stderr by default).
    """

    def __init__(self, script: OperatorScript, *, say: Callable[[str], None] | None = None) -> None:
        super().__init__(say=say)
        self.script = script
        self._pending: dict[str, list[str]] = {}

    def instruction(self, trial: TrialSpec) -> str:
        """The script's instruction for the trial, else its own; starts the trial's refinements over."""
        entry = self.script.entry(trial)
        self._pending[trial.trial_id] = list(entry.refinements) if entry is not None else []
        return entry.instruction if entry is not None and entry.instruction is not None else trial.instruction

    def confirm(self, question: str, default: bool = False) -> bool:
        """The script's ``confirm``."""
        self._say(f"{question} [y/n] {'y' if self.script.confirm else 'n'} (--operator-script)")
        return self.script.confirm

    def review(self, trial: TrialSpec, text: str) -> str:
        """The trial's next refinement, then its final choice."""
        self._say(text)
        pending = self._pending.setdefault(trial.trial_id, [])
        if pending:
            refinement = pending.pop(0)
            self._say(f"refinement (--operator-script): {refinement}")
            return refinement
        entry = self.script.entry(trial)
        if entry is not None and entry.then == "skip":
            self._say("skipped (--operator-script)")
            return SKIP
        self._say("accepted (--operator-script)")
        return ACCEPT

    def place(self, trial: TrialSpec) -> None:
        """Nobody waits: a scripted session places nothing by hand."""
        self._say(f"{self.placement_text(trial)} (--operator-script: not waiting)")
