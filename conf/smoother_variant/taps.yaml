# @package _global_
# Row `taps`: `kalman_base` without the classical base estimate (base).
defaults:
  - kalman_base
  - _self_
smoother:
  base: none
