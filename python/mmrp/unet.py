"""A denoising UNet eps(x_t, t) laid out as OpenAI guided-diffusion's UNetModel.

The module names and parameter shapes follow guided-diffusion's (input_blocks, middle_block,
output_blocks, time_embed, out; ResBlock in_layers/emb_layers/out_layers/skip_connection;
AttentionBlock norm/qkv/proj_out with the legacy head order), so that a guided-diffusion
checkpoint -- the format of the model the TwinTex authors fine-tuned for MMRP (paper Sec. 5.3) --
loads into it with load_state_dict(strict=True). Written here from the architecture's
description (Dhariwal and Nichol 2021, Appendix), scriptable with torch.jit.script.
"""
import math
from dataclasses import dataclass, field
from typing import List

import torch
import torch.nn as nn
import torch.nn.functional as F


@dataclass
class UNetConfig:
    image_size: int = 64
    in_channels: int = 3
    model_channels: int = 64
    num_res_blocks: int = 2
    # Feature-map downsampling factors (image_size // resolution) that get self-attention.
    attention_ds: List[int] = field(default_factory=lambda: [8])
    channel_mult: List[float] = field(default_factory=lambda: [1, 2, 2])
    num_heads: int = 4
    num_head_channels: int = -1  # when set, heads = channels // num_head_channels
    learn_sigma: bool = False  # output 6 channels: eps and the variance interpolation v
    use_scale_shift_norm: bool = True
    resblock_updown: bool = False
    dropout: float = 0.0

    def to_json(self):
        return dict(self.__dict__)


