# @package _global_
# Row `constant_lr`: no learning-rate decay (the default multiplies it by optim.lr_decay per epoch).
optim:
  lr_decay: 1.0
