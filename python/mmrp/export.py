"""TorchScript export of an eps(x_t, t) model with the metadata twintex's sampler reads."""
import json
import os

import torch

FORMAT = "twintex-mmrp"


def export(model: torch.nn.Module, cfg, path: str, schedule: str = "linear",
           diffusion_steps: int = 1000, provenance=None) -> dict:
    """Scripts `model` and writes it to `path` atomically, metadata in mmrp.json inside."""
    model = model.eval().float()
    scripted = torch.jit.script(model)
    meta = {
        "format": FORMAT,
        "version": 1,
        "image_size": cfg.image_size,
        "learn_sigma": cfg.learn_sigma,
        "noise_schedule": schedule,
        "diffusion_steps": diffusion_steps,
        "unet": cfg.to_json(),
        "parameters": sum(p.numel() for p in model.parameters()),
        "provenance": provenance or {},
    }
    tmp = path + ".partial"
    torch.jit.save(scripted, tmp, _extra_files={"mmrp.json": json.dumps(meta, indent=1)})
    os.replace(tmp, path)
    return meta
