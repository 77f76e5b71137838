"""The package installs like a library: its wheel, installed into a fresh virtual environment,
runs a session from any folder.

A fresh install with every dependency (torch pinned as in the Makefile) writes the 3.1 GB of
third-party packages the CI environment holds and byte-compiles them: on the 2-core development
machine merely copying them took 246 s and compiling their .py files 127 s (pip's cache was empty
there, so pip itself could not be timed), far more than this test's ~90 s share of CI. So the
wheel goes in with ``--no-deps``, into a fresh venv that sees the test interpreter's third-party
site-packages through a ``.pth`` file; the checkout's editable install is left out of it (its
``.pth`` is not copied), and the test checks that ``rtgrasp_robot`` imports from the new venv.
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

from tests.conftest import REPO, guard_s

pytestmark = pytest.mark.slow

COPY_IGNORED = shutil.ignore_patterns(".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache", ".hypothesis")


def build_wheel(tmp_path: Path) -> Path:
    """The wheel built from a copy of the checkout (so no build output lands in it), logs included."""
    source = tmp_path / "source"
    shutil.copytree(REPO, source, symlinks=True, ignore=COPY_IGNORED)
    (source / "logs" / "20260101-000000-household").mkdir(parents=True, exist_ok=True)
    (source / "logs" / "20260101-000000-household" / "journal.jsonl").write_text("{}\n")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--wheel-dir",
            str(tmp_path / "dist"),
            str(source),
        ],
        check=True,
        timeout=guard_s(300),
    )
    (wheel,) = (tmp_path / "dist").glob("rtgrasp_robot-*.whl")
    return wheel


def third_party_pth() -> str:
    """A ``.pth`` body that puts this interpreter's site-packages behind a venv's own, running their
    ``.pth`` files except the editable install's."""
    lines = []
    for folder in map(Path, site.getsitepackages()):
        lines.append(str(folder))
        for pth in sorted(folder.glob("*.pth")):
            if pth.name.startswith("__editable__"):
                continue
            for line in pth.read_text().splitlines():
                if line.startswith(("import ", "import\t")):
                    lines.append(line)
                elif line.strip() and not line.startswith("#"):
                    lines.append(str(folder / line.strip()))
    return "\n".join(lines) + "\n"


def fresh_venv(tmp_path: Path, wheel: Path) -> Path:
    """A new venv with the wheel installed in it (``--no-deps``); its ``bin`` folder."""
    root = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(root)
    python = root / "bin" / "python"
    purelib = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], check=True, capture_output=True, text=True
    ).stdout.strip()
    (Path(purelib) / "zz_ci_third_party.pth").write_text(third_party_pth())
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps", str(wheel)],
        check=True,
        timeout=guard_s(300),
    )
    return root / "bin"


def test_a_wheel_install_runs_a_session_from_a_folder_of_its_own(tmp_path: Path) -> None:
    wheel = build_wheel(tmp_path)
    names = zipfile.ZipFile(wheel).namelist()
    assert not [n for n in names if n.startswith(("tests/", "logs/", "models/", "benchmarks/"))]
    for shipped in (
        "rtgrasp_robot/data/calibration/sim.yaml",
        "rtgrasp_robot/data/calibration/README.md",
        "rtgrasp_robot/data/household.yaml",
        "rtgrasp_robot/data/workcell.yaml",
        "rtgrasp_robot/dataset/reasoning_templates.yaml",
        "franka_bridge/__init__.py",
    ):
        assert shipped in names

    bin_dir = fresh_venv(tmp_path, wheel)
    work = tmp_path / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")} | {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    where = subprocess.run(
        [bin_dir / "python", "-c", "import rtgrasp_robot, franka_bridge; print(rtgrasp_robot.__file__); print(franka_bridge.__file__)"],
        cwd=work,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.split()
    assert all(Path(path).is_relative_to(tmp_path / "venv") for path in where), where

    subprocess.run([bin_dir / "rtgrasp-robot", "init", "."], cwd=work, env=env, check=True, capture_output=True, timeout=guard_s(120))
    (work / "workcell.yaml").unlink()  # the built-in workcell: its calibration comes from the package
    done = subprocess.run(
        [bin_dir / "rtgrasp-robot", "run", "--objects", "household.yaml", "--limit", "2", "--yes"],
        cwd=work,
        env=env,
        capture_output=True,
        check=False,
        text=True,
        timeout=guard_s(300),
    )
    assert done.returncode == 0, done.stderr[-2000:]
    (session,) = (work / "logs").iterdir()
    records = [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]
    assert len(records) == 2 and len(list(session.glob("*.rrd"))) == 2

    # the shipped models travel in the wheel as data files, and --model finds them by id from any folder
    for model in ("rt-sim-tiny", "no-reasoning-a-sim-tiny"):
        for name in ("config.json", "model.safetensors", "run_card.json", "checksums.sha256"):
            assert f"rtgrasp_robot-0.1.0.data/data/share/rtgrasp-robot/models/{model}/{name}" in names
    found = subprocess.run(
        [bin_dir / "python", "-c", "from rtgrasp_robot.config.shipped_models import resolve_model; print(resolve_model('rt-sim-tiny'))"],
        cwd=work,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    assert Path(found) == tmp_path / "venv" / "share" / "rtgrasp-robot" / "models" / "rt-sim-tiny"
    one = subprocess.run(
        [
            bin_dir / "rtgrasp-robot",
            "run",
            "--objects",
            "builtin:household.yaml",
            "--model",
            "rt-sim-tiny",
            "--limit",
            "1",
            "--yes",
            "--world",
            "kinematic",
            "--out",
            "model-logs",
        ],
        cwd=work,
        env=env,
        capture_output=True,
        check=False,
        text=True,
        timeout=guard_s(300),
    )
    assert one.returncode == 0, one.stderr[-2000:]
    assert f"model rt-sim-tiny: {found}; run card {found}/run_card.json" in one.stdout
