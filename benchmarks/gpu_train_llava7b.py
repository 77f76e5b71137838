"""Training step time and peak memory of a LLaVA-7B-sized model with random weights, both strategies.

The model has LLaVA-1.5-7B's shapes (built by ``gpu_llava7b.py``'s ``build``, nothing downloaded),
bf16 weights on the GPU, SDPA attention and gradient checkpointing. The strategies are the
project's own (:func:`rtgrasp_robot.training.strategies.apply_strategy`): ``pretrain`` trains the
projector, ``lora`` puts LoRA (r 64, alpha 32) on every linear layer of the language model and
trains it with the projector. One optimiser step covers the paper's effective batch of 32 samples,
as ``--micro-batch`` samples per forward-backward pass with gradient accumulation. A sample is
576 image tokens, ``--prompt`` prompt tokens and ``--answer`` answer tokens (the loss covers the
answer only). AdamW, bf16 autocast.

    python benchmarks/gpu_train_llava7b.py                    # on a CUDA machine
    python benchmarks/gpu_train_llava7b.py --tiny --steps 1   # a small stand-in, to check the script on a CPU
"""

from __future__ import annotations

import argparse
import statistics
import time

from gpu_llava7b import build


def train_step(model, optimiser, ids, pixels, labels, passes: int, device: str) -> float:
    """One optimiser step over ``passes`` accumulated micro-batches; returns the last loss."""
    import torch

    for _ in range(passes):
        with torch.autocast(device_type=device, dtype=torch.bfloat16, enabled=device == "cuda"):
            loss = model(input_ids=ids, pixel_values=pixels, labels=labels).loss
        (loss / passes).backward()
    optimiser.step()
    optimiser.zero_grad(set_to_none=True)
    return float(loss.detach())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tiny", action="store_true", help="a small stand-in model, runs on a CPU")
    parser.add_argument("--strategies", default="lora,pretrain")
    parser.add_argument("--batch", type=int, default=32, help="effective batch per optimiser step")
    parser.add_argument("--micro-batch", type=int, default=8, help="samples per forward-backward pass")
    parser.add_argument("--prompt", type=int, default=48, help="prompt tokens besides the image")
    parser.add_argument("--answer", type=int, default=124, help="answer tokens (reasoning and pose)")
    parser.add_argument("--steps", type=int, default=3, help="timed optimiser steps, after one warm-up step")
    args = parser.parse_args()
    if args.batch % args.micro_batch:
        raise SystemExit("--batch must be a multiple of --micro-batch")
    import torch

    from rtgrasp_robot.training.strategies import apply_strategy

    device = "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cpu" and not args.tiny:
        raise SystemExit("no CUDA device: run with --tiny to check the script, or on a GPU machine")
    dtype = torch.bfloat16 if device == "cuda" else torch.float32
    image_tokens = (336 // 14) ** 2
    length = 1 + image_tokens + args.prompt + args.answer
    name = torch.cuda.get_device_name() if device == "cuda" else "CPU"
    for strategy in args.strategies.split(","):
        torch.manual_seed(0)
        model = build(args.tiny, device, dtype)
        model = apply_strategy(model, strategy)
        model.train()
        model.gradient_checkpointing_enable(gradient_checkpointing_kwargs={"use_reentrant": False})
        if hasattr(model, "enable_input_require_grads"):
            model.enable_input_require_grads()
        trainable = [p for p in model.parameters() if p.requires_grad]
        optimiser = torch.optim.AdamW(trainable, lr=1e-4)
        ids = torch.randint(3, 32000, (args.micro_batch, length), device=device)
        ids[:, 1 : 1 + image_tokens] = 32000
        labels = ids.clone()
        labels[:, : length - args.answer] = -100
        pixels = torch.randn(args.micro_batch, 3, 336, 336, device=device, dtype=dtype)

        def sync() -> None:
            if device == "cuda":
                torch.cuda.synchronize()

        batch = (model, optimiser, ids, pixels, labels, args.batch // args.micro_batch, device)
        train_step(*batch)  # warm-up: kernels, allocator, optimiser state
        if device == "cuda":
            torch.cuda.reset_peak_memory_stats()
        times = []
        for _ in range(args.steps):
            sync()
            t0 = time.perf_counter()
            train_step(*batch)
            sync()
            times.append(time.perf_counter() - t0)
        t = statistics.median(times)
        total = sum(p.numel() for p in model.parameters()) / 1e9
        print(
            f"[{strategy}] device: {name}; {total:.2f} B parameters, {sum(p.numel() for p in trainable) / 1e6:.2f} M trainable; "
            f"{dtype}, gradient checkpointing; {args.batch} samples of {length} tokens per step ({args.micro_batch} per pass)"
        )
        print(
            f"[{strategy}] step: {t:.2f} s (median of {args.steps}) = {args.batch / t:.1f} samples/s, {args.batch * length / t:.0f} tokens/s"
        )
        if device == "cuda":
            print(f"[{strategy}] peak GPU memory: {torch.cuda.max_memory_allocated() / 2**30:.1f} GiB")
        del model, optimiser, batch
        if device == "cuda":
            torch.cuda.empty_cache()


if __name__ == "__main__":
    main()
