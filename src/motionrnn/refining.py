"""The refiner (models/refiner.py) on a user's files: any skeleton, at the file's own frame rate,
every joint. The self-tuning smoother gives the base exactly as `motionrnn smooth` without a
model does; the refiner's correction is applied at the scale its calibration chose on validation
for the nearest trained rate. Where that scale is 0 (the refiner did not beat its base there on
every metric users judge), the base is the result and a note says why."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from motionrnn import inference
from motionrnn.checkpoints import training_stage
from motionrnn.errors import DataFormatError, UserError
from motionrnn.motion import Motion

DEFAULT = Path("models/refiner/best.ckpt")


@dataclass
class Refined:
    """A trained refiner in eval mode and its calibration (evaluation.refiner_calibration.calibrate)."""

    model: torch.nn.Module
    calibration: dict
    path: Path

    def scale_at(self, fps: float) -> tuple[float, float]:
        """The correction's scale for a file at ``fps``: that of the calibrated rate nearest to it
        (on a log scale), and that rate."""
        rates = self.calibration["fps"]
        k = int(np.argmin([abs(math.log(fps / r)) for r in rates]))
        return float(self.calibration["scale"][k]), float(rates[k])


def is_refiner(path: str | Path) -> bool:
    """Whether the checkpoint at ``path`` is a refiner's: by its hyperparameters where the file
    loads, else (missing, damaged) by its folder's name (models/refiner*/), so that the error
    comes from the loader of the kind it is meant to be."""
    import warnings

    path = Path(path)
    if not path.is_file():
        return path.parent.name.startswith("refiner")
    with warnings.catch_warnings():  # a damaged pickle's warnings: its loader gives the one-line error
        warnings.simplefilter("ignore")
        try:
            state = torch.load(path, map_location="cpu", weights_only=True)
        except Exception:
            return path.parent.name.startswith("refiner")
    return isinstance(state, dict) and "refiner" in (state.get("hyper_parameters") or {})


def load_refiner(path: str | Path) -> Refined:
    from motionrnn.learned import load_lightning_checkpoint
    from motionrnn.models.refiner_task import RefinerTask

    path = Path(path)
    module = load_lightning_checkpoint(path, RefinerTask, "refiner")
    if not module.calibration or not module.calibration.get("fps"):
        raise DataFormatError(path, "the refiner checkpoint holds no calibration (it was never validated): "
                                    f"retrain it with `dvc repro {training_stage(path, 'refiner')}`")
    return Refined(module.model.eval(), module.calibration, path)


def no_refinement_note(refined: Refined, fps: float) -> str | None:
    """Why the refiner leaves a file at ``fps`` as the self-tuning smoother smooths it, or None."""
    scale, rate = refined.scale_at(fps)
    if scale > 0:
        return None
    return (f"{refined.path} was no better than the self-tuning smoother on validation at {rate:g} fps (the trained "
            f"rate nearest to {fps:g}): the self-tuning estimate is used as it is")


def smooth_motions(refined: Refined, view_a: Motion, view_b: Motion | None,
                   offset: int | None = None) -> inference.Smoothed:
    """Every joint of one or two recordings refined at their own rate (with one recording the
    refiner reads it as both views would be read with the other one missing); the positions as
    the self-tuning smoother smooths them. The views paired by ``inference.paired_views``."""
    from motionrnn.baselines.self_tuning import self_tuning_smooth
    from motionrnn.models.refiner import refine, refiner_inputs

    view_a, view_b, offset = inference.paired_views(view_a, view_b, offset)
    usable = inference.screened(view_a, view_b)
    started = time.perf_counter()
    part_a, rotations_b, valid_a, valid_b = inference.smoother_inputs(view_a, view_b, usable)
    fps = view_a.fps
    base, noise = self_tuning_smooth(part_a.rotations, rotations_b, valid_a, valid_b, fps)
    scale, _ = refined.scale_at(fps)
    estimate = base
    if scale > 0:
        cells = [np.broadcast_to(v[:, None] if v.ndim == 1 else v, base.shape[:2]) for v in (valid_a, valid_b)]
        inputs = refiner_inputs(part_a.rotations, rotations_b, *cells, fps, base, noise,
                                part_a.skeleton.parents, refined.model.context)
        estimate = refine(refined.model, inputs, base, scale)
    smoothed = part_a.with_frames(estimate, part_a.root_positions, fps)
    positions = inference.smooth_positions(view_a, view_b, False, 0, usable)
    seconds = time.perf_counter() - started
    method = "refiner" if scale > 0 else "self-tuning"
    return inference.Smoothed(inference.merged_motion(view_a, smoothed, smoothed, positions), view_a.num_frames, seconds,
                              method, noise, list(view_a.skeleton.names), positions, offset, usable.summary)


def check_offline(online: bool) -> None:
    if online:
        raise UserError("the refiner smooths whole recordings (offline): for --online the learned model is the causal "
                        "one (models/smoother_online/best.ckpt)")
