# CMU trials retargeted to the Character Creator skeleton (60 fps BVH). Twist, share, finger,
# toe-digit and facial bones are dropped; the static CC_Base_Pelvis and, where present, the
# scene root RL_BoneRoot are folded into their kept children.
name: cmu_iclone
format: bvh
root: ${paths.raw}/cmu/iclone
pattern: "*.bvh"
index: ${paths.raw}/cmu/cmu_index.csv   # descriptions per subject and trial (optional)
joints: [CC_Base_Hip,
         CC_Base_L_Thigh, CC_Base_L_Calf, CC_Base_L_Foot, CC_Base_L_ToeBase,
         CC_Base_R_Thigh, CC_Base_R_Calf, CC_Base_R_Foot, CC_Base_R_ToeBase,
         CC_Base_Waist, CC_Base_Spine01, CC_Base_Spine02, CC_Base_NeckTwist01, CC_Base_NeckTwist02, CC_Base_Head,
         CC_Base_L_Clavicle, CC_Base_L_Upperarm, CC_Base_L_Forearm, CC_Base_L_Hand,
         CC_Base_R_Clavicle, CC_Base_R_Upperarm, CC_Base_R_Forearm, CC_Base_R_Hand]
split:                 # by performer, as S5 for Human3.6M: subject 6 (14 motions) is never trained on
  by: subject
  test: ["6"]
  validation: ["1", "3"]
# The random split of earlier reports: split: {by: fraction, train: 0.7, validation: 0.1, test: 0.2}
unit_mm: 10.0        # millimetres per length unit of the files: Character Creator lengths are in cm
on_bad_file: fail
min_frames: null      # shortest motion kept (frames at resample.fps); null: resample.min_frames
