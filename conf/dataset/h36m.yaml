# Human3.6M, exponential-map release (Martinez et al. 2017): S{subject}/{action}_{1,2}.txt[.gz].
name: h36m
format: h36m_expmap
root: ${paths.raw}/h36m
subjects: [S1, S5, S6, S7, S8, S9, S11]
actions: [directions, discussion, eating, greeting, phoning, posing, purchases, sitting,
          sittingdown, smoking, takingphoto, waiting, walking, walkingdog, walkingtogether]
subsequences: [1, 2]
joints: all          # the predictor sees all 32 joints, as in QuaterNet
split:                 # the standard protocol: S5 test, S11 validation, the rest train
  by: subject
  validation: [S11]
  test: [S5]
unit_mm: 1.0        # millimetres per length unit of the files: offsets are in mm
on_bad_file: fail    # or skip: list unreadable files in the summary and go on
min_frames: null      # shortest motion kept (frames at resample.fps); null: resample.min_frames
