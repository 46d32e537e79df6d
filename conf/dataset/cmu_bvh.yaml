# CMU trials in the common 31-joint BVH conversion (root Hips, 120 fps). The static hip joints
# LHipJoint/RHipJoint and the finger and thumb bones are dropped.
name: cmu_bvh
format: bvh
root: ${paths.raw}/cmu/bvh
pattern: "*.bvh"
index: ${paths.raw}/cmu/cmu_index.csv
joints: [Hips,
         LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase,
         RightUpLeg, RightLeg, RightFoot, RightToeBase,
         LowerBack, Spine, Spine1, Neck, Neck1, Head,
         LeftShoulder, LeftArm, LeftForeArm, LeftHand,
         RightShoulder, RightArm, RightForeArm, RightHand]
split:                 # the paper's split; needs at least 3 motions
  by: fraction
  train: 0.9
  validation: 0.05
  test: 0.05
unit_mm: 56.444        # millimetres per length unit of the files: CMU lengths are inches / 0.45 (25.4 mm / 0.45)
on_bad_file: fail
min_frames: null      # shortest motion kept (frames at resample.fps); null: resample.min_frames
