"""``rtgrasp-robot config show|keys``: the effective workcell with where each value came from, and
every key a workcell file takes."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rtgrasp_robot.config.keys import KeyInfo
    from rtgrasp_robot.workcell.sources import SourcedWorkcell


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``config`` verb and its actions."""
    parser = verbs.add_parser(
        "config",
        help="print the effective workcell (where each value came from) or every key a workcell file takes",
        description="Inspect the workcell configuration: `config show` loads it as `run` does and marks each value's source; "
        "`config keys` lists every key with its type, default and help.",
    )
    actions = parser.add_subparsers(dest="action", metavar="ACTION", parser_class=type(parser))
    actions.required = True
    show = actions.add_parser(
        "show",
        help="print the effective workcell as YAML, each value marked default, file or command line",
        description="Print the workcell a run with these options would use, as a workcell file (YAML), each value followed by "
        "where it came from: the built-in defaults, the --config file, or the command line.",
    )
    show.add_argument("--config", type=Path, metavar="FILE", help="workcell YAML (default: the built-in simulated workcell)")
    show.add_argument("--driver", metavar="NAME", help="driver backend (overrides driver.type)")
    show.add_argument("--camera", metavar="NAME", help="camera backend (overrides camera.type)")
    show.add_argument("--predictor", metavar="NAME", help="predictor backend (overrides predictor.type)")
    show.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one workcell value, e.g. --set motion.speed_scale=0.3 (repeatable)",
    )
    show.set_defaults(handler=handle_show)
    keys = actions.add_parser(
        "keys",
        help="list every workcell key with its type, default and help",
        description="List every key a workcell file (or --set) takes, with its type, default and meaning; a backend's keys "
        "are marked with the backend, e.g. (camera: sim).",
    )
    keys.add_argument(
        "prefix", nargs="?", default="", metavar="PREFIX", help="only the keys that start with PREFIX, e.g. grasp or predictor."
    )
    keys.set_defaults(handler=handle_keys)


def handle_show(args: argparse.Namespace) -> int:
    """Run ``config show``."""
    from rtgrasp_robot.workcell.sources import sourced_workcell

    backends = {"driver": args.driver, "camera": args.camera, "predictor": args.predictor}
    print(format_sourced(sourced_workcell(args.config, args.set, backends)))
    return 0


def handle_keys(args: argparse.Namespace) -> int:
    """Run ``config keys``."""
    from rtgrasp_robot.config.keys import config_keys
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.workcell.schema import WorkcellConfig

    keys = [k for k in dict.fromkeys(config_keys(WorkcellConfig)) if k.key.startswith(args.prefix)]
    if not keys:
        raise UsageError(f"no workcell key starts with {args.prefix!r}; see rtgrasp-robot config keys")
    print("\n".join(format_key(k) for k in keys))
    return 0


def format_key(info: KeyInfo) -> str:
    """Two lines: the key, its backend, type and default; then its help, indented."""
    backend = f" ({info.backend.replace(' ', ': ', 1)})" if info.backend else ""
    default = "required" if info.default == "required" else f"default {info.default}"
    return f"{info.key}{backend}: {info.type_name}, {default}\n    {info.help}"


def format_sourced(sourced: SourcedWorkcell) -> str:
    """The effective workcell as YAML, each value followed by a comment naming its source."""
    from rtgrasp_robot.workcell.sources import ValueSource

    file_name = str(sourced.config_path) if sourced.config_path else None
    names = {ValueSource.DEFAULT: "default", ValueSource.FILE: f"file {file_name}", ValueSource.COMMAND_LINE: "command line"}
    order = "built-in defaults" + (f" < {file_name}" if file_name else "") + " < the command line"
    lines = [f"# the effective workcell ({order}); after each value, where it came from"]
    rows: list[tuple[str, str]] = []
    open_sections: list[str] = []
    for value in sourced.values:
        *sections, name = value.key.split(".")
        common = next((i for i, (a, b) in enumerate(zip(open_sections, sections)) if a != b), min(len(open_sections), len(sections)))
        for depth in range(common, len(sections)):
            rows.append(("  " * depth + f"{sections[depth]}:", ""))
        open_sections = sections
        text = json.dumps(value.value, ensure_ascii=False, default=lambda v: getattr(v, "value", str(v)))
        rows.append(("  " * len(sections) + f"{name}: {text}", names[value.source]))
    width = min(60, max(len(text) for text, source in rows if source))
    lines += [f"{text:<{width}}  # {source}" if source else text for text, source in rows]
    return "\n".join(lines)
