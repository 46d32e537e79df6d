# @package _global_
# Row `noise_mix`: `features` without the reliability inputs.
defaults:
  - features
  - _self_
smoother:
  features: false
