# @package _global_
# The smoother as noise grows: the configured noise's (`noise=...` and its edits) lost-tracking
# rate p and its imprecision and bias scales (means and spreads), all multiplied by noise_level
# (motionrnn.pipeline.settings.scale_noise). Run with:
#   python -m motionrnn.pipeline.experiment -m +sweep=noise_levels [noise=webcam] [trainer=smoke] [seed=0,1,2]
task: smoother
noise_level: 1.0                 # 1 = the configured noise as it is
experiment:
  name: noise_levels
hydra:
  sweeper:
    params:
      noise_level: 0.25,0.5,1,2,4
