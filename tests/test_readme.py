"""README.md and the pages in docs/ name only what exists.

Every ``rtgrasp-robot`` command in a fenced shell block (or an inline code span that starts with
``rtgrasp-robot``) of README.md and docs/*.md must name a verb, an action and options that the
command line's argparse tree has, built in-process. README's own commands must also parse, and
their verbs answer ``--help``. Every ``make`` target they name must be in the Makefile, and every
relative link (with its ``#anchor``) in README.md, BENCHMARKS.md and docs/*.md must point at a
file, and a heading, that exists. docs/benchmarks-history.md is the lab notebook kept verbatim,
with commands of its day, so only its links are checked.
"""

from __future__ import annotations

import argparse
import itertools
import re
import shlex
from dataclasses import dataclass
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import build_parser
from tests.conftest import REPO

README = REPO / "README.md"
HISTORY = REPO / "docs" / "benchmarks-history.md"
COMMAND_PAGES = [README, *sorted(p for p in (REPO / "docs").glob("*.md") if p != HISTORY)]
LINK_PAGES = [README, REPO / "BENCHMARKS.md", *sorted((REPO / "docs").glob("*.md"))]

SHELL_FENCES = {"sh", "bash", "shell", "console"}
SEPARATORS = {"&&", "||", ";", ">", ">>", "2>", "2>&1", "&"}
FENCE = re.compile(r"^\s*```\s*([\w-]*)")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
INLINE_COMMAND = re.compile(r"`(rtgrasp-robot [^`]+)`")


@dataclass(frozen=True)
class Command:
    """One ``rtgrasp-robot`` invocation found in a page: its arguments after the program name."""

    page: Path
    line: int
    argv: tuple[str, ...]
    inline: bool = False

    def where(self) -> str:
        return f"{self.page.relative_to(REPO)}:{self.line}: rtgrasp-robot {' '.join(self.argv)}"


def _fenced_shell_lines(text: str) -> list[tuple[int, str]]:
    """The lines of a page's shell blocks, continuations joined: (first line number, line)."""
    lines: list[tuple[int, str]] = []
    fence: str | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
        opened = FENCE.match(raw)
        if opened:
            fence = None if fence is not None else opened.group(1)
            continue
        if fence not in SHELL_FENCES:
            continue
        continues = lines and (lines[-1][1].endswith("\\") or (raw[:1].isspace() and raw.strip()))
        if continues:
            lines[-1] = (lines[-1][0], lines[-1][1].rstrip("\\") + " " + raw.strip())
        elif raw.strip():
            lines.append((number, raw.strip()))
    return lines


def _commands_in(line: str) -> list[list[str]]:
    """The argument lists of the ``rtgrasp-robot`` invocations on one shell line."""
    tokens = shlex.split(line, comments=True)
    found: list[list[str]] = []
    for i, token in enumerate(tokens):
        module = token == "rtgrasp_robot" and i > 0 and tokens[i - 1] == "-m"
        if token.endswith("rtgrasp-robot") or module:
            argv: list[str] = []
            for arg in tokens[i + 1 :]:
                if arg in SEPARATORS:
                    break
                argv.append(arg)
            found.append(argv)
    return found


def page_commands(page: Path) -> list[Command]:
    """Every ``rtgrasp-robot`` command a page names, in shell blocks and inline code."""
    text = page.read_text(encoding="utf-8")
    commands = [Command(page, n, tuple(argv)) for n, line in _fenced_shell_lines(text) for argv in _commands_in(line)]
    for number, raw in enumerate(text.splitlines(), start=1):
        for span in INLINE_COMMAND.findall(raw):
            commands += [Command(page, number, tuple(argv), inline=True) for argv in _commands_in(span)]
    return commands


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _options(parser: argparse.ArgumentParser) -> set[str]:
    return {option for action in parser._actions for option in action.option_strings}


def _option_names(token: str) -> list[str]:
    """The option names in a token of a command or a synopsis (``[--a N | --b]``, ``--set=K=V``)."""
    names = []
    for piece in token.strip("[](),").split("|"):
        piece = piece.strip("[](),")
        if re.match(r"^--?[A-Za-z]", piece):
            names.append(piece.split("=", 1)[0])
    return names


