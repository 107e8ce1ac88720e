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
  valve:                     # sections 3–4: a dark water valve on a back-lit table
    kind: valve
    distance_mm: 550.0       # table surface; the reference pose is 550 mm above it
    scale: 1.0               # one edit resizes the whole valve (all dimensions below)
    yaw_deg: 0.0
    body_diameter_mm: 70.0
    pipe_diameter_mm: 36.0
    pipe_length_mm: 230.0
    pipe_height_mm: 40.0
    nut_diameter_mm: 54.0
    nut_length_mm: 22.0
    stem_diameter_mm: 16.0
    wheel_height_mm: 140.0
    wheel_diameter_mm: 120.0
    wheel_rim_mm: 10.0
    spokes: 4
    drain_plug: true
    object_grey: 40.0
    table_grey: 225.0
    backlight_falloff: 0.12
    table_seed: 0
    coverage_supersample: 16  # sub-pixel samples a pixel side: edges in 1/16-px steps (4: 4× faster, 1/4-px steps)
  cylinder_head:             # section 4: close-range, coarsely textured 3-D relief
    kind: cylinder_head
    distance_mm: 550.0       # deck face
    yaw_deg: 0.0
    length_mm: 900.0         # larger than the view at every pose: its outer edges stay out
    width_mm: 760.0
    chambers: 4
    chamber_pitch_mm: 100.0
    chamber_diameter_mm: 80.0
    chamber_depth_mm: 22.0
    valve_seat_diameter_mm: 28.0
    bolt_hole_diameter_mm: 14.0
    port_diameter_mm: 20.0
    rib_heights_mm: [16.0, 28.0, 40.0]
    surface_grey: 135.0
    background_grey: 25.0
    texture_seed: 7          # a new seed is a new part nobody tuned for
    texture_contrast: 0.2    # relative std of the cast surface's albedo
    texture_scale_mm: 25.0   # size of its coarse blobs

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
    reference_repeats: 128   # captures about the reference: the fixed point is the reference
    reference_jitter_mm: 2.0  # ± 4 % of the range, in mirrored pairs
    reference_jitter_deg: 0.12
    perturbation: unperturbed  # perturbations.<name> the samples are acquired under
    augment: none            # augmentations.<name>: each train and test sample under a draw of its own (none: the paper's)
  valve:                     # sections 3.3 and 4.5: ±25 mm, ±15° about a point 550 mm ahead
    scene: valve
    seed: 4
    train: 750               # table2 uses the first 500, table3 all 750
    test: 500                # table2 tests on 500, table3 on the first 250
    translation_mm: 25.0
    rotation_deg: 15.0
    rotation_center_mm: 550.0
    descriptors: [fourier, moments, moments_hi, moments_raw]
    reference_repeats: 1024  # captures about the reference: the fixed point is the reference
    reference_jitter_mm: 0.25  # ± 1 % of the range, in mirrored pairs: where valve trials end
    reference_jitter_deg: 0.15
    perturbation: unperturbed  # perturbations.<name> the samples are acquired under
    augment: none
  cylinder_head:
    scene: cylinder_head
    seed: 5
    train: 750
    test: 250
    translation_mm: 25.0
    rotation_deg: 15.0
    rotation_center_mm: 550.0
    descriptors: [moments, moments_hi, moments_raw]
    reference_repeats: 1024  # captures about the reference: the fixed point, and fitted (reference_weight)
    reference_jitter_mm: 1.0  # ± 4 % of the range, in mirrored pairs: where its trials end (1–2 mm out)
    reference_jitter_deg: 0.6
    perturbation: unperturbed  # perturbations.<name> the samples are acquired under
    augment: none
  cylinder_head_fine:        # section 5.1: the fine network's data, 20 % of the moments' range
    scene: cylinder_head
    seed: 13
    train: 750
    test: 250
    translation_mm: 5.0
    rotation_deg: 3.0
    rotation_center_mm: 550.0
    descriptors: [correlation]
    reference_repeats: 128   # captures about the reference: the fixed point is the reference
    reference_jitter_mm: 0.1  # ± 2 % of the range, in mirrored pairs
    reference_jitter_deg: 0.06
    perturbation: unperturbed  # perturbations.<name> the samples are acquired under
    augment: none
  cylinder_head_fine_moments:  # the cylinder head's refined network: cylinder_head_fine's poses (its seed),
    scene: cylinder_head       # and 1 024 captures about the reference, fitted, where its trials end
    seed: 13
    train: 750
    test: 250
    translation_mm: 5.0
    rotation_deg: 3.0
    rotation_center_mm: 550.0
    descriptors: [moments_hi]
    reference_repeats: 1024  # captures about the reference: the fixed point, and fitted (reference_weight)
    reference_jitter_mm: 0.5  # ± 10 % of the range, in mirrored pairs: where its trials end (0.1–0.3 mm out)
    reference_jitter_deg: 0.3
    perturbation: unperturbed
    augment: none
  valve_fine:                # sections 4.8 and 6: the refined networks' data, ±5 mm, ±3° (1/5 of the range)
    scene: valve
    seed: 15
    train: 750
    test: 250
    translation_mm: 5.0
    rotation_deg: 3.0
    rotation_center_mm: 550.0
    descriptors: [fourier, moments]
    reference_repeats: 128
    reference_jitter_mm: 0.1   # ± 2 % of the range
    reference_jitter_deg: 0.06
    perturbation: unperturbed  # perturbations.<name> the samples are acquired under
    augment: none

  valve_robust:              # issue 29: the valve's samples each under a perturbation drawn for it (augmentations.robust_valve)
    scene: valve
    seed: 41
    train: 3000
    test: 500
    translation_mm: 25.0
    rotation_deg: 15.0
    rotation_center_mm: 550.0
    descriptors: [moments]
    reference_repeats: 256   # captures about the reference, clean: the networks' error there, the windows' places
    reference_jitter_mm: 0.25
    reference_jitter_deg: 0.15
    perturbation: unperturbed  # the reference and its captures
    augment: robust_valve
  cylinder_head_robust:      # and the cylinder head's
    scene: cylinder_head
    seed: 42
    train: 3000
    test: 500
    translation_mm: 25.0
    rotation_deg: 15.0
    rotation_center_mm: 550.0
    descriptors: [moments]
    reference_repeats: 256
    reference_jitter_mm: 0.1
    reference_jitter_deg: 0.06
    perturbation: unperturbed
    augment: robust_cylinder_head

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
  fourier:
    harmonics: 16            # D-16 … D16: 66 reals a camera
    samples: 512             # equidistant contour points
    block_px: 63             # adaptive threshold neighbourhood
    offset_grey: 10.0
    min_area_px: 30
    upsample: 1              # k: trace a bilinear k× enlargement (the pixels contour to 1/k px)
    contour: isoline         # isoline: interpolated where the image crosses the threshold; pixels: the boundary pixels (the paper)
  moments:                   # every moments variant
    noise_floor: 3.0         # × median gradient subtracted first (0 = the paper, literally)
  correlation:               # section 5: four windows found again by normalised correlation
    window_px: 16            # reference windows, 16 × 16 as in the paper
    search_px: 32            # searched in 32 × 32 areas
    grid_step_px: 4          # candidate windows every 4 px
    min_texture_grey: 4.0    # a window's grey-level std, at least
    min_correlation: 0.5     # a weaker best match is a lost window

