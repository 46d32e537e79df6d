# The pipeline. Each stage's code is one module in src/motionrnn/stages/; parameters come from
# params.yaml, which is conf/ composed (`make params`, or `dvc exp run -S ...`).
# Code deps: every src file a stage's command imports, transitively (motionrnn.codedeps;
# tests/test_stage_deps.py fails when a stage's imports outgrow its deps).
stages:
  ingest:
    cmd: python -m motionrnn.stages.ingest
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines/__init__.py
      - src/motionrnn/baselines/kalman.py
      - src/motionrnn/config.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/ingest.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/resample.py
      - src/motionrnn/errors.py
      - src/motionrnn/geometry
      - src/motionrnn/inference.py
      - src/motionrnn/io
      - src/motionrnn/models
      - src/motionrnn/motion.py
      - src/motionrnn/settings.py
      - src/motionrnn/stages/__init__.py
      - src/motionrnn/stages/ingest.py
      # every configured dataset's folder (from params.yaml), so that a changed folder reruns
      # ingest: the extra datasets live under paths.raw; the smoother's and the predictor's folders
      # and dataset.test_root may lie anywhere (a repeated or nested dep is fine for DVC)
      - ${paths.raw}
      - ${dataset.root}
      - ${prediction_dataset.root}
      - ${paths.test_root}
    params:
      - dataset
      - prediction_dataset
      - extra_datasets
      - paths.ingested
    outs:
      - data/ingested

  resample:
    cmd: python -m motionrnn.stages.resample
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/config.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/resample.py
      - src/motionrnn/data/summary.py
      - src/motionrnn/errors.py
      - src/motionrnn/geometry/__init__.py
      - src/motionrnn/geometry/kinematics.py
      - src/motionrnn/geometry/quaternion.py
      - src/motionrnn/io/__init__.py
      - src/motionrnn/io/asfamc.py
      - src/motionrnn/io/bvh.py
      - src/motionrnn/io/files.py
      - src/motionrnn/io/h36m.py
      - src/motionrnn/io/store.py
      - src/motionrnn/motion.py
      - src/motionrnn/settings.py
      - src/motionrnn/stages/__init__.py
      - src/motionrnn/stages/resample.py
      - data/ingested
    params:
      - resample
      - paths.resampled
      - paths.reports
    outs:
      - data/resampled
    metrics:
      - reports/data/summary.json:
          cache: false

  synthesize_noise:
    cmd: python -m motionrnn.stages.synthesize_noise
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/config.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/noisy_splits.py
      - src/motionrnn/data/splits.py
      - src/motionrnn/errors.py
      - src/motionrnn/evaluation/__init__.py
      - src/motionrnn/evaluation/metrics.py
      - src/motionrnn/evaluation/noise.py
      - src/motionrnn/geometry/__init__.py
      - src/motionrnn/geometry/kinematics.py
      - src/motionrnn/geometry/quaternion.py
      - src/motionrnn/io
      - src/motionrnn/motion.py
      - src/motionrnn/settings.py
      - src/motionrnn/stages/__init__.py
      - src/motionrnn/stages/synthesize_noise.py
      - data/resampled
    params:
      - seed
      - noise
      - dataset.name
      - dataset.split
      - prediction_dataset.name
      - prediction_dataset.split
      - pipeline.predictor
      - paths.splits
      - paths.noisy
    outs:
      - data/splits
      - data/noisy
    metrics:
      - reports/data/noise.json:
          cache: false
    plots:
      - reports/data/noise_example.png:
          cache: false

  train_predictor:
    cmd: python -m motionrnn.stages.train predictor
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines/__init__.py
      - src/motionrnn/baselines/kalman.py
      - src/motionrnn/codedeps.py
      - src/motionrnn/config.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/augment.py
      - src/motionrnn/data/datamodules.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/windows.py
      - src/motionrnn/errors.py
      - src/motionrnn/geometry
      - src/motionrnn/io
      - src/motionrnn/models/__init__.py
      - src/motionrnn/models/losses.py
      - src/motionrnn/models/network.py
      - src/motionrnn/models/predictor.py
      - src/motionrnn/models/smoother.py
      - src/motionrnn/models/smoother_task.py
      - src/motionrnn/models/tasks.py
      - src/motionrnn/motion.py
      - src/motionrnn/settings.py
      - src/motionrnn/stages/__init__.py
      - src/motionrnn/stages/train.py
      - src/motionrnn/tracking.py
      - src/motionrnn/training.py
      - data/resampled
      - data/splits
    params:
      - seed
      - model
      - trainer
      - optim
      - predictor
      - prediction_dataset.name
      - pipeline.predictor
    outs:
      - models/predictor:
          persist: true   # an interrupted run resumes from its last checkpoint
    metrics:
      - reports/train/predictor.json:
          cache: false

  train_predictor_gru:   # the predictor with QuaterNet's cell, beside the paper's LSTM
    cmd: python -m motionrnn.stages.train predictor --name predictor_gru model.cell=gru
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines/__init__.py
      - src/motionrnn/baselines/kalman.py
      - src/motionrnn/codedeps.py
      - src/motionrnn/config.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/augment.py
      - src/motionrnn/data/datamodules.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/windows.py
      - src/motionrnn/errors.py
      - src/motionrnn/geometry
      - src/motionrnn/io
      - src/motionrnn/models/__init__.py
      - src/motionrnn/models/losses.py
      - src/motionrnn/models/network.py
      - src/motionrnn/models/predictor.py
      - src/motionrnn/models/smoother.py
      - src/motionrnn/models/smoother_task.py
      - src/motionrnn/models/tasks.py
      - src/motionrnn/motion.py
      - src/motionrnn/settings.py
      - src/motionrnn/stages/__init__.py
      - src/motionrnn/stages/train.py
      - src/motionrnn/tracking.py
      - src/motionrnn/training.py
      - data/resampled
      - data/splits
    params:
      - seed
      - model
      - trainer
      - optim
      - predictor
      - prediction_dataset.name
      - pipeline.predictor
    outs:
      - models/predictor_gru:
          persist: true   # an interrupted run resumes from its last checkpoint
    metrics:
      - reports/train/predictor_gru.json:
          cache: false

  train_smoother:      # the offline model (`motionrnn smooth`)
    cmd: python -m motionrnn.stages.train smoother
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines/__init__.py
      - src/motionrnn/baselines/kalman.py
      - src/motionrnn/codedeps.py
      - src/motionrnn/config.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/augment.py
      - src/motionrnn/data/datamodules.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/windows.py
      - src/motionrnn/errors.py
      - src/motionrnn/geometry
      - src/motionrnn/io
      - src/motionrnn/models/__init__.py
      - src/motionrnn/models/losses.py
      - src/motionrnn/models/network.py
      - src/motionrnn/models/predictor.py
      - src/motionrnn/models/smoother.py
      - src/motionrnn/models/smoother_task.py
      - src/motionrnn/models/tasks.py
      - src/motionrnn/motion.py
      - src/motionrnn/settings.py
      - src/motionrnn/stages/__init__.py
      - src/motionrnn/stages/train.py
      - src/motionrnn/tracking.py
      - src/motionrnn/training.py
      - data/noisy
    params:
      - seed
      - model
      - trainer
      - optim
      - smoother
      - noise
      - dataset.name
      - dataset.unit_mm
    outs:
      - models/smoother:
          persist: true
    metrics:
      - reports/train/smoother.json:
          cache: false

  train_smoother_online:   # the causal model (`motionrnn smooth --online`)
    cmd: python -m motionrnn.stages.train smoother_online
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines/__init__.py
      - src/motionrnn/baselines/kalman.py
      - src/motionrnn/codedeps.py
      - src/motionrnn/config.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/augment.py
      - src/motionrnn/data/datamodules.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/windows.py
      - src/motionrnn/errors.py
      - src/motionrnn/geometry
      - src/motionrnn/io
      - src/motionrnn/models/__init__.py
      - src/motionrnn/models/losses.py
      - src/motionrnn/models/network.py
      - src/motionrnn/models/predictor.py
      - src/motionrnn/models/smoother.py
      - src/motionrnn/models/smoother_task.py
      - src/motionrnn/models/tasks.py
      - src/motionrnn/motion.py
      - src/motionrnn/settings.py
      - src/motionrnn/stages/__init__.py
      - src/motionrnn/stages/train.py
      - src/motionrnn/tracking.py
      - src/motionrnn/training.py
      - data/noisy
    params:
      - seed
      - model
      - trainer
      - optim
      - smoother
      - noise
      - dataset.name
      - dataset.unit_mm
    outs:
      - models/smoother_online:
          persist: true
    metrics:
      - reports/train/smoother_online.json:
          cache: false

  evaluate_predictor:
    cmd: python -m motionrnn.stages.evaluate_predictor
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/config.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/errors.py
      - src/motionrnn/evaluation/__init__.py
      - src/motionrnn/evaluation/evaluate_prediction.py
      - src/motionrnn/evaluation/h36m_protocol.py
      - src/motionrnn/evaluation/prediction.py
      - src/motionrnn/evaluation/prediction_report.py
      - src/motionrnn/geometry
      - src/motionrnn/io/__init__.py
      - src/motionrnn/io/asfamc.py
      - src/motionrnn/io/bvh.py
      - src/motionrnn/io/files.py
      - src/motionrnn/io/h36m.py
      - src/motionrnn/io/store.py
      - src/motionrnn/models/__init__.py
      - src/motionrnn/models/losses.py
      - src/motionrnn/models/network.py
      - src/motionrnn/models/predictor.py
      - src/motionrnn/models/tasks.py
      - src/motionrnn/motion.py
      - src/motionrnn/settings.py
      - src/motionrnn/stages/__init__.py
      - src/motionrnn/stages/evaluate_predictor.py
      - src/motionrnn/tracking.py
      - conf/reported/table3.csv
      - data/resampled
      - models/predictor   # one per folder of evaluation.predictors
      - models/predictor_gru
    params:
      - prediction_dataset   # whole: its actions exist only for Human3.6M
      - paths.paper_table3
      - evaluation.predictors
      - evaluation.compare_with
      - pipeline.predictor
    metrics:
      - reports/prediction/metrics.json:
          cache: false
    outs:
      - reports/prediction/table.md:
          cache: false
      - reports/prediction/table.csv:
          cache: false
      - reports/prediction/all_actions.md:
          cache: false
    plots:
      - reports/prediction/error_vs_horizon.png:
          cache: false

  evaluate_smoother:
    cmd: python -m motionrnn.stages.evaluate_smoother
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines/__init__.py
      - src/motionrnn/baselines/filters.py
      - src/motionrnn/baselines/kalman.py
      - src/motionrnn/codedeps.py
      - src/motionrnn/config.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/augment.py
      - src/motionrnn/data/datamodules.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/resample.py
      - src/motionrnn/data/windows.py
      - src/motionrnn/errors.py
      - src/motionrnn/evaluation/__init__.py
      - src/motionrnn/evaluation/metrics.py
      - src/motionrnn/evaluation/smoothing.py
      - src/motionrnn/evaluation/smoothing_report.py
      - src/motionrnn/evaluation/statistics.py
      - src/motionrnn/geometry
      - src/motionrnn/inference.py
      - src/motionrnn/io
      - src/motionrnn/models
      - src/motionrnn/motion.py
      - src/motionrnn/render.py
      - src/motionrnn/settings.py
      - src/motionrnn/stages/__init__.py
      - src/motionrnn/stages/evaluate_smoother.py
      - src/motionrnn/tracking.py
      - src/motionrnn/training.py
      - data/resampled
      - data/noisy
      - models/smoother
      - models/smoother_online
    params:
      - seed
      - noise
      - evaluation
      - dataset.name
      - dataset.unit_mm
      - model.cell
    metrics:
      - reports/smoothing/metrics.json:
          cache: false
      - reports/smoothing/metrics_realistic.json:
          cache: false
      - reports/smoothing/limitation.json:
          cache: false
    outs:
      - reports/smoothing/per_motion.csv:
          cache: false
      - reports/smoothing/table.md:
          cache: false
    plots:
      - reports/smoothing/per_motion_l1.png:
          cache: false
      - reports/smoothing/l1_distribution.png:
          cache: false
      - reports/smoothing/frames.png:
          cache: false

  # The standard smoother ablation (conf/sweep/noise_cell.yaml: noise level x LSTM/GRU), run by
  # the experiment app, which composes conf/experiment.yaml itself: `dvc exp run -S` reaches it
  # through the `ablation` params only. Jobs and their runs: multirun/noise_cell/, MLflow.
  ablation_noise_cell:
    cmd: >-
      python -m motionrnn.experiment -m +sweep=noise_cell trainer=${ablation.trainer} evaluation.classical=false
      hydra/launcher=parallel hydra.launcher.n_jobs=${ablation.n_jobs} hydra.sweep.dir=multirun/noise_cell
      && python -m motionrnn.stages.ablation --sweep noise_cell
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines/__init__.py
      - src/motionrnn/baselines/filters.py
      - src/motionrnn/baselines/kalman.py
      - src/motionrnn/codedeps.py
      - src/motionrnn/config.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/augment.py
      - src/motionrnn/data/datamodules.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/noisy_splits.py
      - src/motionrnn/data/resample.py
      - src/motionrnn/data/splits.py
      - src/motionrnn/data/windows.py
      - src/motionrnn/errors.py
      - src/motionrnn/evaluation/__init__.py
      - src/motionrnn/evaluation/ablation.py
      - src/motionrnn/evaluation/evaluate_prediction.py
      - src/motionrnn/evaluation/h36m_protocol.py
      - src/motionrnn/evaluation/metrics.py
      - src/motionrnn/evaluation/prediction.py
      - src/motionrnn/evaluation/prediction_report.py
      - src/motionrnn/evaluation/smoothing.py
      - src/motionrnn/evaluation/smoothing_report.py
      - src/motionrnn/evaluation/statistics.py
      - src/motionrnn/experiment.py
      - src/motionrnn/geometry
      - src/motionrnn/inference.py
      - src/motionrnn/io
      - src/motionrnn/models
      - src/motionrnn/motion.py
      - src/motionrnn/render.py
      - src/motionrnn/settings.py
      - src/motionrnn/stages/__init__.py
      - src/motionrnn/stages/ablation.py
      - src/motionrnn/sweeps.py
      - src/motionrnn/tracking.py
      - src/motionrnn/training.py
      - conf
      - data/resampled
      - data/splits
    params:
      - ablation
      - mlflow
    outs:
      - reports/ablation/noise_cell.md:
          cache: false
    plots:
      - reports/ablation/noise_cell.png:
          cache: false