def resolve(parser: argparse.ArgumentParser, argv: tuple[str, ...]) -> tuple[list[str], argparse.ArgumentParser]:
    """The verb (and action) a command names, and the parser of its options; fails on an unknown verb."""
    positionals = [arg for arg in argv if not arg.startswith(("-", "[", "$")) and arg != "..."]
    verbs = _subparsers(parser)
    if not positionals or positionals[0] not in verbs:
        raise AssertionError(f"no such verb {positionals[:1]} (verbs: {sorted(verbs)})")
    path, current = [positionals[0]], verbs[positionals[0]]
    actions = _subparsers(current)
    action = next((arg for arg in positionals[1:] if arg in actions), None)
    if action is not None:
        path, current = [*path, action], actions[action]
    elif actions and _options(current) <= {"-h", "--help"}:  # a verb that is only its actions
        raise AssertionError(f"no action of {path[0]} named (actions: {sorted(actions)})")
    return path, current


def unknown_options(command: Command) -> list[str]:
    """The options a command names that its verb's parser does not have."""
    _, parser = resolve(build_parser(), command.argv)
    known = _options(parser)
    return [name for token in command.argv for name in _option_names(token) if name not in known]


def test_the_extractor_finds_synopses_continuations_and_inline_commands(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text(
        "Run `rtgrasp-robot config keys motion`.\n\n"
        "```sh\n"
        ".venv/bin/rtgrasp-robot run --objects household.yaml \\\n    --limit 5   # five\n"
        "rtgrasp-robot report A [--out DIR [--force]]\n"
        "                     [--reevaluation DIR ...]\n"
        "python -m rtgrasp_robot replay X.rrd --summary && echo done\n"
        "```\n\n```\nrtgrasp-robot not-a-shell-block\n```\n",
        encoding="utf-8",
    )
    assert sorted(c.argv for c in page_commands(page)) == sorted(
        [
            ("config", "keys", "motion"),
            ("run", "--objects", "household.yaml", "--limit", "5"),
            ("report", "A", "[--out", "DIR", "[--force]]", "[--reevaluation", "DIR", "...]"),
            ("replay", "X.rrd", "--summary"),
        ]
    )


def test_an_option_or_verb_that_does_not_exist_is_found(tmp_path: Path) -> None:
    assert unknown_options(Command(tmp_path, 1, ("run", "--objects", "x.yaml", "[--no-such-flag", "N]"))) == ["--no-such-flag"]
    assert unknown_options(Command(tmp_path, 1, ("calibrate", "check", "--calibration", "F", "--limit", "3"))) == ["--limit"]
    with pytest.raises(AssertionError, match="no such verb"):
        resolve(build_parser(), ("fly", "--to", "moon"))
    with pytest.raises(AssertionError, match="no action of config"):
        resolve(build_parser(), ("config", "--config", "lab.yaml"))
    assert resolve(build_parser(), ("calibrate", "--config", "lab.yaml", "--name", "lab"))[0] == ["calibrate"]
    assert resolve(build_parser(), ("calibrate", "board", "--out", "b.pdf"))[0] == ["calibrate", "board"]


def test_the_pages_name_at_least_the_commands_readme_shows() -> None:
    verbs = {c.argv[0] for c in page_commands(README)}
    assert {"run", "replay", "report", "config"} <= verbs
    assert len([c for page in COMMAND_PAGES for c in page_commands(page)]) > 50


@pytest.mark.parametrize("page", COMMAND_PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_command_names_a_verb_and_options_that_exist(page: Path) -> None:
    problems = []
    for command in page_commands(page):
        try:
            unknown = unknown_options(command)
        except AssertionError as err:
            problems.append(f"{command.where()}: {err}")
            continue
        problems += [f"{command.where()}: no option {name}" for name in unknown]
    assert not problems, "\n".join(problems)


def test_readmes_commands_parse_and_their_verbs_answer_help(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(REPO)  # the object file and the shipped models README names are found from here
    commands = [command for command in page_commands(README) if not command.inline]  # inline ones name a verb, not a whole command
    assert commands
    for command in commands:
        build_parser().parse_args(list(command.argv))
        path, _ = resolve(build_parser(), command.argv)
        with pytest.raises(SystemExit) as done:
            build_parser().parse_args([*path, "--help"])
        assert done.value.code == 0, command.where()
        assert "usage: rtgrasp-robot " + " ".join(path) in capsys.readouterr().out


def _make_targets() -> set[str]:
    text = (REPO / "Makefile").read_text(encoding="utf-8")
    return set(re.findall(r"^([A-Za-z0-9_.-]+)\s*:(?!=)", text, flags=re.MULTILINE))


def make_targets_named(page: Path) -> list[tuple[int, str]]:
    """The ``make`` targets a page's shell blocks name: (line, target)."""
    named = []
    for number, line in _fenced_shell_lines(page.read_text(encoding="utf-8")):
        tokens = shlex.split(line, comments=True)
        named += [(number, after) for word, after in itertools.pairwise(tokens) if word == "make" and "=" not in after]
    return named


def test_readme_names_the_two_set_up_commands() -> None:
    assert [target for _, target in make_targets_named(README)][:2] == ["run", "test"]


@pytest.mark.parametrize("page", COMMAND_PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_make_target_a_page_names_is_in_the_makefile(page: Path) -> None:
    missing = [f"{page.relative_to(REPO)}:{n}: make {target}" for n, target in make_targets_named(page) if target not in _make_targets()]
    assert not missing, missing


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """The anchors of a page's headings (outside code blocks), with GitHub's -1, -2 for repeats."""
    seen: dict[str, int] = {}
    found: set[str] = set()
    in_code = False
    for raw in page.read_text(encoding="utf-8").splitlines():
        if FENCE.match(raw):
            in_code = not in_code
            continue
        heading = HEADING.match(raw)
        if heading and not in_code:
            base = slug(heading.group(2))
            repeats = seen.get(base, 0)
            found.add(f"{base}-{repeats}" if repeats else base)
            seen[base] = repeats + 1
    return found


def test_the_slugs_are_githubs() -> None:
    assert slug("Comparing sessions: `report`") == "comparing-sessions-report"
    assert slug("Pictures of every grasp and the report's figure") == "pictures-of-every-grasp-and-the-reports-figure"
    assert slug("Set-up: two commands on a fresh machine") == "set-up-two-commands-on-a-fresh-machine"
    assert slug("Training data from the trials: `dataset from-trials`") == "training-data-from-the-trials-dataset-from-trials"
    assert slug("The simulated session: 27 objects × 5 placements") == "the-simulated-session-27-objects--5-placements"


def _prose(text: str) -> str:
    """A page's text with its code blocks blanked, line for line."""
    lines, in_code = [], False
    for raw in text.splitlines():
        fence = FENCE.match(raw)
        lines.append("" if in_code or fence else raw)
        in_code = in_code != bool(fence)
    return "\n".join(lines)


def broken_links(page: Path, root: Path = REPO) -> list[str]:
    """The relative links of a page whose file, or whose heading, does not exist."""
    broken = []
    prose = _prose(page.read_text(encoding="utf-8"))
    for link in LINK.finditer(prose):  # a link's text may run over a line break
        target = link.group(1)
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:
            continue
        path_part, _, anchor = target.partition("#")
        resolved = (page.parent / path_part).resolve() if path_part else page
        where = f"{page.relative_to(root)}:{prose.count(chr(10), 0, link.start()) + 1}: {target}"
        if not resolved.exists():
            broken.append(f"{where} (no such file)")
        elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
            broken.append(f"{where} (no such heading)")
    return broken


def test_a_broken_link_or_anchor_is_found(tmp_path: Path) -> None:
    (tmp_path / "there.md").write_text("# Here\n\n## A `code` heading\n", encoding="utf-8")
    page = tmp_path / "page.md"
    page.write_text(
        "[ok](there.md) [ok](there.md#a-code-heading) [ok](#top) [web](https://example.org/x)\n"
        "[gone](missing.md) [wrong](there.md#nowhere) [over a\nline](there.md#here)\n\n# Top\n\n```\n[in code](ignored.md)\n```\n",
        encoding="utf-8",
    )
    assert broken_links(page, root=tmp_path) == ["page.md:2: missing.md (no such file)", "page.md:2: there.md#nowhere (no such heading)"]


@pytest.mark.parametrize("page", LINK_PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_points_at_something_that_exists(page: Path) -> None:
    assert not broken_links(page), "\n".join(broken_links(page))


def test_readme_stays_a_page_a_newcomer_reads() -> None:
    """Reference material belongs in docs/ (issue 27: README at most about 200 lines)."""
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 210, f"README.md has {len(lines)} lines; move reference material to docs/"


def test_readme_states_the_atomic_output_rule() -> None:
    """Issue 28: a newcomer learns from README that a stopped write never leaves a half-written output."""
    text = " ".join(README.read_text(encoding="utf-8").split())
    assert "renamed when complete" in text and "never a half-written one" in text
