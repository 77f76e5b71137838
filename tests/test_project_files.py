"""The files a lab looks for first: the licence pyproject names, and how to cite the software and the paper."""

from __future__ import annotations

import tomllib

import yaml

from tests.conftest import REPO


def _project() -> dict:
    return tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def test_the_license_file_is_the_licence_pyproject_names() -> None:
    text = (REPO / "LICENSE").read_text(encoding="utf-8")
    assert _project()["license"] == "Apache-2.0"
    assert "Apache License" in text and "Version 2.0, January 2004" in text
    assert "TERMS AND CONDITIONS FOR USE, REPRODUCTION, AND DISTRIBUTION" in text


def test_the_citation_file_cites_this_version_and_the_rt_grasp_paper() -> None:
    citation = yaml.safe_load((REPO / "CITATION.cff").read_text(encoding="utf-8"))
    assert citation["cff-version"] == "1.2.0"
    assert citation["type"] == "software"
    assert citation["version"] == _project()["version"]
    assert citation["license"] == _project()["license"]
    (paper,) = citation["references"]
    assert paper["title"] == "RT-Grasp: Reasoning Tuning Robotic Grasping via Multi-modal Large Language Model"
    assert [a["family-names"] for a in paper["authors"]] == ["Xu", "Jin", "Lei", "Zhang", "Zhang"]
