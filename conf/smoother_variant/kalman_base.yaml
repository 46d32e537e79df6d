# @package _global_
# Row `kalman_base`: `position_loss` without the joint-position loss term.
defaults:
  - position_loss
  - _self_
smoother:
  position_weight: 0
