# @package _global_
# What each training choice of the predictor buys on the Martinez et al. protocol (S5, the 11-action
# averages at 80-400 ms): each row (conf/predictor_variant/) changes one key of the default. Every
# job trains for the same wall time, so that a costlier step (a larger model, a longer rollout)
# pays for itself in fewer steps. Run with (about 6 x 5 minutes on 2 cores):
#   python -m motionrnn.pipeline.experiment -m +sweep=predictor_design trainer.max_minutes=5 trainer.max_steps=1000000
#   python -m motionrnn.pipeline.stages.ablation --sweep predictor_design
# A seed sweep of one row: append `predictor_variant=default seed=0,1,2 experiment.name=predictor_seeds`.
defaults:
  - /predictor_variant: default
  - _self_
task: predictor
evaluation:
  classical: false
experiment:
  name: predictor_design
hydra:
  sweeper:
    params:
      predictor_variant: default,predicted_loss_only,mirror,rollout_20,constant_lr,no_teacher_forcing,wide
