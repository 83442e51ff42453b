"""The DDPM noise schedules of guided-diffusion (linear, cosine) for training."""
import math

import torch


def betas_for(schedule: str, steps: int) -> torch.Tensor:
    if schedule == "linear":
        # Ho et al.'s 1e-4 .. 0.02 for 1000 steps, scaled to other step counts.
        scale = 1000.0 / steps
        return torch.linspace(scale * 1e-4, scale * 0.02, steps, dtype=torch.float64)
    if schedule == "cosine":
        def alpha_bar(t):
            return math.cos((t + 0.008) / 1.008 * math.pi / 2) ** 2
        return torch.tensor([min(1 - alpha_bar((i + 1) / steps) / alpha_bar(i / steps), 0.999)
                             for i in range(steps)], dtype=torch.float64)
    raise ValueError(f"unknown noise schedule '{schedule}' (linear, cosine)")


class Diffusion:
    def __init__(self, schedule: str = "linear", steps: int = 1000):
        self.schedule, self.steps = schedule, steps
        betas = betas_for(schedule, steps)
        self.alphas_cumprod = torch.cumprod(1 - betas, dim=0).float()

    def q_sample(self, x0: torch.Tensor, t: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        a = self.alphas_cumprod.to(x0.device)[t].view(-1, 1, 1, 1)
        return a.sqrt() * x0 + (1 - a).sqrt() * noise
