#!/usr/bin/env python3
"""Turns an OpenAI guided-diffusion checkpoint into twintex's TorchScript MMRP model.

The checkpoint is a state dict saved by guided-diffusion (e.g. 256x256_diffusion_uncond.pt, or
a RePaint/TwinTex fine-tune of it). Its architecture is not stored in it: pass the same flags as
guided-diffusion's MODEL_FLAGS (their names are kept). The weights must load exactly (strict).

  /usr/bin/python3 python/convert_guided_diffusion.py CKPT OUT.pt --image_size 256 \
      --num_channels 256 --num_res_blocks 2 --attention_resolutions 32,16,8 \
      --num_head_channels 64 --learn_sigma True --resblock_updown True \
      --use_scale_shift_norm True --noise_schedule linear
"""
import argparse
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mmrp.export import export  # noqa: E402
from mmrp.unet import DEFAULT_CHANNEL_MULT, UNetConfig, UNetModel  # noqa: E402


def boolean(s: str) -> bool:
    if s.lower() in ("true", "1", "yes"):
        return True
    if s.lower() in ("false", "0", "no"):
        return False
    raise argparse.ArgumentTypeError(f"expected True or False, got '{s}'")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("checkpoint")
    p.add_argument("out")
    p.add_argument("--image_size", type=int, required=True)
    p.add_argument("--num_channels", type=int, default=128)
    p.add_argument("--num_res_blocks", type=int, default=2)
    p.add_argument("--attention_resolutions", default="16,8")
    p.add_argument("--channel_mult", default="", help="e.g. 1,1,2,2,4,4 (default: by size)")
    p.add_argument("--num_heads", type=int, default=4)
    p.add_argument("--num_head_channels", type=int, default=-1)
    p.add_argument("--learn_sigma", type=boolean, default=False)
    p.add_argument("--resblock_updown", type=boolean, default=False)
    p.add_argument("--use_scale_shift_norm", type=boolean, default=True)
    p.add_argument("--class_cond", type=boolean, default=False)
    p.add_argument("--noise_schedule", default="linear", choices=["linear", "cosine"])
    p.add_argument("--diffusion_steps", type=int, default=1000)
    a = p.parse_args()
    if a.class_cond:
        sys.exit(f"{a.checkpoint}: class-conditional models are not supported (MMRP is "
                 "unconditional); use an unconditional checkpoint")
    if a.channel_mult:
        mult = [float(m) if "." in m else int(m) for m in a.channel_mult.split(",")]
    elif a.image_size in DEFAULT_CHANNEL_MULT:
        mult = DEFAULT_CHANNEL_MULT[a.image_size]
    else:
        sys.exit(f"--image_size {a.image_size}: give --channel_mult")
    cfg = UNetConfig(image_size=a.image_size, model_channels=a.num_channels,
                     num_res_blocks=a.num_res_blocks,
                     attention_ds=[a.image_size // int(r) for r in
                                   a.attention_resolutions.split(",") if r],
                     channel_mult=mult, num_heads=a.num_heads,
                     num_head_channels=a.num_head_channels, learn_sigma=a.learn_sigma,
                     use_scale_shift_norm=a.use_scale_shift_norm,
                     resblock_updown=a.resblock_updown)
    try:
        state = torch.load(a.checkpoint, map_location="cpu")
    except Exception as e:  # noqa: BLE001 - any unreadable file ends the same way
        sys.exit(f"{a.checkpoint}: not a PyTorch checkpoint ({e})")
    if isinstance(state, dict) and "state_dict" in state:
        state = state["state_dict"]
    if not isinstance(state, dict):
        sys.exit(f"{a.checkpoint}: expected a state dict")
    if "label_emb.weight" in state:
        sys.exit(f"{a.checkpoint}: a class-conditional model (label_emb); MMRP needs an "
                 "unconditional one")
    model = UNetModel(cfg)
    try:
        model.load_state_dict({k: v.float() for k, v in state.items()}, strict=True)
    except RuntimeError as e:
        sys.exit(f"{a.checkpoint}: does not match the given architecture: {e}")
    meta = export(model, cfg, a.out, a.noise_schedule, a.diffusion_steps,
                  {"converted_from": os.path.basename(a.checkpoint)})
    print(f"{a.out}: {meta['parameters']} parameters, {a.image_size} px, "
          f"learn_sigma {a.learn_sigma}")


if __name__ == "__main__":
    main()