perturbations:               # the simulator's perturbations (pipeline/perturbations), each component with its own seed,
                             # named by datasets.<d>.perturbation (acquisition) and experiments.<e>.perturbation (trials)
  unperturbed:               # the default: none
    occluder: null
    defects: null
    lighting: null
    start: null
  occluded:                  # an opaque plate covering a share of the object's image (the occlusion sweeps edit fraction)
    occluder:
      seed: 31               # where it stands: on the ray of a random pixel of the object's image
      fraction: 0.3          # of the object's image (left camera, reference pose)
      shape: disc
      distance_mm: 300.0     # from the reference pose: in front of every scene
      grey: 90.0
      motion: fixed          # entering: slides into view; leaving: slides out of view
      move_start_s: 1.0      # entering, leaving: when it starts to move (robot clock: a move 0.5 s, a capture 0.04 s)
      move_duration_s: 2.0   # and how long it takes
    defects: null
    lighting: null
    start: null
  occluder_entering:         # the same plate, sliding into view during each trial
    occluder:
      seed: 31
      fraction: 0.3
      shape: disc
      distance_mm: 300.0
      grey: 90.0
      motion: entering
      move_start_s: 1.0
      move_duration_s: 2.0
    defects: null
    lighting: null
    start: null
  occluded_leaving:          # half the object hidden at the start, the plate gone after a few moves (§6's claim)
    occluder:
      seed: 31
      fraction: 0.5
      shape: disc
      distance_mm: 300.0
      grey: 90.0
      motion: leaving
      move_start_s: 1.0      # in place for the start and the first move's image, gone from 3 s (move 5)
      move_duration_s: 2.0
    defects: null
    lighting: null
    start: null
  occluded_dot:              # points4: a plate over one dot (the smallest covering a quarter of the dots' pixels)
    occluder:
      seed: 32
      fraction: 0.25
      shape: disc
      distance_mm: 300.0
      grey: 30.0             # as dark as the background
      motion: fixed
      move_start_s: 1.0
      move_duration_s: 2.0
    defects: null
    lighting: null
    start: null
  defects_valve:             # a valve with every flaw it can have
    occluder: null
    defects:
      seed: 33
      items: [missing_spoke, scratch, chipped_rim, stain]
      scratch_length_mm: 40.0
      scratch_width_mm: 3.0
      chip_mm: 30.0          # of the hand wheel's rim
      stain_diameter_mm: 60.0
      stain_contrast: 0.4
    lighting: null
    start: null
  defects_cylinder_head:     # a cylinder head with every flaw it can have
    occluder: null
    defects:
      seed: 34
      items: [missing_bolt_hole, scratch, chipped_rim, stain]
      scratch_length_mm: 60.0
      scratch_width_mm: 3.0
      chip_mm: 10.0          # off a rib's corner
      stain_diameter_mm: 60.0
      stain_contrast: 0.4
    lighting: null
    start: null
  light_train:               # a directional light for acquiring training data ...
    occluder: null
    defects: null
    lighting:
      seed: 35
      azimuth_deg: 30.0
      elevation_deg: 45.0
      ambient: 0.4
      diffuse: 0.9
      jitter_deg: 0.0
    start: null
  light_moved:               # ... and the same light moved for the trials
    occluder: null
    defects: null
    lighting:
      seed: 36
      azimuth_deg: 150.0
      elevation_deg: 35.0
      ambient: 0.4
      diffuse: 0.9
      jitter_deg: 0.0
    start: null
  start_outside:             # start poses with part of the object outside the image
    occluder: null
    defects: null
    lighting: null
    start:
      seed: 37
      outside_fraction: 0.3  # of the object's image in the reference view
  clutter:                   # issue 29: a plate already in the reference image, staying (experiments with reference: scene)
    occluder:
      seed: 51
      fraction: 0.3
      shape: square
      distance_mm: 300.0
      grey: 90.0
      motion: fixed
      move_start_s: 1.0
      move_duration_s: 2.0
    defects: null
    lighting: null
    start: null
  heldout_plate_a:           # issue 29, held out: plates and flaws and a light no entry of section 6 draws,
    occluder:                # run once to check the robust positioners' figures (never tuned on)
      seed: 61
      fraction: 0.3
      shape: square
      distance_mm: 300.0
      grey: 90.0
      motion: fixed
      move_start_s: 1.0
      move_duration_s: 2.0
    defects: null
    lighting: null
    start: null
  heldout_plate_b:
    occluder:
      seed: 62
      fraction: 0.25
      shape: disc
      distance_mm: 310.0
      grey: 80.0
      motion: fixed
      move_start_s: 1.0
      move_duration_s: 2.0
    defects: null
    lighting: null
    start: null
  heldout_plate_c:
    occluder:
      seed: 63
      fraction: 0.35
      shape: square
      distance_mm: 290.0
      grey: 100.0
      motion: fixed
      move_start_s: 1.0
      move_duration_s: 2.0
    defects: null
    lighting: null
    start: null
  heldout_plate_d:           # issue 29, held out again: defined after plate b showed the bias the
    occluder:                # windows' neighbours carry (docs/robustness.md), run once with the fix
      seed: 64
      fraction: 0.2
      shape: disc
      distance_mm: 280.0
      grey: 110.0
      motion: fixed
      move_start_s: 1.0
      move_duration_s: 2.0
    defects: null
    lighting: null
    start: null
  heldout_plate_e:
    occluder:
      seed: 65
      fraction: 0.3
      shape: square
      distance_mm: 320.0
      grey: 70.0
      motion: fixed
      move_start_s: 1.0
      move_duration_s: 2.0
    defects: null
    lighting: null
    start: null
  heldout_defects_valve:
    occluder: null
    defects:
      seed: 71
      items: [missing_spoke, scratch, chipped_rim, stain]
      scratch_length_mm: 40.0
      scratch_width_mm: 3.0
      chip_mm: 30.0
      stain_diameter_mm: 60.0
      stain_contrast: 0.4
    lighting: null
    start: null
  heldout_defects_cylinder_head:
    occluder: null
    defects:
      seed: 72
      items: [missing_bolt_hole, scratch, chipped_rim, stain]
      scratch_length_mm: 60.0
      scratch_width_mm: 3.0
      chip_mm: 10.0
      stain_diameter_mm: 60.0
      stain_contrast: 0.4
    lighting: null
    start: null
  heldout_light:             # another moved light (the training light is light_train's)
    occluder: null
    defects: null
    lighting:
      seed: 73
      azimuth_deg: -60.0
      elevation_deg: 55.0
      ambient: 0.4
      diffuse: 0.9
      jitter_deg: 0.0
    start: null

