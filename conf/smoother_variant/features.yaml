# @package _global_
# Row `features`: `gate` correcting the views' mean instead of gating the views.
defaults:
  - gate
  - _self_
smoother:
  fusion: mean
