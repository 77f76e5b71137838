"""``rtgrasp-robot dataset objects|build|templates|sim|from-trials``: the Reasoning Tuning VLM Grasp dataset."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from rtgrasp_robot.cli.numbers import COUNT, FRACTION, SEED, Real
from rtgrasp_robot.cli.options import RenamedOption, force_option
from rtgrasp_robot.dataset.templates import ALL_VARIANTS, VARIANTS
from rtgrasp_robot.net.urls import server_url

if TYPE_CHECKING:
    from rtgrasp_robot.dataset.augment import AugmentSettings


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``dataset`` verb."""
    parser = verbs.add_parser("dataset", help="build the Reasoning Tuning dataset from Cornell")
    actions = parser.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True

    objects = actions.add_parser(
        "objects",
        help="propose an image -> object -> category map for a person to review",
        parents=[force_option("replace an existing map (a reviewed one loses its corrections)")],
    )
    objects.add_argument(
        "cornell", type=Path, metavar="CORNELL_DIR", help="a Cornell grasping dataset folder (its pcdNNNNr.png and pcdNNNNcpos.txt files)"
    )
    objects.add_argument(
        "--out", type=Path, required=True, metavar="MAP.csv", help="where the proposed image -> object -> category map goes (CSV)"
    )
    objects.add_argument(
        "--z-file",
        type=Path,
        metavar="FILE",
        help="Cornell's z.txt (image id, object id, description); default: CORNELL_DIR/z.txt when it is there",
    )
    objects.add_argument(
        "--similarity",
        type=Real(ge=-1.0, le=1.0),
        default=0.8,
        help="without z.txt: histogram correlation that keeps consecutive images together",
    )
    objects.set_defaults(handler=handle_objects)

    build = actions.add_parser("build", help="augment Cornell into the dataset: the paper's 3 variants, image- and object-wise folds")
    build.add_argument(
        "cornell",
        type=Path,
        metavar="CORNELL_DIR",
        help="a Cornell-layout folder (Cornell, or what `dataset sim` or `dataset from-trials` wrote)",
    )
    build.add_argument(
        "--out", type=Path, required=True, metavar="DIR", help="the dataset folder to write (its variants' fold files and crops)"
    )
    build.add_argument(
        "--object-map",
        "--objects",
        type=Path,
        required=True,
        metavar="MAP.csv",
        action=RenamedOption,
        dest="object_map",
        help="the reviewed image -> object -> category map (CSV) from `dataset objects`; --objects is its old name",
    )
    build.add_argument("--samples-per-image", type=COUNT, default=86, help="augmented samples per Cornell image (86 gives about 76k)")
    build.add_argument("--seed", type=SEED, default=0, help="seed of the augmentation and the folds (default 0)")
    build.add_argument("--workers", type=COUNT, default=None, help="processes (default: all cores)")
    build.add_argument("--depth", action="store_true", help="also write depth crops from the point-cloud files")
    build.add_argument(
        "--max-rotation-deg",
        type=Real(ge=0.0, le=180.0),
        default=180.0,
        metavar="DEG",
        help="largest random rotation of a sample (default 180, as for Cornell; a fixed camera's data may want less)",
    )
    build.add_argument("--zoom", default="0.8,1.2", metavar="MIN,MAX", help="range of the random zoom (default 0.8,1.2)")
    build.add_argument(
        "--max-shift-px", type=Real(ge=0.0), default=50.0, metavar="PX", help="largest random shift of the crop window (default 50)"
    )
    build.add_argument(
        "--variants",
        metavar="NAMES",
        help=f"answer variants to write folds for, comma-separated, from {', '.join(ALL_VARIANTS)} (default: the paper's {', '.join(VARIANTS)}, "
        "less rt where the object map has unfilled categories)",
    )
    build.add_argument(
        "--refinement-fraction",
        type=FRACTION,
        default=0.0,
        metavar="F",
        help="share of samples (of categories with a named part, with a negative rectangle in the crop) that become "
        "two-turn refinement dialogues: a wrong grasp, 'grasp the handle instead', a right one (default 0)",
    )
    build.add_argument(
        "--correction-fraction",
        type=FRACTION,
        default=0.0,
        metavar="F",
        help="share of samples (with a negative rectangle in the crop, not drawn for a refinement) that become "
        "correction dialogues as run --attempts holds them: a failing grasp, 'The grasp failed. Grasp it again.', a right one (default 0)",
    )
    build.add_argument(
        "--object-window",
        type=Real(ge=0.0, le=400.0),
        default=0.0,
        metavar="PX",
        help="make each crop the object's square window of at least PX crop pixels (centred on its rectangles, grown to "
        "hold them), resampled to 400x400: a model trained on it sees the object enlarged, and its predictor cuts the same "
        "window around the segmented object (default 0: the whole crop)",
    )
    build.set_defaults(handler=handle_build)

    sim = actions.add_parser(
        "sim",
        help="render training data in the simulated workcell, in Cornell's layout",
        parents=[force_option("replace a previous `dataset sim` output in --out")],
    )
    sim.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="DIR",
        help="the Cornell-layout folder to write (images, grasp rectangles, objects.csv, manifest.json)",
    )
    sim.add_argument("--objects-per-category", type=COUNT, default=20, metavar="N", help="objects generated per category")
    sim.add_argument("--images-per-object", type=COUNT, default=6, metavar="K", help="placements rendered per object")
    sim.add_argument("--seed", type=SEED, default=0, help="seed of the generated objects and placements (default 0)")
    sim.add_argument("--categories", default="", metavar="A,B,...", help="comma-separated categories (default: all)")
    sim.add_argument("--workers", type=COUNT, default=None, help="processes (default: all cores)")
    sim.add_argument(
        "--depth", action="store_true", help="also write the depth as point clouds (about 6.5 MB per image), for `dataset build --depth`"
    )
    sim.add_argument(
        "--held-out",
        type=Path,
        default=None,
        metavar="OBJECTS.yaml",
        help="objects kept out of the data by shape (default: household.yaml)",
    )
    sim.set_defaults(handler=handle_sim)

    trials = actions.add_parser(
        "from-trials",
        help="turn sessions' logged crops and executed grasps into a Cornell-layout tree",
        parents=[force_option("replace a previous `dataset from-trials` output in --out")],
    )
    trials.add_argument("sessions", nargs="+", type=Path, metavar="SESSION_DIR", help="session folders that `run` wrote")
    trials.add_argument("--out", type=Path, required=True, metavar="CORNELL_DIR", help="the Cornell-layout folder to write")
    trials.add_argument(
        "--merge", type=Path, metavar="TREE", help="a Cornell-layout tree (Cornell, or `dataset sim`'s) to link in beside the trials"
    )
    trials.add_argument("--merge-objects", type=Path, metavar="MAP.csv", help="the merged tree's object map (default: TREE/objects.csv)")
    trials.set_defaults(handler=handle_from_trials)

    templates = actions.add_parser(
        "templates",
        help="draft reasoning templates with an LLM (OpenAI-compatible) for review",
        parents=[force_option("replace an existing review file (one a person may have reviewed)")],
    )
    templates.add_argument("--llm", required=True, type=server_url, metavar="URL", help="an OpenAI-compatible server")
    templates.add_argument("--model-name", default="default", help="the model name the server knows")
    templates.add_argument("--categories", required=True, help="comma-separated categories, e.g. mug,bottle")
    templates.add_argument("--per-category", type=COUNT, default=6, metavar="N", help="templates drafted per category (default 6)")
    templates.add_argument("--out", type=Path, required=True, metavar="REVIEW.yaml", help="the drafts, for a person to review (YAML)")
    templates.set_defaults(handler=handle_templates)