augmentations:               # randomised perturbations of a dataset's train and test samples, one draw a sample
                             # (datasets.<d>.augment; pipeline/perturbations/augment.py). Spans [[lo, hi], …]
                             # leave out what the entries test: their plates stand 290-310 mm away and are
                             # grey 80-100 (occluded*, clutter, heldout_plate_*), their lights at azimuth 30°,
                             # 150° and -60° (light_train, light_moved, heldout_light); a test checks every
                             # draw against the perturbations the entries name
  none:                      # the default: the paper's data
    seed: 0
    occluder: null
    defects: null
    lighting: null
    start: null
  robust_valve:
    seed: 43
    occluder:
      probability: 0.5
      fraction: [[0.05, 0.6]]
      shapes: [disc, square]
      distance_mm: [[120.0, 270.0], [330.0, 390.0]]  # the valve's nearest surface is 404 mm away
      grey: [[0.0, 65.0], [115.0, 255.0]]
    defects:
      probability: 0.3
      draws: 16
      items: [missing_spoke, scratch, chipped_rim, stain]
      scratch_length_mm: [[10.0, 80.0]]
      scratch_width_mm: [[1.0, 6.0]]
      chip_mm: [[5.0, 50.0]]
      stain_diameter_mm: [[20.0, 120.0]]
      stain_contrast: [[0.1, 0.7]]
    lighting:
      probability: 0.3
      azimuth_deg: [[-180.0, -75.0], [-45.0, 15.0], [45.0, 135.0], [165.0, 180.0]]
      elevation_deg: [[20.0, 80.0]]
      ambient: [[0.3, 0.5]]
      diffuse: [[0.7, 1.1]]
    start:
      probability: 0.15
      outside_fraction: [[0.05, 0.5]]
  robust_cylinder_head:
    seed: 44
    occluder:
      probability: 0.5
      fraction: [[0.05, 0.6]]
      shapes: [disc, square]
      distance_mm: [[120.0, 270.0], [330.0, 480.0]]  # the part's nearest surface is 510 mm away
      grey: [[0.0, 65.0], [115.0, 255.0]]
    defects:
      probability: 0.3
      draws: 16
      items: [missing_bolt_hole, scratch, chipped_rim, stain]
      scratch_length_mm: [[10.0, 120.0]]
      scratch_width_mm: [[1.0, 6.0]]
      chip_mm: [[3.0, 20.0]]
      stain_diameter_mm: [[20.0, 120.0]]
      stain_contrast: [[0.1, 0.7]]
    lighting:
      probability: 0.3
      azimuth_deg: [[-180.0, -75.0], [-45.0, 15.0], [45.0, 135.0], [165.0, 180.0]]
      elevation_deg: [[20.0, 80.0]]
      ambient: [[0.3, 0.5]]
      diffuse: [[0.7, 1.1]]
    start:
      probability: 0.15
      outside_fraction: [[0.05, 0.5]]

