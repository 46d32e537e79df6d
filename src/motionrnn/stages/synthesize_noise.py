"""DVC stage `synthesize_noise`: split both datasets (the smoother's alone when the predictor is
skipped), and write two noisy views of every motion of the smoother's dataset, per split, with a
report of the noise actually drawn."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from motionrnn.config import get, load_params
from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.noisy_splits import write_noisy_splits
from motionrnn.data.splits import SPLITS, split_motions
from motionrnn.evaluation.noise import noise_statistics, plot_noise_example
from motionrnn.io.files import write_text
from motionrnn.io.store import load_store
from motionrnn.stages import run_stage

log = logging.getLogger("motionrnn.synthesize_noise")


def write_json(path: Path, data: dict) -> None:
    write_text(path, json.dumps(data, indent=2) + "\n")


def main() -> None:
    cfg = load_params()
    noise = NoiseConfig.from_dict(get(cfg, "noise"))
    seed = get(cfg, "seed")
    resampled, splits_dir = Path(get(cfg, "paths.resampled")), Path(get(cfg, "paths.splits"))
    # The predictor's dataset is split only when the predictor stages run (pipeline.predictor).
    roles = {"prediction_dataset": get(cfg, "prediction_dataset")} if get(cfg, "pipeline.predictor") else {}
    roles["dataset"] = get(cfg, "dataset")
    loaded, splits = {}, {}
    for role, ds in roles.items():  # every split is checked before any noise is drawn
        motions, info = load_store(resampled / f"{ds['name']}.npz")
        loaded[role] = motions
        splits[role] = split_motions(motions, get(cfg, f"{role}.split"), seed, key=f"{role}.split",
                                     test=info.get("test_motions"))
    for role, ds in roles.items():
        write_json(splits_dir / f"{ds['name']}.json", splits[role])
        log.info("%s: %s", ds["name"], ", ".join(f"{len(splits[role][s])} {s}" for s in SPLITS))

    name = roles["dataset"]["name"]
    sets = write_noisy_splits(loaded["dataset"], splits["dataset"], noise, seed, Path(get(cfg, "paths.noisy")), name)
    report = {"dataset": name, "noise": noise.to_dict(), "seed": seed}
    for split, noisy in sets.items():
        report[split] = noise_statistics(noisy)
    plot_noise_example(sets["test"], Path(get(cfg, "paths.reports")) / "data" / "noise_example.png",
                       list(loaded["dataset"][0].skeleton.names))
    write_json(Path(get(cfg, "paths.reports")) / "data" / "noise.json", report)


if __name__ == "__main__":
    run_stage(main)
