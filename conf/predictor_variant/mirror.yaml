# @package _global_
# Row `mirror`: half the training windows mirrored left/right (the skeleton's joint pairs).
predictor:
  mirror: 0.5
