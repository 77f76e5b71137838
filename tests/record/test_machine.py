"""The machine and software a session ran on, as session.json records it."""

from __future__ import annotations

import json
from importlib import metadata
from pathlib import Path

from rtgrasp_robot.record import machine
from rtgrasp_robot.record.machine import PACKAGES, describe, differences, machine_record


def test_the_record_names_the_cpu_the_threads_and_each_packages_installed_version(monkeypatch) -> None:
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    record = json.loads(json.dumps(machine_record()))  # plain JSON values
    assert set(record) == {"host", "system", "arch", "cpu", "logical_cpus", "python", "packages", "omp_num_threads"}
    assert record["packages"]["torch"] == metadata.version("torch")
    assert set(record["packages"]) == set(PACKAGES)
    assert record["omp_num_threads"] == "1" and record["cpu"]


def test_a_package_that_is_not_installed_is_recorded_as_none(monkeypatch) -> None:
    monkeypatch.setattr(machine, "PACKAGES", ("torch", "no-such-distribution-rtgrasp"))
    assert machine_record()["packages"]["no-such-distribution-rtgrasp"] is None


def test_the_cpu_is_the_model_name_of_cpuinfo_or_platforms_word_without_it(tmp_path: Path, monkeypatch) -> None:
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 7B13 64-Core Processor\n")
    monkeypatch.setattr(machine, "CPUINFO", info)
    assert machine_record()["cpu"] == "AMD EPYC 7B13 64-Core Processor"
    monkeypatch.setattr(machine, "CPUINFO", tmp_path / "absent")
    assert machine_record()["cpu"]


def test_two_records_differ_in_the_fields_that_change_floats_not_in_the_host_name() -> None:
    first = {"host": "a", "cpu": "X", "logical_cpus": 2, "packages": {"torch": "2.13.0", "numpy": "2.4.6"}, "omp_num_threads": "1"}
    assert differences(first, first | {"host": "b"}) == []
    other = first | {"cpu": "Y", "packages": {"torch": "2.12.0", "numpy": "2.4.6"}, "omp_num_threads": None}
    assert differences(first, other) == ["cpu", "omp_num_threads", "packages.torch"]


def test_the_description_is_one_line_with_the_cpu_threads_and_model_software() -> None:
    record = {
        "cpu": "AMD EPYC",
        "logical_cpus": 2,
        "omp_num_threads": "1",
        "packages": {"rtgrasp-robot": "0.1.0", "torch": "2.13.0", "mujoco": None},
    }
    assert describe(record) == "AMD EPYC, 2 logical CPUs, OMP_NUM_THREADS=1; torch 2.13.0"
