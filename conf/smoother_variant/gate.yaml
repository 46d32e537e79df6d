# @package _global_
# Row `gate`: `sign_invariant` with the paper's L1 loss (Eq. 1).
defaults:
  - sign_invariant
  - _self_
smoother:
  loss: l1
