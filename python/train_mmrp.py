#!/usr/bin/env python3
"""Trains (or fine-tunes) MMRP's denoising UNet on facade images and exports TorchScript.

Data: folders of images (a `twintex dataset` folder, ../shared/datasets/cmp-facade/base, ...),
read recursively (.png, .jpg). Images whose names are in --exclude (one per line) are skipped;
--exclude-inpaint-bench skips the cmp-facade images bench/inpaint_bench.cc tests on (the
(k * N / 8)-th of the sorted base set), so that the benchmark measures unseen facades.
Each sample is a random square crop (side between --size and the image's shorter side), resized
to --size with area averaging, flipped left-right at random: facades at many scales.
Loss: the DDPM objective on eps (Ho et al. 2020), timesteps uniform; weights averaged by an EMA,
which is what is exported. Deterministic for a --seed on CPU (torch threads aside).

  /usr/bin/python3 python/train_mmrp.py --data ../shared/datasets/cmp-facade/base \
      --exclude-inpaint-bench --size 64 --minutes 60 --out models/mmrp_facade64.pt
"""
import argparse
import json
import os
import random
import sys
import time

import numpy as np
import torch
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mmrp.diffusion import Diffusion  # noqa: E402
from mmrp.export import export  # noqa: E402
from mmrp.unet import UNetConfig, UNetModel  # noqa: E402


def list_images(folders, exclude, exclude_bench):
    files = []
    for folder in folders:
        if not os.path.isdir(folder):
            sys.exit(f"{folder}: not a folder")
        found = []
        for root, _, names in os.walk(folder):
            for n in names:
                if n.lower().endswith((".png", ".jpg", ".jpeg")) and not n.endswith(".mask.png"):
                    found.append(os.path.join(root, n))
        found.sort()
        if exclude_bench:
            jpgs = sorted(f for f in found if os.path.basename(f).startswith("cmp_b")
                          and f.endswith(".jpg"))
            bench = {jpgs[(k * len(jpgs)) // 8] for k in range(8)} if jpgs else set()
            found = [f for f in found if f not in bench]
        # cmp-facade's label images (cmp_bNNNN.png beside the photo) are not photos.
        found = [f for f in found if not (os.path.basename(f).startswith("cmp_b")
                                          and f.endswith(".png"))]
        files += [f for f in found if os.path.basename(f) not in exclude]
    return files


def load(files, longest):
    """Images as uint8 HxWx3, reduced so that the longest side is at most `longest`."""
    images = []
    for f in files:
        im = Image.open(f).convert("RGB")
        s = longest / max(im.size)
        if s < 1:
            im = im.resize((max(1, round(im.size[0] * s)), max(1, round(im.size[1] * s))),
                           Image.BOX)
        images.append(np.asarray(im))
    return images


def sample_batch(images, size, batch, rng):
    out = np.empty((batch, size, size, 3), np.float32)
    for b in range(batch):
        im = images[rng.randrange(len(images))]
        h, w = im.shape[:2]
        side = rng.randint(min(size, h, w), min(h, w))
        y, x = rng.randint(0, h - side), rng.randint(0, w - side)
        crop = Image.fromarray(im[y:y + side, x:x + side]).resize((size, size), Image.BOX)
        a = np.asarray(crop, np.float32)
        if rng.random() < 0.5:
            a = a[:, ::-1]
        out[b] = a / 127.5 - 1
    return torch.from_numpy(out).permute(0, 3, 1, 2).contiguous()


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--data", nargs="+", required=True)
    p.add_argument("--exclude", default="", help="file of image names to skip")
    p.add_argument("--exclude-inpaint-bench", action="store_true")
    p.add_argument("--out", required=True)
    p.add_argument("--size", type=int, default=64)
    p.add_argument("--channels", type=int, default=32)
    p.add_argument("--channel-mult", default="1,2,2")
    p.add_argument("--res-blocks", type=int, default=1)
    p.add_argument("--attention-ds", default="4", help="downsampling factors with attention")
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--lr", type=float, default=2e-4)
    p.add_argument("--ema", type=float, default=0.999)
    p.add_argument("--iterations", type=int, default=1000000)
    p.add_argument("--minutes", type=float, default=0, help="stop after this long (0: none)")
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--init", default="", help="a state dict (.pt) to fine-tune from")
    p.add_argument("--save-every", type=int, default=500)
    p.add_argument("--device", default="cpu", help="cpu, or cuda where a GPU is at hand")
    a = p.parse_args()

    torch.manual_seed(a.seed)
    rng = random.Random(a.seed)
    if a.threads:
        torch.set_num_threads(a.threads)
    exclude = set()
    if a.exclude:
        exclude = {line.strip() for line in open(a.exclude) if line.strip()}
    files = list_images(a.data, exclude, a.exclude_inpaint_bench)
    if not files:
        sys.exit("no training images found")
    images = load(files, 4 * a.size)
    cfg = UNetConfig(image_size=a.size, model_channels=a.channels,
                     num_res_blocks=a.res_blocks,
                     attention_ds=[int(d) for d in a.attention_ds.split(",") if d],
                     channel_mult=[int(m) for m in a.channel_mult.split(",")])
    model = UNetModel(cfg)
    if a.init:
        model.load_state_dict(torch.load(a.init, map_location="cpu"), strict=True)
    device = torch.device(a.device)
    model.to(device)
    ema = UNetModel(cfg).to(device)
    ema.load_state_dict(model.state_dict())
    for q in ema.parameters():
        q.requires_grad_(False)
    diffusion = Diffusion("linear", 1000)
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=0.0)
    params = sum(q.numel() for q in model.parameters())
    print(f"train_mmrp: {len(files)} images, {params} parameters, {a.size} px", flush=True)
    start, losses, it = time.time(), [], 0

    def save():
        cpu = UNetModel(cfg)
        cpu.load_state_dict({k: v.cpu() for k, v in ema.state_dict().items()})
        meta = export(cpu, cfg, a.out, "linear", 1000, {
            "images": len(files), "data": [os.path.abspath(d) for d in a.data],
            "iterations": it, "batch": a.batch, "lr": a.lr, "ema": a.ema, "seed": a.seed,
            "minutes": round((time.time() - start) / 60, 1),
            "final_loss": float(np.mean(losses[-200:])) if losses else None,
            "command": " ".join(sys.argv)})
        torch.save(cpu.state_dict(), a.out + ".state.pt")
        return meta

    while it < a.iterations:
        x0 = sample_batch(images, a.size, a.batch, rng).to(device)
        t = torch.randint(0, diffusion.steps, (a.batch,)).to(device)
        noise = torch.randn_like(x0)
        loss = torch.nn.functional.mse_loss(model(diffusion.q_sample(x0, t, noise), t.float()),
                                            noise)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        with torch.no_grad():
            for pe, pm in zip(ema.parameters(), model.parameters()):
                pe.mul_(a.ema).add_(pm, alpha=1 - a.ema)
        losses.append(loss.item())
        it += 1
        elapsed = time.time() - start
        if it % 50 == 0:
            print(f"train_mmrp: iteration {it}, loss {np.mean(losses[-50:]):.4f}, "
                  f"{elapsed / 60:.1f} min", flush=True)
        if it % a.save_every == 0:
            save()
        if a.minutes and elapsed > 60 * a.minutes:
            break
    meta = save()
    print(json.dumps(meta["provenance"]), flush=True)


if __name__ == "__main__":
    main()
