"""``dataset objects`` with Cornell's z.txt: its object ids, categories from its descriptions, unmapped ones listed."""

from __future__ import annotations

from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.dataset.cornell_objects import propose_category, read_object_map, read_z_file
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.dataset.templates import load_templates
from rtgrasp_robot.errors import ConfigError

DESCRIPTIONS = {"mug": "red_mug", "screwdriver": "Flat Screwdriver", "banana": "bananas", "box": "cardboard box", "bottle": "spray bottle"}
CATEGORY = {"mug": "mug", "screwdriver": "screwdriver", "banana": "banana", "box": "box", "bottle": "spray_bottle"}


def write_z(path: Path, truth, *, skip: tuple[str, ...] = ()) -> None:
    """One line per rectangle, as Cornell's z.txt has: image id, object id, description, background."""
    lines = []
    for t in truth:
        if t.image_id in skip:
            continue
        description = "mystery gadget" if t.object_id == 3 else DESCRIPTIONS[t.category]
        lines += [f"{int(t.image_id)} {70 + t.object_id} {description} pcdb_{t.object_id:04d}"] * len(t.positives)
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def cornell(tmp_path_factory):
    root = tmp_path_factory.mktemp("cornell-z")
    return root, write_synthetic_cornell(root, objects=6, images_per_object=3, seed=2)


def test_object_ids_and_categories_come_from_z_txt(cornell, tmp_path: Path, capsys) -> None:
    root, truth = cornell
    write_z(root / "z.txt", truth)
    assert main(["dataset", "objects", str(root), "--out", str(tmp_path / "map.csv")]) == 0
    out = capsys.readouterr().out
    proposal = read_object_map(tmp_path / "map.csv")
    for t in truth:
        assert proposal[t.image_id].object_id == str(70 + t.object_id)
        assert proposal[t.image_id].category == ("unknown" if t.object_id == 3 else CATEGORY[t.category])
    assert "no template key for 'mystery gadget' (3 images)" in out and "z.txt" in out
    note = (tmp_path / "map.csv").read_text()
    assert note.startswith("# PROPOSAL") and "'mystery gadget': images 0109, 0110, 0111" in note


def test_a_z_file_elsewhere_and_images_it_lacks(cornell, tmp_path: Path, capsys) -> None:
    root, truth = cornell
    (root / "z.txt").unlink(missing_ok=True)
    write_z(tmp_path / "cornell-z.txt", truth, skip=("0100", "0101"))
    assert main(["dataset", "objects", str(root), "--z-file", str(tmp_path / "cornell-z.txt"), "--out", str(tmp_path / "map.csv")]) == 0
    assert "2 images are not in z.txt" in capsys.readouterr().out
    proposal = read_object_map(tmp_path / "map.csv")
    assert proposal["0100"].object_id == proposal["0101"].object_id == "x000" and proposal["0102"].object_id == "70"
    assert main(["dataset", "objects", str(root), "--z-file", str(tmp_path / "none.txt"), "--out", str(tmp_path / "x.csv")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_without_z_txt_the_colour_heuristic_proposes(cornell, tmp_path: Path, capsys) -> None:
    root, _ = cornell
    (root / "z.txt").unlink(missing_ok=True)
    assert main(["dataset", "objects", str(root), "--out", str(tmp_path / "map.csv")]) == 0
    assert "colour similarity (no z.txt)" in capsys.readouterr().out
    assert {e.category for e in read_object_map(tmp_path / "map.csv").values()} == {"unknown"}


@pytest.mark.parametrize(
    ("description", "category"),
    [
        ("plastic cup", "cup"),
        ("spray bottle", "spray_bottle"),
        ("toy cars", "toy_car"),
        ("kitchen knives", "knife"),
        ("sock_(dark)", None),
        ("Light-Bulb", "light_bulb"),
        ("brushes", "brush"),
    ],
)
def test_descriptions_map_to_template_keys(description: str, category: str | None) -> None:
    assert propose_category(description, load_templates().by_category) == category


def test_malformed_z_files_are_named_by_line(tmp_path: Path) -> None:
    path = tmp_path / "z.txt"
    path.write_text("100 1 mug pcdb_0001\nmug 1\n")
    with pytest.raises(ConfigError, match="line 2"):
        read_z_file(path)
    path.write_text("100 1 mug pcdb_0001\n100 2 mug pcdb_0001\n")
    with pytest.raises(ConfigError, match="line 2.*objects 1 and 2"):
        read_z_file(path)
    path.write_text("100 1 paper towel roll 7\n101 1 paper towel roll\n")
    assert read_z_file(path) == {"0100": ("1", "paper towel roll"), "0101": ("1", "paper towel roll")}


def test_an_image_mapped_twice_is_named_with_both_lines(tmp_path: Path) -> None:
    path = tmp_path / "map.csv"
    path.write_text("# reviewed\nimage_id,object_id,category\n0100,0,mug\n\n0101,0,mug\n100,1,cup\n")
    with pytest.raises(ConfigError, match="line 6: image 0100 is mapped twice, on lines 3 and 6"):
        read_object_map(path)
    path.write_text("image_id,object_id,category\n0100,0,mug\n0101,x\n")
    with pytest.raises(ConfigError, match="line 3: expected image_id,object_id,category"):
        read_object_map(path)
