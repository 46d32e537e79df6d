# @package _global_
# Row `mirror`: `speed` without the speed change (augment.speed).
defaults:
  - speed
  - _self_
smoother:
  augment:
    speed: [1, 1]
