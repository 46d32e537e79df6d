seed: 2
paths:
  raw: data/raw
  ingested: data/ingested
  resampled: data/resampled
  splits: data/splits
  noisy: data/noisy
  models: models
  reports: reports
  paper_table3: conf/reported/table3.csv
  test_root: ${oc.select:dataset.test_root,${dataset.root}}
pipeline:
  predictor: true
resample:
  fps: 25
  min_frames: 60
optim:
  lr: 0.001
  lr_decay: 0.9995
  grad_clip: 0.1
  batch_size: 64
predictor:
  observed: 50
  predicted: 10
  velocity: true
  loss_on_observed: true
  mirror: 0.0
  teacher_forcing:
    start: 1.0
    decay: 0.9975
smoother:
  window: 30
  fusion: gate
  taps:
  - -2
  - -1
  - 0
  - 1
  - 2
  base: self_tuning
  base_params:
  - q: 10.0
    r: 0.02
    gate: 5.0
    norm_tolerance: 0.2
  - q: 100.0
    r: 0.02
    gate: 5.0
    norm_tolerance: 0.2
  - q: 10.0
    r: 0.005
    gate: 3.0
    norm_tolerance: 0.2
  features: true
  loss: sign_invariant
  position_weight: 1.0
  acceleration_weight: 1.0
  bidirectional: true
  augment:
    mirror: 0.5
    speed:
    - 0.8
    - 1.25
    heading: true
  use_masks: auto
  fresh_noise: true
  training_mix:
  - weight: 0.35
  - weight: 0.15
    renormalize: true
  - weight: 0.3
    renormalize: true
    burst_mean_length: 5.0
    ar_coefficient: 0.8
    dropped_frame_p: 0.02
    dead_view_fraction: 0.1
  - weight: 0.1
    dead_view_fraction: 1.0
    dead_view_mode: noise
  - weight: 0.1
    dead_view_fraction: 1.0
    dead_view_mode: missing
  hidden_size: null
  online:
    bidirectional: false
    base: kalman_forward
    taps:
    - 0
    - -1
    hidden_size: 128
refiner:
  max_steps: 1000
  datasets:
  - ${dataset.name}
  - ${prediction_dataset.name}
  - cmu_asfamc
  rates:
  - 24
  - 25
  - 30
  - 60
  - 120
  max_frames: 30000
  validation_frames: 8000
  training_mix:
  - weight: 0.5
  - weight: 0.5
    burst_mean_length: 5.0
    ar_coefficient: 0.8
    dropped_frame_p: 0.02
    dead_view_fraction: 0.1
  window: 64
  hidden: 48
  kernel: 3
  dilations:
  - 1
  - 2
  - 4
  - 8
  context: none
  acceleration_weight: 300.0
  batch_size: 512
  lr: 0.003
  scales:
  - 0.25
  - 0.5
  - 0.75
  - 1.0
  held_out: ${prediction_dataset.name}
evaluation:
  classical: true
  tuning:
    max_frames: 20000
    grid: full
  rates:
    fps:
    - 24
    - 30
    - 60
    - 120
    datasets:
    - cmu_bvh
    - h36m
    max_frames: 20000
    chunk_seconds: 4
  predictors:
  - predictor
  - predictor_gru
  compare_with:
  - Our model
  - QuaterNet
  realistic_noise:
    bias_mean: 0.005
    bias_std: 0.002
    imprecision_mean: 0.005
    imprecision_std: 0.002
    lost_mean: 1.0
    lost_std: 0.01
    p: 0.01
    lost_granularity: joint
    renormalize: true
    burst_mean_length: 5.0
    ar_coefficient: 0.8
    dead_view_fraction: 0.1
    dead_view_mode: noise
    dropped_frame_p: 0.02
mlflow:
  tracking_uri: sqlite:///mlflow.db
  artifact_location: mlartifacts
  sweep_experiment: ablation
ablation:
  trainer: sweep
  n_jobs: 2
  noise_levels: 0.25,0.5,1,2,4
