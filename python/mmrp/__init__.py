"""twintex's MMRP tooling: the denoising UNet, its diffusion schedule, TorchScript export."""
