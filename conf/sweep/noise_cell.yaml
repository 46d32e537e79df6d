# @package _global_
# The standard smoother ablation: noise_levels x {LSTM, GRU}, on the causal smoother. The DVC stage ablation_noise_cell
# runs it with the `sweep` trainer profile and writes reports/ablation/noise_cell.md.
defaults:
  - noise_levels
  - _self_
experiment:
  name: noise_cell
# The causal model's design (that of smoother.online): ten trainings of the offline model, whose
# RTS base and two-way reading cost about three times as much per step, would not fit the
# pipeline's budget on 2 cores.
smoother:
  bidirectional: false
  base: kalman_forward
  taps: [0, -1]
hydra:
  sweeper:
    params:
      model.cell: lstm,gru
