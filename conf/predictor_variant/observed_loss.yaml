# @package _global_
# Row `observed_loss`: the loss also counts the one-step predictions over the 50 observed frames.
predictor:
  loss_on_observed: true
