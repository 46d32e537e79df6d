# @package _global_
# Row `speed`: `heading` without the random heading.
defaults:
  - heading
  - _self_
smoother:
  augment:
    heading: false