models:                      # train@<model> → data/models/<model>.*
  points4_points:
    controller: neural
    dataset: points4
    descriptor: points
    cameras: [left]          # 8 inputs
    hidden: [30]
    activation: tanh
    optimizer: lbfgsb        # full-batch scipy L-BFGS-B (lbfgs: torch's); adam and sgd use batch_size
    learning_rate: 1.0
    max_growth_factor: 1.75  # Quickprop's μ (used by quickprop only)
    epochs: 300              # L-BFGS: 20 iterations an epoch
    batch_size: 64
    weight_decay: 0.0
    validation_fraction: 0.1
    train_samples: null      # all of the dataset's
    test_samples: null
    seed: 2
    networks: 3              # an ensemble: trained from seeds seed, seed + 1, seed + 2
    reference_weight: 0.0    # the captures about the reference, fitted too (× the training split's weight)
    reference_bias: mean     # the error at the reference the servo subtracts: the captures' mean, or intercept
  valve_fourier:             # table2: 66 inputs, 30 hidden, 500 / 500 poses, mono
    controller: neural
    dataset: valve
    descriptor: fourier
    cameras: [left]
    hidden: [30]
    activation: tanh
    optimizer: lbfgsb
    learning_rate: 1.0
    max_growth_factor: 1.75  # Quickprop's μ (used by quickprop only)
    epochs: 300
    batch_size: 64
    weight_decay: 0.0001     # L2 penalty: 66 or 20 inputs from 500–750 poses overfit
    validation_fraction: 0.1
    train_samples: 500
    test_samples: 500
    seed: 6
    networks: 3              # an ensemble: trained from seeds seed, seed + 1, seed + 2
    reference_weight: 1.0    # its captures about the reference fitted too, as much as the training split
    reference_bias: intercept # the quadratic intercept over its captures: their mean is off by the curvature (ablations)
  valve_moments:             # table3: 20 inputs (stereo), 30 hidden, 750 / 250 poses
    controller: neural
    dataset: valve
    descriptor: moments
    cameras: [left, right]
    hidden: [30]
    activation: tanh
    optimizer: lbfgsb
    learning_rate: 1.0
    max_growth_factor: 1.75  # Quickprop's μ (used by quickprop only)
    epochs: 300
    batch_size: 64
    weight_decay: 0.0001     # L2 penalty: 66 or 20 inputs from 500–750 poses overfit
    validation_fraction: 0.1
    test_samples: 250
    train_samples: null      # all of the dataset's
    seed: 7
    networks: 3              # an ensemble: trained from seeds seed, seed + 1, seed + 2
    reference_weight: 0.0    # the captures about the reference, fitted too (× the training split's weight)
    reference_bias: mean     # the error at the reference the servo subtracts: the captures' mean, or intercept
  cylinder_head_moments:     # table3: 20 inputs (stereo), 50 hidden, 750 / 250 poses
    controller: neural
    dataset: cylinder_head
    descriptor: moments
    cameras: [left, right]
    hidden: [50]
    activation: tanh
    optimizer: lbfgsb
    learning_rate: 1.0
    max_growth_factor: 1.75  # Quickprop's μ (used by quickprop only)
    epochs: 300
    batch_size: 64
    weight_decay: 0.0001     # L2 penalty: 66 or 20 inputs from 500–750 poses overfit
    validation_fraction: 0.1
    train_samples: null      # all of the dataset's
    test_samples: null
    seed: 8
    networks: 3              # an ensemble: trained from seeds seed, seed + 1, seed + 2
    reference_weight: 1.0    # its captures about the reference fitted too, as much as the training split
    reference_bias: mean     # the error at the reference the servo subtracts: the captures' mean, or intercept
  cylinder_head_correlation: # section 5: 4 correlation points a camera, stereo (16 inputs)
    controller: neural
    dataset: cylinder_head_fine
    descriptor: correlation
    cameras: [left, right]
    hidden: [30]
    activation: tanh
    optimizer: lbfgsb
    learning_rate: 1.0
    max_growth_factor: 1.75  # Quickprop's μ (used by quickprop only)
    epochs: 300
    batch_size: 64
    weight_decay: 0.0001
    validation_fraction: 0.1
    train_samples: null      # all of the dataset's
    test_samples: null
    seed: 14
    networks: 3              # an ensemble: trained from seeds seed, seed + 1, seed + 2
    reference_weight: 0.0    # the captures about the reference, fitted too (× the training split's weight)
    reference_bias: mean     # the error at the reference the servo subtracts: the captures' mean, or intercept

  valve_fourier_fine:         # table2_refined's fine stage: the same Fourier network on ±5 mm, ±3°
    controller: neural
    dataset: valve_fine
    descriptor: fourier
    cameras: [left]
    hidden: [30]
    activation: tanh
    optimizer: lbfgsb
    learning_rate: 1.0
    max_growth_factor: 1.75
    epochs: 300
    batch_size: 64
    weight_decay: 0.0001
    validation_fraction: 0.1
    train_samples: null
    test_samples: null
    seed: 16
    networks: 3
    reference_weight: 0.0    # the captures about the reference, fitted too (× the training split's weight)
    reference_bias: mean     # the error at the reference the servo subtracts: the captures' mean, or intercept
  valve_moments_fine:         # table3_valve_refined's fine stage
    controller: neural
    dataset: valve_fine
    descriptor: moments
    cameras: [left, right]
    hidden: [30]
    activation: tanh
    optimizer: lbfgsb
    learning_rate: 1.0
    max_growth_factor: 1.75
    epochs: 300
    batch_size: 64
    weight_decay: 0.0001
    validation_fraction: 0.1
    test_samples: null
    train_samples: null
    seed: 17
    networks: 3
    reference_weight: 0.0    # the captures about the reference, fitted too (× the training split's weight)
    reference_bias: mean     # the error at the reference the servo subtracts: the captures' mean, or intercept
  cylinder_head_moments_hi_fine: # table3_cylinder_head_refined's fine stage (moments_hi)
    controller: neural
    dataset: cylinder_head_fine_moments
    descriptor: moments_hi
    cameras: [left, right]
    hidden: [50]
    activation: tanh
    optimizer: lbfgsb
    learning_rate: 1.0
    max_growth_factor: 1.75
    epochs: 300
    batch_size: 64
    weight_decay: 0.0001
    validation_fraction: 0.1
    train_samples: null
    test_samples: null
    seed: 18
    networks: 3
    reference_weight: 1.0  # its captures about the reference fitted too, as much as the training split
    reference_bias: intercept # the quadratic intercept over its captures: their mean is off by the curvature (ablations)

  valve_moments_robust:      # issue 29: the robust valve positioner's coarse stage, on valve_robust's drawn samples
    controller: neural
    dataset: valve_robust
    descriptor: moments
    cameras: [left, right]
    hidden: [50]
    activation: tanh
    optimizer: lbfgsb
    learning_rate: 1.0
    max_growth_factor: 1.75
    epochs: 300
    batch_size: 64
    weight_decay: 0.0001
    validation_fraction: 0.1
    train_samples: null
    test_samples: null
    seed: 45
    networks: 3
    reference_weight: 0.0    # its precision at the reference is the fine stage's business
    reference_bias: mean
  cylinder_head_moments_robust:  # and the robust cylinder head's (table3_cylinder_head_robust, table4_robust)
    controller: neural
    dataset: cylinder_head_robust
    descriptor: moments
    cameras: [left, right]
    hidden: [50]
    activation: tanh
    optimizer: lbfgsb
    learning_rate: 1.0
    max_growth_factor: 1.75
    epochs: 300
    batch_size: 64
    weight_decay: 0.0001
    validation_fraction: 0.1
    train_samples: null
    test_samples: null
    seed: 48
    networks: 3
    reference_weight: 0.0
    reference_bias: mean

analytic_models:             # the build stage → data/models/<model>.* (every entry): the analytic peers the method is compared with
  points4_ibvs:              # table1's peers (no learning: the reference frame and the 3-D layout)
    controller: ibvs
    dataset: points4
    cameras: [left]
    interaction: desired     # L̂ at the desired features and depths (or current, mean)
    current_depth: pnp       # for interaction current or mean: depths from PnP (or triangulation)
    points: dots             # the scene's dots (or correlation: the correlation descriptor's windows)
  valve_fine_photometric:    # best_valve's fine stage, from the valve's fine dataset's reference
    controller: photometric
    feature: normalised
    dataset: valve_fine
    cameras: [left, right]
    mu: 0.001                # the sweep's (docs/peers.md)
    border_px: 10
  cylinder_head_fine_ibvs:   # table4's fine stage as point IBVS: the correlation windows' matches, depths from the reference
    controller: ibvs
    dataset: cylinder_head_fine  # its reference frame and correlation reference state: the correlation network's
    cameras: [left, right]
    interaction: desired     # the windows have no 3-D layout: L̂ at the desired features and depths only
    current_depth: pnp       # (unused with interaction desired)
    points: correlation
  points4_pbvs:
    controller: pbvs
    dataset: points4
    cameras: [left]
  valve_photometric:         # table3's peer: photometric servoing (Collewet & Marchand), stereo
    controller: photometric
    feature: normalised      # each image at zero mean, unit std (raw: the grey levels)
    dataset: valve           # its reference images, and the scene's depth at every reference pixel
    cameras: [left, right]
    mu: 0.001                # Levenberg–Marquardt damping, chosen by the sweep of docs/peers.md (ViSP's example: 0.01)
    border_px: 10            # pixels left out at the image edge (ViSP's default)
  valve_photometric_mono:
    controller: photometric
    feature: normalised      # each image at zero mean, unit std (raw: the grey levels)
    dataset: valve
    cameras: [left]
    mu: 0.001                # the sweep's
    border_px: 10
  cylinder_head_photometric:
    controller: photometric
    feature: normalised      # each image at zero mean, unit std (raw: the grey levels)
    dataset: cylinder_head
    cameras: [left, right]
    mu: 0.0003               # chosen by the sweep of docs/peers.md (ViSP's example: 0.01)
    border_px: 10
  cylinder_head_photometric_mono:
    controller: photometric
    feature: normalised      # each image at zero mean, unit std (raw: the grey levels)
    dataset: cylinder_head
    cameras: [left]
    mu: 0.0001               # the sweep's
    border_px: 10
  cylinder_head_fine_photometric:  # table4_photometric's fine stage, from the fine dataset's reference
    controller: photometric
    feature: normalised      # each image at zero mean, unit std (raw: the grey levels)
    dataset: cylinder_head_fine
    cameras: [left, right]
    mu: 0.0001               # the sweep's
    border_px: 10

  valve_windows:             # issue 29: the robust valve positioner's fine stage, robust IBVS on correlation windows
    controller: windows
    dataset: valve_robust    # its reference frame and captures, the lights its augmentation draws
    cameras: [left, right]
    windows: 128             # a camera, at most: a plate hides half, and each window's error averages out over the rest
    window_px: 16
    search_px: 48
    grid_step_px: 4
    min_texture_grey: 4.0    # the valve's faint texture: 6 grey levels and 0.9 left 46 + 48 windows
    max_similarity: 0.95
    min_spacing_px: 4        # one grid step: neighbours overlap by three quarters
    min_correlation: 0.7
    min_scale_px: 0.1
    highpass_px: 3.0         # a smooth change of the background (a stain) moves no edge
    appearance_scale: 6.0
    outlier_margin_px: 16.0  # a window's width: the windows overlapping a lost or disagreeing one, near the end
    depth: stereo
    interaction: mean
    light_variants: 10
    max_captures: 256
  cylinder_head_windows:     # the robust cylinder head's fine stage (table3_cylinder_head_robust, table4_robust)
    controller: windows
    dataset: cylinder_head_robust
    cameras: [left, right]
    windows: 48
    window_px: 16
    search_px: 48
    grid_step_px: 4
    min_texture_grey: 6.0
    max_similarity: 0.9
    min_spacing_px: 6
    min_correlation: 0.7
    min_scale_px: 0.1
    highpass_px: 3.0
    appearance_scale: 6.0
    outlier_margin_px: 16.0  # a window's width: the windows overlapping a lost or disagreeing one, near the end
    depth: stereo
    interaction: mean
    light_variants: 10
    max_captures: 256

