# @package _global_
# Row `no_teacher_forcing`: the rollout always feeds back its own predictions in training.
predictor:
  teacher_forcing:
    start: 0.0
