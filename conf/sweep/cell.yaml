# @package _global_
# LSTM (the paper's cell) against GRU (QuaterNet's), for both tasks. Run with:
#   python -m motionrnn.pipeline.experiment -m +sweep=cell [trainer=smoke] [seed=0,1,2]
experiment:
  name: cell
hydra:
  sweeper:
    params:
      task: predictor,smoother
      model.cell: lstm,gru
