# Every knob of the pipeline. Validated on load by pipeline/config.py: an unknown key or a bad
# value is an error naming the key. Units are in the key names (mm, deg, px, grey levels).

camera:                      # one pinhole model for both cameras of the parallel stereo rig
  width_px: 128
  height_px: 128
  focal_length_px: 150.0     # 46° horizontal field of view
  stereo_baseline_mm: 100.0  # the paper's ~10 cm

sensor:                      # what makes a rendered image look like a camera's
  noise_std_grey: 2.0        # additive read noise per pixel
  gain_std: 0.02             # per-capture lighting gain (relative)
  offset_std_grey: 2.0       # per-capture lighting offset

robot:
  backend: sim               # or a backend registered in the `pipeline.robots` entry points
  options: {}                # passed to a plugin backend's factory
  repeatability_mm: 0.02     # per-axis std of the executed pose about the commanded one
  repeatability_deg: 0.005

scenes:
  points4:                   # paper section 2: four dots, a 100 mm square 750 mm away
    kind: points4
    distance_mm: 750.0
    side_mm: 100.0
    depth_offset_mm: 100.0   # one dot moved back off the plane (the paper's disambiguation)
    planar: false
    dot_radius_mm: 10.0
    background_grey: 30.0
    dot_grey: 220.0

datasets:                    # acquire@<dataset> → recordings/acquire/<dataset>.mcap
  points4:
    scene: points4
    seed: 1
    train: 1000              # section 2.2: 1000 training and 250 test poses
    test: 250
    translation_mm: 50.0     # ±50 mm on each axis
    rotation_deg: 3.0        # ±3° about each axis
    rotation_center_mm: 750.0
    descriptors: [points]

imports: {}                  # import@<name>: a ROS 2 MCAP recorded elsewhere → recordings/acquire/<name>.mcap
# e.g. (README, "Importing a ROS 2 recording"; every key in pipeline/config.py, ImportConfig):
#  lab_points4:
#    path: recordings/external/lab_points4      # an .mcap file or a rosbag2 directory
#    topics: {left: /stereo/left/image_raw, right: /stereo/right/image_raw, pose: /tool_pose}
#    rotation_center_mm: 750.0
#    descriptors: [points]

descriptors:
  points:
    source: image            # image: blob centroids; projection: the exact projections
    min_area_px: 2
    window_px: 4

models:                      # train@<model> → data/models/<model>.*
  points4_points:
    dataset: points4
    descriptor: points
    cameras: [left]          # 8 inputs
    hidden: [30]
    activation: tanh
    optimizer: lbfgs         # full-batch L-BFGS; adam and sgd use batch_size
    learning_rate: 1.0
    epochs: 300              # L-BFGS: 20 iterations an epoch
    batch_size: 64
    validation_fraction: 0.1
    seed: 2

experiments:                 # evaluate@<experiment> → data/trials, data/metrics/evaluate
  table1:
    model: points4_points
    scene: points4
    paper_table: table1
    ratios: [1, 2, 3]        # initial poses within 1, 2, 3 × the training ranges
    trials: 100
    seed: 3
    servo:
      gain: 1.0
      max_moves: 50
      stop_rule: mean_offset_change
      stop_threshold: 0.001  # px: the paper's rule
