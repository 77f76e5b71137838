"""What a predictor is called in summaries and output folders: its backend, and for a model its
folder (``rtgrasp rt-sim-tiny``), so two models of one backend are told apart."""

from __future__ import annotations

import json
import re
from pathlib import Path, PurePath
from typing import Any

RUN_CARD = "run_card.json"
RUN_FOLDERS = ("model", "merged")
"""Model folders named by their training run: ``train --strategy full`` writes ``RUN_DIR/model``,
``train --merge`` ``RUN_DIR/merged``."""


def model_folder_name(model: str | PurePath) -> str:
    """A model folder's name; a training run's ``model/`` or ``merged/`` goes by the run's name."""
    folder = PurePath(model)
    return folder.parent.name if folder.name in RUN_FOLDERS else folder.name


def method_label(predictor: Any) -> str:
    """A predictor config's label: ``geometric``, ``rtgrasp rt-sim-tiny``, ``rtgrasp base + adapter``,
    ``rtgrasp-server NAME``.

    Args:
        predictor: A predictor config (its ``type``, and ``model``, ``adapter`` or ``model_name`` where it has them).
    """
    parts = [predictor.type]
    model = getattr(predictor, "model", "")
    if isinstance(model, str) and model:
        parts.append(model_folder_name(model))
    adapter = getattr(predictor, "adapter", None)
    if isinstance(adapter, str) and adapter:
        parts.append(f"+ {model_folder_name(adapter)}")
    served = getattr(predictor, "model_name", "")
    if isinstance(served, str) and served and not model:
        parts.append(served)
    return " ".join(parts)


def folder_label(label: str) -> str:
    """A label as one folder name: every run of characters other than letters, digits, ``_.-`` becomes ``-``."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", label).strip("-") or "predictor"


def run_card_line(predictor: Any, resolve: Any = Path) -> str | None:
    """One line naming a model predictor's folder and its run card, for a session's summary.

    Args:
        predictor: A predictor config.
        resolve: Turns the config's path into a real one (the workcell's ``resolve``).

    Returns:
        ``model rt-sim-tiny: DIR; run card DIR/run_card.json (variant rt, strategy full, 400 steps,
        validation accuracy 25.0%)``, or ``None`` for a predictor without a model folder.
    """
    model = getattr(predictor, "model", "")
    if not isinstance(model, str) or not model:
        return None
    folder = Path(resolve(model))
    card_path = next((p for p in (folder / RUN_CARD, folder.parent / RUN_CARD) if p.is_file()), None)
    line = f"model {model_folder_name(model)}: {folder}"
    if card_path is None:
        return f"{line}; no run card"
    return f"{line}; run card {card_path}{_card_facts(card_path)}"


def _card_facts(path: Path) -> str:
    """`` (variant rt, strategy full, 400 steps, validation accuracy 25.0%)`` from a run card; empty if unreadable."""
    try:
        card = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return " (unreadable)"
    settings = card.get("settings") if isinstance(card.get("settings"), dict) else {}
    facts = [f"{name} {settings[name]}" for name in ("variant", "strategy") if settings.get(name)]
    if isinstance(card.get("steps"), int):
        facts.append(f"{card['steps']} steps")
    accuracy = card.get("final_validation_accuracy")
    if isinstance(accuracy, (int, float)):
        facts.append(f"validation accuracy {100 * accuracy:.1f}%")
    return f" ({', '.join(facts)})" if facts else ""
