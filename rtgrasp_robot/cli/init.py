"""``rtgrasp-robot init DIR``: the example files, copied out of the package for editing.

DIR gets the example object set, a commented workcell template, and the calibration format's
README in ``calibration/``, where ``calibrate`` writes next to that workcell file. Nothing already
there is replaced without ``--force``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rtgrasp_robot.cli.options import force_option
from rtgrasp_robot.config.builtin import CALIBRATION_README, HOUSEHOLD_OBJECTS, WORKCELL_TEMPLATE

COPIES = {
    "household.yaml": HOUSEHOLD_OBJECTS,
    "workcell.yaml": WORKCELL_TEMPLATE,
    "calibration/README.md": CALIBRATION_README,
}
"""What ``init`` writes, by path inside DIR, and the built-in file it copies."""


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``init`` verb."""
    parser = verbs.add_parser(
        "init",
        help="copy the example object set, a workcell template and the calibration README into DIR",
        description="Copy the example files out of the package for editing: household.yaml (the 27 test objects), "
        "workcell.yaml (a commented workcell template) and calibration/README.md (the calibration format).",
        parents=[force_option("replace files of the same names already in DIR")],
    )
    parser.add_argument("dir", type=Path, metavar="DIR", help="the folder to write into (made when missing)")
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Run ``init``."""
    from rtgrasp_robot.config.builtin import builtin_file
    from rtgrasp_robot.config.outputs import check_output_folder, write_bytes_atomic
    from rtgrasp_robot.errors import OutputWriteError, UsageError

    check_output_folder(args.dir, option="DIR", force=None)  # a folder with other files in it is fine
    targets = {args.dir / inside: name for inside, name in COPIES.items()}
    folders = [path for path in targets if path.is_dir()]
    if folders:
        raise UsageError(f"init: '{folders[0]}' is a folder; move it away or choose another DIR")
    files = [parent for path in targets for parent in _parents_inside(path, args.dir) if parent.exists() and not parent.is_dir()]
    if files:
        raise UsageError(f"init: '{files[0]}' is a file where init puts a folder; move it away or choose another DIR")
    root = args.dir.resolve()
    outside = [path for path in targets if not path.resolve().is_relative_to(root)]
    if outside:
        raise UsageError(
            f"init: '{outside[0]}' leads outside {args.dir} (a symbolic link to {outside[0].resolve()}); remove the link or choose another DIR"
        )
    existing = [str(path) for path in targets if path.exists() or path.is_symlink()]
    if existing and not args.force:
        raise UsageError(f"init: {', '.join(existing)} already exist; pass --force to replace them, or choose another DIR")
    try:
        for path, name in targets.items():
            path.parent.mkdir(parents=True, exist_ok=True)
            write_bytes_atomic(path, builtin_file(name).read_bytes())
    except OutputWriteError as err:
        raise UsageError(f"init: cannot write into {args.dir}: {err.reason}") from None
    except OSError as err:
        raise UsageError(f"init: cannot write {err.filename or args.dir}: {err.strerror or err}") from None
    for path in targets:
        print(f"wrote {path}")
    where = "" if args.dir.resolve() == Path.cwd() else f"cd {args.dir} && "
    print(f"next: {where}rtgrasp-robot run --objects household.yaml --config workcell.yaml --limit 3")
    return 0


def _parents_inside(path: Path, top: Path) -> list[Path]:
    """The folders between ``top`` and ``path`` that ``init`` makes, e.g. ``DIR/calibration``."""
    return [parent for parent in path.parents if parent != top and top in parent.parents]
