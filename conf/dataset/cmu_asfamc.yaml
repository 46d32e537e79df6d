# CMU trials as original ASF/AMC files: {subject}_{trial}.amc beside {subject}.asf. Point `root`
# at a full CMU release to train on all of it. AMC files carry no frame rate: it comes from the
# index's framerate column, else from `fps`.
name: cmu_asfamc
format: asfamc
root: ${paths.raw}/cmu/asfamc
pattern: "*.amc"
skeleton_pattern: "{subject}.asf"
fps: 120
index: ${paths.raw}/cmu/cmu_index.csv
joints: [root,
         lfemur, ltibia, lfoot, ltoes,
         rfemur, rtibia, rfoot, rtoes,
         lowerback, upperback, thorax, lowerneck, upperneck, head,
         lclavicle, lhumerus, lradius, lwrist,
         rclavicle, rhumerus, rradius, rwrist]
split:                 # the paper's split; needs at least 3 motions
  by: fraction
  train: 0.9
  validation: 0.05
  test: 0.05
unit_mm: 56.444        # millimetres per length unit of the files: CMU lengths are inches / 0.45 (25.4 mm / 0.45)
on_bad_file: fail
min_frames: null      # shortest motion kept (frames at resample.fps); null: resample.min_frames