arrival:                     # a trial "arrived" when its true final pose is within this of the reference, every axis
  translation_mm: 1.0
  rotation_deg: 0.2

servo:                       # every experiment's servo defaults; an experiment's own servo overrides keys
  gain: 1.0                  # the move corrects this fraction of the estimate (the paper: 1)
  frames_per_move: 1         # frames at each pose, their commands averaged (the paper: 1)
  max_moves: 50
  stop_rule: mean_offset_change  # or max_moves: no rule, every trial makes max_moves
  stop_threshold: 0.001      # px: the paper's rule on the change of the mean image offset
  cost_change_threshold: 0.01  # stop_rule cost_change: the law's cost fell by less than this of itself
  stall_moves: 1             # also settled once that change stops decreasing (0: the paper's rule alone)
  run_to_max_moves: false    # true: the rule only marks when a trial settled; it goes on to max_moves
  settle_gain: 1.0           # the gain of the moves after the rule fired (run_to_max_moves)
  settle_schedule: constant  # or harmonic: settle_gain / (j + 1), a running average
  subtract_reference_estimate: true  # subtract the networks' mean error about the reference: settle there
  divergence_factor: 4.0     # image error growth past this × the initial one is divergence
  max_input_distance_q99: 1.0  # "converged" only on the training data, else "extrapolated" (null: no check)
  max_spread_q99: 2.0        # ... and where the networks agree, else "uncertain" (null: no check)
  max_residual_q99: 3.0      # ... and near the reference image (photometric), else "stalled" (null: no check)
  min_agreement: null        # ... and where this share of a windows law's windows agree, else "changed" (null: no check)
  min_global_match: null     # ... and where this share of those found again over the whole image, else "aliased" (null: no check)
  global_match_px: 2.0       # ... within this of where the law's local search found them (either axis)
  max_drift_t: null          # ... and where the law's estimates since the rule fired do not keep pointing one way, else "unsettled" (null: no check)
  max_end_image_error: null  # ... and where the law's image error is at most this (its unit), else "unsettled" (null: no check)
  max_step_mm: 400.0         # safety limits of one commanded step
  max_step_deg: 45.0

