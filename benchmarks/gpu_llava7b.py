"""Time-to-pose and tokens/s of a LLaVA-7B-sized model with random weights (bf16, KV cache, SDPA).

Built from the LLaVA-1.5-7B shapes (CLIP ViT-L/14 at 336 px: 576 image tokens; a Llama-7B text
model), initialised randomly on the GPU; nothing is downloaded. A prediction is timed as
RT-Grasp's: prefill of image + prompt, a reasoning phase of ``--reasoning`` tokens and a pose of
``--pose`` tokens, decoded greedily with the KV cache.

    python benchmarks/gpu_llava7b.py            # on a CUDA machine
    python benchmarks/gpu_llava7b.py --tiny     # a small stand-in, to check the script on a CPU
"""

from __future__ import annotations

import argparse
import statistics
import time


def build(tiny: bool, device: str, dtype):
    from transformers import CLIPVisionConfig, LlamaConfig, LlavaConfig, LlavaForConditionalGeneration

    if tiny:
        vision = CLIPVisionConfig(
            hidden_size=64, intermediate_size=128, num_hidden_layers=2, num_attention_heads=2, image_size=336, patch_size=14
        )
        text = LlamaConfig(
            vocab_size=32064, hidden_size=128, intermediate_size=256, num_hidden_layers=2, num_attention_heads=4, num_key_value_heads=4
        )
    else:
        vision = CLIPVisionConfig(
            hidden_size=1024,
            intermediate_size=4096,
            num_hidden_layers=24,
            num_attention_heads=16,
            image_size=336,
            patch_size=14,
            projection_dim=768,
        )
        text = LlamaConfig(
            vocab_size=32064,
            hidden_size=4096,
            intermediate_size=11008,
            num_hidden_layers=32,
            num_attention_heads=32,
            num_key_value_heads=32,
            max_position_embeddings=4096,
        )
    config = LlavaConfig(
        vision_config=vision, text_config=text, image_token_id=32000, vision_feature_select_strategy="default", vision_feature_layer=-2
    )
    config._attn_implementation = "sdpa"
    import torch

    with torch.device(device):
        model = LlavaForConditionalGeneration._from_config(config, dtype=dtype, attn_implementation="sdpa")
    return model.eval()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tiny", action="store_true", help="a small stand-in model, runs on a CPU")
    parser.add_argument("--reasoning", type=int, default=96, help="reasoning tokens")
    parser.add_argument("--pose", type=int, default=28, help="pose tokens (Grasp: [x=0.512, y=0.433, theta=-0.785])")
    parser.add_argument("--prompt", type=int, default=48, help="text prompt tokens besides the image")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    import torch

    device = "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cpu" and not args.tiny:
        raise SystemExit("no CUDA device: run with --tiny to check the script, or on a GPU machine")
    dtype = torch.bfloat16 if device == "cuda" else torch.float32
    torch.manual_seed(0)
    start = time.perf_counter()
    model = build(args.tiny, device, dtype)
    build_s = time.perf_counter() - start
    image_tokens = (336 // 14) ** 2
    ids = torch.randint(3, 32000, (1, args.prompt + image_tokens), device=device)
    ids[0, 1 : 1 + image_tokens] = 32000
    pixels = torch.randn(1, 3, 336, 336, device=device, dtype=dtype)
    new_tokens = args.reasoning + args.pose

    def sync() -> None:
        if device == "cuda":
            torch.cuda.synchronize()

    with torch.inference_mode():
        model.generate(input_ids=ids, pixel_values=pixels, max_new_tokens=4, min_new_tokens=4, do_sample=False)  # warm-up
        prefill, total = [], []
        for _ in range(args.repeats):
            sync()
            t0 = time.perf_counter()
            model(input_ids=ids, pixel_values=pixels, use_cache=True)
            sync()
            prefill.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            model.generate(
                input_ids=ids, pixel_values=pixels, max_new_tokens=new_tokens, min_new_tokens=new_tokens, do_sample=False, use_cache=True
            )
            sync()
            total.append(time.perf_counter() - t0)
    p, t = statistics.median(prefill), statistics.median(total)
    name = torch.cuda.get_device_name() if device == "cuda" else "CPU"
    params = sum(x.numel() for x in model.parameters()) / 1e9
    print(
        f"device: {name}; model: {params:.2f} B parameters ({'tiny stand-in' if args.tiny else 'LLaVA-7B-sized'}), {dtype}, SDPA, KV cache"
    )
    print(f"built in {build_s:.1f} s; prompt {ids.shape[1]} tokens ({image_tokens} image tokens)")
    print(f"prefill: {1000 * p:.1f} ms (median of {args.repeats})")
    print(f"time to pose ({args.reasoning} reasoning + {args.pose} pose tokens): {1000 * t:.0f} ms")
    print(f"decode: {new_tokens / max(t - p, 1e-9):.1f} tokens/s")
    if device == "cuda":
        print(f"peak GPU memory: {torch.cuda.max_memory_allocated() / 2**30:.1f} GiB")


if __name__ == "__main__":
    main()
