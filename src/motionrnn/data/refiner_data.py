"""The refiner's data: every configured dataset pooled, at its own frame rate and at the rates of
``rates`` that keep every k-th of its frames (validation: at every one of them, under every
noise model of the mix), two recordings of each motion as files hold them (unit quaternions, a dropped frame holding the last pose),
with the self-tuning estimate of each whole recording and the refiner's inputs over it
(models/refiner.py). Training serves windows of single joints (the network is the same on every
joint, so skeletons of any size share a batch); validation serves whole motions."""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytorch_lightning as pl
import torch
from torch.utils.data import DataLoader, Dataset

from motionrnn.data.capture import as_file, at_rate
from motionrnn.data.datamodules import RandomWindows
from motionrnn.data.noise import motion_rng, synthesize_pair
from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.resample import integer_step, resample
from motionrnn.errors import UserError
from motionrnn.io.store import load_store
from motionrnn.models.refiner import prepared
from motionrnn.motion import Motion, Skeleton

log = logging.getLogger(__name__)


@dataclass
class Example:
    """One recorded pair of one motion at one rate: the refiner's inputs (T, J, F), the base and the
    truth (T, J, 4), and what the metrics need."""

    name: str
    dataset: str
    fps: float
    inputs: np.ndarray
    base: np.ndarray
    clean: np.ndarray
    skeleton: Skeleton
    unit_mm: float
    noise: int | None = None  # which noise model of the mix drew it, where each one drew the motion

    @property
    def cell(self) -> str:
        return f"{self.dataset} @ {self.fps:g} fps" + ("" if self.noise is None else f", noise {self.noise}")


CHUNK_SECONDS = 4.0  # a dataset without a split: its takes cut into chunks, alternately train and validation


def split_of(motions: list[Motion], split_file: Path, part: str) -> list[Motion]:
    """The motions of ``part`` (train, validation) in the dataset's split; a dataset without one
    (not a smoother's or a predictor's) is cut into chunks of CHUNK_SECONDS, the even ones
    training, the odd ones validation."""
    if split_file.is_file():
        names = json.loads(split_file.read_text())[part]
        by_name = {m.name: m for m in motions}
        return [by_name[n] for n in names if n in by_name]
    out = []
    for motion in motions:
        size = max(3, int(round(CHUNK_SECONDS * motion.fps)))
        for i, start in enumerate(range(0, motion.num_frames, size)):
            if (i % 2 == 0) == (part == "train"):
                chunk = motion.take(slice(start, start + size))
                chunk.name = f"{motion.name}[{start}:{start + chunk.num_frames}]"
                out.append(chunk)
    return out


def examples(motions: list[Motion], dataset: str, unit_mm: float, rates: list[float], mix: list[tuple[float, NoiseConfig]],
             max_frames: int, seed: int, context: str, min_frames: int = 3, validation: bool = False) -> list[Example]:
    """Examples of ``motions`` at their own rate and at each of ``rates`` that keeps every k-th of
    their frames (a capture at that rate; an interpolated motion is smoother than any capture),
    each rate's motions in a seeded order up to ``max_frames`` frames (whole motions); one noise
    model of ``mix`` drawn per motion and rate, and two recordings from it. ``validation``: at
    every one of ``rates`` (data.capture.at_rate, as the rate evaluation makes its cells), and two
    recordings of each motion from every noise model of ``mix`` (so that the calibration sees
    each noise form on its own)."""
    weights = np.array([w for w, _ in mix], dtype=float)
    out = []
    for fps in sorted(set(float(r) for r in rates) | {m.fps for m in motions}):
        order = np.random.default_rng([seed, int(round(fps * 1000))]).permutation(len(motions))
        frames = 0
        for i in order:
            motion = motions[i]
            if integer_step(motion.fps, fps) is not None:
                clip = resample(motion, fps)
            elif validation:
                clip = at_rate(motion, fps)
            else:
                continue
            if clip.num_frames < min_frames:
                continue
            if frames and frames + clip.num_frames > max_frames:
                break
            frames += clip.num_frames
            rng = motion_rng(seed, f"{dataset}/{motion.name}@{fps:g}")
            drawn = range(len(mix)) if validation else [rng.choice(len(mix), p=weights / weights.sum())]
            for k in drawn:
                a, b = synthesize_pair(clip.rotations, mix[k][1], rng)
                (ra, pa), (rb, pb) = as_file(a.rotations, a.valid), as_file(b.rotations, b.valid)
                inputs, base = prepared(ra, rb, fps, clip.skeleton.parents, context, pa, pb)
                out.append(Example(motion.name, dataset, fps, inputs, base.astype(np.float32),
                                   clip.rotations.astype(np.float32), clip.skeleton, unit_mm,
                                   k if validation else None))
    return out


