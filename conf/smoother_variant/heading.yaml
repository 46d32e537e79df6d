# @package _global_
# Row `heading`: the default with the robust RTS smoother (conf/config.yaml's base_params) as its
# base instead of the self-tuning smoother (the choice `default` adds).
defaults:
  - default
  - _self_
smoother:
  base: kalman_rts
