# @package _global_
# Row `default` of the predictor_design sweep (conf/sweep/predictor_design.yaml): the `predictor:`,
# `model:` and `optim:` sections of conf/config.yaml as they are. Every other row changes one key.
