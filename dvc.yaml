# The pipeline. Each stage's code is one module in src/motionrnn/stages/; parameters come from
# params.yaml, which is conf/ composed (`make params`, or `dvc exp run -S ...`).
# Code deps: every src file a stage's command imports, transitively (motionrnn.pipeline.codedeps;
# tests/test_stage_deps.py fails when a stage's imports outgrow its deps).
stages:
  ingest:
    cmd: python -m motionrnn.pipeline.stages.ingest
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/dataset_config.py
      - src/motionrnn/data/ingest.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/errors.py
      - src/motionrnn/geometry/__init__.py
      - src/motionrnn/geometry/kinematics.py
      - src/motionrnn/geometry/quaternion.py
      - src/motionrnn/io/__init__.py
      - src/motionrnn/io/asfamc.py
      - src/motionrnn/io/bvh.py
      - src/motionrnn/io/files.py
      - src/motionrnn/io/h36m.py
      - src/motionrnn/io/readers.py
      - src/motionrnn/io/store.py
      - src/motionrnn/kernels.py
      - src/motionrnn/motion.py
      - src/motionrnn/pipeline/__init__.py
      - src/motionrnn/pipeline/config.py
      - src/motionrnn/pipeline/settings.py
      - src/motionrnn/pipeline/stages/__init__.py
      - src/motionrnn/pipeline/stages/ingest.py
      - src/motionrnn/sections.py
      - src/motionrnn/units.py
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
    cmd: python -m motionrnn.pipeline.stages.resample
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/dataset_config.py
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
      - src/motionrnn/io/readers.py
      - src/motionrnn/io/store.py
      - src/motionrnn/kernels.py
      - src/motionrnn/motion.py
      - src/motionrnn/pipeline/__init__.py
      - src/motionrnn/pipeline/config.py
      - src/motionrnn/pipeline/settings.py
      - src/motionrnn/pipeline/stages/__init__.py
      - src/motionrnn/pipeline/stages/resample.py
      - src/motionrnn/sections.py
      - src/motionrnn/units.py
      - data/ingested
    params:
      - resample
      - dataset.name
      - dataset.min_frames
      - prediction_dataset.name
      - prediction_dataset.min_frames
      - extra_datasets
      - paths.ingested
      - paths.resampled
      - paths.reports
    outs:
      - data/resampled
    metrics:
      - reports/data/summary.json:
          cache: false

  synthesize_noise:
    cmd: python -m motionrnn.pipeline.stages.synthesize_noise
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/dataset_config.py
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
      - src/motionrnn/kernels.py
      - src/motionrnn/markdown.py
      - src/motionrnn/motion.py
      - src/motionrnn/pipeline/__init__.py
      - src/motionrnn/pipeline/config.py
      - src/motionrnn/pipeline/settings.py
      - src/motionrnn/pipeline/stages/__init__.py
      - src/motionrnn/pipeline/stages/synthesize_noise.py
      - src/motionrnn/sections.py
      - src/motionrnn/units.py
      - data/resampled
    params:
      - seed
      - noise
      - dataset.name
      - dataset.split
      - prediction_dataset.name
      - prediction_dataset.split
      - pipeline.predictor
      - paths.resampled
      - paths.splits
      - paths.noisy
      - paths.reports
    outs:
      - data/splits
      - data/noisy
    metrics:
      - reports/data/noise.json:
          cache: false
    plots:
      - reports/data/noise_example.png:
          cache: false

  # The four models (`dvc repro train_predictors`, `dvc repro train@smoother`): the predictor with the
  # paper's LSTM and with QuaterNet's GRU cell, trained side by side with one thread each (a third
  # less time than one after the other, the same weights), the offline smoother (`motionrnn smooth
  # --learned`) and the causal one (`--online`), one stage each with both threads (their weights
  # depend on the thread count). Each smoother item names its data and the params beyond those all
  # share (param_a, param_b).
  train:
    foreach:
      smoother: {task: smoother, data: data/noisy, section: smoother, dataset: dataset.name,
                 param_a: noise, param_b: dataset.unit_mm}
      smoother_online: {task: smoother_online, data: data/noisy, section: smoother,
                        dataset: dataset.name, param_a: noise, param_b: dataset.unit_mm}
    do:
      cmd: python -m motionrnn.pipeline.stages.train ${item.task} --name ${key}
      deps:
        - src/motionrnn/__init__.py
        - src/motionrnn/baselines/__init__.py
        - src/motionrnn/baselines/kalman.py
        - src/motionrnn/baselines/self_tuning.py
        - src/motionrnn/data/__init__.py
        - src/motionrnn/data/augment.py
        - src/motionrnn/data/datamodules.py
        - src/motionrnn/data/dataset_config.py
        - src/motionrnn/data/noise.py
        - src/motionrnn/data/noise_config.py
        - src/motionrnn/data/windows.py
        - src/motionrnn/errors.py
        - src/motionrnn/geometry
        - src/motionrnn/io
        - src/motionrnn/kernels.py
        - src/motionrnn/models/__init__.py
        - src/motionrnn/models/losses.py
        - src/motionrnn/models/network.py
        - src/motionrnn/models/predictor.py
        - src/motionrnn/models/smoother.py
        - src/motionrnn/models/smoother_task.py
        - src/motionrnn/models/tasks.py
        - src/motionrnn/motion.py
        - src/motionrnn/pipeline/__init__.py
        - src/motionrnn/pipeline/codedeps.py
        - src/motionrnn/pipeline/config.py
        - src/motionrnn/pipeline/settings.py
        - src/motionrnn/pipeline/stages/__init__.py
        - src/motionrnn/pipeline/stages/train.py
        - src/motionrnn/pipeline/tracking.py
        - src/motionrnn/pipeline/training.py
        - src/motionrnn/sections.py
        - src/motionrnn/units.py
        - data/resampled
        - ${item.data}
      params:
        - seed
        - model
        - trainer
        - optim
        - ${item.section}
        - ${item.dataset}
        - ${item.param_a}
        - ${item.param_b}
        - paths
      outs:
        - models/${key}:
            persist: true   # an interrupted run resumes from its last checkpoint
      metrics:
        - reports/train/${key}.json:
            cache: false

  train_predictors:
    cmd: >-
      python -m motionrnn.pipeline.stages.train_side_by_side "predictor --name predictor"
      "predictor --name predictor_gru model.cell=gru"
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines/__init__.py
      - src/motionrnn/baselines/kalman.py
      - src/motionrnn/baselines/self_tuning.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/augment.py
      - src/motionrnn/data/datamodules.py
      - src/motionrnn/data/dataset_config.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/windows.py
      - src/motionrnn/errors.py
      - src/motionrnn/geometry
      - src/motionrnn/io
      - src/motionrnn/kernels.py
      - src/motionrnn/models/__init__.py
      - src/motionrnn/models/losses.py
      - src/motionrnn/models/network.py
      - src/motionrnn/models/predictor.py
      - src/motionrnn/models/smoother.py
      - src/motionrnn/models/smoother_task.py
      - src/motionrnn/models/tasks.py
      - src/motionrnn/motion.py
      - src/motionrnn/pipeline/__init__.py
      - src/motionrnn/pipeline/codedeps.py
      - src/motionrnn/pipeline/config.py
      - src/motionrnn/pipeline/settings.py
      - src/motionrnn/pipeline/side_by_side.py
      - src/motionrnn/pipeline/stages/__init__.py
      - src/motionrnn/pipeline/stages/train.py
      - src/motionrnn/pipeline/stages/train_side_by_side.py
      - src/motionrnn/pipeline/tracking.py
      - src/motionrnn/pipeline/training.py
      - src/motionrnn/sections.py
      - src/motionrnn/units.py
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
      - paths
    outs:
      - models/predictor:
          persist: true   # an interrupted run resumes from its last checkpoint
      - models/predictor_gru:
          persist: true
    metrics:
      - reports/train/predictor.json:
          cache: false
      - reports/train/predictor_gru.json:
          cache: false

  # The refiner (`motionrnn smooth --learned`): one network shared by every joint over the
  # self-tuning estimate, trained on every dataset of refiner.datasets pooled, at their own rates;
  # refiner_held_out: the same without refiner.held_out (the rate evaluation's unseen-dataset row).
  train_refiner:
    foreach:
      refiner: {flags: ""}
      refiner_held_out: {flags: --held-out}
    do:
      cmd: python -m motionrnn.pipeline.stages.train_refiner ${item.flags}
      deps:
        - src/motionrnn/__init__.py
        - src/motionrnn/baselines/__init__.py
        - src/motionrnn/baselines/kalman.py
        - src/motionrnn/baselines/self_tuning.py
        - src/motionrnn/data/__init__.py
        - src/motionrnn/data/augment.py
        - src/motionrnn/data/capture.py
        - src/motionrnn/data/datamodules.py
        - src/motionrnn/data/dataset_config.py
        - src/motionrnn/data/noise.py
        - src/motionrnn/data/noise_config.py
        - src/motionrnn/data/refiner_data.py
        - src/motionrnn/data/resample.py
        - src/motionrnn/data/windows.py
        - src/motionrnn/errors.py
        - src/motionrnn/evaluation/__init__.py
        - src/motionrnn/evaluation/metrics.py
        - src/motionrnn/evaluation/refiner_calibration.py
        - src/motionrnn/faults.py
        - src/motionrnn/geometry
        - src/motionrnn/io
        - src/motionrnn/kernels.py
        - src/motionrnn/models/__init__.py
        - src/motionrnn/models/losses.py
        - src/motionrnn/models/network.py
        - src/motionrnn/models/predictor.py
        - src/motionrnn/models/refiner.py
        - src/motionrnn/models/refiner_task.py
        - src/motionrnn/models/smoother.py
        - src/motionrnn/models/smoother_task.py
        - src/motionrnn/models/tasks.py
        - src/motionrnn/motion.py
        - src/motionrnn/pipeline/__init__.py
        - src/motionrnn/pipeline/codedeps.py
        - src/motionrnn/pipeline/config.py
        - src/motionrnn/pipeline/refiner_training.py
        - src/motionrnn/pipeline/settings.py
        - src/motionrnn/pipeline/stages/__init__.py
        - src/motionrnn/pipeline/stages/train_refiner.py
        - src/motionrnn/pipeline/tracking.py
        - src/motionrnn/pipeline/training.py
        - src/motionrnn/sections.py
        - src/motionrnn/units.py
        - data/ingested
        - data/splits
      params:
        - seed
        - trainer
        - optim.lr_decay
        - optim.grad_clip
        - refiner
        - noise
        - dataset
        - prediction_dataset
        - extra_datasets
        - paths
      outs:
        - models/${key}:
            persist: true   # an interrupted run resumes from its last checkpoint
      metrics:
        - reports/train/${key}.json:
            cache: false

  evaluate_predictor:
    cmd: python -m motionrnn.pipeline.stages.evaluate_predictor
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/dataset_config.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/errors.py
      - src/motionrnn/evaluation/__init__.py
      - src/motionrnn/evaluation/h36m_protocol.py
      - src/motionrnn/evaluation/prediction.py
      - src/motionrnn/evaluation/prediction_report.py
      - src/motionrnn/geometry
      - src/motionrnn/io/__init__.py
      - src/motionrnn/io/asfamc.py
      - src/motionrnn/io/bvh.py
      - src/motionrnn/io/files.py
      - src/motionrnn/io/h36m.py
      - src/motionrnn/io/readers.py
      - src/motionrnn/io/store.py
      - src/motionrnn/kernels.py
      - src/motionrnn/markdown.py
      - src/motionrnn/models/__init__.py
      - src/motionrnn/models/losses.py
      - src/motionrnn/models/network.py
      - src/motionrnn/models/predictor.py
      - src/motionrnn/models/tasks.py
      - src/motionrnn/motion.py
      - src/motionrnn/pipeline/__init__.py
      - src/motionrnn/pipeline/config.py
      - src/motionrnn/pipeline/evaluate_prediction.py
      - src/motionrnn/pipeline/settings.py
      - src/motionrnn/pipeline/stages/__init__.py
      - src/motionrnn/pipeline/stages/evaluate_predictor.py
      - src/motionrnn/pipeline/tracking.py
      - src/motionrnn/sections.py
      - src/motionrnn/units.py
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
      - paths.resampled
      - paths.models
      - paths.reports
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
    cmd: python -m motionrnn.pipeline.stages.evaluate_smoother
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines
      - src/motionrnn/checkpoints.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/dataset_config.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/resample.py
      - src/motionrnn/errors.py
      - src/motionrnn/evaluation/__init__.py
      - src/motionrnn/evaluation/metrics.py
      - src/motionrnn/evaluation/smoothing.py
      - src/motionrnn/evaluation/statistics.py
      - src/motionrnn/faults.py
      - src/motionrnn/geometry
      - src/motionrnn/inference.py
      - src/motionrnn/io
      - src/motionrnn/kernels.py
      - src/motionrnn/learned.py
      - src/motionrnn/markdown.py
      - src/motionrnn/models/__init__.py
      - src/motionrnn/models/losses.py
      - src/motionrnn/models/network.py
      - src/motionrnn/models/predictor.py
      - src/motionrnn/models/smoother.py
      - src/motionrnn/models/smoother_task.py
      - src/motionrnn/models/streaming.py
      - src/motionrnn/models/tasks.py
      - src/motionrnn/motion.py
      - src/motionrnn/pipeline/__init__.py
      - src/motionrnn/pipeline/config.py
      - src/motionrnn/pipeline/evaluate_smoothing.py
      - src/motionrnn/pipeline/settings.py
      - src/motionrnn/pipeline/stages/__init__.py
      - src/motionrnn/pipeline/stages/evaluate_smoother.py
      - src/motionrnn/pipeline/tracking.py
      - src/motionrnn/render.py
      - src/motionrnn/sections.py
      - src/motionrnn/sync.py
      - src/motionrnn/units.py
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
      - paths.resampled
      - paths.noisy
      - paths.models
      - paths.reports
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
      - reports/smoothing/parameters.json:
          cache: false
    plots:
      - reports/smoothing/per_motion_l1.png:
          cache: false
      - reports/smoothing/l1_distribution.png:
          cache: false
      - reports/smoothing/frames.png:
          cache: false

  # Smoothing at the files' own rates: `motionrnn smooth`'s default (the self-tuning smoother)
  # against the tuned three-line filter, the fixed-parameter RTS smoother and the learned one.
  evaluate_rates:
    cmd: python -m motionrnn.pipeline.stages.evaluate_rates
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines
      - src/motionrnn/checkpoints.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/capture.py
      - src/motionrnn/data/dataset_config.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/resample.py
      - src/motionrnn/errors.py
      - src/motionrnn/evaluation/__init__.py
      - src/motionrnn/evaluation/metrics.py
      - src/motionrnn/evaluation/rates.py
      - src/motionrnn/evaluation/smoothing.py
      - src/motionrnn/evaluation/statistics.py
      - src/motionrnn/faults.py
      - src/motionrnn/geometry
      - src/motionrnn/inference.py
      - src/motionrnn/io
      - src/motionrnn/kernels.py
      - src/motionrnn/learned.py
      - src/motionrnn/markdown.py
      - src/motionrnn/models
      - src/motionrnn/motion.py
      - src/motionrnn/pipeline/__init__.py
      - src/motionrnn/pipeline/config.py
      - src/motionrnn/pipeline/evaluate_rates.py
      - src/motionrnn/pipeline/settings.py
      - src/motionrnn/pipeline/stages/__init__.py
      - src/motionrnn/pipeline/stages/evaluate_rates.py
      - src/motionrnn/refining.py
      - src/motionrnn/render.py
      - src/motionrnn/sections.py
      - src/motionrnn/sync.py
      - src/motionrnn/units.py
      - data/ingested
      - data/splits
      - models/smoother
      - models/refiner
      - models/refiner_held_out
      - reports/smoothing/parameters.json
    params:
      - seed
      - noise
      - evaluation.rates
      - evaluation.realistic_noise
      - dataset
      - prediction_dataset
      - extra_datasets
      - refiner.held_out
      - model.cell
      - paths.ingested
      - paths.splits
      - paths.models
      - paths.reports
    metrics:
      - reports/smoothing_rates/metrics.json:
          cache: false
    outs:
      - reports/smoothing_rates/table.md:
          cache: false
      - reports/smoothing_rates/per_motion.csv:
          cache: false
    plots:
      - reports/smoothing_rates/rate_sweep.png:
          cache: false

  # The standard smoother ablation (conf/sweep/noise_cell.yaml: noise level x LSTM/GRU), run by
  # the experiment app, which composes conf/experiment.yaml itself: `dvc exp run -S` reaches it
  # through the `ablation` params only. Jobs and their runs: multirun/noise_cell/, MLflow.
  ablation_noise_cell:
    cmd: >-
      python -m motionrnn.pipeline.experiment -m +sweep=noise_cell trainer=${ablation.trainer} evaluation.classical=false
      noise_level=${ablation.noise_levels}
      hydra/launcher=parallel hydra.launcher.n_jobs=${ablation.n_jobs} hydra.sweep.dir=multirun/noise_cell
      && python -m motionrnn.pipeline.stages.ablation --sweep noise_cell
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines
      - src/motionrnn/checkpoints.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/augment.py
      - src/motionrnn/data/datamodules.py
      - src/motionrnn/data/dataset_config.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/noisy_splits.py
      - src/motionrnn/data/resample.py
      - src/motionrnn/data/splits.py
      - src/motionrnn/data/windows.py
      - src/motionrnn/errors.py
      - src/motionrnn/evaluation/__init__.py
      - src/motionrnn/evaluation/h36m_protocol.py
      - src/motionrnn/evaluation/metrics.py
      - src/motionrnn/evaluation/prediction.py
      - src/motionrnn/evaluation/prediction_report.py
      - src/motionrnn/evaluation/smoothing.py
      - src/motionrnn/evaluation/statistics.py
      - src/motionrnn/faults.py
      - src/motionrnn/geometry
      - src/motionrnn/inference.py
      - src/motionrnn/io
      - src/motionrnn/kernels.py
      - src/motionrnn/learned.py
      - src/motionrnn/markdown.py
      - src/motionrnn/models/__init__.py
      - src/motionrnn/models/losses.py
      - src/motionrnn/models/network.py
      - src/motionrnn/models/predictor.py
      - src/motionrnn/models/smoother.py
      - src/motionrnn/models/smoother_task.py
      - src/motionrnn/models/streaming.py
      - src/motionrnn/models/tasks.py
      - src/motionrnn/motion.py
      - src/motionrnn/pipeline/__init__.py
      - src/motionrnn/pipeline/ablation.py
      - src/motionrnn/pipeline/codedeps.py
      - src/motionrnn/pipeline/config.py
      - src/motionrnn/pipeline/evaluate_prediction.py
      - src/motionrnn/pipeline/evaluate_smoothing.py
      - src/motionrnn/pipeline/experiment.py
      - src/motionrnn/pipeline/settings.py
      - src/motionrnn/pipeline/stages/__init__.py
      - src/motionrnn/pipeline/stages/ablation.py
      - src/motionrnn/pipeline/sweeps.py
      - src/motionrnn/pipeline/tracking.py
      - src/motionrnn/pipeline/training.py
      - src/motionrnn/render.py
      - src/motionrnn/sections.py
      - src/motionrnn/sync.py
      - src/motionrnn/units.py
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

  # reports/README.md: the index of the current results (headline tables, costs, where each report is)
  report_index:
    cmd: python -m motionrnn.pipeline.stages.report_index
    deps:
      - src/motionrnn/__init__.py
      - src/motionrnn/baselines/__init__.py
      - src/motionrnn/baselines/filters.py
      - src/motionrnn/baselines/kalman.py
      - src/motionrnn/data/__init__.py
      - src/motionrnn/data/dataset_config.py
      - src/motionrnn/data/noise.py
      - src/motionrnn/data/noise_config.py
      - src/motionrnn/data/resample.py
      - src/motionrnn/errors.py
      - src/motionrnn/evaluation/__init__.py
      - src/motionrnn/evaluation/metrics.py
      - src/motionrnn/evaluation/smoothing.py
      - src/motionrnn/geometry/__init__.py
      - src/motionrnn/geometry/kinematics.py
      - src/motionrnn/geometry/quaternion.py
      - src/motionrnn/io
      - src/motionrnn/kernels.py
      - src/motionrnn/markdown.py
      - src/motionrnn/motion.py
      - src/motionrnn/pipeline/__init__.py
      - src/motionrnn/pipeline/config.py
      - src/motionrnn/pipeline/results_index.py
      - src/motionrnn/pipeline/settings.py
      - src/motionrnn/pipeline/stages/__init__.py
      - src/motionrnn/pipeline/stages/report_index.py
      - src/motionrnn/render.py
      - src/motionrnn/sections.py
      - src/motionrnn/units.py
      - reports/prediction/table.md
      - reports/smoothing/metrics.json
      - reports/smoothing/metrics_realistic.json
      - reports/smoothing_rates/metrics.json
      - reports/train
    params:
      - paths.reports
    outs:
      - reports/README.md:
          cache: false
