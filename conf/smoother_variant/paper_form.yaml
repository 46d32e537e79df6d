# @package _global_
# Row `paper_form`: the paper's smoother, `residual` estimating the frame itself, not a correction.
defaults:
  - residual
  - _self_
smoother:
  fusion: none
