# @package _global_
# Row `speed`: the default without the random heading (the choice `default` adds).
defaults:
  - default
  - _self_
smoother:
  augment:
    heading: false