experiments:                 # evaluate@<experiment> → data/trials, data/metrics/evaluate
  table1:
    model: points4_points
    scene: points4
    paper_table: table1
    ratios: [1, 2, 3]        # initial poses within 1, 2, 3 × the training ranges
    trials: 100
    seed: 3
    perturbation: unperturbed
    reference: model
    servo: {}                # the defaults above
  table2:                    # valve, Fourier descriptors; 10 moves a trial as in section 3.4
    model: valve_fourier
    scene: valve
    paper_table: table2
    ratios: [1]
    trials: 100
    seed: 9
    perturbation: unperturbed
    reference: model
    servo:
      max_moves: 10
      run_to_max_moves: true # report when the rule fires, but make the paper's 10 moves
      settle_gain: 0.5       # once settled, halve the step: averages the noisy estimates
  table3_valve:              # valve, stereo geometric moments
    model: valve_moments
    scene: valve
    paper_table: table3
    ratios: [1]
    trials: 100
    seed: 10
    perturbation: unperturbed
    reference: model
    servo:
      max_moves: 10
      run_to_max_moves: true # report when the rule fires, but make the paper's 10 moves
      settle_gain: 0.5       # once settled, halve the step: averages the noisy estimates
  table3_cylinder_head:      # cylinder head, stereo geometric moments
    model: cylinder_head_moments
    scene: cylinder_head
    paper_table: table3
    ratios: [1]
    trials: 100
    seed: 11
    perturbation: unperturbed
    reference: model
    servo:
      max_moves: 10
      run_to_max_moves: true # report when the rule fires, but make the paper's 10 moves
      settle_gain: 0.5       # once settled, halve the step: averages the noisy estimates
  table3_valve_occluded:     # table3_valve's trials with a plate over 30 % of the valve's image (docs/robustness.md)
    model: valve_moments
    scene: valve
    paper_table: null
    ratios: [1]
    trials: 100
    seed: 10
    perturbation: occluded
    reference: model
    servo:
      max_moves: 10
      run_to_max_moves: true
      settle_gain: 0.5
  table3_cylinder_head_occluded:  # and over 30 % of the cylinder head's
    model: cylinder_head_moments
    scene: cylinder_head
    paper_table: null
    ratios: [1]
    trials: 100
    seed: 11
    perturbation: occluded
    reference: model
    servo:
      max_moves: 10
      run_to_max_moves: true
      settle_gain: 0.5
  table1_ibvs:               # table1's trials (same seed, starts, robot) with point IBVS
    model: points4_ibvs
    scene: points4
    paper_table: table1      # reported beside the network in table 1
    ratios: [1, 2, 3]
    trials: 100
    seed: 3
    perturbation: unperturbed
    reference: model
    servo:                   # chosen by the sweep of docs/peers.md on calibration starts (seed 1003)
      gain: 1.0
      max_moves: 30
      stop_rule: cost_change # the law's own cost: the mean square of the dots' pixel offsets
      cost_change_threshold: 0.01
      run_to_max_moves: true # then average the estimates: the j-th move after settling at 0.5 / (j + 1)
      settle_gain: 0.5
      settle_schedule: harmonic
  table1_pbvs:               # and with PnP PBVS
    model: points4_pbvs
    scene: points4
    paper_table: table1
    ratios: [1, 2, 3]
    trials: 100
    seed: 3
    perturbation: unperturbed
    reference: model
    servo:                   # the same sweep's pick for PBVS
      gain: 1.0
      max_moves: 30
      stop_rule: cost_change # the law's own cost: the mean square of the dots' pixel offsets
      cost_change_threshold: 0.01
      run_to_max_moves: true # then average the estimates: the j-th move after settling at 0.5 / (j + 1)
      settle_gain: 0.5
      settle_schedule: harmonic
  table3_valve_photometric:  # table3_valve's trials (same seed, starts, robot) with photometric servoing
    model: valve_photometric
    scene: valve
    paper_table: null
    ratios: [1]
    trials: 100
    seed: 10
    perturbation: unperturbed
    reference: model
    servo:                   # the sweep's (seed 1010)
      gain: 1.25
      max_moves: 30
      stop_rule: cost_change
      cost_change_threshold: 0.03
      run_to_max_moves: true
      settle_gain: 0.5
  table3_valve_photometric_mono:
    model: valve_photometric_mono
    scene: valve
    paper_table: null
    ratios: [1]
    trials: 100
    seed: 10
    perturbation: unperturbed
    reference: model
    servo:                   # the sweep's (seed 1010)
      gain: 1.25
      max_moves: 30
      stop_rule: cost_change
      cost_change_threshold: 0.01
      run_to_max_moves: true
      settle_gain: 1.0
  table3_cylinder_head_photometric:  # table3_cylinder_head's trials with photometric servoing
    model: cylinder_head_photometric
    scene: cylinder_head
    paper_table: null
    ratios: [1]
    trials: 100
    seed: 11
    perturbation: unperturbed
    reference: model
    servo:                   # chosen by the sweep of docs/peers.md on calibration starts (seed 1011)
      gain: 1.25
      max_moves: 30          # a first-order law needs more than the paper's 10
      stop_rule: cost_change # the mean grey offset is the capture's lighting
      cost_change_threshold: 0.01
      run_to_max_moves: true # then average: the j-th move after settling at 1 / (j + 1)
      settle_gain: 1.0
      settle_schedule: harmonic
  table3_cylinder_head_photometric_mono:
    model: cylinder_head_photometric_mono
    scene: cylinder_head
    paper_table: null
    ratios: [1]
    trials: 100
    seed: 11
    perturbation: unperturbed
    reference: model
    servo:                   # the sweep's (seed 1011)
      gain: 1.0
      max_moves: 30
      stop_rule: cost_change
      cost_change_threshold: 0.01
      run_to_max_moves: true
      settle_gain: 0.3