dataset:
  name: cmu_iclone
  format: bvh
  root: ${paths.raw}/cmu/iclone
  pattern: '*.bvh'
  index: ${paths.raw}/cmu/cmu_index.csv
  joints:
  - CC_Base_Hip
  - CC_Base_L_Thigh
  - CC_Base_L_Calf
  - CC_Base_L_Foot
  - CC_Base_L_ToeBase
  - CC_Base_R_Thigh
  - CC_Base_R_Calf
  - CC_Base_R_Foot
  - CC_Base_R_ToeBase
  - CC_Base_Waist
  - CC_Base_Spine01
  - CC_Base_Spine02
  - CC_Base_NeckTwist01
  - CC_Base_NeckTwist02
  - CC_Base_Head
  - CC_Base_L_Clavicle
  - CC_Base_L_Upperarm
  - CC_Base_L_Forearm
  - CC_Base_L_Hand
  - CC_Base_R_Clavicle
  - CC_Base_R_Upperarm
  - CC_Base_R_Forearm
  - CC_Base_R_Hand
  split:
    by: subject
    test:
    - '6'
    validation:
    - '1'
    - '3'
  unit_mm: 10.0
  on_bad_file: fail
  min_frames: null
prediction_dataset:
  name: h36m
  format: h36m_expmap
  root: ${paths.raw}/h36m
  subjects:
  - S1
  - S5
  - S6
  - S7
  - S8
  - S9
  - S11
  actions:
  - directions
  - discussion
  - eating
  - greeting
  - phoning
  - posing
  - purchases
  - sitting
  - sittingdown
  - smoking
  - takingphoto
  - waiting
  - walking
  - walkingdog
  - walkingtogether
  subsequences:
  - 1
  - 2
  joints: all
  split:
    by: subject
    validation:
    - S11
    test:
    - S5
  unit_mm: 1.0
  on_bad_file: fail
  min_frames: null
extra_datasets:
  cmu_bvh:
    name: cmu_bvh
    format: bvh
    root: ${paths.raw}/cmu/bvh
    pattern: '*.bvh'
    index: ${paths.raw}/cmu/cmu_index.csv
    joints:
    - Hips
    - LeftUpLeg
    - LeftLeg
    - LeftFoot
    - LeftToeBase
    - RightUpLeg
    - RightLeg
    - RightFoot
    - RightToeBase
    - LowerBack
    - Spine
    - Spine1
    - Neck
    - Neck1
    - Head
    - LeftShoulder
    - LeftArm
    - LeftForeArm
    - LeftHand
    - RightShoulder
    - RightArm
    - RightForeArm
    - RightHand
    split:
      by: fraction
      train: 0.9
      validation: 0.05
      test: 0.05
    unit_mm: 56.444
    on_bad_file: fail
    min_frames: null
  cmu_asfamc:
    name: cmu_asfamc
    format: asfamc
    root: ${paths.raw}/cmu/asfamc
    pattern: '*.amc'
    skeleton_pattern: '{subject}.asf'
    fps: 120
    index: ${paths.raw}/cmu/cmu_index.csv
    joints:
    - root
    - lfemur
    - ltibia
    - lfoot
    - ltoes
    - rfemur
    - rtibia
    - rfoot
    - rtoes
    - lowerback
    - upperback
    - thorax
    - lowerneck
    - upperneck
    - head
    - lclavicle
    - lhumerus
    - lradius
    - lwrist
    - rclavicle
    - rhumerus
    - rradius
    - rwrist
    split:
      by: fraction
      train: 0.9
      validation: 0.05
      test: 0.05
    unit_mm: 56.444
    on_bad_file: fail
    min_frames: null
noise:
  bias_mean: 0.005
  bias_std: 0.002
  imprecision_mean: 0.005
  imprecision_std: 0.002
  lost_mean: 1.0
  lost_std: 0.01
  p: 0.01
  lost_granularity: joint
  renormalize: false
  burst_mean_length: 1.0
  ar_coefficient: 0.0
  dead_view_fraction: 0.0
  dead_view_mode: noise
  dropped_frame_p: 0.0
model:
  cell: lstm
  hidden_size: 256
  num_layers: 2
trainer:
  smoother_max_steps: 1500
  accelerator: cpu
  devices: 1
  strategy: auto
  num_workers: 0
  deterministic: true
  progress_bar: auto
  progress_every_s: 60
  snapshot_every_n_steps: 2000
  profile: long
  max_steps: 12000
  max_minutes: null
  steps_per_epoch: 3
  val_every_n_epochs: 34
  val_stride: 20
  early_stopping_patience: 50
  threads: 1
  log_every_n_steps: 10
task: predictor
experiment:
  name: predictor_long
