# @package _global_
# Row `fresh_noise`: `noise_mix` drawing every window's views from the configured noise alone.
defaults:
  - noise_mix
  - _self_
smoother:
  training_mix: [{weight: 1}]