two_stage_experiments:       # evaluate_two_stage@<experiment>: coarse network, then fine (section 5)
  table4:
    model: cylinder_head_moments       # coarse stage, from the table3 ranges
    fine_model: cylinder_head_correlation
    hand_over: converged     # the fine stage takes over where the coarse one converged
    hand_over_agreement: null
    scene: cylinder_head
    paper_table: table4
    ratios: [1]
    trials: 100
    seed: 12
    perturbation: unperturbed
    reference: model
    servo:                   # coarse: until its moves settle, at most 10
      max_moves: 10
    fine_servo:              # fine: the paper's fine trials took 5.9 ± 6.7 moves
      max_moves: 10
      run_to_max_moves: true
      settle_gain: 0.5
  table4_photometric:        # table4's trials, with photometric servoing as the fine stage
    model: cylinder_head_moments
    fine_model: cylinder_head_fine_photometric
    hand_over: converged     # the fine stage takes over where the coarse one converged
    hand_over_agreement: null
    scene: cylinder_head
    paper_table: null
    ratios: [1]
    trials: 100
    seed: 12
    perturbation: unperturbed
    reference: model
    servo:
      max_moves: 10
    fine_servo:              # table4's 10 moves; the rest the sweep's (seed 1012)
      gain: 0.75
      max_moves: 10
      stop_rule: cost_change
      cost_change_threshold: 0.01
      run_to_max_moves: true
      settle_gain: 0.3
  table4_ibvs:               # table4's trials, with point IBVS on the correlation windows as the fine stage
    model: cylinder_head_moments
    fine_model: cylinder_head_fine_ibvs
    hand_over: converged
    hand_over_agreement: null
    scene: cylinder_head
    paper_table: null
    ratios: [1]
    trials: 100
    seed: 12
    perturbation: unperturbed
    reference: model
    servo:
      max_moves: 10
    fine_servo:              # table4's 10 moves; the rest the sweep's (seed 1012)
      gain: 1.0
      max_moves: 10
      run_to_max_moves: true
      settle_gain: 0.3
  best_cylinder_head:        # the moments network's wide convergence, then normalised photometric servoing's precision
    model: cylinder_head_moments
    fine_model: cylinder_head_fine_photometric  # table4_photometric's fine stage
    hand_over: settled       # wherever the network settles, even off its data: the photometric law's checks judge the end
    hand_over_agreement: null
    scene: cylinder_head
    paper_table: null
    ratios: [1]
    trials: 100
    seed: 11                 # table3_cylinder_head's trials
    perturbation: unperturbed
    reference: model
    servo:
      max_moves: 10
    fine_servo:              # table4_photometric's fine stage (its sweep), allowed 30 moves
      gain: 0.75
      max_moves: 30
      stop_rule: cost_change
      cost_change_threshold: 0.01
      run_to_max_moves: true
      settle_gain: 0.3
  best_valve:                # table2's Fourier network's wide convergence, then normalised photometric servoing
    model: valve_fourier
    fine_model: valve_fine_photometric
    hand_over: settled
    hand_over_agreement: null
    scene: valve
    paper_table: null
    ratios: [1]
    trials: 100
    seed: 10                 # table3_valve's trials
    perturbation: unperturbed
    reference: model
    servo:
      max_moves: 10
    fine_servo:              # its own sweep's (docs/peers.md)
      gain: 1.25
      max_moves: 30
      stop_rule: cost_change
      cost_change_threshold: 0.03
      run_to_max_moves: true
      settle_gain: 0.5
  best_points4:              # table1's network, then PnP PBVS averaging its estimates (the peers' sweep)
    model: points4_points
    fine_model: points4_pbvs
    hand_over: settled
    hand_over_agreement: null
    scene: points4
    paper_table: null
    ratios: [1, 2, 3]
    trials: 100
    seed: 3                  # table1's trials
    perturbation: unperturbed
    reference: model
    servo: {}
    fine_servo:              # the PBVS peer's settings
      gain: 1.0
      max_moves: 30
      stop_rule: cost_change # the law's own cost: the mean square of the dots' pixel offsets
      cost_change_threshold: 0.01
      run_to_max_moves: true # then average the estimates: the j-th move after settling at 0.5 / (j + 1)
      settle_gain: 0.5
      settle_schedule: harmonic
  table2_refined:            # sections 4.8 and 6: table2's network, then the same descriptor's fine network
    model: valve_fourier
    fine_model: valve_fourier_fine
    hand_over: converged     # the fine stage takes over where the coarse one converged
    hand_over_agreement: null
    scene: valve
    paper_table: table2
    ratios: [1]
    trials: 100
    seed: 9                  # table2's trials
    perturbation: unperturbed
    reference: model
    servo:
      max_moves: 10
    fine_servo:              # 20 moves, the last ones averaging the estimates (harmonic gains)
      max_moves: 20
      run_to_max_moves: true
      settle_gain: 1.0
      settle_schedule: harmonic
  table3_valve_refined:
    model: valve_moments
    fine_model: valve_moments_fine
    hand_over: converged     # the fine stage takes over where the coarse one converged
    hand_over_agreement: null
    scene: valve
    paper_table: table3
    ratios: [1]
    trials: 100
    seed: 10
    perturbation: unperturbed
    reference: model
    servo:
      max_moves: 10
    fine_servo:
      max_moves: 20
      run_to_max_moves: true
      settle_gain: 1.0
      settle_schedule: harmonic
  table3_cylinder_head_refined:
    model: cylinder_head_moments
    fine_model: cylinder_head_moments_hi_fine
    hand_over: converged     # the fine stage takes over where the coarse one converged
    hand_over_agreement: null
    scene: cylinder_head
    paper_table: table3
    ratios: [1]
    trials: 100
    seed: 11
    perturbation: unperturbed
    reference: model
    servo:
      max_moves: 10
    fine_servo:
      max_moves: 20
      run_to_max_moves: true
      settle_gain: 1.0
      settle_schedule: harmonic

  table3_valve_robust:      # issue 29: the robust valve positioner (docs/robustness.md)
    model: valve_moments_robust
    fine_model: valve_windows
    hand_over: converged     # where the coarse stage converged, or where the windows agree (below)
    hand_over_agreement: 0.5  # hand over once half the fine stage's windows agree
    scene: valve
    paper_table: table3
    ratios: [1]
    trials: 100
    seed: 10
    perturbation: unperturbed
    reference: model
    servo:                   # the coarse stage brings the view within the windows' reach; the fine stage judges
      max_moves: 10
      max_input_distance_q99: null
      max_spread_q99: null
    fine_servo:              # gain 1.3: the valve's weakest direction (Ty with Rx about the centre) moves its
      gain: 1.3              # windows least, and at gain 1 closes only a third of its error a move
      max_moves: 30
      run_to_max_moves: true
      settle_gain: 1.3
      min_agreement: 0.4
      min_global_match: 0.85   # a false fixed point a period of the part away: 35–73 % found again there (docs/robustness.md)
      max_end_image_error: 0.5  # px: its arrived trials end within 0.15 px (docs/robustness.md)
  table3_cylinder_head_robust:
    model: cylinder_head_moments_robust
    fine_model: cylinder_head_windows
    hand_over: converged     # where the coarse stage converged, or where the windows agree (below)
    hand_over_agreement: 0.5  # hand over once half the fine stage's windows agree
    scene: cylinder_head
    paper_table: table3
    ratios: [1]
    trials: 100
    seed: 11
    perturbation: unperturbed
    reference: model
    servo:                   # the coarse stage brings the view within the windows' reach; the fine stage judges
      max_moves: 10
      max_input_distance_q99: null
      max_spread_q99: null
    fine_servo:
      max_moves: 30
      run_to_max_moves: true
      settle_gain: 1.0
      settle_schedule: harmonic  # the final pose the running average of the windows' estimates (docs/robustness.md)
      min_agreement: 0.4
      min_global_match: 0.85   # a false fixed point a period of the part away: 35–73 % found again there (docs/robustness.md)
      max_drift_t: 5.0       # still moving when it ended: a weak direction read several times too small (docs/robustness.md)
      max_end_image_error: 0.5  # px: its arrived trials end within 0.07 px (docs/robustness.md)
  table4_robust:
    model: cylinder_head_moments_robust
    fine_model: cylinder_head_windows
    hand_over: converged     # where the coarse stage converged, or where the windows agree (below)
    hand_over_agreement: 0.5  # hand over once half the fine stage's windows agree
    scene: cylinder_head
    paper_table: table4
    ratios: [1]
    trials: 100
    seed: 12
    perturbation: unperturbed
    reference: model
    servo:                   # the coarse stage brings the view within the windows' reach; the fine stage judges
      max_moves: 10
      max_input_distance_q99: null
      max_spread_q99: null
    fine_servo:
      max_moves: 30
      run_to_max_moves: true
      settle_gain: 1.0
      settle_schedule: harmonic  # the final pose the running average of the windows' estimates (docs/robustness.md)
      min_agreement: 0.4
      min_global_match: 0.85   # a false fixed point a period of the part away: 35–73 % found again there (docs/robustness.md)
      max_drift_t: 5.0       # still moving when it ended: a weak direction read several times too small (docs/robustness.md)
      max_end_image_error: 0.5  # px: its arrived trials end within 0.07 px (docs/robustness.md)

convergence_domains:         # the domain stage → data/metrics/domain/<name>.json (docs/images/convergence_domain_<name>.png)
  points4:                   # the network, point IBVS, PnP PBVS and the network then PBVS, from the same starts
    experiments: [table1, table1_ibvs, table1_pbvs, best_points4]
    ratios: [1, 2, 3, 4, 5]
    trials: 60
    seed: 21
    budgets: [10, 20, 30]    # every controller's last stage allowed 30 moves; figures after 10, 20, 30 and at convergence
    best: best_points4       # the candidate best positioner, held against every single-law peer (report)
  valve:                     # the valve's networks, photometric servoing (stereo, mono), the Fourier network then photometric
    experiments: [table2, table3_valve, table2_refined, table3_valve_photometric, table3_valve_photometric_mono,
                  best_valve]
    ratios: [1, 2, 3, 4, 5]
    trials: 60
    seed: 23
    budgets: [10, 20, 30]
    best: best_valve
  cylinder_head:             # moments, the two-stage ones (correlation, photometric, IBVS fine stages), photometric alone
    experiments: [table3_cylinder_head, table4, table4_photometric, table4_ibvs, table3_cylinder_head_photometric,
                  table3_cylinder_head_photometric_mono, best_cylinder_head]
    ratios: [1, 2, 3, 4, 5]
    trials: 60
    seed: 22
    budgets: [10, 20, 30]
    best: best_cylinder_head