class JointWindows(Dataset):
    """Windows of ``length`` frames of one joint of one example, indexed over every (example,
    joint, start); keys are (draw, window) pairs of datamodules.RandomWindows."""

    def __init__(self, data: list[Example], length: int):
        self.data, self.length = [e for e in data if e.inputs.shape[0] >= length], length
        counts = [e.inputs.shape[1] * (e.inputs.shape[0] - length + 1) for e in self.data]
        self.ends = np.cumsum(counts)

    def __len__(self) -> int:
        return int(self.ends[-1]) if len(self.ends) else 0

    def __getitem__(self, key) -> dict[str, torch.Tensor]:
        i = key[1] if isinstance(key, tuple) else key
        e = int(np.searchsorted(self.ends, i, side="right"))
        example = self.data[e]
        offset = i - (self.ends[e - 1] if e else 0)
        starts = example.inputs.shape[0] - self.length + 1
        joint, start = divmod(int(offset), starts)
        span = slice(start, start + self.length)
        return {"inputs": torch.from_numpy(example.inputs[span, joint]), "fps": torch.tensor(example.fps),
                "base": torch.from_numpy(example.base[span, joint]),
                "clean": torch.from_numpy(example.clean[span, joint])}


class WholeMotions(Dataset):
    """Validation: one whole example an item, with its index (the callback's key to its skeleton)."""

    def __init__(self, data: list[Example]):
        self.data = data

    def __len__(self) -> int:
        return len(self.data)

    def __getitem__(self, i: int) -> dict:
        e = self.data[i]
        return {"index": i, "inputs": torch.from_numpy(e.inputs), "base": torch.from_numpy(e.base)}


@dataclass
class Source:
    """A dataset the refiner trains on: its motion store, split file and unit."""

    name: str
    store: Path
    split_file: Path
    unit_mm: float


class RefinerData(pl.LightningDataModule):
    def __init__(self, sources: list[Source], rates: list[float], mix: list[tuple[float, NoiseConfig]], window: int,
                 max_frames: int, validation_frames: int, context: str, batch_size: int, steps_per_epoch: int,
                 seed: int, num_workers: int = 0):
        super().__init__()
        self.sources, self.rates, self.mix, self.window = sources, rates, mix, window
        self.max_frames, self.validation_frames, self.context = max_frames, validation_frames, context
        self.batch_size, self.steps_per_epoch, self.seed, self.num_workers = batch_size, steps_per_epoch, seed, num_workers
        self._ready = False

    def setup(self, stage: str | None = None):
        if self._ready:  # Lightning calls setup again in fit: the examples cost a self-tuning fit each
            return
        train, val = [], []
        for source in self.sources:
            if not source.store.is_file():
                raise UserError(f"{source.store}: no such motion store (the refiner's dataset {source.name}: "
                                "run `dvc repro ingest`)")
            motions, _ = load_store(source.store)
            for part, into, cap in (("train", train, self.max_frames), ("validation", val, self.validation_frames)):
                chosen = split_of(motions, source.split_file, part)
                if chosen:
                    into += examples(chosen, source.name, source.unit_mm, self.rates, self.mix, cap, self.seed,
                                     self.context, min_frames=self.window if part == "train" else 3,
                                     validation=part == "validation")
        if not val:
            raise UserError("the refiner has no validation motions: at least one of refiner.datasets needs a split "
                            "(the smoother's or the predictor's dataset)")
        self.train, self.val = JointWindows(train, self.window), WholeMotions(val)
        if len(self.train) == 0:
            raise UserError(f"no training windows of {self.window} frames in refiner.datasets")
        log.info("refiner data: %d training recordings (%d frames), %d validation (%d frames)", len(train),
                 sum(e.inputs.shape[0] for e in train), len(val), sum(e.inputs.shape[0] for e in val))
        sampler = RandomWindows(len(self.train), self.steps_per_epoch * self.batch_size, self.seed)
        self._train_loader = DataLoader(self.train, batch_size=self.batch_size, sampler=sampler,
                                        num_workers=self.num_workers, persistent_workers=self.num_workers > 0)
        self._val_loader = DataLoader(self.val, batch_size=None, shuffle=False)
        self._ready = True

    def train_dataloader(self):
        return self._train_loader

    def val_dataloader(self):
        return self._val_loader
