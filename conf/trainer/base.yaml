# @package _global_
# What every training profile starts from (each profile's `defaults` lists it first, then
# overrides). Not a profile to select by itself.
trainer:
  smoother_max_steps: null     # the smoother models' step budget where it differs from max_steps (the predictor's)
  accelerator: cpu
  devices: 1
  strategy: auto
  num_workers: 0               # DataLoader worker processes per training process (noise is drawn in them)
  deterministic: true          # Lightning's deterministic algorithms: a run repeats bit for bit
  progress_bar: auto           # auto: a bar when stderr is a terminal, else a progress line on the log
  progress_every_s: 60         # seconds between progress lines on the log
  snapshot_every_n_steps: null # N: also keep a checkpoint every N steps (an error-against-training-time curve)
optim:
  batch_size: 64
