"""The models the project ships (``models/`` of the repository), named by id: ``--model rt-sim-tiny``.

A checkout (or an editable install) has them in the repository's ``models/`` folder; a wheel
carries them as data files, installed under ``<prefix>/share/rtgrasp-robot/models/`` (pyproject's
``[tool.setuptools.data-files]``). A model folder is one that holds a ``config.json``.
"""

from __future__ import annotations

import sysconfig
from collections.abc import Callable
from pathlib import Path

from rtgrasp_robot.errors import UsageError

MODELS_DATA_DIR = Path("share") / "rtgrasp-robot" / "models"
"""Where a wheel installs the shipped models, under the installation's data prefix."""
DEFAULT_MODEL_ID = "rt-sim-tiny"
"""The shipped reasoning model, which the ``rtgrasp`` predictor loads where no model is named."""


def shipped_model_dirs() -> list[Path]:
    """The folders that may hold shipped models, first the checkout's, then the installation's."""
    root = Path(__file__).resolve().parents[2]
    checkout = [root / "models"] if (root / "pyproject.toml").is_file() else []  # not an installed package's site-packages
    prefixes = dict.fromkeys(Path(sysconfig.get_path("data", scheme)) for scheme in _schemes())
    return [*checkout, *(prefix / MODELS_DATA_DIR for prefix in prefixes)]


def _schemes() -> list[str]:
    """The installation schemes whose data prefix a wheel may have been installed under."""
    names = [sysconfig.get_default_scheme()]
    user = f"{'posix' if sysconfig.get_default_scheme().startswith('posix') else 'nt'}_user"
    return names + ([user] if user in sysconfig.get_scheme_names() else [])


def shipped_models() -> dict[str, Path]:
    """Every shipped model by id (its folder's name), the first place that has it winning."""
    found: dict[str, Path] = {}
    for folder in shipped_model_dirs():
        if folder.is_dir():
            for model in sorted(folder.iterdir()):
                if (model / "config.json").is_file():
                    found.setdefault(model.name, model)
    return found


def resolve_model(text: str | Path, option: str = "--model") -> Path:
    """A ``--model`` value as a folder: an existing path as it is, else a shipped model's id, else a
    path (one with a folder in it, left for the model's loader to report as missing).

    Args:
        text: A model folder, or a shipped model's id (e.g. ``rt-sim-tiny``).
        option: The option that gave it, for the message.

    Returns:
        The folder, absolute.

    Raises:
        UsageError: A bare name that is neither a folder here nor a shipped model's id.
    """
    path = Path(text).expanduser()
    if path.exists():
        return path.resolve()
    models = shipped_models()
    if str(text) in models:
        return models[str(text)]
    if path.is_absolute() or len(path.parts) > 1:
        return path.resolve()
    ids = ", ".join(models) or "none found"
    raise UsageError(
        f"{option} {text}: no such folder, and no shipped model has that id (shipped: {ids}); give a model folder or one of those ids"
    )


def workcell_model_folder(text: str, resolve: Callable[[str], Path]) -> Path:
    """A workcell's ``predictor.model`` as a folder: the path it names, where the workcell resolves
    it, if that exists; else the shipped model of that id, if there is one; else that path (for the
    model's loader to report as missing).

    Args:
        text: The value, e.g. ``models/mine`` or ``rt-sim-tiny``.
        resolve: The workcell's path resolver (relative paths against its file's folder).
    """
    path = resolve(text)
    return path if path.exists() else shipped_models().get(text, path)