class GroupNorm32(nn.GroupNorm):
    """GroupNorm with 32 groups, computed in float32 (as guided-diffusion's normalization())."""

    def __init__(self, channels: int):
        super().__init__(32, channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.group_norm(x.float(), self.num_groups, self.weight, self.bias,
                            self.eps).type(x.dtype)


def timestep_embedding(t: torch.Tensor, dim: int) -> torch.Tensor:
    """Sinusoidal embedding of (possibly fractional) timesteps: [cos | sin], periods up to 1e4."""
    half = dim // 2
    freqs = torch.exp(
        -math.log(10000.0) * torch.arange(half, dtype=torch.float32, device=t.device) / half)
    args = t.float()[:, None] * freqs[None]
    emb = torch.cat([torch.cos(args), torch.sin(args)], dim=-1)
    if dim % 2 == 1:
        emb = torch.cat([emb, torch.zeros_like(emb[:, :1])], dim=-1)
    return emb


class Conv2dWithEmbedding(nn.Conv2d):
    """The first input block's convolution; takes (and ignores) the embedding."""

    def forward(self, x: torch.Tensor, emb: torch.Tensor) -> torch.Tensor:
        return self._conv_forward(x, self.weight, self.bias)


class Downsample(nn.Module):
    def __init__(self, channels: int, use_conv: bool, out_channels: int = -1):
        super().__init__()
        out_channels = channels if out_channels < 0 else out_channels
        self.use_conv = use_conv
        self.op = (nn.Conv2d(channels, out_channels, 3, stride=2, padding=1)
                   if use_conv else nn.AvgPool2d(2))

    def forward(self, x: torch.Tensor, emb: torch.Tensor) -> torch.Tensor:
        return self.op(x)


class Upsample(nn.Module):
    def __init__(self, channels: int, use_conv: bool, out_channels: int = -1):
        super().__init__()
        out_channels = channels if out_channels < 0 else out_channels
        self.use_conv = use_conv
        self.conv = nn.Conv2d(channels, out_channels, 3, padding=1) if use_conv else nn.Identity()

    def forward(self, x: torch.Tensor, emb: torch.Tensor) -> torch.Tensor:
        return self.conv(F.interpolate(x, scale_factor=2.0, mode="nearest"))


class Resample(nn.Module):
    """Parameter-free up/down sampling inside a ResBlock (resblock_updown)."""

    def __init__(self, mode: int):
        super().__init__()
        self.mode = mode  # 0 none, 1 up, -1 down

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.mode > 0:
            return F.interpolate(x, scale_factor=2.0, mode="nearest")
        if self.mode < 0:
            return F.avg_pool2d(x, 2)
        return x


class ResBlock(nn.Module):
    def __init__(self, channels: int, emb_channels: int, dropout: float, out_channels: int,
                 use_scale_shift_norm: bool, up: bool = False, down: bool = False):
        super().__init__()
        self.use_scale_shift_norm = use_scale_shift_norm
        self.in_layers = nn.Sequential(GroupNorm32(channels), nn.SiLU(),
                                       nn.Conv2d(channels, out_channels, 3, padding=1))
        self.updown = up or down
        self.h_upd = Resample(1 if up else (-1 if down else 0))
        self.x_upd = Resample(1 if up else (-1 if down else 0))
        self.emb_layers = nn.Sequential(
            nn.SiLU(),
            nn.Linear(emb_channels, 2 * out_channels if use_scale_shift_norm else out_channels))
        conv_out = nn.Conv2d(out_channels, out_channels, 3, padding=1)
        nn.init.zeros_(conv_out.weight)
        nn.init.zeros_(conv_out.bias)
        self.out_layers = nn.Sequential(GroupNorm32(out_channels), nn.SiLU(),
                                        nn.Dropout(p=dropout), conv_out)
        self.skip_connection = (nn.Identity() if out_channels == channels else
                                nn.Conv2d(channels, out_channels, 1))

    def forward(self, x: torch.Tensor, emb: torch.Tensor) -> torch.Tensor:
        if self.updown:
            h = self.in_layers[1](self.in_layers[0](x))
            h = self.in_layers[2](self.h_upd(h))
            x = self.x_upd(x)
        else:
            h = self.in_layers(x)
        emb_out = self.emb_layers(emb).type(h.dtype)[:, :, None, None]
        if self.use_scale_shift_norm:
            scale, shift = torch.chunk(emb_out, 2, dim=1)
            h = self.out_layers[0](h) * (1 + scale) + shift
            h = self.out_layers[3](self.out_layers[2](self.out_layers[1](h)))
        else:
            h = self.out_layers(h + emb_out)
        return self.skip_connection(x) + h


class QKVAttentionLegacy(nn.Module):
    """Multi-head attention over [q k v] stacked per head (guided-diffusion's legacy order)."""

    def __init__(self, n_heads: int):
        super().__init__()
        self.n_heads = n_heads

    def forward(self, qkv: torch.Tensor) -> torch.Tensor:
        bs, width, length = qkv.shape
        ch = width // (3 * self.n_heads)
        q, k, v = qkv.reshape(bs * self.n_heads, ch * 3, length).split(ch, dim=1)
        scale = 1.0 / math.sqrt(math.sqrt(ch))
        weight = torch.einsum("bct,bcs->bts", q * scale, k * scale)
        weight = torch.softmax(weight.float(), dim=-1).type(weight.dtype)
        a = torch.einsum("bts,bcs->bct", weight, v)
        return a.reshape(bs, -1, length)


class AttentionBlock(nn.Module):
    def __init__(self, channels: int, num_heads: int, num_head_channels: int):
        super().__init__()
        heads = num_heads if num_head_channels == -1 else channels // num_head_channels
        self.norm = GroupNorm32(channels)
        self.qkv = nn.Conv1d(channels, channels * 3, 1)
        self.attention = QKVAttentionLegacy(heads)
        self.proj_out = nn.Conv1d(channels, channels, 1)
        nn.init.zeros_(self.proj_out.weight)
        nn.init.zeros_(self.proj_out.bias)

    def forward(self, x: torch.Tensor, emb: torch.Tensor) -> torch.Tensor:
        b, c, hgt, wid = x.shape
        flat = x.reshape(b, c, hgt * wid)
        h = self.proj_out(self.attention(self.qkv(self.norm(flat))))
        return (flat + h).reshape(b, c, hgt, wid)


class TimestepEmbedSequential(nn.Sequential):
    def forward(self, x: torch.Tensor, emb: torch.Tensor) -> torch.Tensor:  # type: ignore
        for layer in self:
            x = layer(x, emb)
        return x


class UNetModel(nn.Module):
    def __init__(self, cfg: UNetConfig):
        super().__init__()
        self.model_channels = cfg.model_channels
        mc, ted = cfg.model_channels, cfg.model_channels * 4
        self.time_embed = nn.Sequential(nn.Linear(mc, ted), nn.SiLU(), nn.Linear(ted, ted))
        ch = input_ch = int(cfg.channel_mult[0] * mc)
        self.input_blocks = nn.ModuleList(
            [TimestepEmbedSequential(Conv2dWithEmbedding(cfg.in_channels, ch, 3, padding=1))])
        chans, ds = [ch], 1

        def res(c_in, c_out, up=False, down=False):
            return ResBlock(c_in, ted, cfg.dropout, c_out, cfg.use_scale_shift_norm, up, down)

        def attn(c):
            return AttentionBlock(c, cfg.num_heads, cfg.num_head_channels)

        for level, mult in enumerate(cfg.channel_mult):
            for _ in range(cfg.num_res_blocks):
                layers = [res(ch, int(mult * mc))]
                ch = int(mult * mc)
                if ds in cfg.attention_ds:
                    layers.append(attn(ch))
                self.input_blocks.append(TimestepEmbedSequential(*layers))
                chans.append(ch)
            if level != len(cfg.channel_mult) - 1:
                self.input_blocks.append(TimestepEmbedSequential(
                    res(ch, ch, down=True) if cfg.resblock_updown else Downsample(ch, True, ch)))
                chans.append(ch)
                ds *= 2
        self.middle_block = TimestepEmbedSequential(res(ch, ch), attn(ch), res(ch, ch))
        self.output_blocks = nn.ModuleList([])
        for level, mult in list(enumerate(cfg.channel_mult))[::-1]:
            for i in range(cfg.num_res_blocks + 1):
                skip = chans.pop()
                layers = [res(ch + skip, int(mc * mult))]
                ch = int(mc * mult)
                if ds in cfg.attention_ds:
                    layers.append(attn(ch))
                if level and i == cfg.num_res_blocks:
                    layers.append(res(ch, ch, up=True) if cfg.resblock_updown else
                                  Upsample(ch, True, ch))
                    ds //= 2
                self.output_blocks.append(TimestepEmbedSequential(*layers))
        conv_out = nn.Conv2d(input_ch, 6 if cfg.learn_sigma else 3, 3, padding=1)
        nn.init.zeros_(conv_out.weight)
        nn.init.zeros_(conv_out.bias)
        self.out = nn.Sequential(GroupNorm32(ch), nn.SiLU(), conv_out)

    def forward(self, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        emb = self.time_embed(timestep_embedding(t, self.model_channels))
        hs: List[torch.Tensor] = []
        h = x
        for block in self.input_blocks:
            h = block(h, emb)
            hs.append(h)
        h = self.middle_block(h, emb)
        for block in self.output_blocks:
            h = block(torch.cat([h, hs.pop()], dim=1), emb)
        return self.out(h)


# guided-diffusion's channel multipliers by image size (its create_model() defaults).
DEFAULT_CHANNEL_MULT = {512: [0.5, 1, 1, 2, 2, 4, 4], 256: [1, 1, 2, 2, 4, 4],
                        128: [1, 1, 2, 3, 4], 64: [1, 2, 3, 4]}
