"""A trial's instruction: a training phrasing drawn per trial by default, the object's hint on request."""

from __future__ import annotations

import dataclasses

from rtgrasp_robot.answer import INSTRUCTIONS
from rtgrasp_robot.objects.object_set import InstructionSource, TrialSpec, load_objects
from rtgrasp_robot.trials.listing import all_trials
from tests.conftest import HOUSEHOLD


def test_task_instructions_are_training_phrasings_drawn_reproducibly_per_trial() -> None:
    trials = all_trials(load_objects(HOUSEHOLD))
    drawn = [t.instruction for t in trials]
    assert all(text in INSTRUCTIONS for text in drawn)
    assert drawn == [t.instruction for t in all_trials(load_objects(HOUSEHOLD))], "the same on every run and resume"
    assert len(set(drawn)) >= len(INSTRUCTIONS) - 2, "the draw covers the phrasings"
    hinted = [t for t in trials if t.obj.instruction]
    assert hinted and all(t.instruction != t.obj.instruction and t.hint == t.obj.instruction for t in hinted)


def test_the_object_source_gives_the_objects_hint_where_it_has_one() -> None:
    trials = all_trials(load_objects(HOUSEHOLD), InstructionSource.OBJECT)
    assert all(t.instruction == t.obj.instruction for t in trials)
    bare = dataclasses.replace(trials[0].obj, instruction=None)
    assert TrialSpec(bare, 1, InstructionSource.OBJECT).instruction == TrialSpec(bare, 1).instruction in INSTRUCTIONS
