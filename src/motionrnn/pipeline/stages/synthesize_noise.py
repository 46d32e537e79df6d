"""DVC stage `synthesize_noise`: split both datasets (the smoother's alone when the predictor is
skipped), and write two noisy views of every motion of the smoother's dataset, per split, with a
report of the noise actually drawn."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from motionrnn.data.noisy_splits import write_noisy_splits
from motionrnn.data.splits import SPLITS, split_motions
from motionrnn.evaluation.noise import noise_statistics, plot_noise_example
from motionrnn.io.files import write_text
from motionrnn.io.store import load_store
from motionrnn.pipeline.config import load_settings
from motionrnn.pipeline.stages import run_stage

log = logging.getLogger("motionrnn.synthesize_noise")


def write_json(path: Path, data: dict) -> None:
    write_text(path, json.dumps(data, indent=2) + "\n")


def main() -> None:
    settings = load_settings()
    noise, seed, paths = settings.noise, settings.seed, settings.paths
    resampled, splits_dir = Path(paths.resampled), Path(paths.splits)
    # The predictor's dataset is split only when the predictor stages run (pipeline.predictor).
    roles = {"prediction_dataset": settings.prediction_dataset} if settings.pipeline.predictor else {}
    roles["dataset"] = settings.dataset
    loaded, splits = {}, {}
    for role, ds in roles.items():  # every split is checked before any noise is drawn
        motions, info = load_store(resampled / f"{ds.name}.npz")
        loaded[role] = motions
        splits[role] = split_motions(motions, ds.split, seed, key=f"{role}.split", test=info.get("test_motions"))
    for role, ds in roles.items():
        write_json(splits_dir / f"{ds.name}.json", splits[role])
        log.info("%s: %s", ds.name, ", ".join(f"{len(splits[role][s])} {s}" for s in SPLITS))

    name = settings.dataset.name
    sets = write_noisy_splits(loaded["dataset"], splits["dataset"], noise, seed, Path(paths.noisy), name)
    report = {"dataset": name, "noise": noise.to_dict(), "seed": seed}
    for split, noisy in sets.items():
        report[split] = noise_statistics(noisy)
    plot_noise_example(sets["test"], Path(paths.reports) / "data" / "noise_example.png",
                       list(loaded["dataset"][0].skeleton.names))
    write_json(Path(paths.reports) / "data" / "noise.json", report)


if __name__ == "__main__":
    run_stage(main)
