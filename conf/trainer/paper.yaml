# @package _global_
# The paper's sizes trained to convergence; meant for a GPU (several: trainer.devices=N trainer.strategy=ddp).
defaults:
  - base                       # conf/trainer/base.yaml, then this profile's values
  - _self_
model:
  hidden_size: 1000
trainer:
  profile: paper
  max_steps: 200000
  max_minutes: null
  steps_per_epoch: 3           # short epochs, as QuaterNet's schedule: decays apply per epoch
  val_every_n_epochs: 100
  val_stride: 10
  early_stopping_patience: 20  # validations without improvement
  accelerator: auto
  threads: 2
  num_workers: 4               # draw the training noise beside the GPU
  deterministic: false         # cuDNN's fastest kernels
  log_every_n_steps: 50
