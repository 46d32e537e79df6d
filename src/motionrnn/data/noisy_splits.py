"""Two noisy views of every motion of each split, written as one view set per split: what the
synthesize_noise stage writes, and what every sweep job redraws with its own noise."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.noise import synthesize_set
from motionrnn.io.views import NoisySet
from motionrnn.data.splits import SPLITS
from motionrnn.io.views import save_noisy_set
from motionrnn.motion import Motion


def write_noisy_splits(motions: list[Motion], splits: dict[str, list[str]], noise: NoiseConfig, seed: int,
                       out_dir: Path, dataset: str) -> dict[str, NoisySet]:
    """Views of the motions named in each split, saved to ``out_dir``/<split>.npz; returns the sets."""
    by_name = {m.name: m for m in motions}
    sets = {}
    for split in SPLITS:
        chosen = [by_name[n] for n in splits[split]]
        sets[split] = synthesize_set([m.name for m in chosen], [m.rotations for m in chosen], noise, seed)
        # The skeleton travels with the views, and from them into the trained checkpoint.
        info = {"dataset": dataset, "split": split, "joint_names": list(chosen[0].skeleton.names), "fps": chosen[0].fps,
                "parents": chosen[0].skeleton.parents.tolist(),
                "mean_offsets": np.mean([m.skeleton.offsets for m in chosen], axis=0).tolist()}
        save_noisy_set(Path(out_dir) / f"{split}.npz", sets[split], info=info)
    return sets
