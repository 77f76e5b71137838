"""``train --fsdp`` on CPUs: FSDP2 across ``torchrun`` processes over gloo.

accelerate (and so the transformers ``Trainer``) turns FSDP on only for GPU-like devices, so on a
CPU ``train --fsdp`` runs this loop instead: each process joins a gloo group, shards the model with
``torch.distributed.fsdp.fully_shard`` by the config's ``transformer_layer_cls_to_wrap`` (one unit
per decoder or encoder layer, then the whole model) and ``reshard_after_forward``, reads its part of
every batch through a ``DistributedSampler``, and steps AdamW with the Trainer's cosine schedule.
At the end every rank gathers the full state dict, and rank 0 loads it into an unsharded copy of
the model, saves it as ``train`` does (``adapter/``, ``projector.safetensors`` or ``model/``) and
scores it once on the held-out validation images.

It exists to run the shipped FSDP configuration end to end where no GPU is at hand, on small
models; it keeps no intermediate checkpoints (so no ``--resume``), writes each step's loss and
learning rate to ``train_log.jsonl``, scores the validation images only at the end (not every ``--validate-every`` steps), takes no loss weights and reports to no
tracker. The run card's ``sharding`` gives each rank's share of the parameters.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import time
from pathlib import Path
from typing import Any, cast

from rtgrasp_robot.errors import ConfigError, ModelLoadError, UsageError

COLLECTIVE_TIMEOUT_S = 600.0
"""How long a rank waits in a collective (a step's all-gather, the loss's all-reduce) for the others [s]."""


def wrap_settings(config_path: Path) -> tuple[tuple[str, ...], bool]:
    """The layer classes to shard one by one and whether to reshard after forward, from an FSDP config.

    Raises:
        ConfigError: The file is not a JSON mapping with ``transformer_layer_cls_to_wrap``.
    """
    try:
        config = json.loads(Path(config_path).read_text())
        classes = config["transformer_layer_cls_to_wrap"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as err:
        raise ConfigError(
            str(config_path), "--fsdp", f"not an FSDP config with transformer_layer_cls_to_wrap ({type(err).__name__}: {err})"
        ) from None
    classes = [classes] if isinstance(classes, str) else list(classes)
    return tuple(classes), bool(config.get("reshard_after_forward", True))


def check_cpu_fsdp(settings: Any, resume: bool) -> None:
    """Refuse what the CPU loop does not do, before anything loads.

    Raises:
        UsageError: Not under torchrun with two or more processes, ``--resume``, loss weights or
            ``--report-to``.
    """
    if int(os.environ.get("WORLD_SIZE", "1")) < 2:
        raise UsageError(
            "--fsdp on a CPU shards across processes: run it under torchrun --nproc_per_node=2 (or more) -m rtgrasp_robot train ..."
        )
    if resume:
        raise UsageError("--fsdp on a CPU keeps no checkpoints to --resume from; run it again without --resume into a new --out")
    if settings.pose_weight != 1.0 or settings.category_weight != 1.0:
        raise UsageError("--fsdp on a CPU takes no --pose-weight/--category-weight; leave them at 1, or train on GPUs")
    if settings.report_to != "none":
        raise UsageError(
            f"--fsdp on a CPU reports to no tracker: leave out --report-to {settings.report_to}; each step's loss is in train_log.jsonl"
        )


def shard(model: Any, classes: tuple[str, ...], reshard_after_forward: bool) -> int:
    """Shard ``model`` in place: each module of a class in ``classes``, then the whole; returns the units."""
    from torch.distributed.fsdp import fully_shard

    units = [m for m in model.modules() if type(m).__name__ in classes]
    for module in units:
        fully_shard(module, reshard_after_forward=reshard_after_forward)
    fully_shard(model, reshard_after_forward=reshard_after_forward)
    return len(units) + 1


def _local_parameters(model: Any) -> int:
    return sum(p.to_local().numel() if hasattr(p, "to_local") else p.numel() for p in model.parameters())


def _run_steps(
    model: Any, loader: Any, sampler: Any, optimiser: Any, schedule: Any, *, accumulation: int, total_steps: int, log_path: Path | None
) -> list[float]:
    """The optimiser steps; returns each step's loss, averaged over the ranks.

    Args:
        log_path: Where rank 0 appends each step's record (``None`` on the other ranks).
    """
    import torch
    import torch.distributed as dist

    world = dist.get_world_size()
    losses: list[float] = []
    epoch, batches = 0, iter(())
    while len(losses) < total_steps:
        summed = torch.zeros(())
        for _ in range(accumulation):
            batch = next(batches, None)
            if batch is None:  # the next epoch, in a new order
                sampler.set_epoch(epoch)
                epoch += 1
                batches = iter(loader)
                batch = next(batches)
            loss = model(**batch).loss / accumulation
            loss.backward()
            summed += loss.detach()
        optimiser.step()
        schedule.step()
        optimiser.zero_grad(set_to_none=True)
        dist.all_reduce(summed)
        losses.append(float(summed) / world)
        if log_path is not None:
            with log_path.open("a") as log:
                log.write(json.dumps({"step": len(losses), "loss": losses[-1], "learning_rate": schedule.get_last_lr()[0]}) + "\n")
            print(f"train: step {len(losses)}/{total_steps}, loss {losses[-1]:.4f} (FSDP2 on {world} CPU processes)", flush=True)
    return losses


def train_sharded_cpu(s: Any, *, train_entries: list[dict[str, Any]], data_dir: Path, load: Any, apply: Any, save: Any) -> dict[str, Any]:
    """Train ``s`` (resolved :class:`~rtgrasp_robot.training.train.TrainSettings`) with FSDP2 on CPUs.

    Args:
        s: The run, with ``fsdp`` naming the config.
        train_entries: The samples to train on.
        data_dir: Where their images are.
        load: ``() -> LoadedVLM``, the base model.
        apply: ``model -> model``, the strategy applied.
        save: ``(model, processor, steps) -> [(step, accuracy)]``, writes the trained weights and
            scores them (rank 0 only).

    Returns:
        The card's training part (rank 0), or ``{}`` on the other ranks.
    """
    import warnings

    import torch
    import torch.distributed as dist
    from torch.distributed.checkpoint.state_dict import StateDictOptions, get_model_state_dict
    from torch.utils.data import DataLoader, Dataset, DistributedSampler
    from transformers import get_cosine_schedule_with_warmup

    from rtgrasp_robot.training.data import Collator, GraspSamples
    from rtgrasp_robot.training.progress import LOG_NAME

    # The model's output holds the loss as a view; nothing here changes it in place.
    warnings.filterwarnings("ignore", message="FSDP2-wrapped module .* returned a view tensor")
    if not dist.is_initialized():
        dist.init_process_group("gloo", timeout=datetime.timedelta(seconds=COLLECTIVE_TIMEOUT_S))
    rank, world = dist.get_rank(), dist.get_world_size()
    classes, reshard = wrap_settings(Path(s.fsdp))
    started_wall_s, started_cpu_s = time.monotonic(), time.process_time()
    vlm = load()
    torch.set_grad_enabled(True)
    model = apply(vlm.model)
    model.train()
    total_parameters = sum(p.numel() for p in model.parameters())
    units = shard(model, classes, reshard)
    # A map-style dataset by its __len__ and __getitem__: no torch subclass, so torch stays a lazy import.
    samples = cast("Dataset[dict[str, Any]]", GraspSamples(train_entries, data_dir))
    sampler: DistributedSampler[dict[str, Any]] = DistributedSampler(samples, num_replicas=world, rank=rank, shuffle=True, seed=s.seed)
    loader: DataLoader[dict[str, Any]] = DataLoader(
        samples, batch_size=s.per_device_batch, sampler=sampler, collate_fn=Collator(vlm.processor), num_workers=s.workers
    )
    accumulation = max(1, s.batch_size // (s.per_device_batch * world))
    per_epoch = max(1, len(loader) // accumulation)
    total_steps = s.max_steps if s.max_steps > 0 else max(1, math.ceil(s.epochs * per_epoch))
    optimiser = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=s.learning_rate)
    schedule = get_cosine_schedule_with_warmup(optimiser, math.ceil(0.03 * total_steps), total_steps)
    log_path = Path(s.out) / LOG_NAME if rank == 0 else None
    losses = _run_steps(model, loader, sampler, optimiser, schedule, accumulation=accumulation, total_steps=total_steps, log_path=log_path)
    shares: list[Any] = [None] * world
    dist.all_gather_object(shares, {"rank": rank, "local_parameters": _local_parameters(model), "steps": len(losses)})
    full = get_model_state_dict(model, options=StateDictOptions(full_state_dict=True, cpu_offload=True))
    if rank != 0:
        return {}
    copy = apply(load().model)
    missing, unexpected = copy.load_state_dict(full, strict=False)
    if unexpected or [k for k in missing if k in dict(copy.named_parameters())]:
        raise ModelLoadError(
            str(s.base),
            "--base",
            f"the state gathered from the shards does not fit the model (missing {missing[:3]}, unexpected {unexpected[:3]})",
        )
    curve = save(copy, vlm.processor, len(losses))
    return {
        "steps": len(losses),
        "final_train_loss": sum(losses) / len(losses),
        "losses": losses,
        "validation": [{"step": k, "accuracy": a} for k, a in curve],
        "final_validation_accuracy": curve[-1][1],
        "device": "cpu",
        "processes": world,
        "sharding": {
            "kind": "fsdp2-gloo-cpu",
            "config": str(s.fsdp),
            "units": units,
            "total_parameters": total_parameters,
            "ranks": shares,
        },
        "cpu_seconds": round(time.process_time() - started_cpu_s, 1),
        "wall_seconds": round(time.monotonic() - started_wall_s, 1),
        "resumed_from_step": None,
    }
