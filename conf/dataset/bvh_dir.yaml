# Your own BVH recordings: every file matching `pattern` in `root`, all on one skeleton, at any
# frame rate. Select it with `dataset=bvh_dir dataset.root=/path/to/folder`.
name: bvh_dir
format: bvh
root: ???            # your folder: required (dataset.root=/path/to/folder)
pattern: "*.bvh"
# `auto`: every joint (of all files) that turns more than `static_joint_degrees` (default 1) from
# its first frame in some motion, and their common ancestor; static joints fold into their
# parents (exactly). Or a list of names.
joints: auto
split:                 # needs at least 3 motions; seed fixes the split independently of `seed`
  by: fraction
  train: 0.8
  validation: 0.1
  test: 0.1
  seed: 0
unit_mm: auto          # millimetres per length unit of the files (cm: 10, inches: 25.4, m: 1000); auto: told
                       # from the skeleton (a person is 1-2.5 m across at rest), centimetres if it looks human in no unit
on_bad_file: skip      # unreadable files are listed in reports/data/summary.json
min_frames: 2          # shortest motion kept (frames at resample.fps, over resample.min_frames: 60):
                       # 2 drops no take of 10 frames or more at any rate up to 120 fps (10 frames at
                       # 120 fps are 2 at 25 fps). Takes shorter than smoother.window train on one
                       # padded window each; every dropped file is listed in reports/data/summary.json
