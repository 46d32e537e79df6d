# @package _global_
# Row `wide`: twice the hidden size (512), in the same wall time as every row (the sweep's budget).
model:
  hidden_size: 512