def handle_objects(args: argparse.Namespace) -> int:
    """Run ``dataset objects``."""
    from rtgrasp_robot.config.outputs import check_output_file
    from rtgrasp_robot.dataset.cornell import load_cornell
    from rtgrasp_robot.dataset.cornell_objects import PROPOSAL_NOTE, Z_FILE, objects_from_z, propose_objects, read_z_file, write_object_map
    from rtgrasp_robot.dataset.templates import load_templates

    check_output_file(args.out, force=args.force)
    images, report = load_cornell(args.cornell)
    z_path = args.z_file or (args.cornell / Z_FILE if (args.cornell / Z_FILE).is_file() else None)
    if z_path is None:
        proposal, note, how = (
            propose_objects(images, similarity=args.similarity),
            PROPOSAL_NOTE,
            "consecutive ids and colour similarity (no z.txt)",
        )
    else:
        from_z = objects_from_z(images, read_z_file(z_path), load_templates().by_category, similarity=args.similarity)
        proposal, note, how = from_z.entries, from_z.note(), f"{z_path}"
    write_object_map(args.out, proposal, note)
    objects = len({e.object_id for e in proposal.values()})
    print(report.summary(objects))
    print(f"wrote a PROPOSED map of {len(proposal)} images to {objects} objects, from {how}, to {args.out}")
    if z_path is None:
        print("review it and fill in the categories")
    else:
        for text, ids in sorted(from_z.unmapped.items()):
            print(f"  no template key for {text!r} ({len(ids)} images): set their category by hand")
        if from_z.missing:
            print(f"  {len(from_z.missing)} images are not in z.txt; they were grouped by colour similarity")
        print("review it; the comment block at its top lists what needs a hand")
    return 0


