# @package _global_
# Row `predicted_loss_only`: the loss counts the 10 rolled-out frames only (QuaterNet's), not the
# one-step predictions over the 50 observed frames.
predictor:
  loss_on_observed: false
