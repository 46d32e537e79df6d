"""Synthetic capture noise on quaternion streams: the paper's model and realistic extensions.

The paper's model (Graßhof et al. 2023) adds N = B + I + L to every quaternion component:
- bias B ~ N(0, thB^2), one value per joint and component, constant over a motion;
- imprecision I ~ N(0, thI^2), independent per frame, joint and component;
- lost tracking L = L1 * L2 with L1 ~ Bernoulli(p) marking a joint lost in a frame (or, with
  ``lost_granularity: component``, one component) and L2 ~ N(0, thL^2) giving it arbitrary values.
The scales are drawn once per motion and view: thX = |N(muX, sdX^2)|.

Extensions, each off by default: burst loss (lost runs of geometric length), AR(1) imprecision
(temporally correlated jitter), dead views (one view pure noise, or missing, for a fraction of
motions) and dropped frames (whole frames missing from a view, marked in its frame mask).
"""

from __future__ import annotations

import zlib
import numpy as np

from motionrnn.data.noise_config import NoiseConfig
from motionrnn.geometry.quaternion import qnormalize
from motionrnn.io.views import NoisySet, NoisyView


def motion_rng(seed: int, name: str, epoch: int = 0) -> np.random.Generator:
    """A generator fixed by (seed, motion name, epoch): a motion's noise does not depend on
    which other motions are in the dataset or in what order they are processed."""
    return np.random.default_rng([int(seed), zlib.crc32(name.encode("utf-8")), int(epoch)])


def _scale(rng: np.random.Generator, mean: float, std: float) -> float:
    return float(abs(rng.normal(mean, std)))


def _lost_mask(rng: np.random.Generator, shape: tuple[int, ...], p: float, mean_length: float) -> np.ndarray:
    """Independent Bernoulli(p) per cell, or runs along axis 0 of geometric length whose
    starts are drawn so that the fraction of lost cells stays close to p."""
    if mean_length <= 1.0:
        return rng.random(shape) < p
    start_p = p / mean_length
    starts = rng.random(shape) < start_p
    lengths = rng.geometric(1.0 / mean_length, size=shape)
    mask = np.zeros(shape, dtype=bool)
    for t, *cell in zip(*np.nonzero(starts)):
        mask[(slice(t, t + lengths[(t, *cell)]), *cell)] = True
    return mask


def _imprecision(rng: np.random.Generator, shape: tuple[int, ...], scale: float, rho: float) -> np.ndarray:
    white = rng.normal(0.0, scale, size=shape)
    if rho == 0.0:
        return white
    # Stationary AR(1): x_t = rho x_{t-1} + sqrt(1 - rho^2) e_t keeps the variance at scale^2.
    out = np.empty_like(white)
    out[0] = white[0]
    gain = np.sqrt(1.0 - rho * rho)
    for t in range(1, len(white)):
        out[t] = rho * out[t - 1] + gain * white[t]
    return out


def synthesize_view(clean: np.ndarray, cfg: NoiseConfig, rng: np.random.Generator, dead: bool = False) -> NoisyView:
    """One noisy view of clean quaternions (T, J, 4)."""
    frames, joints = clean.shape[:2]
    scales = {
        "bias": _scale(rng, cfg.bias_mean, cfg.bias_std),
        "imprecision": _scale(rng, cfg.imprecision_mean, cfg.imprecision_std),
        "lost": _scale(rng, cfg.lost_mean, cfg.lost_std),
    }
    bias = rng.normal(0.0, scales["bias"], size=(1, joints, 4))
    imprecision = _imprecision(rng, clean.shape, scales["imprecision"], cfg.ar_coefficient)
    lost_shape = (frames, joints) if cfg.lost_granularity == "joint" else (frames, joints, 4)
    lost = _lost_mask(rng, lost_shape, cfg.p, cfg.burst_mean_length)
    lost_values = rng.normal(0.0, scales["lost"], size=clean.shape)
    lost_cells = lost[..., None] if cfg.lost_granularity == "joint" else lost
    noisy = clean + bias + imprecision + lost_cells * lost_values
    valid = rng.random(frames) >= cfg.dropped_frame_p
    valid[rng.integers(frames)] = True  # a view always holds at least one frame
    lost_joint = lost if cfg.lost_granularity == "joint" else lost.any(axis=-1)
    if dead:
        if cfg.dead_view_mode == "noise":
            noisy = rng.normal(0.0, 1.0, size=clean.shape)  # arbitrary values, unrelated to the motion
            lost_joint = np.ones((frames, joints), dtype=bool)
        else:
            valid = np.zeros(frames, dtype=bool)
    if cfg.renormalize:
        noisy = qnormalize(noisy)
    noisy = np.where(valid[:, None, None], noisy, 0.0)
    return NoisyView(noisy, lost_joint & valid[:, None], valid, scales, dead)


def synthesize_pair(clean: np.ndarray, cfg: NoiseConfig, rng: np.random.Generator) -> tuple[NoisyView, NoisyView]:
    """Two independent views A and B of the same clean motion. With probability
    ``dead_view_fraction`` one of them, chosen at random, is dead."""
    dead_index = int(rng.integers(2)) if rng.random() < cfg.dead_view_fraction else -1
    return (
        synthesize_view(clean, cfg, rng, dead=dead_index == 0),
        synthesize_view(clean, cfg, rng, dead=dead_index == 1),
    )


def synthesize_set(names: list[str], clean: list[np.ndarray], cfg: NoiseConfig, seed: int, epoch: int = 0) -> NoisySet:
    """Noisy views for every motion; fully determined by seed, epoch and each motion's name."""
    views = [synthesize_pair(c, cfg, motion_rng(seed, name, epoch)) for name, c in zip(names, clean)]
    return NoisySet(list(names), list(clean), views)
