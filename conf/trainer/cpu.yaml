# @package _global_
# The default for `dvc repro`: sizes and steps measured to train each model in at most 25 minutes
# on a 2-core CPU (see reports/benchmarks/ and the README).
defaults:
  - base                       # conf/trainer/base.yaml, then this profile's values
  - _self_
model:
  hidden_size: 256
smoother:
  online:
    hidden_size: 128           # the causal model, for live use: a frame's step reads every weight once, and
                               #   at 256 those products alone (6 MB) take longer than 5,000 frames/s allow
trainer:
  profile: cpu
  max_steps: 6000
  smoother_max_steps: 1500     # each of the two smoother models: they start from classical estimates (three
                               #   Kalman filters a window make the offline model's step about 0.75 s)
  max_minutes: 60              # a hard cap for a loaded machine; the step budget is what normally ends the run
  steps_per_epoch: 3           # about one window per training motion, as QuaterNet's epochs
  val_every_n_epochs: 34       # validate about every 100 steps
  val_stride: 20
  early_stopping_patience: 30  # validations; the step budget normally ends the run
  threads: 2
  log_every_n_steps: 10