def _augment_settings(args: argparse.Namespace) -> AugmentSettings:
    """The augmentation ranges of ``dataset build``'s options."""

    from rtgrasp_robot.dataset.augment import AugmentSettings
    from rtgrasp_robot.errors import UsageError

    try:
        low, high = (float(v) for v in args.zoom.split(","))
    except ValueError:
        raise UsageError(f"--zoom takes MIN,MAX, e.g. 0.9,1.1; got {args.zoom!r}") from None
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low <= high):
        raise UsageError(f"--zoom needs finite 0 < MIN <= MAX, e.g. 0.9,1.1; got {args.zoom}")
    if not 0.0 <= args.max_rotation_deg <= 180.0:
        raise UsageError(f"--max-rotation-deg must lie in [0, 180], got {args.max_rotation_deg}")
    if args.max_shift_px < 0.0:
        raise UsageError(f"--max-shift-px must be at least 0, got {args.max_shift_px}")
    return AugmentSettings(max_rotation_rad=math.radians(args.max_rotation_deg), zoom_range=(low, high), max_shift_px=args.max_shift_px)


def handle_build(args: argparse.Namespace) -> int:
    """Run ``dataset build``."""
    from rtgrasp_robot.config.outputs import check_output_folder
    from rtgrasp_robot.dataset.build import BuildSettings, build_dataset
    from rtgrasp_robot.errors import UsageError

    if args.samples_per_image < 1:
        raise UsageError("--samples-per-image must be at least 1")
    if not 0.0 <= args.refinement_fraction <= 1.0:
        raise UsageError(f"--refinement-fraction must lie in [0, 1], got {args.refinement_fraction}")
    if not 0.0 <= args.correction_fraction <= 1.0:
        raise UsageError(f"--correction-fraction must lie in [0, 1], got {args.correction_fraction}")
    check_output_folder(args.out, force=None)
    variants = None if args.variants is None else tuple(v.strip() for v in args.variants.split(",") if v.strip())
    unknown = [v for v in variants or () if v not in ALL_VARIANTS]
    if unknown or variants == ():
        raise UsageError(f"--variants: choose from {', '.join(ALL_VARIANTS)}, got {args.variants!r}")
    settings = BuildSettings(
        samples_per_image=args.samples_per_image,
        seed=args.seed,
        depth=args.depth,
        variants=variants,
        augment=_augment_settings(args),
        refinement_fraction=args.refinement_fraction,
        correction_fraction=args.correction_fraction,
        object_window_px=args.object_window,
        **({"workers": args.workers} if args.workers else {}),
    )
    summary = build_dataset(args.cornell, args.out, args.object_map, settings, progress=sys.stderr.isatty())
    counts = [f"{summary[f'{kind}_samples']} {kind} dialogues" for kind in ("refinement", "correction") if summary[f"{kind}_samples"]]
    dialogues = f" ({', '.join(counts)})" if counts else ""
    print(
        f"wrote {summary['samples']} samples{dialogues} from {summary['images']} images to {args.out}, variants {', '.join(summary['variants'])} "
        f"(sha256 {summary['sha256'][:12]})"
    )
    return 0


