"""Torch Datasets of fixed-length windows at every offset of every motion of a split."""

from __future__ import annotations

import numpy as np
import torch
from torch.utils.data import Dataset

from motionrnn.data.augment import Augmentation, Symmetry, mirror
from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.noise import synthesize_pair
from motionrnn.io.views import NoisySet


def window_index(lengths: list[int], length: int, stride: int = 1, short: bool = False) -> np.ndarray:
    """(motion, start) pairs of every window of ``length`` frames; shorter motions give none, or
    with ``short`` one window from frame 0 each (that SmoothingWindows pads)."""
    if length < 1 or stride < 1:
        raise ValueError(f"window length and stride must be positive, got {length} and {stride}")
    pairs = [(m, s) for m, n in enumerate(lengths)
             for s in ((0,) if short and 0 < n < length else range(0, n - length + 1, stride))]
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def _padded(x: torch.Tensor, length: int) -> torch.Tensor:
    """x (frames, ...) followed by zeros (False for masks) up to ``length`` frames."""
    return torch.cat([x, x.new_zeros((length - len(x),) + x.shape[1:])])


class PredictionWindows(Dataset):
    """The predictor's windows: ``observed`` past frames and the ``predicted`` frames after them,
    as float32 tensors of shape (frames, joints, 4). With ``symmetry`` and ``mirror_p``, a drawn
    window (a (draw, window) key of datamodules.RandomWindows) is mirrored left/right with that
    probability, decided by a generator seeded by (seed, draw), so that a run repeats."""

    def __init__(self, motions: list[np.ndarray], observed: int = 50, predicted: int = 10, stride: int = 1,
                 mirror_p: float = 0.0, symmetry: Symmetry | None = None, seed: int = 0):
        self.motions = [torch.as_tensor(np.asarray(m), dtype=torch.float32) for m in motions]
        self.observed, self.predicted = observed, predicted
        self.index = window_index([len(m) for m in motions], observed + predicted, stride)
        self.mirror_p, self.symmetry, self.seed = mirror_p, symmetry, seed

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, key: int | tuple[int, int]) -> dict[str, torch.Tensor]:
        draw, i = key if isinstance(key, tuple) else (None, key)  # (draw, window) in training
        motion, start = self.index[i]
        window = self.motions[motion][start : start + self.observed + self.predicted]
        if draw is not None and self.symmetry is not None and self.mirror_p > 0:
            if np.random.default_rng([int(self.seed), int(draw)]).random() < self.mirror_p:
                window = torch.as_tensor(mirror(window.numpy(), self.symmetry), dtype=torch.float32)
        return {"observed": window[: self.observed], "future": window[self.observed :]}


class SmoothingWindows(Dataset):
    """The smoother's windows: both noisy views (frames, joints, 4), their frame masks
    (frames,) and the ground truth (frames, joints, 4).

    Without ``mix``, the views are the stored ones. With ``mix`` (training), every window gets
    fresh views: a noise model drawn from the mix by weight, then two views of the window's clean
    frames from it (its per-motion bias and scales drawn anew), so that a model sees as many noise
    draws as windows. Each draw's generator is seeded by (seed, draw): ``key`` is a (draw, window)
    pair of datamodules.RandomWindows, whose draw numbers are unique over the run's epochs, so that
    a run repeats and no two DataLoader workers or DDP ranks draw the same noise.
    With ``augment`` too, the clean window itself is first mirrored, sped up or slowed down, or
    turned (``motionrnn.data.augment``), and the views are drawn from it, with the same generator.

    A motion shorter than ``length`` gives one window of its frames, padded to ``length``: the
    padded frames are zero, invalid in both views' masks and false in ``frames`` (bool (frames,),
    the real frames, that the losses count).
    """

    def __init__(self, data: NoisySet, length: int = 60, stride: int = 1,
                 mix: list[tuple[float, NoiseConfig]] | None = None, seed: int = 0,
                 augment: Augmentation | None = None):
        self.length, self.seed = length, seed
        self.augment = augment if mix and augment is not None and augment.active else None
        self.index = window_index([len(c) for c in data.clean], length, stride, short=True)
        self.mix = mix
        if mix:
            weights = np.array([w for w, _ in mix], dtype=float)
            self.mix_p = weights / weights.sum()
        self.clean_np = [np.asarray(c, dtype=np.float64) for c in data.clean]
        as_tensor = lambda x: torch.as_tensor(np.asarray(x), dtype=torch.float32)  # noqa: E731
        self.clean = [as_tensor(c) for c in data.clean]
        self.views = [(as_tensor(a.rotations), as_tensor(b.rotations)) for a, b in data.views]
        self.valid = [(torch.as_tensor(a.valid), torch.as_tensor(b.valid)) for a, b in data.views]

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, key: int | tuple[int, int]) -> dict[str, torch.Tensor]:
        draw, i = key if isinstance(key, tuple) else (key, key)
        motion, start = self.index[i]
        span = slice(start, start + self.length)
        target = self.clean[motion][span]
        real = len(target)  # fewer than self.length in a short motion's window
        if self.mix:
            rng = np.random.default_rng([int(self.seed), int(draw)])
            clean = self.clean_np[motion][span]
            if self.augment is not None:
                clean = self.augment.window(self.clean_np[motion], int(start), real, rng)
                target = torch.as_tensor(clean, dtype=torch.float32)
            noise = self.mix[rng.choice(len(self.mix), p=self.mix_p)][1]
            a, b = synthesize_pair(clean, noise, rng)
            views = [torch.as_tensor(x, dtype=torch.float32) for x in (a.rotations, b.rotations)]
            valid = [torch.as_tensor(a.valid), torch.as_tensor(b.valid)]
        else:
            views = [v[span] for v in self.views[motion]]
            valid = [v[span] for v in self.valid[motion]]
        item = {"view_a": views[0], "view_b": views[1], "valid_a": valid[0], "valid_b": valid[1], "target": target}
        if real < self.length:
            item = {k: _padded(v, self.length) for k, v in item.items()}
        item["frames"] = torch.arange(self.length) < real
        return item
