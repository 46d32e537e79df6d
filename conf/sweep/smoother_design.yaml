# @package _global_
# What each design choice of the learned smoother buys: cumulative variants (conf/smoother_variant/),
# from the paper's form to the default, each row adding one choice to the row before it:
#   paper_form         fusion none, no reliability inputs, L1 loss, the stored views, causal, no
#                      base, no position or acceleration loss, no augmentation
#   residual           + a correction of the views' mean (fusion: mean)
#   fresh_noise        + new views for every training window (the configured noise alone)
#   noise_mix          + the training mix (unit views, webcam-like, one view noise or missing)
#   features           + reliability inputs
#   gate               + the learned gate over the views (causal taps 0, -1)
#   sign_invariant     + the sign-invariant loss
#   bidirectional      + reading windows both ways
#   taps               + the configured taps (future frames too)
#   kalman_base        + the robust RTS smoother as base estimate
#   position_loss      + the joint-position loss term
#   acceleration_loss  + the acceleration loss term
#   mirror, speed      + left/right mirroring, + speed change
#   heading            + random heading
#   default            + the self-tuning smoother as base instead of the RTS smoother: the
#                      `smoother:` section of conf/config.yaml
# Learned variants only (no classical tuning); the report shows the view mean as reference. Run with:
#   python -m motionrnn.pipeline.experiment -m +sweep=smoother_design trainer=sweep hydra/launcher=parallel [seed=0,1,2]
#   python -m motionrnn.pipeline.stages.ablation --sweep smoother_design
defaults:
  - /smoother_variant: default
  - _self_
task: smoother
evaluation:
  classical: false
experiment:
  name: smoother_design
hydra:
  sweeper:
    params:
      smoother_variant: paper_form,residual,fresh_noise,noise_mix,features,gate,sign_invariant,bidirectional,taps,kalman_base,position_loss,acceleration_loss,mirror,speed,heading,default
