# @package _global_
# The predictor trained longer than `make repro` allows, by hand (reports/prediction/long/README.md):
# the `cpu` profile with 4x its steps and its schedules stretched to match, so that the learning rate
# and the teacher forcing end where the cpu run's end (at the cpu profile's per-epoch decays they
# would reach 3e-7 and 0 a third of the way in, and the extra steps would learn nothing).
defaults:
  - cpu                        # conf/trainer/cpu.yaml, then these differences
  - _self_
trainer:
  profile: long
  max_steps: 24000
  max_minutes: 600
  threads: 1                   # beside other work on a 2-core machine
  snapshot_every_n_steps: 2000 # the error-against-training-time curve
  early_stopping_patience: 50  # validations (about 5,000 steps): the stretched schedule improves slowly
optim:
  lr_decay: 0.99975            # 0.999 ** (1/4) per epoch
predictor:
  teacher_forcing:
    decay: 0.99875             # 0.995 ** (1/4) per epoch