def handle_templates(args: argparse.Namespace) -> int:
    """Run ``dataset templates``."""
    from rtgrasp_robot.dataset.llm_templates import draft_templates
    from rtgrasp_robot.errors import UsageError

    categories = [c.strip() for c in args.categories.split(",") if c.strip()]
    if not categories:
        raise UsageError(f"--categories names no category, got {args.categories!r}; give e.g. --categories mug,bottle")
    if args.per_category < 1:
        raise UsageError(f"--per-category must be at least 1, got {args.per_category}")
    path = draft_templates(args.llm, args.model_name, categories, args.per_category, args.out, force=args.force)
    print(f"wrote draft templates for {len(categories)} categories to {path}; accept or edit each one before use")
    return 0


def handle_sim(args: argparse.Namespace) -> int:
    """Run ``dataset sim``."""
    from rtgrasp_robot.config.outputs import check_output_folder
    from rtgrasp_robot.dataset.sim_catalogue import families
    from rtgrasp_robot.dataset.sim_cornell import SimSettings, default_workers, write_sim_dataset
    from rtgrasp_robot.dataset.sim_inputs import workcell_inputs
    from rtgrasp_robot.errors import UsageError

    check_output_folder(args.out, force=None)  # a previous output is replaced only with --force, which write_sim_dataset checks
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
    settings = SimSettings(
        families=tuple(dict.fromkeys(chosen)),
        objects_per_family=args.objects_per_category,
        images_per_object=args.images_per_object,
        seed=args.seed,
        depth=args.depth,
        workers=args.workers or default_workers(),
    )
    inputs, sources = workcell_inputs(args.held_out)
    manifest = write_sim_dataset(args.out, settings, inputs, force=args.force, progress=sys.stderr.isatty(), sources=sources)
    print(
        f"wrote {manifest['images']} images of {len(manifest['objects'])} objects to {args.out} "
        f"(objects.csv, manifest.json; objects sha256 {manifest['objects_sha256'][:12]})"
    )
    return 0


def handle_from_trials(args: argparse.Namespace) -> int:
    """Run ``dataset from-trials``."""
    from rtgrasp_robot.config.outputs import check_output_folder
    from rtgrasp_robot.dataset.from_trials import write_trials_dataset
    from rtgrasp_robot.dataset.templates import load_templates
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.reports.comparison import open_sessions

    if args.merge_objects is not None and args.merge is None:
        raise UsageError("--merge-objects names the object map of the --merge tree; give --merge TREE too")
    check_output_folder(args.out, force=None)  # a previous output is replaced only with --force, which write_trials_dataset checks
    report = write_trials_dataset(
        open_sessions(args.sessions),
        args.out,
        set(load_templates().by_category),
        merge=args.merge,
        merge_objects=args.merge_objects,
        force=args.force,
    )
    print("\n".join(report.lines(args.out)))
    print(f"build it with: rtgrasp-robot dataset build {args.out} --object-map {args.out / 'objects.csv'} --out DATA [--depth]")
    return 0