bounds:                      # the bounds stage → data/metrics/bounds/<name>.json (pipeline/bounds.py)
  points4:                   # Cramér–Rao bound of one capture at the reference, and the robot's floor
    scene: points4
    dataset: points4         # its rotation_center_mm parametrises the pose
    experiment: table1       # its servo's final gain sets the floor
    steps: {tx: 0.1, ty: 0.1, tz: 0.1, rx: 0.1, ry: 0.1, rz: 0.1}  # mm, deg
    linearity_tolerance: 0.25  # halving the steps changes the bound by at most this (relative)
  valve:                     # edges quantised by the renderer: steps that move them ~¼ px or more
    scene: valve
    dataset: valve
    experiment: table3_valve
    steps: {tx: 1.0, ty: 1.0, tz: 4.0, rx: 1.0, ry: 1.0, rz: 1.0}
    linearity_tolerance: 0.25
  cylinder_head:
    scene: cylinder_head
    dataset: cylinder_head
    experiment: table3_cylinder_head
    steps: {tx: 1.0, ty: 1.0, tz: 4.0, rx: 1.0, ry: 1.0, rz: 1.0}
    linearity_tolerance: 0.25

# Dynamic tracking (docs/tracking.md): the object moves, the rig follows it by a twist at camera rate.
velocity_robot:              # the simulator's velocity interface (pipeline/robots/velocity.py, sim_velocity.py)
  rate_hz: 25.0              # camera frames a second, one command each (the paper's 40 ms digitiser)
  latency_frames: 2          # frames from an image to its command taking effect
  max_speed_mm_s: 500.0      # the twist is scaled down to keep its translational norm within this ...
  max_speed_deg_s: 90.0      # ... and its angular one within this
  max_accel_mm_s2: 2000.0    # the twist's change a second, scaled likewise
  max_accel_deg_s2: 360.0
  substeps: 4                # integration steps a frame period

targets:                     # how the object moves (pipeline/tracking/target.py); its speed is the experiment's
  conveyor:                  # a part on a running belt: constant velocity in the table plane
    kind: conveyor
    seed: 41
    heading_deg: 0.0         # along +x (image right) ...
    heading_spread_deg: 30.0 # ... each trial's heading uniform within ± this
  sinusoid:                  # to and fro along a random direction, turning about a random axis
    kind: sinusoid
    seed: 42
    period_s: 2.0
    rotation_deg_per_mm: 0.1 # rotation amplitude per mm of translation amplitude
  stop_and_go:               # a belt that starts and stops
    kind: stop_and_go
    seed: 43
    heading_deg: 90.0        # along +y (image down)
    heading_spread_deg: 30.0
    accel_mm_s2: 200.0
    go_s: [1.0, 2.0]         # cruising, each time uniform within
    stop_s: [0.5, 1.0]       # standing, each time uniform within

tracking:                    # every tracking experiment's defaults; an experiment's tracking overrides keys (parts too)
  duration_s: 6.0            # a trial: 151 frames at 25 frames/s
  subtract_reference_estimate: true  # the networks' error at the reference subtracted (as servo's)
  gain:                      # λ of the continuous law (pipeline/tracking/gain.py)
    kind: constant           # or adaptive (ViSP's vpAdaptiveGain): lambda_per_s at zero error, at_infinity_per_s far
    lambda_per_s: 3.0        # 1/s: λ Δ = 0.12 a frame, well inside the 2-frame latency's stability limit (0.62)
    at_infinity_per_s: 1.0
    slope_at_zero_per_s: 5.0
    error_scale_mm: 1.0
    error_scale_deg: 1.0
  filter:                    # the constant-velocity Kalman filter of the target's pose (pipeline/tracking/filter.py)
    process_noise_mm_s2: 2.0 # σ_Q of the white acceleration: a belt's steady speed, averaged over many frames
    process_noise_deg_s2: 0.2
    measurement_noise_mm: 1.0  # σ_R of one estimate
    measurement_noise_deg: 0.3
    initial_speed_mm_s: 200.0  # the prior on the target's velocity at the first image
    initial_speed_deg_s: 20.0
  lock:                      # when a trial has locked on, and lost the object (pipeline/tracking/lock.py)
    transient_s: 2.0         # the steady window (steady_rms, lag) starts here
    lock_mm: 3.0             # the lock band, per axis
    lock_deg: 1.5
    lost_ratio: 3.0          # lost once the error leaves this × the positioner's training ranges on an axis
  image_every_frames: 5      # the recordings' images: 5 a second

tracking_experiments:        # track@<experiment> → data/tracking, data/metrics/tracking, recordings/tracking
  tracking_cylinder_head:    # the cylinder head on a conveyor: its refined and coarse networks, photometric servoing
    scene: cylinder_head
    positioners: [cylinder_head_moments_hi_fine, cylinder_head_moments, cylinder_head_photometric]
    compensations: [kalman, none]
    target: conveyor
    speeds_mm_s: [0, 10, 20, 40, 80, 160]
    trials: 3
    seed: 51
    start_mm: 2.0            # each trial starts uniform within ± these of the reference (the same for every positioner)
    start_deg: 1.0
    tracking: {}             # the defaults above
  tracking_valve:            # the valve swinging to and fro: its networks and photometric servoing
    scene: valve
    positioners: [valve_moments_fine, valve_moments, valve_photometric]
    compensations: [kalman, none]
    target: sinusoid
    speeds_mm_s: [0, 10, 20, 40, 80]
    trials: 2
    seed: 52
    start_mm: 2.0
    start_deg: 1.0
    tracking:
      filter: {process_noise_mm_s2: 50.0, process_noise_deg_s2: 5.0}  # a swinging part changes its velocity
  tracking_points4:          # the four dots on a stop-and-go belt: the network, IBVS and PBVS
    scene: points4
    positioners: [points4_points, points4_ibvs, points4_pbvs]
    compensations: [kalman, none]
    target: stop_and_go
    speeds_mm_s: [0, 40, 80, 160, 320, 640]
    trials: 2
    seed: 53
    start_mm: 5.0
    start_deg: 0.5
    tracking:
      filter: {process_noise_mm_s2: 100.0}  # the belt starts and stops: its velocity changes fast
