# The Hydra app `python -m motionrnn.pipeline.experiment`: the pipeline's configuration (config.yaml, the
# one DVC composes into params.yaml) plus what one experiment job needs. `-m` sweeps; ready-made
# sweeps are selected with one override: `+sweep=noise_levels`, `+sweep=cell`, `+sweep=noise_cell`, `+sweep=smoother_design`, `+sweep=predictor_design`.
defaults:
  - config
  - override hydra/launcher: serial   # or parallel (joblib), slurm (submitit): conf/hydra/launcher/
  - _self_

task: smoother                   # predictor | smoother: what each job trains and evaluates
experiment:
  name: adhoc                    # the sweep's name: its MLflow parent run and reports/ablation/<name>.md

hydra:
  run:
    dir: outputs/${experiment.name}/${now:%Y-%m-%d_%H-%M-%S.%f}-${pid:}  # unique per run, even at once
  sweep:
    dir: multirun/${experiment.name}/${now:%Y-%m-%d_%H-%M-%S.%f}-${pid:}
  callbacks:
    mlflow_parent_run:           # one MLflow parent run per sweep, recording its overrides
      _target_: motionrnn.pipeline.sweeps.ParentRunCallback
  job:
    chdir: false                 # paths stay relative to where the sweep was started
