# @package _global_
# Row `residual`: `fresh_noise` trained on the stored views of synthesize_noise.
defaults:
  - fresh_noise
  - _self_
smoother:
  fresh_noise: false
