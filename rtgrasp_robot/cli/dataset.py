"""``rtgrasp-robot dataset objects|build|templates|sim``: the Reasoning Tuning VLM Grasp dataset."""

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

    sim = actions.add_parser("sim", help="render training data in the simulated workcell, in Cornell's layout")
    sim.add_argument("--out", type=Path, required=True, metavar="DIR")
    sim.add_argument("--objects-per-category", type=int, default=20, metavar="N", help="objects generated per category")
    sim.add_argument("--images-per-object", type=int, default=6, metavar="K", help="placements rendered per object")
    sim.add_argument("--seed", type=int, default=0)
    sim.add_argument("--categories", default="", metavar="A,B,...", help="comma-separated categories (default: all)")
    sim.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    sim.add_argument("--depth", action="store_true", help="also write the depth as point clouds (about 6.5 MB per image), for `dataset build --depth`")
    sim.add_argument("--held-out", type=Path, default=None, metavar="OBJECTS.yaml", help="objects kept out of the data by shape (default: household.yaml)")
    sim.add_argument("--force", action="store_true", help="replace a previous `dataset sim` output in --out")
    sim.set_defaults(handler=handle_sim)

    templates = actions.add_parser("templates", help="draft reasoning templates with an LLM (OpenAI-compatible) for review")
    templates.add_argument("--llm", required=True, metavar="URL", help="an OpenAI-compatible server")
    templates.add_argument("--model-name", default="default", help="the model name the server knows")
    templates.add_argument("--categories", required=True, help="comma-separated categories, e.g. mug,bottle")
    templates.add_argument("--per-category", type=int, default=6)
    templates.add_argument("--out", type=Path, required=True, metavar="REVIEW.yaml")
    templates.set_defaults(handler=handle_templates)


def handle_objects(args: argparse.Namespace) -> int:
    """Run ``dataset objects``."""
    from rtgrasp_robot.dataset.cornell import load_cornell
    from rtgrasp_robot.dataset.objects import PROPOSAL_NOTE, propose_objects, write_object_map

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
    from rtgrasp_robot.dataset.build import BuildSettings, build_dataset

    if args.samples_per_image < 1:
        raise UsageError("--samples-per-image must be at least 1")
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


def handle_sim(args: argparse.Namespace) -> int:
    """Run ``dataset sim``."""
    from rtgrasp_robot.cli.main import UsageError
    from rtgrasp_robot.dataset.sim_cornell import SimSettings, default_workers, write_sim_dataset
    from rtgrasp_robot.dataset.sim_inputs import workcell_inputs
    from rtgrasp_robot.dataset.sim_objects import families

    for flag, value in (("--objects-per-category", args.objects_per_category), ("--images-per-object", args.images_per_object)):
        if value < 1:
            raise UsageError(f"{flag} must be at least 1, got {value}")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    known = families()
    chosen = tuple(c.strip() for c in args.categories.split(",") if c.strip()) or tuple(known)
    unknown = [c for c in chosen if c not in known]
    if unknown:
        raise UsageError(f"--categories: unknown {', '.join(unknown)}; known: {', '.join(known)}")
    settings = SimSettings(families=tuple(dict.fromkeys(chosen)), objects_per_family=args.objects_per_category,
                           images_per_object=args.images_per_object, seed=args.seed, depth=args.depth,
                           workers=args.workers or default_workers())
    inputs, sources = workcell_inputs(args.held_out)
    manifest = write_sim_dataset(args.out, settings, inputs, force=args.force, progress=sys.stderr.isatty(), sources=sources)
    print(f"wrote {manifest['images']} images of {len(manifest['objects'])} objects to {args.out} "
          f"(objects.csv, manifest.json; objects sha256 {manifest['objects_sha256'][:12]})")
    return 0
