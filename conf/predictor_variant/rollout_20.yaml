# @package _global_
# Row `rollout_20`: training windows roll out 20 frames (800 ms) instead of 10; the evaluation
# protocol is unchanged (50 observed frames, horizons up to 400 ms).
predictor:
  predicted: 20
