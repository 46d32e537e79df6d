# @package _global_
# Row `default` of the smoother_design sweep (conf/sweep/smoother_design.yaml): the `smoother:`
# section of conf/config.yaml as it is. Each earlier row is the row after it with that row's
# choice undone (so every row but the paper's form takes its values from conf/config.yaml): the
# choice a row adds is the one the row before it undoes.
