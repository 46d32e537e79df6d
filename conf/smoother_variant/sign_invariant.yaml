# @package _global_
# Row `sign_invariant`: `bidirectional` reading each window forwards only.
defaults:
  - bidirectional
  - _self_
smoother:
  bidirectional: false
