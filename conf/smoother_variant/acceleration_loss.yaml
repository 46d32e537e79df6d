# @package _global_
# Row `acceleration_loss`: `mirror` without the left/right mirroring (augment.mirror).
defaults:
  - mirror
  - _self_
smoother:
  augment:
    mirror: 0
