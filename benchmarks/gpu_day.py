"""What BENCHMARKS needs from a day with one GPU, in one run of under 10 minutes.

On a LLaVA-7B-sized model with random weights (LLaVA-1.5-7B's shapes built in code by
``gpu_llava7b.py``'s ``build``: nothing downloaded), bf16, SDPA, gradient checkpointing:

1. ``pretrain`` and ``lora`` (the project's :func:`~rtgrasp_robot.training.strategies.apply_strategy`):
   the time of one optimiser step at the paper's batch of 32 samples (``--micro-batch`` a pass,
   gradient accumulation) and the peak GPU memory, each beside ``model estimate``'s figures
   (:mod:`rtgrasp_robot.training.estimate`), so the estimates can be checked;
2. time to pose: prefill of image and prompt, then ``--reasoning`` + ``--pose`` tokens decoded
   greedily with the KV cache, and the decode rate in tokens per second.

    python benchmarks/gpu_day.py --out gpu_day.json            # on a CUDA machine
    python benchmarks/gpu_day.py --tiny --out tiny.json        # shrunken shapes on a CPU: checks the script, measures nothing of a GPU

Without CUDA it refuses to run the 7B shapes, and with ``--tiny`` every figure is labelled a CPU
stand-in's: it never reports GPU numbers it did not measure on a GPU.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from gpu_llava7b import build
from gpu_train_llava7b import train_step

IMAGE_PX, PATCH_PX, IMAGE_TOKEN = 336, 14, 32000


def sample_batch(micro_batch: int, prompt: int, answer: int, device: str, dtype):
    """Random token ids (the image tokens in place), labels on the answer only, random pixels."""
    import torch

    image_tokens = (IMAGE_PX // PATCH_PX) ** 2
    length = 1 + image_tokens + prompt + answer
    ids = torch.randint(3, IMAGE_TOKEN, (micro_batch, length), device=device)
    ids[:, 1 : 1 + image_tokens] = IMAGE_TOKEN
    labels = ids.clone()
    labels[:, : length - answer] = -100
    pixels = torch.randn(micro_batch, 3, IMAGE_PX, IMAGE_PX, device=device, dtype=dtype)
    return ids, pixels, labels, length


def sync(device: str) -> None:
    import torch

    if device == "cuda":
        torch.cuda.synchronize()


def measure_training(strategy: str, args: argparse.Namespace, device: str, dtype) -> dict:
    """One warm-up step, then ``--steps`` timed steps of ``strategy``; its estimate beside them."""
    import torch

    from rtgrasp_robot.training.estimate import Shapes, estimate
    from rtgrasp_robot.training.strategies import apply_strategy

    torch.manual_seed(0)
    model = build(args.tiny, device, dtype)
    shapes = Shapes.from_config(model.config)
    model = apply_strategy(model, strategy)
    model.train()
    if hasattr(model, "activation_checkpointing_enable"):  # transformers 5's name
        model.activation_checkpointing_enable(activation_checkpointing_kwargs={"use_reentrant": False})
    else:
        model.gradient_checkpointing_enable(gradient_checkpointing_kwargs={"use_reentrant": False})
    if hasattr(model, "enable_input_require_grads"):
        model.enable_input_require_grads()
    trainable = [p for p in model.parameters() if p.requires_grad]
    optimiser = torch.optim.AdamW(trainable, lr=1e-4)
    ids, pixels, labels, length = sample_batch(args.micro_batch, args.prompt, args.answer, device, dtype)
    passes = args.batch // args.micro_batch
    train_step(model, optimiser, ids, pixels, labels, passes, device)  # kernels, allocator, optimiser state
    if device == "cuda":
        torch.cuda.reset_peak_memory_stats()
    times = []
    for _ in range(args.steps):
        sync(device)
        start = time.perf_counter()
        train_step(model, optimiser, ids, pixels, labels, passes, device)
        sync(device)
        times.append(time.perf_counter() - start)
    step_s = statistics.median(times)
    guess = estimate(
        shapes, strategy, per_device_batch=args.micro_batch, batch=args.batch, prompt_tokens=args.prompt, answer_tokens=args.answer
    )
    result = {
        "strategy": strategy,
        "parameters": sum(p.numel() for p in model.parameters()),
        "trainable": sum(p.numel() for p in trainable),
        "tokens_per_sample": length,
        "batch": args.batch,
        "micro_batch": args.micro_batch,
        "timed_steps": args.steps,
        "step_s": step_s,
        "samples_per_s": args.batch / step_s,
        "train_tokens_per_s": args.batch * length / step_s,
        "peak_memory_gib": torch.cuda.max_memory_allocated() / 2**30 if device == "cuda" else None,
        "estimate": {"step_s": guess.step_s, "memory_gib": guess.total_bytes / 2**30},
    }
    del model, optimiser
    if device == "cuda":
        torch.cuda.empty_cache()
    return result


def measure_pose(args: argparse.Namespace, device: str, dtype) -> dict:
    """Prefill and time to pose, greedy with the KV cache, median of ``--repeats``."""
    import torch

    torch.manual_seed(0)
    model = build(args.tiny, device, dtype)
    ids, pixels, _, _ = sample_batch(1, args.prompt, 0, device, dtype)
    new = args.reasoning + args.pose
    prefill, first, total = [], [], []

    def timed(call) -> float:
        sync(device)
        start = time.perf_counter()
        call()
        sync(device)
        return time.perf_counter() - start

    with torch.inference_mode():
        model.generate(input_ids=ids, pixel_values=pixels, max_new_tokens=4, min_new_tokens=4, do_sample=False)  # warm-up
        for _ in range(args.repeats):
            prefill.append(timed(lambda: model(input_ids=ids, pixel_values=pixels, use_cache=True)))
            first.append(
                timed(lambda: model.generate(input_ids=ids, pixel_values=pixels, max_new_tokens=1, do_sample=False, use_cache=True))
            )
            total.append(
                timed(
                    lambda: model.generate(
                        input_ids=ids, pixel_values=pixels, max_new_tokens=new, min_new_tokens=new, do_sample=False, use_cache=True
                    )
                )
            )
    p, f, t = statistics.median(prefill), statistics.median(first), statistics.median(total)
    model = None  # frees the GPU memory before the next stage
    decode_s = t - f  # the new tokens after the first, each a step with the KV cache
    return {
        "prompt_tokens": int(ids.shape[1]),
        "new_tokens": new,
        "prefill_s": p,
        "time_to_pose_s": t,
        "decode_tokens_per_s": (new - 1) / decode_s if decode_s > 0 else None,
        "repeats": args.repeats,
    }


def report(results: dict) -> str:
    """The figures, each line saying what produced it."""
    where = results["device"] + ("" if results["gpu"] else " (tiny stand-in on a CPU: NOT GPU figures)")
    lines = [f"device: {where}; torch {results['torch']}"]
    for r in results["training"]:
        memory = f"peak {r['peak_memory_gib']:.1f} GiB" if r["peak_memory_gib"] is not None else "peak memory not measured (no GPU)"
        lines.append(
            f"[{r['strategy']}] {r['parameters'] / 1e9:.2f} B parameters, {r['trainable'] / 1e6:.1f} M trainable; {r['batch']} samples of "
            f"{r['tokens_per_sample']} tokens a step ({r['micro_batch']} a pass): {r['step_s']:.2f} s a step (median of {r['timed_steps']}), "
            f"{r['train_tokens_per_s']:.0f} tokens/s; {memory}; estimated {r['estimate']['step_s']:.1f} s and {r['estimate']['memory_gib']:.1f} GiB"
        )
    pose = results["pose"]
    rate = "n/a (too noisy to tell)" if pose["decode_tokens_per_s"] is None else f"{pose['decode_tokens_per_s']:.1f}"
    lines.append(
        f"[pose] prompt {pose['prompt_tokens']} tokens: prefill {1000 * pose['prefill_s']:.0f} ms; time to pose ({pose['new_tokens']} tokens) "
        f"{1000 * pose['time_to_pose_s']:.0f} ms; decode {rate} tokens/s (median of {pose['repeats']})"
    )
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tiny", action="store_true", help="shrunken shapes that run on a CPU (to check the script; no GPU figures)")
    parser.add_argument("--strategies", default="pretrain,lora", help="comma-separated: pretrain, lora (default both)")
    parser.add_argument("--batch", type=int, default=32, help="samples an optimiser step (default 32, the paper's)")
    parser.add_argument(
        "--micro-batch", type=int, default=4, help="samples a forward-backward pass (default 4, train's --per-device-batch)"
    )
    parser.add_argument("--prompt", type=int, default=48, help="prompt tokens besides the image")
    parser.add_argument("--answer", type=int, default=124, help="answer tokens (reasoning and pose)")
    parser.add_argument("--steps", type=int, default=2, help="timed optimiser steps a strategy, after one warm-up step")
    parser.add_argument("--reasoning", type=int, default=96, help="reasoning tokens of a prediction")
    parser.add_argument("--pose", type=int, default=28, help="pose tokens of a prediction")
    parser.add_argument("--repeats", type=int, default=5, help="timed predictions")
    parser.add_argument("--out", type=Path, help="also write the figures as JSON here")
    args = parser.parse_args()
    if args.batch < 1 or args.micro_batch < 1 or args.batch % args.micro_batch or args.steps < 1 or args.repeats < 1:
        print("error: --batch must be a multiple of --micro-batch, and --steps and --repeats at least 1", file=sys.stderr)
        return 2
    strategies = args.strategies.split(",")
    if not set(strategies) <= {"pretrain", "lora"}:
        print(f"error: --strategies takes pretrain and lora, got {args.strategies}", file=sys.stderr)
        return 2
    import torch

    gpu = torch.cuda.is_available()
    if not gpu and not args.tiny:
        print(
            "error: no CUDA device here, so no GPU figures: run this on a GPU machine, or add --tiny to check the script on a CPU",
            file=sys.stderr,
        )
        return 2
    device = "cuda" if gpu else "cpu"
    dtype = torch.bfloat16 if gpu else torch.float32
    started = time.perf_counter()
    results = {
        "device": torch.cuda.get_device_name() if gpu else "CPU",
        "gpu": gpu,
        "tiny": args.tiny,
        "torch": torch.__version__,
        "dtype": str(dtype),
        "training": [measure_training(s, args, device, dtype) for s in strategies],
        "pose": measure_pose(args, device, dtype),
    }
    results["wall_s"] = time.perf_counter() - started
    print(report(results))
    print(f"measured in {results['wall_s']:.0f} s")
    if args.out:
        args.out.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
