"""``rtgrasp-robot dataset objects|build|templates``: the Reasoning Tuning VLM Grasp dataset."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``dataset`` verb."""
    parser = verbs.add_parser("dataset", help="build the Reasoning Tuning dataset from Cornell")
    actions = parser.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True

    objects = actions.add_parser("objects", help="propose an image -> object -> category map for a person to review")
    objects.add_argument("cornell", type=Path, metavar="CORNELL_DIR")
    objects.add_argument("--out", type=Path, required=True, metavar="MAP.csv")
    objects.add_argument("--similarity", type=float, default=0.8, help="histogram correlation that keeps consecutive images together")
    objects.add_argument("--force", action="store_true", help="replace an existing map (a reviewed one loses its corrections)")
    objects.set_defaults(handler=handle_objects)

    build = actions.add_parser("build", help="augment Cornell into the dataset: 3 variants, image- and object-wise folds")
    build.add_argument("cornell", type=Path, metavar="CORNELL_DIR")
    build.add_argument("--out", type=Path, required=True, metavar="DIR")
    build.add_argument("--objects", type=Path, required=True, metavar="MAP.csv", help="the reviewed object map")
    build.add_argument("--samples-per-image", type=int, default=86, help="augmented samples per Cornell image (86 gives about 76k)")
    build.add_argument("--seed", type=int, default=0)
    build.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    build.add_argument("--depth", action="store_true", help="also write depth crops from the point-cloud files")
    build.set_defaults(handler=handle_build)

    templates = actions.add_parser("templates", help="draft reasoning templates with an LLM (OpenAI-compatible) for review")
    templates.add_argument("--llm", required=True, metavar="URL", help="an OpenAI-compatible server")
    templates.add_argument("--model-name", default="default", help="the model name the server knows")
    templates.add_argument("--categories", required=True, help="comma-separated categories, e.g. mug,bottle")
    templates.add_argument("--per-category", type=int, default=6)
    templates.add_argument("--out", type=Path, required=True, metavar="REVIEW.yaml")
    templates.set_defaults(handler=handle_templates)


def handle_objects(args: argparse.Namespace) -> int:
    """Run ``dataset objects``."""
    from rtgrasp_robot.config.outputs import check_output_file
    from rtgrasp_robot.dataset.cornell import load_cornell
    from rtgrasp_robot.dataset.objects import PROPOSAL_NOTE, propose_objects, write_object_map

    check_output_file(args.out, force=args.force)
    images, report = load_cornell(args.cornell)
    proposal = propose_objects(images, similarity=args.similarity)
    write_object_map(args.out, proposal, PROPOSAL_NOTE)
    objects = len({e.object_id for e in proposal.values()})
    print(report.summary(objects))
    print(f"wrote a PROPOSED map of {len(proposal)} images to {objects} objects to {args.out}; review it and fill in the categories")
    return 0


def handle_build(args: argparse.Namespace) -> int:
    """Run ``dataset build``."""
    from rtgrasp_robot.cli.main import UsageError
    from rtgrasp_robot.config.outputs import check_output_folder
    from rtgrasp_robot.dataset.build import BuildSettings, build_dataset

    if args.samples_per_image < 1:
        raise UsageError("--samples-per-image must be at least 1")
    check_output_folder(args.out, force=None)
    settings = BuildSettings(samples_per_image=args.samples_per_image, seed=args.seed, depth=args.depth, **({"workers": args.workers} if args.workers else {}))
    summary = build_dataset(args.cornell, args.out, args.objects, settings, progress=sys.stderr.isatty())
    print(f"wrote {summary['samples']} samples from {summary['images']} images to {args.out} (sha256 {summary['sha256'][:12]})")
    return 0


def handle_templates(args: argparse.Namespace) -> int:
    """Run ``dataset templates``."""
    from rtgrasp_robot.dataset.llm_templates import draft_templates

    categories = [c.strip() for c in args.categories.split(",") if c.strip()]
    path = draft_templates(args.llm, args.model_name, categories, args.per_category, args.out)
    print(f"wrote draft templates for {len(categories)} categories to {path}; accept or edit each one before use")
    return 0
