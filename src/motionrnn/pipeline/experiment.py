"""The Hydra app `python -m motionrnn.pipeline.experiment`: one experiment (train, evaluate, log to MLflow)
for the composed configuration; with `-m`, a sweep of them (see conf/experiment.yaml)."""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from motionrnn.pipeline.config import register_resolvers
from motionrnn.pipeline.sweeps import run_hydra_job

register_resolvers()  # before Hydra resolves the sweep configs, in every launcher's worker too


@hydra.main(config_path="../../../conf", config_name="experiment", version_base="1.3")
def main(cfg: DictConfig) -> str:
    return run_hydra_job(cfg)


if __name__ == "__main__":
    main()
