# @package _global_
# Row `bidirectional`: `taps` with the causal taps only (the gate reads frames 0 and -1).
defaults:
  - taps
  - _self_
smoother:
  taps: [0, -1]
