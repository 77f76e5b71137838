"""The trials of an object file: every object in every placement."""

from __future__ import annotations

from rtgrasp_robot.objects.object_set import InstructionSource, LoadedObjects, TrialSpec


def all_trials(objects: LoadedObjects, instruction_source: InstructionSource = InstructionSource.TASK) -> list[TrialSpec]:
    """Every object in every placement, in file order, with instructions from ``instruction_source``."""
    return [TrialSpec(obj, k + 1, instruction_source) for obj in objects.objects for k in range(len(obj.placements))]
