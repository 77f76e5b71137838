"""The bridge driver's settings: its CurveZMQ key files resolve as every workcell path does."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from rtgrasp_robot.workcell.schema import build_raw, load_workcell


def test_key_files_in_a_workcell_file_resolve_next_to_it(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path.parent)
    path = tmp_path / "cell.yaml"
    path.write_text("driver: {type: bridge, server_public_key: keys/server.key, client_secret_key: keys/client.key_secret}\n")
    cell = load_workcell(build_raw(path, [], {}), str(path))
    driver = cell.driver.make(SimpleNamespace(resolve=cell.resolve, world=None, robot=None))
    assert driver._key_files == (tmp_path / "keys" / "server.key", tmp_path / "keys" / "client.key_secret")
