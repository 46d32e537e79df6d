# @package _global_
# Ablation sweeps on a 2-core CPU: the standard noise x cell sweep (10 smoother jobs, two at a
# time, one thread each) in about 10 minutes. Measured here: the default smoother (gate and
# reliability inputs) costs about 0.2 s per step at hidden 64 with one thread beside a second job,
# so 500 steps take about 2 minutes per job and the step budget, not the time cap, ends a job.
# Small next to `cpu`: compare the jobs of a sweep with each other, not with the paper's numbers.
defaults:
  - base                       # conf/trainer/base.yaml, then this profile's values
  - _self_
model:
  hidden_size: 64
trainer:
  profile: sweep
  max_steps: 500
  max_minutes: 6               # a cap for a loaded machine only: near 2.5 (a job's idle time) it cut jobs short
                               #   whenever the machine was busy, and the sweep's results with them
  steps_per_epoch: 3
  val_every_n_epochs: 34       # validate about every 100 steps
  val_stride: 20
  early_stopping_patience: 10  # validations
  threads: 1                   # two parallel jobs share the two cores
  log_every_n_steps: 20
