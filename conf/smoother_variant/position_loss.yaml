# @package _global_
# Row `position_loss`: `acceleration_loss` without the acceleration loss term.
defaults:
  - acceleration_loss
  - _self_
smoother:
  acceleration_weight: 0
