"""Each case of issue 32 whose message blamed the wrong cause now exits 2 with one line that names
the real cause and the file; an object file is read once; a server URL is checked as it is read."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import threading
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from tests.cli.test_run import only_session
from tests.conftest import HANG_GUARD_S, REPO, one_line_error, python_cli, subprocess_env, write_objects

KINEMATIC = ["--world", "kinematic"]


@pytest.fixture(scope="module")
def session(tmp_path_factory, household_doc_module) -> Path:
    """A finished one-trial session (the kinematic world, fast)."""
    root = tmp_path_factory.mktemp("session")
    objects = write_objects(root / "screwdriver.yaml", household_doc_module, ["screwdriver"])
    assert (
        main(["run", "--predictor", "geometric", "--objects", str(objects), "--limit", "1", "--out", str(root / "logs"), *KINEMATIC]) == 0
    )
    return only_session(root / "logs")


@pytest.fixture(scope="module")
def household_doc_module() -> dict:
    import yaml

    from tests.conftest import HOUSEHOLD

    return yaml.safe_load(HOUSEHOLD.read_text())


def test_a_lock_path_that_is_a_directory_is_named_as_such(tmp_path, session, capsys) -> None:
    copy = Path(shutil.copytree(session, tmp_path / session.name))
    (copy / "session.lock").unlink()
    (copy / "session.lock").mkdir()
    err = one_line_error(capsys, "run", "--resume", str(copy))
    assert f"{copy / 'session.lock'}: Is a directory" in err and "move that directory away" in err
    assert "df -h" not in err


def test_a_read_only_session_folder_is_named_as_such(tmp_path, session) -> None:
    copy = Path(shutil.copytree(session, tmp_path / session.name))
    command = python_cli() + ["run", "--resume", str(copy)]
    if os.geteuid() == 0:  # root writes anywhere: resume in a new user namespace, without root's override
        if (
            shutil.which("unshare") is None
            or subprocess.run(["unshare", "--user", "true"], capture_output=True, check=False).returncode != 0
        ):
            pytest.skip("running as root, and no user namespace to drop the right to write")
        command = ["unshare", "--user"] + command
    for path in copy.iterdir():
        path.chmod(0o444)
    copy.chmod(0o555)
    try:
        result = subprocess.run(command, capture_output=True, check=False, text=True, env=subprocess_env(), timeout=HANG_GUARD_S)
    finally:
        copy.chmod(0o755)
    assert result.returncode == 2, result.stderr[-2000:]
    (line,) = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert "Permission denied" in line and "not writable for this user" in line and "df -h" not in line, line


def test_an_object_name_too_long_for_a_file_name_is_refused_by_the_schema(tmp_path, household_doc_module, capsys) -> None:
    objects = write_objects(tmp_path / "long.yaml", household_doc_module, ["screwdriver"])
    objects.write_text(objects.read_text().replace("name: screwdriver", "name: " + "s" * 300))
    err = one_line_error(capsys, "run", "--objects", str(objects), "--out", str(tmp_path / "logs"), *KINEMATIC)
    assert "long.yaml" in err and "name" in err and "at most 64 characters" in err
    assert not (tmp_path / "logs").exists(), "refused before a session was made"


def test_a_name_of_the_longest_length_in_a_file_of_the_longest_name_runs(tmp_path, household_doc_module) -> None:
    objects = write_objects(tmp_path / ("o" * 250 + ".yaml"), household_doc_module, ["screwdriver"])
    objects.write_text(objects.read_text().replace("name: screwdriver", "name: " + "s" * 64))
    assert (
        main(["run", "--predictor", "geometric", "--objects", str(objects), "--limit", "1", "--out", str(tmp_path / "logs"), *KINEMATIC])
        == 0
    )
    assert (only_session(tmp_path / "logs") / f"{'s' * 64}-1.rrd").is_file()


def test_replay_of_a_directory_names_its_logs(session, capsys) -> None:
    err = one_line_error(capsys, "replay", str(session), "--summary")
    assert f"'{session}' is a directory" in err and str(session / "screwdriver-1.rrd") in err and "does not exist" not in err


def test_replay_summary_of_another_programs_recording_is_refused(tmp_path, capsys) -> None:
    import rerun as rr

    foreign = tmp_path / "other.rrd"
    recording = rr.RecordingStream("another_program")
    recording.save(str(foreign))
    recording.log("points", rr.Points3D([[0.0, 0.0, 0.0]]))
    recording.flush()
    del recording
    err = one_line_error(capsys, "replay", str(foreign), "--summary")
    assert "is a Rerun recording but not a trial log" in err and "trial: None" not in err


@pytest.mark.parametrize("garbage", ["{not json", "[1, 2]", "\xff\xfe"])
def test_a_malformed_adapter_config_is_named(tmp_path, garbage: str, capsys) -> None:
    adapter = tmp_path / "adapter"
    adapter.mkdir()
    (adapter / "adapter_config.json").write_bytes(garbage.encode("latin-1"))
    from rtgrasp_robot.errors import ModelLoadError
    from rtgrasp_robot.llava.loading import load_vlm

    with pytest.raises(ModelLoadError) as caught:
        load_vlm(REPO / "models" / "rt-sim-tiny", adapter, device="cpu")
    message = str(caught.value)
    assert str(adapter / "adapter_config.json") in message and "does not fit the base model" not in message, message


def test_init_where_calibration_is_a_file_names_it(tmp_path, capsys) -> None:
    (tmp_path / "calibration").write_text("not a folder\n")
    err = one_line_error(capsys, "init", str(tmp_path))
    assert f"'{tmp_path / 'calibration'}' is a file where init puts a folder" in err and "File exists" not in err


@pytest.mark.parametrize(
    ("make", "words"),
    [
        (lambda p: p.symlink_to(p), "a symbolic link loop"),
        (lambda p: p.symlink_to(p.parent / "nowhere"), "which does not exist"),
        (lambda p: p.write_text("a file\n"), "it is a file, not a folder"),
    ],
)
def test_a_logs_path_that_cannot_be_a_folder_says_why_before_the_model_loads(
    tmp_path, household_doc_module, make, words: str, capsys
) -> None:
    objects = write_objects(tmp_path / "one.yaml", household_doc_module, ["screwdriver"])
    logs = tmp_path / "logs"
    make(logs)
    unloadable = tmp_path / "no-model"  # the model would fail if it were loaded first
    err = one_line_error(
        capsys, "run", "--objects", str(objects), "--limit", "1", "--out", str(logs), "--model", str(unloadable), *KINEMATIC
    )
    assert f"'{logs}'" in err and words in err and "File exists" not in err, err


def _piped(data: bytes) -> str:
    """A ``/dev/fd/N`` path that gives ``data`` once, as ``<(cat file)`` does."""
    read_end, write_end = os.pipe()

    def feed() -> None:
        with os.fdopen(write_end, "wb") as pipe:
            pipe.write(data)

    threading.Thread(target=feed, daemon=True).start()
    return f"/dev/fd/{read_end}"


def test_an_object_file_from_a_pipe_is_read_once_and_resumes(tmp_path, household_doc_module) -> None:
    data = write_objects(tmp_path / "one.yaml", household_doc_module, ["screwdriver"]).read_bytes()
    assert (
        main(["run", "--predictor", "geometric", "--objects", _piped(data), "--limit", "1", "--out", str(tmp_path / "logs"), *KINEMATIC])
        == 0
    )
    session = only_session(tmp_path / "logs")
    assert json.loads((session / "session.json").read_text())["objects_sha256"] == hashlib.sha256(data).hexdigest()
    assert main(["run", "--resume", str(session), "--objects", _piped(data), "--limit", "2"]) == 0


@pytest.mark.parametrize(
    "url", ["http://127.0.0.1:99999", "http://[::1", "http://[::1]x:8000", "http://127.0.0.1:0", "http://:8000", "ftp://127.0.0.1:21"]
)
@pytest.mark.parametrize(
    "verb", [["run", "--objects", "builtin:household.yaml", "--model-server"], ["dataset", "templates", "--out", "review.yaml", "--llm"]]
)
def test_a_server_url_is_checked_as_the_option_is_read(tmp_path, monkeypatch, verb: list[str], url: str, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    err = one_line_error(capsys, *verb, url)
    assert f"argument {verb[-1]}: " in err and repr(url) in err
    assert not list(tmp_path.iterdir()), "nothing was started or written"
