# The paper's ablations (issue 4, item 4), each a params edit run as a DVC experiment:
#
#   python -m pipeline ablations run --jobs 2    # dvc repro, queue, run, data/tables/ablations.md
#   python -m pipeline ablations report          # rewrite the table and plots from stored experiments
#
# Validated on load by pipeline/ablations/definitions.py (unknown key → an error naming it).
# Per ablation:
#   section, claim   the paper's section and its words (shortened with […])
#   experiment       the params experiment compared: every variant reproduces evaluate@<experiment>
#                    (and the stages it depends on that the overrides touch), nothing else
#   variants         name → `dvc exp run -S` overrides (key=value changes an existing key of
#                    params.yaml, +key=value adds one); DVC experiment <ablation>-<variant>
#   agree_if         conditions that must all hold for "agree"; each compares a figure of `of`
#                    with the one of `over` (a ratio; per-axis figures axis by axis, reduced by
#                    `axes`: mean, min or max) or, without `over`, takes the figure itself;
#                    bounds at_least / at_most; at_ratio picks a generalisation ratio ("1").
#                    `baseline` is HEAD's own metrics.
#   also_show        figures shown beside the verdict but not judged
#   why              how the rule reads the claim
# An ablation without a claim is a reference: figures shown (also_show, why), no verdict.
# Figures (pipeline/ablations/rules.py): axis_std (final error std per axis), paper_ratio (max
# over axes of std / the paper's std), translation_mm, rotation_deg, image_px (table 1's mean
# errors), converged (fraction), moves, test_rms (the network's standardised test RMS).
#
# Scope: the table-3 ablations run on one model at a time, in both table-3 scenes; each variant
# trains one network and runs 100 servo trials (measured wall time in the README, "Ablations").

ablations:
  planar_points:
    section: "2.3"
    claim: >-
      With four coplanar points the servo "often converged to positions in which the observed
      image very closely resembled the reference image (2D error < 0.5 pixel), but which were
      somewhat displaced from the reference position (3D translation error < 12 mm, rotation
      error < 1.5 degrees)"; moving one point 100 mm back off the plane solved it.
    experiment: table1
    variants:
      planar: [scenes.points4.planar=true]
    agree_if:
      - {metric: translation_mm, of: planar, over: baseline, at_least: 2.0}
      - {metric: rotation_deg, of: planar, over: baseline, at_least: 2.0}
      - {metric: image_px, of: planar, at_most: 0.5}
    also_show:
      - {metric: test_rms, of: planar, over: baseline}
    why: >-
      "Significant" 3D errors with a matching image: at least twice the non-planar errors while
      the 2D error stays below 0.5 px (the paper's numbers are 8–14× table 1's).

  hidden_valve:
    section: "4.6"
    claim: >-
      "Hidden layers of 10, 20, 30, 40, 50 and 60 nodes were tested. A minimum of 30 hidden nodes
      were found necessary for the valve data […] reducing the number of nodes by 10 increased the
      final error for the test set by 2-3% and steadily increased with fewer nodes. Adding more
      nodes […] produced a negligible reduction in the final error."
    experiment: table3_valve
    variants:
      h10: ["models.valve_moments.hidden=[10]"]
      h20: ["models.valve_moments.hidden=[20]"]
      h40: ["models.valve_moments.hidden=[40]"]
      h50: ["models.valve_moments.hidden=[50]"]
      h60: ["models.valve_moments.hidden=[60]"]
    agree_if:
      - {metric: test_rms, of: h20, over: baseline, at_least: 1.0}
      - {metric: test_rms, of: h10, over: h20, at_least: 1.0}
      - {metric: test_rms, of: [h40, h50, h60], over: baseline, at_least: 0.95}
    also_show:
      - {metric: axis_std, of: [h10, h20, h40, h50, h60], over: baseline}
    why: >-
      The claim is about the test-set error: it rises below the minimum (30 here) and with
      every further 10 removed, and more nodes lower it by less than 5 %.

  hidden_cylinder_head:
    section: "4.6"
    claim: >-
      "A minimum of 30 hidden nodes were found necessary for the valve data, and 50 for the
      cylinder head. In both cases, reducing the number of nodes by 10 increased the final error
      for the test set by 2-3% and steadily increased with fewer nodes. Adding more nodes […]
      produced a negligible reduction in the final error."
    experiment: table3_cylinder_head
    variants:
      h10: ["models.cylinder_head_moments.hidden=[10]"]
      h20: ["models.cylinder_head_moments.hidden=[20]"]
      h30: ["models.cylinder_head_moments.hidden=[30]"]
      h40: ["models.cylinder_head_moments.hidden=[40]"]
      h60: ["models.cylinder_head_moments.hidden=[60]"]
    agree_if:
      - {metric: test_rms, of: h40, over: baseline, at_least: 1.0}
      - {metric: test_rms, of: h30, over: h40, at_least: 1.0}
      - {metric: test_rms, of: h20, over: h30, at_least: 1.0}
      - {metric: test_rms, of: h10, over: h20, at_least: 1.0}
      - {metric: test_rms, of: h60, over: baseline, at_least: 0.95}
    also_show:
      - {metric: axis_std, of: [h10, h20, h30, h40, h60], over: baseline}
    why: >-
      As for the valve, with the cylinder head's minimum of 50.

  training_set_valve:
    section: "4.6"
    claim: >-
      "The minimum training set was determined by comparing training results using 500, 750,
      1000, 3000 and 10,000 examples. Training times were unacceptably slow for more than 1000
      examples, with no significant improvement in performance for more than 750. The final
      training error was only slightly higher with 500 examples."
    experiment: table3_valve
    variants:  # one 10 000-pose acquisition (test set: the same 500 poses) for every size
      n500: [datasets.valve.train=10000, models.valve_moments.train_samples=500]
      n750: [datasets.valve.train=10000, models.valve_moments.train_samples=750]
      n1000: [datasets.valve.train=10000, models.valve_moments.train_samples=1000]
      n3000: [datasets.valve.train=10000, models.valve_moments.train_samples=3000]
      n10000: [datasets.valve.train=10000]
    agree_if:
      - {metric: axis_std, of: [n1000, n3000, n10000], over: n750, at_least: 0.85}
      - {metric: test_rms, of: n500, over: n750, at_least: 1.0, at_most: 1.25}
    also_show:
      - {metric: test_rms, of: [n1000, n3000, n10000], over: n750}
    why: >-
      "No significant improvement": more data lowers the positioning std by less than 15 %;
      "only slightly higher": 500 samples raise the test error by 0–25 %.

  training_set_cylinder_head:
    section: "4.6"
    claim: >-
      "[…] comparing training results using 500, 750, 1000, 3000 and 10,000 examples […] no
      significant improvement in performance for more than 750. The final training error was
      only slightly higher with 500 examples."
    experiment: table3_cylinder_head
    variants:  # one 10 000-pose acquisition (test set: the same 250 poses) for every size
      n500: [datasets.cylinder_head.train=10000, models.cylinder_head_moments.train_samples=500]
      n750: [datasets.cylinder_head.train=10000, models.cylinder_head_moments.train_samples=750]
      n1000: [datasets.cylinder_head.train=10000, models.cylinder_head_moments.train_samples=1000]
      n3000: [datasets.cylinder_head.train=10000, models.cylinder_head_moments.train_samples=3000]
      n10000: [datasets.cylinder_head.train=10000]
    agree_if:
      - {metric: axis_std, of: [n1000, n3000, n10000], over: n750, at_least: 0.85}
      - {metric: test_rms, of: n500, over: n750, at_least: 1.0, at_most: 1.25}
    also_show:
      - {metric: test_rms, of: [n1000, n3000, n10000], over: n750}
    why: As for the valve.

  stereo_valve:
    section: "4.2"
    claim: >-
      Two cameras about 10 cm apart: "This was found to improve positioning performance by up
      to 15% on some coordinate axes and to help prevent divergence when positioning is begun
      from poses relatively far from the reference pose."
    experiment: table3_valve
    variants:
      mono: ["models.valve_moments.cameras=[left]"]
      mono_far: ["models.valve_moments.cameras=[left]", "experiments.table3_valve.ratios=[2,3]"]
      stereo_far: ["experiments.table3_valve.ratios=[2,3]"]
    agree_if:
      - {metric: axis_std, of: baseline, over: mono, axes: min, at_most: 0.95}
      - {metric: axis_std, of: baseline, over: mono, at_most: 1.0}
      - {metric: converged, of: stereo_far, over: mono_far, at_ratio: 3, at_least: 1.05}
    also_show:
      - {metric: converged, of: [stereo_far, mono_far], at_ratio: 2}
      - {metric: converged, of: [stereo_far, mono_far], at_ratio: 3}
    why: >-
      Stereo (the baseline) beats mono by at least 5 % on some axis and is not worse on average,
      and from 3 × the training range converges at least 5 % more often.

  stereo_cylinder_head:
    section: "4.2"
    claim: >-
      Two cameras about 10 cm apart "improve positioning performance by up to 15% on some
      coordinate axes and […] help prevent divergence when positioning is begun from poses
      relatively far from the reference pose."
    experiment: table3_cylinder_head
    variants:
      mono: ["models.cylinder_head_moments.cameras=[left]"]
      mono_far: ["models.cylinder_head_moments.cameras=[left]", "experiments.table3_cylinder_head.ratios=[2,3]"]
      stereo_far: ["experiments.table3_cylinder_head.ratios=[2,3]"]
    agree_if:
      - {metric: axis_std, of: baseline, over: mono, axes: min, at_most: 0.95}
      - {metric: axis_std, of: baseline, over: mono, at_most: 1.0}
      - {metric: converged, of: stereo_far, over: mono_far, at_ratio: 3, at_least: 1.05}
    also_show:
      - {metric: converged, of: [stereo_far, mono_far], at_ratio: 2}
      - {metric: converged, of: [stereo_far, mono_far], at_ratio: 3}
    why: As for the valve.

  stereo_baseline_valve:
    section: "4.8"
    claim: '"Increasing the stereo basis from 10 to 20 cm was found to have little effect on results."'
    experiment: table3_valve
    variants:
      b200: [camera.stereo_baseline_mm=200.0]
    agree_if:
      - {metric: axis_std, of: b200, over: baseline, at_least: 0.85, at_most: 1.15}
    why: '"Little effect": the positioning std changes by less than 15 % (every stage reruns).'

  stereo_baseline_cylinder_head:
    section: "4.8"
    claim: '"Increasing the stereo basis from 10 to 20 cm was found to have little effect on results."'
    experiment: table3_cylinder_head
    variants:
      b200: [camera.stereo_baseline_mm=200.0]
    agree_if:
      - {metric: axis_std, of: b200, over: baseline, at_least: 0.85, at_most: 1.15}
    why: As for the valve.

  moments_hi_valve:
    section: "4.8"
    claim: >-
      "the 2nd, 4th and 5th-order moments were added to the image feature vector (14 additional
      descriptors). This resulted in a 4% training improvement, but little noticeable
      improvement in positioning performance."
    experiment: table3_valve
    variants:
      hi: [models.valve_moments.descriptor=moments_hi]
    agree_if:
      - {metric: test_rms, of: hi, over: baseline, at_most: 1.0}
      - {metric: axis_std, of: hi, over: baseline, at_least: 0.85}
    why: The test error improves (any amount) and the positioning std by less than 15 %.

  moments_hi_cylinder_head:
    section: "4.8"
    claim: >-
      "the 2nd, 4th and 5th-order moments were added […] (14 additional descriptors). This
      resulted in a 4% training improvement, but little noticeable improvement in positioning
      performance."
    experiment: table3_cylinder_head
    variants:
      hi: [models.cylinder_head_moments.descriptor=moments_hi]
    agree_if:
      - {metric: test_rms, of: hi, over: baseline, at_most: 1.0}
      - {metric: axis_std, of: hi, over: baseline, at_least: 0.85}
    why: As for the valve.

  moments_raw_valve:
    section: "4.8"
    claim: >-
      With "only the two coordinates of the centroid and the moments of orders 2 through 5" as
      inputs, instead of the descriptors related to physical quantities, "the precision is from
      6–12% better when these specially formulated descriptors are included."
    experiment: table3_valve
    variants:
      raw: [models.valve_moments.descriptor=moments_raw]
    agree_if:
      - {metric: axis_std, of: raw, over: baseline, at_least: 1.05}
    also_show:
      - {metric: test_rms, of: raw, over: baseline}
    why: The raw moments' positioning std is at least 5 % above the formulated descriptors'.

  moments_raw_cylinder_head:
    section: "4.8"
    claim: >-
      With the centroid and the raw moments of orders 2 to 5 as inputs, "the precision is from
      6–12% better when these specially formulated descriptors are included."
    experiment: table3_cylinder_head
    variants:
      raw: [models.cylinder_head_moments.descriptor=moments_raw]
    agree_if:
      - {metric: axis_std, of: raw, over: baseline, at_least: 1.05}
    also_show:
      - {metric: test_rms, of: raw, over: baseline}
    why: As for the valve.

  optimiser_valve:
    section: "4.6"
    claim: >-
      "The 'Quickprop' variant of the backpropagation learning rule was used, which provides
      automatic adjustment of the learning rate. Training convergence was achieved after 10,200
      passes through the training set" — for the networks of table 3.
    experiment: table3_valve
    variants:  # Quickprop: ε 0.03, μ 1.75 (models.<m>.max_growth_factor, its default), 10 200 passes
      quickprop: [models.valve_moments.optimizer=quickprop, models.valve_moments.learning_rate=0.03,
                  models.valve_moments.epochs=10200]
      adam: [models.valve_moments.optimizer=adam, models.valve_moments.learning_rate=0.003,
             models.valve_moments.epochs=2000]
    agree_if:
      - {metric: paper_ratio, of: quickprop, at_most: 1.0}
    also_show:
      - {metric: axis_std, of: [quickprop, adam], over: baseline}
      - {metric: test_rms, of: [quickprop, adam], over: baseline}
    why: >-
      Quickprop in 10 200 passes trains a network that positions within the paper's table-3 std
      on every axis; beside it, how it compares with L-BFGS (the baseline) and Adam.

  optimiser_cylinder_head:
    section: "4.6"
    claim: >-
      "The 'Quickprop' variant of the backpropagation learning rule was used […]. Training
      convergence was achieved after 10,200 passes through the training set."
    experiment: table3_cylinder_head
    variants:
      quickprop: [models.cylinder_head_moments.optimizer=quickprop,
                  models.cylinder_head_moments.learning_rate=0.03, models.cylinder_head_moments.epochs=10200]
      adam: [models.cylinder_head_moments.optimizer=adam, models.cylinder_head_moments.learning_rate=0.003,
             models.cylinder_head_moments.epochs=2000]
    agree_if:
      - {metric: paper_ratio, of: quickprop, at_most: 1.0}
    also_show:
      - {metric: axis_std, of: [quickprop, adam], over: baseline}
      - {metric: test_rms, of: [quickprop, adam], over: baseline}
    why: As for the valve.

  servo_gain_points:
    section: "2.3"
    claim: >-
      "The camera is then 'moved' toward the reference position in the negative direction of
      these coordinates" — the whole estimate, gain 1 — converging "after an average of eight
      movement iterations".
    experiment: table1
    variants:
      g05: [+experiments.table1.servo.gain=0.5]
      g15: [+experiments.table1.servo.gain=1.5]
    agree_if:
      - {metric: translation_mm, of: baseline, over: [g05, g15], at_most: 1.15}
      - {metric: rotation_deg, of: baseline, over: [g05, g15], at_most: 1.15}
    also_show:
      - {metric: moves, of: [baseline, g05, g15]}
    why: The full step (the baseline) is within 15 % of a shorter or a longer one, or better.

  servo_gain_cylinder_head:
    section: "2.3, 4.7"
    claim: >-
      The robot moves by the whole estimate (gain 1), "in the negative direction of these
      coordinates", and reaches "a stable pose […] after an average of 5–7 movements".
    experiment: table3_cylinder_head
    variants:
      g05: [+experiments.table3_cylinder_head.servo.gain=0.5]
      g15: [+experiments.table3_cylinder_head.servo.gain=1.5]
    agree_if:
      - {metric: axis_std, of: baseline, over: [g05, g15], at_most: 1.15}
    why: As for the points; the trials make 10 moves, at gain 0.5 once settled (params).

  noise_valve:
    section: "6"
    claim: >-
      "In subsequent tests [43], both the geometric-moment and fine-correction steps of the
      positioning method have shown to be very robust with respect to different perturbations
      such as lighting variations, […] image noise and object defects."
    experiment: table3_valve
    variants:
      noise0: [sensor.noise_std_grey=0.0]
      noise4: [sensor.noise_std_grey=4.0]
      noise8: [sensor.noise_std_grey=8.0]
    agree_if:
      - {metric: converged, of: noise8, at_least: 0.95}
      - {metric: paper_ratio, of: noise8, at_most: 1.0}
    also_show:
      - {metric: axis_std, of: [noise0, noise4, noise8], over: baseline}
    why: >-
      "Very robust": at 4 × our default read noise (σ 8 grey levels) 95 % of the trials still
      converge and every axis stays within the paper's table-3 std.

  noise_cylinder_head:
    section: "6"
    claim: >-
      The geometric-moment step was "very robust with respect to different perturbations such
      as lighting variations, […] image noise" (tests of ref. [43]).
    experiment: table3_cylinder_head
    variants:
      noise0: [sensor.noise_std_grey=0.0]
      noise4: [sensor.noise_std_grey=4.0]
      noise8: [sensor.noise_std_grey=8.0]
    agree_if:
      - {metric: converged, of: noise8, at_least: 0.95}
      - {metric: paper_ratio, of: noise8, at_most: 1.0}
    also_show:
      - {metric: axis_std, of: [noise0, noise4, noise8], over: baseline}
    why: As for the valve.

  lighting_valve:
    section: "4.2"
    claim: >-
      "Due to the sensitivity of geometric moments to variations in pixel grey levels, a
      controlled lighting arrangement was used […]. This ensured contrast and relatively uniform
      illumination."
    experiment: table3_valve
    variants:
      gain10: [sensor.gain_std=0.1]
      offset10: [sensor.offset_std_grey=10.0]
    agree_if:
      - {metric: axis_std, of: gain10, over: baseline, at_least: 1.15}
    also_show:
      - {metric: axis_std, of: offset10, over: baseline}
    why: >-
      "Sensitive": a 10 % per-capture lighting change (5 × our default) raises the positioning
      std by at least 15 %.

  lighting_cylinder_head:
    section: "4.2"
    claim: >-
      "Due to the sensitivity of geometric moments to variations in pixel grey levels, a
      controlled lighting arrangement was used."
    experiment: table3_cylinder_head
    variants:
      gain10: [sensor.gain_std=0.1]
      offset10: [sensor.offset_std_grey=10.0]
    agree_if:
      - {metric: axis_std, of: gain10, over: baseline, at_least: 1.15}
    also_show:
      - {metric: axis_std, of: offset10, over: baseline}
    why: As for the valve.

  # Unseen scenes: a valve and a cylinder head nobody tuned for, each one params edit. Not a
  # claim of the paper's side sections but of its method (tables 2 and 3 on one valve and one
  # cylinder head); the bound is the project's acceptance (1.5 × the paper's std).
  unseen_valve_fourier:
    section: "3.4"
    claim: >-
      Fourier descriptors of the outer contour position the robot relative to "a water valve"
      (table 2): the method, not one object.
    experiment: table2
    variants:
      scale080: [scenes.valve.scale=0.8]
      scale125: [scenes.valve.scale=1.25]
    agree_if:
      - {metric: converged, of: [scale080, scale125], at_least: 0.95}
      - {metric: paper_ratio, of: [scale080, scale125], at_most: 1.5}
    also_show:
      - {metric: axis_std, of: [scale080, scale125], over: baseline}
    why: >-
      A valve 0.8 × and 1.25 × the default (every dimension) converges in 95 % of the trials
      and stays within 1.5 × the paper's table-2 std on every axis.

  unseen_valve_moments:
    section: "4.7"
    claim: >-
      Geometric moments of the gradient image position the robot relative to the valve
      (table 3): the method, not one object.
    experiment: table3_valve
    variants:
      scale080: [scenes.valve.scale=0.8]
      scale125: [scenes.valve.scale=1.25]
    agree_if:
      - {metric: converged, of: [scale080, scale125], at_least: 0.95}
      - {metric: paper_ratio, of: [scale080, scale125], at_most: 1.5}
    also_show:
      - {metric: axis_std, of: [scale080, scale125], over: baseline}
    why: As for the Fourier descriptors, against the paper's table-3 valve std.

  unseen_cylinder_head:
    section: "4.7"
    claim: >-
      Geometric moments position the robot relative to "an automobile engine cylinder head"
      (table 3), a textured relief: the method, not one casting.
    experiment: table3_cylinder_head
    variants:
      texture123: [scenes.cylinder_head.texture_seed=123]
      texture2024: [scenes.cylinder_head.texture_seed=2024]
    agree_if:
      - {metric: converged, of: [texture123, texture2024], at_least: 0.95}
      - {metric: paper_ratio, of: [texture123, texture2024], at_most: 1.5}
    also_show:
      - {metric: axis_std, of: [texture123, texture2024], over: baseline}
    why: >-
      Castings with two other texture seeds converge in 95 % of the trials and stay within
      1.5 × the paper's table-3 cylinder-head std on every axis.

  # Our departures from the paper's literal method (README, "What limits us"): references,
  # the paper's way as the variant, so that the README's "effect" column is measured here.
  choices_table2:
    section: "3.3"
    experiment: table2
    variants:
      pixel_contour: [descriptors.fourier.contour=pixels]
      settle_gain1: [experiments.table2.servo.settle_gain=1.0]
      harmonic: [experiments.table2.servo.settle_gain=1.0, +experiments.table2.servo.settle_schedule=harmonic]
    also_show:
      - {metric: axis_std, of: [pixel_contour, settle_gain1], over: baseline}
      - {metric: axis_rms, of: [pixel_contour, settle_gain1, harmonic], over: baseline}
      - {metric: paper_ratio, of: [pixel_contour, settle_gain1]}
    why: >-
      The Fourier contour through the object's boundary pixels (the paper's) instead of the
      iso-line interpolated between them, and full steps after the stopping rule fired
      (settle_gain 1) instead of half steps, or steps 1, 1/2, 1/3, … (harmonic: the final pose
      is the running average of the estimates).

  choices_table3_valve:
    section: "4.3"
    experiment: table3_valve
    variants:
      noise_floor0: [descriptors.moments.noise_floor=0.0]
      settle_gain1: [experiments.table3_valve.servo.settle_gain=1.0]
      harmonic: [experiments.table3_valve.servo.settle_gain=1.0, +experiments.table3_valve.servo.settle_schedule=harmonic]
    also_show:
      - {metric: axis_std, of: [noise_floor0, settle_gain1], over: baseline}
      - {metric: paper_ratio, of: [noise_floor0, settle_gain1]}
      - {metric: axis_rms, of: harmonic, over: baseline}
    why: >-
      The raw Prewitt image (noise_floor 0, the paper literally) instead of one with 3 × its
      median gradient subtracted, and full steps after the stopping rule fired, or harmonic
      steps (the running average of the estimates).

  choices_table3_cylinder_head:
    section: "4.7"
    experiment: table3_cylinder_head
    variants:
      settle_gain1: [experiments.table3_cylinder_head.servo.settle_gain=1.0]
      moves20: [experiments.table3_cylinder_head.servo.max_moves=20]
      harmonic: [experiments.table3_cylinder_head.servo.settle_gain=1.0,
                 +experiments.table3_cylinder_head.servo.settle_schedule=harmonic]
    also_show:
      - {metric: axis_rms, of: [settle_gain1, moves20, harmonic], over: baseline}
      - {metric: paper_ratio, of: [settle_gain1, moves20, harmonic]}
    why: >-
      Full steps after the stopping rule fired instead of half steps, harmonic steps (the
      running average of the estimates), and 20 moves instead of the paper's 10: the cylinder
      head's estimates about the reference are noisy (1–2 mm), and its true error still falls
      from move to move at move 10.

  reference_weight_table3_cylinder_head:
    section: "issue 9"
    claim: >-
      Fitting the captures about the reference too (models.<m>.reference_weight 1: together as
      much as the training split) lowers the cylinder head's final RMS on most axes, against the
      paper's training set alone (0); twice that weight does about as well.
    experiment: table3_cylinder_head
    variants:
      paper_training: [models.cylinder_head_moments.reference_weight=0.0]
      weight2: [models.cylinder_head_moments.reference_weight=2.0]
    agree_if:
      - {metric: axis_rms, of: [paper_training], over: baseline, axes: median, at_least: 1.2}
      - {metric: converged, of: [paper_training, weight2], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [paper_training, weight2], over: baseline}
      - {metric: paper_rms, of: [baseline, paper_training, weight2], axes: max}
      - {metric: paper_rms, of: [baseline, paper_training, weight2], axes: median}
    why: >-
      A network fitted over the whole ±25 mm, ±15° range answers the captures within ±1 mm,
      ±0.6° of the reference, where every trial ends, 1–2 mm wrong (benchmarks/local_resolution.py),
      two to five times what a linear map fitted on the same captures reads from the same
      descriptor: the fit spends its capacity where the servo only needs a direction. Fitting
      the 128 captures about the reference as well asks the networks to be right where the
      loop's fixed point is. The validation split, the normalisation and the learning curves
      stay the training split's.
  reference_weight_table3_cylinder_head_refined:
    section: "issue 9"
    claim: >-
      The refined cylinder head's fine networks, fitted on their 1 024 captures about the
      reference too (models.cylinder_head_moments_hi_fine.reference_weight 1), end closer than
      fitted on the fine training set alone (0).
    experiment: table3_cylinder_head_refined
    variants:
      paper_training_fine: [models.cylinder_head_moments_hi_fine.reference_weight=0.0]
    agree_if:
      - {metric: axis_rms, of: [paper_training_fine], over: baseline, axes: mean, at_least: 1.2}
    also_show:
      - {metric: converged, of: [paper_training_fine]}
      - {metric: axis_rms, of: [paper_training_fine], over: baseline}
      - {metric: paper_rms, of: [baseline, paper_training_fine], axes: max}
      - {metric: paper_rms, of: [baseline, paper_training_fine], axes: median}
    why: >-
      As for the single-stage networks (reference_weight_table3_cylinder_head), one resolution
      finer: the fine dataset's captures about the reference (cylinder_head_fine_moments: 1 024
      within ±0.5 mm and ±0.3°, where the refined trials end) fitted with its training split.

  frames_table3_cylinder_head:
    section: "issue 9"
    claim: >-
      The cylinder head's final error is the image noise's: averaging the commands of 2 or 4
      frames captured at each pose (servo.frames_per_move) lowers the final RMS by about √2
      or 2.
    experiment: table3_cylinder_head
    variants:
      frames2: [servo.frames_per_move=2]
      frames4: [servo.frames_per_move=4]
    agree_if:
      - {metric: axis_rms, of: [frames4], over: baseline, axes: mean, at_most: 0.7}
      - {metric: converged, of: [frames2, frames4], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [frames2, frames4], over: baseline}
      - {metric: paper_rms, of: [baseline, frames2, frames4], axes: max}
      - {metric: paper_rms, of: [baseline, frames2, frames4], axes: median}
    why: >-
      Every frame has its own read noise and lighting draw; standing still, K frames divide the
      noise's share of a move by √K. Four frames a move should then cut the mean per-axis RMS
      to about 0.5 × if the noise of one image sets it (at most 0.7 × to agree); the rest is
      what the network reads wrong the same way in every frame.

  # References (no claim, no verdict): how far our figures move with nothing but another
  # random draw. A ratio inside this spread cannot tell a variant from the baseline.
  spread_valve:
    section: "–"
    experiment: table3_valve
    variants:
      train_seed1: [models.valve_moments.seed=101]
      train_seed2: [models.valve_moments.seed=102]
      train_seed3: [models.valve_moments.seed=103]
      trial_seed1: [experiments.table3_valve.seed=201]
      trial_seed2: [experiments.table3_valve.seed=202]
    also_show:
      - {metric: axis_std, of: [train_seed1, train_seed2, train_seed3, trial_seed1, trial_seed2], over: baseline}
      - {metric: test_rms, of: [train_seed1, train_seed2, train_seed3], over: baseline}
    why: >-
      The same network retrained from other initial weights (train_seed, params otherwise the
      default), and the default network on other random start poses and sensor noise (trial_seed).

  spread_cylinder_head:
    section: "–"
    experiment: table3_cylinder_head
    variants:
      train_seed1: [models.cylinder_head_moments.seed=101]
      train_seed2: [models.cylinder_head_moments.seed=102]
      train_seed3: [models.cylinder_head_moments.seed=103]
      trial_seed1: [experiments.table3_cylinder_head.seed=201]
      trial_seed2: [experiments.table3_cylinder_head.seed=202]
    also_show:
      - {metric: axis_std, of: [train_seed1, train_seed2, train_seed3, trial_seed1, trial_seed2], over: baseline}
      - {metric: test_rms, of: [train_seed1, train_seed2, train_seed3], over: baseline}
    why: As for the valve.

  # ---------------------------------------------------------------------------------------
  # Robustness (issue 11): the claims of section 6 about the tests of ref. [43], on perturbed
  # trials (experiments.<e>.perturbation, pipeline/perturbations) of the networks trained on
  # unperturbed data, except the light, whose training data is acquired under a light of its
  # own (datasets.<d>.perturbation). The rule of every "very robust" claim: at least 95 % of
  # the trials converge, and the final error (RMS over the converged trials of the final
  # translation's length and rotation's angle: the offset counts, not only the spread) at most
  # twice the unperturbed one. docs/robustness.md reads the verdicts.

  light_direction_valve:
    section: "6"
    claim: >-
      "In subsequent tests [43], both the geometric-moment and fine-correction steps of the
      positioning method have shown to be very robust with respect to different perturbations
      such as lighting variations […]"
    experiment: table3_valve
    variants:  # the network trained under a directional light, tried under it and under it moved
      same_light: [datasets.valve.perturbation=light_train, experiments.table3_valve.perturbation=light_train]
      moved_light: [datasets.valve.perturbation=light_train, experiments.table3_valve.perturbation=light_moved]
      # the same pair at the earlier defaults, one change each: 128 captures within ±1 mm, ±0.6°; torch's L-BFGS
      same_light_wide128: [datasets.valve.perturbation=light_train, experiments.table3_valve.perturbation=light_train,
                           datasets.valve.reference_repeats=128, datasets.valve.reference_jitter_mm=1.0,
                           datasets.valve.reference_jitter_deg=0.6]
      moved_light_wide128: [datasets.valve.perturbation=light_train, experiments.table3_valve.perturbation=light_moved,
                            datasets.valve.reference_repeats=128, datasets.valve.reference_jitter_mm=1.0,
                            datasets.valve.reference_jitter_deg=0.6]
      same_light_lbfgs: [datasets.valve.perturbation=light_train, experiments.table3_valve.perturbation=light_train,
                         models.valve_moments.optimizer=lbfgs]
      moved_light_lbfgs: [datasets.valve.perturbation=light_train, experiments.table3_valve.perturbation=light_moved,
                          models.valve_moments.optimizer=lbfgs]
    agree_if:
      - {metric: converged, of: moved_light, at_least: 0.95}
      - {metric: final_t_mm, of: moved_light, over: same_light, at_most: 2.0}
      - {metric: final_r_deg, of: moved_light, over: same_light, at_most: 2.0}
    also_show:
      - {metric: converged, of: [same_light, moved_light_wide128, moved_light_lbfgs]}
      - {metric: final_t_mm, of: [same_light, moved_light, baseline]}
      - {metric: final_r_deg, of: [same_light, moved_light, baseline]}
      - {metric: final_t_mm, of: moved_light_wide128, over: same_light_wide128}
      - {metric: final_r_deg, of: moved_light_wide128, over: same_light_wide128}
      - {metric: final_t_mm, of: moved_light_lbfgs, over: same_light_lbfgs}
      - {metric: final_r_deg, of: moved_light_lbfgs, over: same_light_lbfgs}
      - {metric: final_t_mm, of: [same_light_wide128, moved_light_wide128, same_light_lbfgs, moved_light_lbfgs]}
    why: >-
      The light moves from azimuth 30°, elevation 45° (training) to 150°, 35° (trials): the
      shading of the valve's faces changes, not only a global gain (the light_* ablations of
      §4.2 vary that). "Very robust": 95 % converge and the final error at most doubles against
      trials under the training light. The *_wide128 and *_lbfgs pairs undo one of the
      defaults' changes of d42d195 each, to see which moved this figure.

  light_direction_cylinder_head:
    section: "6"
    claim: >-
      The geometric-moment step was "very robust with respect to different perturbations such
      as lighting variations" (tests of ref. [43]).
    experiment: table3_cylinder_head
    variants:
      same_light: [datasets.cylinder_head.perturbation=light_train,
                   experiments.table3_cylinder_head.perturbation=light_train]
      moved_light: [datasets.cylinder_head.perturbation=light_train,
                    experiments.table3_cylinder_head.perturbation=light_moved]
    agree_if:
      - {metric: converged, of: moved_light, at_least: 0.95}
      - {metric: final_t_mm, of: moved_light, over: same_light, at_most: 2.0}
      - {metric: final_r_deg, of: moved_light, over: same_light, at_most: 2.0}
    also_show:
      - {metric: converged, of: same_light}
      - {metric: final_t_mm, of: [same_light, moved_light, baseline]}
      - {metric: final_r_deg, of: [same_light, moved_light, baseline]}
    why: >-
      As for the valve; on the cylinder head the moved light moves the ribs' and chamber rims'
      shadows and turns which walls are lit.

  light_direction_table4:
    section: "6"
    claim: >-
      "[…] both the geometric-moment and fine-correction steps of the positioning method have
      shown to be very robust with respect to different perturbations such as lighting
      variations […]"
    experiment: table4
    variants:  # both networks trained under the training light
      same_light: [datasets.cylinder_head.perturbation=light_train, datasets.cylinder_head_fine.perturbation=light_train,
                   two_stage_experiments.table4.perturbation=light_train]
      moved_light: [datasets.cylinder_head.perturbation=light_train,
                    datasets.cylinder_head_fine.perturbation=light_train,
                    two_stage_experiments.table4.perturbation=light_moved]
    agree_if:
      - {metric: converged, of: moved_light, at_least: 0.95}
      - {metric: final_t_mm, of: moved_light, over: same_light, at_most: 2.0}
      - {metric: final_r_deg, of: moved_light, over: same_light, at_most: 2.0}
    also_show:
      - {metric: converged, of: same_light}
      - {metric: final_t_mm, of: [same_light, moved_light, baseline]}
      - {metric: final_r_deg, of: [same_light, moved_light, baseline]}
    why: As for table 3, through both stages (the correlation windows see the moved shadows too).

  generalisation_valve:
    section: "6"
    claim: >-
      "[…] very robust with respect to different perturbations such as […] generalization
      outside the range of training poses […]"
    experiment: table3_valve
    variants:
      wide: ["experiments.table3_valve.ratios=[1,2,3]"]
    agree_if:
      - {metric: converged, of: wide, at_ratio: 2, at_least: 0.95}
      - {metric: final_t_mm, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
      - {metric: final_r_deg, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
    also_show:
      - {metric: converged, of: wide, at_ratio: 3}
      - {metric: final_t_mm, of: wide, at_ratio: 3}
      - {metric: converged_started, of: wide, at_ratio: 3}
    why: >-
      Starts within 2 × the training ranges (±50 mm, ±30°) converge in 95 % of the trials and
      end within twice the error of starts within the training ranges; 3 × is shown.

  generalisation_cylinder_head:
    section: "6"
    claim: >-
      The geometric-moment step was very robust to "generalization outside the range of
      training poses" (tests of ref. [43]).
    experiment: table3_cylinder_head
    variants:
      wide: ["experiments.table3_cylinder_head.ratios=[1,2,3]"]
    agree_if:
      - {metric: converged, of: wide, at_ratio: 2, at_least: 0.95}
      - {metric: final_t_mm, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
      - {metric: final_r_deg, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
    also_show:
      - {metric: converged, of: wide, at_ratio: 3}
      - {metric: final_t_mm, of: wide, at_ratio: 3}
      - {metric: converged_started, of: wide, at_ratio: 3}
    why: As for the valve.

  seeds_generalisation_cylinder_head:
    section: "issue 9"
    claim: >-
      The cylinder head's network converges from starts at twice its training range whatever
      its seeds: retrained from other seeds (the networks, the acquisition, the trials), at
      least 95 % of the trials at 2 × still converge.
    experiment: table3_cylinder_head
    variants:
      wide: ["experiments.table3_cylinder_head.ratios=[1,2,3]"]
      wide_train_seeds: ["experiments.table3_cylinder_head.ratios=[1,2,3]", models.cylinder_head_moments.seed=108]
      wide_data_seeds: ["experiments.table3_cylinder_head.ratios=[1,2,3]", datasets.cylinder_head.seed=105,
                        experiments.table3_cylinder_head.seed=111]
    agree_if:
      - {metric: converged, of: [wide, wide_train_seeds, wide_data_seeds], at_ratio: 2, at_least: 0.95}
    also_show:
      - {metric: converged, of: [wide, wide_train_seeds, wide_data_seeds], at_ratio: 3}
      - {metric: final_t_mm, of: [wide, wide_train_seeds, wide_data_seeds], at_ratio: 2}
      - {metric: final_t_mm, of: [wide, wide_train_seeds, wide_data_seeds], at_ratio: 3}
    why: >-
      The convergence domain (the domain stage, 40 starts a ratio) moved with the networks'
      last bits: 25 % at 5 × before b9fc9c8, 12 % after. This measures the near ratios on 100
      trials at three seed sets; the far ones are shown, not judged.

  generalisation_table4:
    section: "6"
    claim: >-
      "[…] both the geometric-moment and fine-correction steps […] very robust with respect to
      […] generalization outside the range of training poses […]"
    experiment: table4
    variants:
      wide: ["two_stage_experiments.table4.ratios=[1,2,3]"]
    agree_if:
      - {metric: converged, of: wide, at_ratio: 2, at_least: 0.95}
      - {metric: final_t_mm, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
      - {metric: final_r_deg, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
    also_show:
      - {metric: converged, of: wide, at_ratio: 3}
      - {metric: final_t_mm, of: wide, at_ratio: 3}
    why: As for table 3, from 2 × the coarse network's training ranges.

  noise_table4:
    section: "6"
    claim: >-
      "[…] both the geometric-moment and fine-correction steps of the positioning method have
      shown to be very robust with respect to different perturbations such as […] image noise
      […]"
    experiment: table4
    variants:
      noise8: [sensor.noise_std_grey=8.0]
    agree_if:
      - {metric: converged, of: noise8, at_least: 0.95}
      - {metric: final_t_mm, of: noise8, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: noise8, over: baseline, at_most: 2.0}
    also_show:
      - {metric: paper_ratio, of: noise8}
    why: >-
      4 × our default read noise (σ 8 grey levels) through both stages (every network retrained
      on data acquired at that noise, as the noise_* ablations of table 3 do).

  defects_valve:
    section: "6"
    claim: >-
      "[…] very robust with respect to different perturbations such as […] image noise and
      object defects."
    experiment: table3_valve
    variants:
      flawed: [experiments.table3_valve.perturbation=defects_valve]
    agree_if:
      - {metric: converged, of: flawed, at_least: 0.95}
      - {metric: final_t_mm, of: flawed, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: flawed, over: baseline, at_most: 2.0}
    also_show:
      - {metric: paper_ratio, of: flawed}
    why: >-
      The network trained on the flawless valve, tried on one with a spoke missing, 30 mm of its
      wheel's rim broken off, a scratch across its body and a stain on the table (params
      perturbations.defects_valve).

  defects_cylinder_head:
    section: "6"
    claim: >-
      The geometric-moment step was very robust to "object defects" (tests of ref. [43]).
    experiment: table3_cylinder_head
    variants:
      flawed: [experiments.table3_cylinder_head.perturbation=defects_cylinder_head]
    agree_if:
      - {metric: converged, of: flawed, at_least: 0.95}
      - {metric: final_t_mm, of: flawed, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: flawed, over: baseline, at_most: 2.0}
    also_show:
      - {metric: paper_ratio, of: flawed}
    why: >-
      A bolt hole never drilled, a rib's corner chipped, a scratch and an oil stain on the deck
      (perturbations.defects_cylinder_head), on the part the network was trained on without them.

  defects_table4:
    section: "6"
    claim: >-
      "[…] both the geometric-moment and fine-correction steps […] very robust with respect to
      […] object defects."
    experiment: table4
    variants:
      flawed: [two_stage_experiments.table4.perturbation=defects_cylinder_head]
    agree_if:
      - {metric: converged, of: flawed, at_least: 0.95}
      - {metric: final_t_mm, of: flawed, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: flawed, over: baseline, at_most: 2.0}
    why: As for table 3, through both stages.

  # Occlusion. The claim: "particularly robust to even severe cases of partial occlusion,
  # converging to the desired pose from initial poses in which large portions of the object
  # were not visible […]. In fact, occlusion is basically unimportant". Two readings: a plate
  # that hides half the object at the start and leaves (occluded_leaving), and a plate that
  # stays, the sweep of issue 11 item 4 (10–50 % of the object's image; 30 % is judged).
  occlusion_start_valve:
    section: "6"
    claim: >-
      "The method has proven to be particularly robust to even severe cases of partial
      occlusion, converging to the desired pose from initial poses in which large portions of
      the object were not visible […]"
    experiment: table3_valve
    variants:
      half_hidden: [experiments.table3_valve.perturbation=occluded_leaving]
    agree_if:
      - {metric: converged_started, of: half_hidden, at_least: 0.95}
      - {metric: final_t_mm, of: half_hidden, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: half_hidden, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: half_hidden}
      - {metric: converged, of: half_hidden}
    why: >-
      A plate over half the valve's image at the start that slides out of view from the third
      image on (gone by the sixth): the trials that could start converge in 95 % of the cases
      and end within twice the unoccluded error.

  occlusion_start_cylinder_head:
    section: "6"
    claim: >-
      "[…] particularly robust to even severe cases of partial occlusion, converging to the
      desired pose from initial poses in which large portions of the object were not visible […]"
    experiment: table3_cylinder_head
    variants:
      half_hidden: [experiments.table3_cylinder_head.perturbation=occluded_leaving]
    agree_if:
      - {metric: converged_started, of: half_hidden, at_least: 0.95}
      - {metric: final_t_mm, of: half_hidden, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: half_hidden, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: half_hidden}
      - {metric: converged, of: half_hidden}
    why: As for the valve.

  occlusion_start_table4:
    section: "6"
    claim: >-
      "[…] particularly robust to even severe cases of partial occlusion, converging to the
      desired pose from initial poses in which large portions of the object were not visible […]"
    experiment: table4
    variants:
      half_hidden: [two_stage_experiments.table4.perturbation=occluded_leaving]
    agree_if:
      - {metric: converged_started, of: half_hidden, at_least: 0.95}
      - {metric: final_t_mm, of: half_hidden, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: half_hidden, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: half_hidden}
      - {metric: converged, of: half_hidden}
    why: As for table 3, through both stages.

  occlusion_valve:
    section: "6"
    claim: >-
      "The method has proven to be particularly robust to even severe cases of partial
      occlusion […] In fact, occlusion is basically unimportant, since the neural network has
      learned to associate the global 'appearance' of the image […] with pose over the entire
      workspace."
    experiment: table3_valve
    variants:
      occ10: [experiments.table3_valve.perturbation=occluded, perturbations.occluded.occluder.fraction=0.1]
      occ20: [experiments.table3_valve.perturbation=occluded, perturbations.occluded.occluder.fraction=0.2]
      occ30: [experiments.table3_valve.perturbation=occluded]
      occ40: [experiments.table3_valve.perturbation=occluded, perturbations.occluded.occluder.fraction=0.4]
      occ50: [experiments.table3_valve.perturbation=occluded, perturbations.occluded.occluder.fraction=0.5]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
    also_show:
      - {metric: converged, of: [occ10, occ20, occ40, occ50]}
      - {metric: final_t_mm, of: [occ10, occ20, occ30, occ40, occ50], over: baseline}
      - {metric: no_start, of: [occ40, occ50]}
    why: >-
      A plate fixed in the world, 300 mm from the camera, over 10–50 % of the valve's image at
      the reference pose (the trials end there: the occlusion stays). "Severe": 30 %; robust:
      95 % converge and the final error at most doubles.

  occlusion_cylinder_head:
    section: "6"
    claim: >-
      "[…] particularly robust to even severe cases of partial occlusion […] occlusion is
      basically unimportant […]"
    experiment: table3_cylinder_head
    variants:
      occ10: [experiments.table3_cylinder_head.perturbation=occluded, perturbations.occluded.occluder.fraction=0.1]
      occ20: [experiments.table3_cylinder_head.perturbation=occluded, perturbations.occluded.occluder.fraction=0.2]
      occ30: [experiments.table3_cylinder_head.perturbation=occluded]
      occ40: [experiments.table3_cylinder_head.perturbation=occluded, perturbations.occluded.occluder.fraction=0.4]
      occ50: [experiments.table3_cylinder_head.perturbation=occluded, perturbations.occluded.occluder.fraction=0.5]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
    also_show:
      - {metric: converged, of: [occ10, occ20, occ40, occ50]}
      - {metric: final_t_mm, of: [occ10, occ20, occ30, occ40, occ50], over: baseline}
      - {metric: no_start, of: [occ40, occ50]}
    why: As for the valve.

  occlusion_table4:
    section: "6"
    claim: >-
      "[…] particularly robust to even severe cases of partial occlusion […] occlusion is
      basically unimportant […]"
    experiment: table4
    variants:
      occ10: [two_stage_experiments.table4.perturbation=occluded, perturbations.occluded.occluder.fraction=0.1]
      occ20: [two_stage_experiments.table4.perturbation=occluded, perturbations.occluded.occluder.fraction=0.2]
      occ30: [two_stage_experiments.table4.perturbation=occluded]
      occ40: [two_stage_experiments.table4.perturbation=occluded, perturbations.occluded.occluder.fraction=0.4]
      occ50: [two_stage_experiments.table4.perturbation=occluded, perturbations.occluded.occluder.fraction=0.5]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
    also_show:
      - {metric: converged, of: [occ10, occ20, occ40, occ50]}
      - {metric: final_t_mm, of: [occ10, occ20, occ30, occ40, occ50], over: baseline}
      - {metric: no_start, of: [occ40, occ50]}
    why: As for table 3, through both stages (a correlation window under the plate is lost).

  occlusion_valve_fourier:
    section: "–"
    experiment: table2
    variants:
      occ10: [experiments.table2.perturbation=occluded, perturbations.occluded.occluder.fraction=0.1]
      occ20: [experiments.table2.perturbation=occluded, perturbations.occluded.occluder.fraction=0.2]
      occ30: [experiments.table2.perturbation=occluded]
      occ40: [experiments.table2.perturbation=occluded, perturbations.occluded.occluder.fraction=0.4]
      occ50: [experiments.table2.perturbation=occluded, perturbations.occluded.occluder.fraction=0.5]
    also_show:
      - {metric: converged, of: [occ10, occ20, occ30, occ40, occ50]}
      - {metric: final_t_mm, of: [occ10, occ20, occ30, occ40, occ50], over: baseline}
    why: >-
      The occlusion sweep for the Fourier descriptors of the outer contour (table 2), which the
      paper's claim does not name: the plate, darker than the back-lit table, joins the valve's
      silhouette.

  outside_valve:
    section: "6"
    claim: >-
      "[…] converging to the desired pose from initial poses in which large portions of the
      object were not visible, either because they were occluded by other parts of the object,
      or else fell outside the image boundary."
    experiment: table3_valve
    variants:
      out30: [experiments.table3_valve.perturbation=start_outside]
    agree_if:
      - {metric: converged_started, of: out30, at_least: 0.95}
      - {metric: final_t_mm, of: out30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: out30, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: out30}
      - {metric: converged, of: out30}
    why: >-
      Each start pose of table 3 pushed sideways until 30 % of the valve's image at the
      reference is outside the left image; the trials that could start converge in 95 % of the
      cases and end within twice the error of starts with the whole object in view.

  outside_cylinder_head:
    section: "6"
    claim: >-
      "[…] converging to the desired pose from initial poses in which large portions of the
      object were not visible, either because they were occluded […] or else fell outside the
      image boundary."
    experiment: table3_cylinder_head
    variants:
      out30: [experiments.table3_cylinder_head.perturbation=start_outside]
    agree_if:
      - {metric: converged_started, of: out30, at_least: 0.95}
      - {metric: final_t_mm, of: out30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: out30, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: out30}
      - {metric: converged, of: out30}
    why: >-
      As for the valve: 30 % of what the left camera sees at the reference (the part is larger
      than the view) is out of view at the start.

  outside_table4:
    section: "6"
    claim: >-
      "[…] converging to the desired pose from initial poses in which large portions of the
      object were not visible, either because they were occluded […] or else fell outside the
      image boundary."
    experiment: table4
    variants:
      out30: [two_stage_experiments.table4.perturbation=start_outside]
    agree_if:
      - {metric: converged_started, of: out30, at_least: 0.95}
      - {metric: final_t_mm, of: out30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: out30, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: out30}
      - {metric: converged, of: out30}
    why: As for table 3, through both stages.

  analytic_fail_points:
    section: "6"
    claim: >-
      "In fact, occlusion is basically unimportant, since the neural network has learned to
      associate the global 'appearance' of the image […] with pose over the entire workspace.
      Analytic feature-based methods would generally fail in these cases unless provided with a
      3D object model or special mechanisms for dealing with missing features."
    experiment: table1
    variants:  # table1's starts within the training range (ratio 1), the network and its analytic peers
      network_occluded: [experiments.table1.perturbation=occluded_dot, "experiments.table1.ratios=[1]"]
      ibvs_occluded: [experiments.table1.model=points4_ibvs, experiments.table1.perturbation=occluded_dot,
                      "experiments.table1.ratios=[1]"]
      pbvs_occluded: [experiments.table1.model=points4_pbvs, experiments.table1.perturbation=occluded_dot,
                      "experiments.table1.ratios=[1]"]
      network_outside: [experiments.table1.perturbation=start_outside, "experiments.table1.ratios=[1]"]
      ibvs_outside: [experiments.table1.model=points4_ibvs, experiments.table1.perturbation=start_outside,
                     "experiments.table1.ratios=[1]"]
      pbvs_outside: [experiments.table1.model=points4_pbvs, experiments.table1.perturbation=start_outside,
                     "experiments.table1.ratios=[1]"]
    agree_if:
      - {metric: converged, of: [network_occluded, network_outside], at_least: 0.9}
      - {metric: converged, of: [ibvs_occluded, pbvs_occluded, ibvs_outside, pbvs_outside], at_most: 0.5}
    also_show:
      - {metric: no_start, of: [network_occluded, ibvs_occluded, pbvs_occluded]}
      - {metric: no_start, of: [network_outside, ibvs_outside, pbvs_outside]}
      - {metric: translation_mm, of: [network_occluded, ibvs_occluded, pbvs_occluded]}
    why: >-
      Four points, one of them under a plate (fixed in the world, 300 mm away: perturbations
      occluded_dot), or 30 % of the dots' image out of view at the start: the network (on its
      points descriptor) converges in 90 % of the trials while point IBVS and PnP PBVS (the
      table1_ibvs and table1_pbvs controllers) converge in at most half.

  # The fixed point at the reference (issue 9): each precision switch off in turn.
  fixed_point_table2:
    section: "issue 9"
    claim: >-
      The servo should settle where the reference image was taken, not where the network's fit
      error happens to be zero: a reference averaged over captures about the reference, the
      networks' mean error there subtracted, and an ensemble of networks each lower the final
      error a robot sees (per-axis RMS, the offset counted).
    experiment: table2
    variants:
      no_subtraction: ["++experiments.table2.servo.subtract_reference_estimate=false"]
      one_capture: [datasets.valve.reference_repeats=0, models.valve_fourier.reference_weight=0.0]
      one_network: [models.valve_fourier.networks=1]
    agree_if:
      - {metric: axis_rms, of: [no_subtraction, one_capture, one_network], over: baseline, axes: mean, at_least: 1.0}
    also_show:
      - {metric: axis_rms, of: [no_subtraction, one_capture, one_network], over: baseline, axes: max}
      - {metric: final_t_mm, of: [baseline, no_subtraction, one_capture, one_network]}
      - {metric: final_r_deg, of: [baseline, no_subtraction, one_capture, one_network]}
      - {metric: converged, of: [no_subtraction, one_capture, one_network]}
    why: >-
      Each switch off in turn, the others left on: without the subtraction the servo settles
      at the networks' own zero; with one reference capture (the paper's) the reference
      descriptor and the subtracted error rest on one noisy image; with one network there is no
      averaging of the fit error. Each should leave the per-axis RMS, averaged over the axes,
      at least as large as with all three on.

  fixed_point_table3_valve:
    section: "issue 9"
    claim: >-
      The servo should settle where the reference image was taken, not where the network's fit
      error happens to be zero: a reference averaged over captures about the reference, the
      networks' mean error there subtracted, and an ensemble of networks each lower the final
      error a robot sees (per-axis RMS, the offset counted).
    experiment: table3_valve
    variants:
      no_subtraction: ["++experiments.table3_valve.servo.subtract_reference_estimate=false"]
      one_capture: [datasets.valve.reference_repeats=0]
      one_network: [models.valve_moments.networks=1]
    agree_if:
      - {metric: axis_rms, of: [no_subtraction, one_capture, one_network], over: baseline, axes: mean, at_least: 1.0}
    also_show:
      - {metric: axis_rms, of: [no_subtraction, one_capture, one_network], over: baseline, axes: max}
      - {metric: final_t_mm, of: [baseline, no_subtraction, one_capture, one_network]}
      - {metric: final_r_deg, of: [baseline, no_subtraction, one_capture, one_network]}
      - {metric: converged, of: [no_subtraction, one_capture, one_network]}
    why: >-
      Each switch off in turn, the others left on: without the subtraction the servo settles
      at the networks' own zero; with one reference capture (the paper's) the reference
      descriptor and the subtracted error rest on one noisy image; with one network there is no
      averaging of the fit error. Each should leave the per-axis RMS, averaged over the axes,
      at least as large as with all three on.

  fixed_point_table3_cylinder_head:
    section: "issue 9"
    claim: >-
      The servo should settle where the reference image was taken, not where the network's fit
      error happens to be zero: a reference averaged over captures about the reference, the
      networks' mean error there subtracted, and an ensemble of networks each lower the final
      error a robot sees (per-axis RMS, the offset counted).
    experiment: table3_cylinder_head
    variants:
      no_subtraction: ["++experiments.table3_cylinder_head.servo.subtract_reference_estimate=false"]
      one_capture: [datasets.cylinder_head.reference_repeats=0, models.cylinder_head_moments.reference_weight=0.0]
      one_network: [models.cylinder_head_moments.networks=1]
    agree_if:
      - {metric: axis_rms, of: [no_subtraction, one_capture, one_network], over: baseline, axes: mean, at_least: 1.0}
    also_show:
      - {metric: axis_rms, of: [no_subtraction, one_capture, one_network], over: baseline, axes: max}
      - {metric: final_t_mm, of: [baseline, no_subtraction, one_capture, one_network]}
      - {metric: final_r_deg, of: [baseline, no_subtraction, one_capture, one_network]}
      - {metric: converged, of: [no_subtraction, one_capture, one_network]}
    why: >-
      Each switch off in turn, the others left on: without the subtraction the servo settles
      at the networks' own zero; with one reference capture (the paper's) the reference
      descriptor and the subtracted error rest on one noisy image; with one network there is no
      averaging of the fit error. Each should leave the per-axis RMS, averaged over the axes,
      at least as large as with all three on.

  # Seed stability (issue 9): the same figure from other training, acquisition and trial seeds.
  seeds_table2:
    section: "issue 9"
    claim: >-
      A figure describes the method, not one trained network: retrained from other seeds
      (the networks' initial weights, the acquisition, the trials), no axis's final RMS moves by more than 1.5 ×.
    experiment: table2
    variants:
      train_seeds: [models.valve_fourier.seed=106]
      data_seeds: [datasets.valve.seed=104, experiments.table2.seed=109]
      train_seeds2: [models.valve_fourier.seed=306]
      data_seeds2: [datasets.valve.seed=204, experiments.table2.seed=209]
    agree_if:
      - {metric: axis_rms, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], at_least: 0.95}
    also_show:
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2], axes: max}
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2], axes: median}
      - {metric: final_t_mm, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2]}
      - {metric: final_r_deg, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2]}
    why: >-
      train_seeds, train_seeds2: every network of the ensemble from other initial weights and
      batches; data_seeds, data_seeds2: another acquisition (poses, robot and sensor draws) and
      other trial starts.
      Each axis's RMS (offset and spread) within 1.5 × of the default seeds', either way.

  seeds_table3_valve:
    section: "issue 9"
    claim: >-
      A figure describes the method, not one trained network: retrained from other seeds
      (the networks' initial weights, the acquisition, the trials), no axis's final RMS moves by more than 1.5 ×.
    experiment: table3_valve
    variants:
      train_seeds: [models.valve_moments.seed=107]
      data_seeds: [datasets.valve.seed=104, experiments.table3_valve.seed=110]
      train_seeds2: [models.valve_moments.seed=307]
      data_seeds2: [datasets.valve.seed=204, experiments.table3_valve.seed=210]
    agree_if:
      - {metric: axis_rms, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], at_least: 0.95}
    also_show:
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2], axes: max}
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2], axes: median}
      - {metric: final_t_mm, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2]}
      - {metric: final_r_deg, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2]}
    why: >-
      train_seeds, train_seeds2: every network of the ensemble from other initial weights and
      batches; data_seeds, data_seeds2: another acquisition (poses, robot and sensor draws) and
      other trial starts.
      Each axis's RMS (offset and spread) within 1.5 × of the default seeds', either way.

  seeds_table3_cylinder_head:
    section: "issue 9"
    claim: >-
      A figure describes the method, not one trained network: retrained from other seeds
      (the networks' initial weights, the acquisition, the trials), no axis's final RMS moves by more than 1.5 ×.
    experiment: table3_cylinder_head
    variants:
      train_seeds: [models.cylinder_head_moments.seed=108]
      data_seeds: [datasets.cylinder_head.seed=105, experiments.table3_cylinder_head.seed=111]
      train_seeds2: [models.cylinder_head_moments.seed=308]
      data_seeds2: [datasets.cylinder_head.seed=205, experiments.table3_cylinder_head.seed=211]
    agree_if:
      - {metric: axis_rms, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], at_least: 0.95}
    also_show:
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2], axes: max}
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2], axes: median}
      - {metric: final_t_mm, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2]}
      - {metric: final_r_deg, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2]}
    why: >-
      train_seeds, train_seeds2: every network of the ensemble from other initial weights and
      batches; data_seeds, data_seeds2: another acquisition (poses, robot and sensor draws) and
      other trial starts.
      Each axis's RMS (offset and spread) within 1.5 × of the default seeds', either way.

  seeds_table4:
    section: "issue 9"
    claim: >-
      A figure describes the method, not one trained network: retrained from other seeds
      (both stages' networks, both acquisitions, the trials), no axis's final RMS moves by more than 1.5 ×.
    experiment: table4
    variants:
      train_seeds: [models.cylinder_head_moments.seed=108, models.cylinder_head_correlation.seed=114]
      data_seeds: [datasets.cylinder_head.seed=105, datasets.cylinder_head_fine.seed=113, two_stage_experiments.table4.seed=112]
      train_seeds2: [models.cylinder_head_moments.seed=308, models.cylinder_head_correlation.seed=314]
      data_seeds2: [datasets.cylinder_head.seed=205, datasets.cylinder_head_fine.seed=213, two_stage_experiments.table4.seed=212]
    agree_if:
      - {metric: axis_rms, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [train_seeds, data_seeds, train_seeds2, data_seeds2], at_least: 0.95}
    also_show:
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2], axes: max}
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2], axes: median}
      - {metric: final_t_mm, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2]}
      - {metric: final_r_deg, of: [baseline, train_seeds, data_seeds, train_seeds2, data_seeds2]}
    why: >-
      train_seeds, train_seeds2: every network of the ensemble from other initial weights and
      batches; data_seeds, data_seeds2: another acquisition (poses, robot and sensor draws) and
      other trial starts.
      Each axis's RMS (offset and spread) within 1.5 × of the default seeds', either way.

  seeds_table3_cylinder_head_refined:
    section: "issue 9"
    claim: >-
      A figure describes the method, not one trained network: retrained from other seeds
      (both stages' networks, both acquisitions, the trials), no axis's final RMS moves by more than 1.5 ×.
    experiment: table3_cylinder_head_refined
    variants:
      train_seeds: [models.cylinder_head_moments.seed=108, models.cylinder_head_moments_hi_fine.seed=118]
      data_seeds: [datasets.cylinder_head.seed=105, datasets.cylinder_head_fine_moments.seed=113, two_stage_experiments.table3_cylinder_head_refined.seed=111]
    agree_if:
      - {metric: axis_rms, of: [train_seeds, data_seeds], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [train_seeds, data_seeds], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [train_seeds, data_seeds], at_least: 0.95}
    also_show:
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds], axes: max}
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds], axes: median}
      - {metric: final_t_mm, of: [baseline, train_seeds, data_seeds]}
      - {metric: final_r_deg, of: [baseline, train_seeds, data_seeds]}
    why: >-
      train_seeds: every network of the ensemble from other initial weights and batches;
      data_seeds: another acquisition (poses, robot and sensor draws) and other trial starts.
      Each axis's RMS (offset and spread) within 1.5 × of the default seeds', either way.

  seeds_table2_refined:
    section: "issue 9"
    claim: >-
      A figure describes the method, not one trained network: retrained from other seeds
      (both stages' networks, both acquisitions, the trials), no axis's final RMS moves by more than 1.5 ×.
    experiment: table2_refined
    variants:
      train_seeds: [models.valve_fourier.seed=106, models.valve_fourier_fine.seed=116]
      data_seeds: [datasets.valve.seed=104, datasets.valve_fine.seed=115, two_stage_experiments.table2_refined.seed=109]
    agree_if:
      - {metric: axis_rms, of: [train_seeds, data_seeds], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [train_seeds, data_seeds], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [train_seeds, data_seeds], at_least: 0.95}
    also_show:
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds], axes: max}
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds], axes: median}
      - {metric: final_t_mm, of: [baseline, train_seeds, data_seeds]}
      - {metric: final_r_deg, of: [baseline, train_seeds, data_seeds]}
    why: >-
      train_seeds: every network of both stages' ensembles from other initial weights and
      batches; data_seeds: both acquisitions and the trial starts from other seeds (the
      coarse acquisition's as in seeds_table2 and seeds_table3_valve). Each axis's RMS within
      1.5 × of the default seeds', either way; the refined rows' target is 0.3 × the paper's.

  seeds_table3_valve_refined:
    section: "issue 9"
    claim: >-
      A figure describes the method, not one trained network: retrained from other seeds
      (both stages' networks, both acquisitions, the trials), no axis's final RMS moves by more than 1.5 ×.
    experiment: table3_valve_refined
    variants:
      train_seeds: [models.valve_moments.seed=107, models.valve_moments_fine.seed=117]
      data_seeds: [datasets.valve.seed=104, datasets.valve_fine.seed=115, two_stage_experiments.table3_valve_refined.seed=110]
    agree_if:
      - {metric: axis_rms, of: [train_seeds, data_seeds], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [train_seeds, data_seeds], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [train_seeds, data_seeds], at_least: 0.95}
    also_show:
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds], axes: max}
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds], axes: median}
      - {metric: final_t_mm, of: [baseline, train_seeds, data_seeds]}
      - {metric: final_r_deg, of: [baseline, train_seeds, data_seeds]}
    why: >-
      train_seeds: every network of both stages' ensembles from other initial weights and
      batches; data_seeds: both acquisitions and the trial starts from other seeds (the
      coarse acquisition's as in seeds_table2 and seeds_table3_valve). Each axis's RMS within
      1.5 × of the default seeds', either way; the refined rows' target is 0.3 × the paper's.

  reference_weight_table2:
    section: "issue 9"
    claim: >-
      Fitting the valve's captures about the reference too (models.valve_fourier.reference_weight 1:
      together as much as the training split) lowers table 2's final RMS, against the paper's
      training set alone (0).
    experiment: table2
    variants:
      paper_training: [models.valve_fourier.reference_weight=0.0]
    agree_if:
      - {metric: axis_rms, of: [paper_training], over: baseline, axes: mean, at_least: 1.2}
      - {metric: converged, of: [paper_training], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [paper_training], over: baseline}
      - {metric: paper_rms, of: [baseline, paper_training], axes: max}
      - {metric: paper_rms, of: [baseline, paper_training], axes: median}
    why: >-
      As for the cylinder head (reference_weight_table3_cylinder_head): the 1 024 captures
      within ±0.25 mm and ±0.15° of the reference, where the valve's trials end, fitted with the
      training split. With the paper's training set alone table 2's smallest axes also moved with
      the data by up to 1.56 × (seeds_table2 at c821b5f).

  seeds_reference_weight_table3_valve:
    section: "issue 9"
    claim: >-
      Fitting the valve's captures about the reference too (models.valve_moments.reference_weight 1)
      lowers table 3 valve's final RMS, and the figure holds for the method: retrained from other
      seeds, no axis's final RMS moves by more than 1.5 ×.
    experiment: table3_valve
    variants:
      rw1: [models.valve_moments.reference_weight=1.0]
      rw1_train_seeds: [models.valve_moments.reference_weight=1.0, models.valve_moments.seed=107]
      rw1_data_seeds: [models.valve_moments.reference_weight=1.0, datasets.valve.seed=104, experiments.table3_valve.seed=110]
    agree_if:
      - {metric: axis_rms, of: [rw1], over: baseline, axes: mean, at_most: 0.85}
      - {metric: axis_rms, of: [rw1_train_seeds, rw1_data_seeds], over: rw1, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [rw1_train_seeds, rw1_data_seeds], over: rw1, axes: min, at_least: 0.667}
      - {metric: converged, of: [rw1, rw1_train_seeds, rw1_data_seeds], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [rw1], over: baseline}
      - {metric: paper_rms, of: [baseline, rw1, rw1_train_seeds, rw1_data_seeds], axes: max}
      - {metric: paper_rms, of: [baseline, rw1, rw1_train_seeds, rw1_data_seeds], axes: median}
    why: >-
      The valve's moments network (table 3) keeps the paper's training set alone: fitted on the
      1 024 captures about the reference as well, one exploratory run made its worst axis worse
      (Rz 0.34 → 0.37 ×, Ty 0.14 → 0.21 ×). This entry measures it over seeds.

  seeds_networks5_table2:
    section: "issue 9"
    claim: >-
      More networks in the ensemble make the figure hold for the method: with five networks a
      model instead of three, retrained from other seeds, no axis's final RMS moves by more than 1.5 ×.
    experiment: table2
    variants:
      five: [models.valve_fourier.networks=5]
      five_train_seeds: [models.valve_fourier.networks=5, models.valve_fourier.seed=106]
      five_data_seeds: [models.valve_fourier.networks=5, datasets.valve.seed=104, experiments.table2.seed=109]
    agree_if:
      - {metric: axis_rms, of: [five_train_seeds, five_data_seeds], over: five, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [five_train_seeds, five_data_seeds], over: five, axes: min, at_least: 0.667}
      - {metric: converged, of: [five, five_train_seeds, five_data_seeds], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [five], over: baseline, axes: max}
      - {metric: axis_rms, of: [five], over: baseline, axes: mean}
      - {metric: final_t_mm, of: [baseline, five, five_train_seeds, five_data_seeds]}
      - {metric: final_r_deg, of: [baseline, five, five_train_seeds, five_data_seeds]}
    why: >-
      The seeds_table2 entry with networks: 5 for every model of the experiment, judged against
      the five-network figure at the default seeds: the networks' fit errors at the reference
      average out as 1/√K, so their seed-to-seed change should shrink; the five-over-baseline rows say
      what the two extra networks do to the figure itself.

  seeds_networks5_table3_valve:
    section: "issue 9"
    claim: >-
      More networks in the ensemble make the figure hold for the method: with five networks a
      model instead of three, retrained from other seeds, no axis's final RMS moves by more than 1.5 ×.
    experiment: table3_valve
    variants:
      five: [models.valve_moments.networks=5]
      five_train_seeds: [models.valve_moments.networks=5, models.valve_moments.seed=107]
      five_data_seeds: [models.valve_moments.networks=5, datasets.valve.seed=104, experiments.table3_valve.seed=110]
    agree_if:
      - {metric: axis_rms, of: [five_train_seeds, five_data_seeds], over: five, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [five_train_seeds, five_data_seeds], over: five, axes: min, at_least: 0.667}
      - {metric: converged, of: [five, five_train_seeds, five_data_seeds], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [five], over: baseline, axes: max}
      - {metric: axis_rms, of: [five], over: baseline, axes: mean}
      - {metric: final_t_mm, of: [baseline, five, five_train_seeds, five_data_seeds]}
      - {metric: final_r_deg, of: [baseline, five, five_train_seeds, five_data_seeds]}
    why: >-
      The seeds_table3_valve entry with networks: 5 for every model of the experiment, judged against
      the five-network figure at the default seeds: the networks' fit errors at the reference
      average out as 1/√K, so their seed-to-seed change should shrink; the five-over-baseline rows say
      what the two extra networks do to the figure itself.

  seeds_networks5_table3_cylinder_head_refined:
    section: "issue 9"
    claim: >-
      More networks in the ensemble make the figure hold for the method: with five networks a
      model instead of three, retrained from other seeds, no axis's final RMS moves by more than 1.5 ×.
    experiment: table3_cylinder_head_refined
    variants:
      five: [models.cylinder_head_moments.networks=5, models.cylinder_head_moments_hi_fine.networks=5]
      five_train_seeds: [models.cylinder_head_moments.networks=5, models.cylinder_head_moments_hi_fine.networks=5, models.cylinder_head_moments.seed=108, models.cylinder_head_moments_hi_fine.seed=118]
      five_data_seeds: [models.cylinder_head_moments.networks=5, models.cylinder_head_moments_hi_fine.networks=5, datasets.cylinder_head.seed=105, datasets.cylinder_head_fine_moments.seed=113, two_stage_experiments.table3_cylinder_head_refined.seed=111]
    agree_if:
      - {metric: axis_rms, of: [five_train_seeds, five_data_seeds], over: five, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [five_train_seeds, five_data_seeds], over: five, axes: min, at_least: 0.667}
      - {metric: converged, of: [five, five_train_seeds, five_data_seeds], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [five], over: baseline, axes: max}
      - {metric: axis_rms, of: [five], over: baseline, axes: mean}
      - {metric: final_t_mm, of: [baseline, five, five_train_seeds, five_data_seeds]}
      - {metric: final_r_deg, of: [baseline, five, five_train_seeds, five_data_seeds]}
    why: >-
      The seeds_table3_cylinder_head_refined entry with networks: 5 for every model of the experiment, judged against
      the five-network figure at the default seeds: the networks' fit errors at the reference
      average out as 1/√K, so their seed-to-seed change should shrink; the five-over-baseline rows say
      what the two extra networks do to the figure itself.

  seeds_networks4_table3_cylinder_head_refined:
    section: "issue 9"
    claim: >-
      Four networks a model instead of three: retrained from other seeds, no axis's final RMS
      moves by more than 1.5 ×.
    experiment: table3_cylinder_head_refined
    variants:
      four: [models.cylinder_head_moments.networks=4, models.cylinder_head_moments_hi_fine.networks=4]
      four_train_seeds: [models.cylinder_head_moments.networks=4, models.cylinder_head_moments_hi_fine.networks=4, models.cylinder_head_moments.seed=108, models.cylinder_head_moments_hi_fine.seed=118]
      four_data_seeds: [models.cylinder_head_moments.networks=4, models.cylinder_head_moments_hi_fine.networks=4, datasets.cylinder_head.seed=105, datasets.cylinder_head_fine_moments.seed=113, two_stage_experiments.table3_cylinder_head_refined.seed=111]
    agree_if:
      - {metric: axis_rms, of: [four_train_seeds, four_data_seeds], over: four, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [four_train_seeds, four_data_seeds], over: four, axes: min, at_least: 0.667}
      - {metric: converged, of: [four, four_train_seeds, four_data_seeds], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [four], over: baseline, axes: max}
      - {metric: axis_rms, of: [four], over: baseline, axes: mean}
      - {metric: final_t_mm, of: [baseline, four, four_train_seeds, four_data_seeds]}
      - {metric: final_r_deg, of: [baseline, four, four_train_seeds, four_data_seeds]}
    why: >-
      As seeds_networks5_table3_cylinder_head_refined with four networks: on a 2-core machine the
      pool trains two networks at a time, so a third leaves a core idle and a fourth costs no wall time.

  reference_bias_table3_cylinder_head_refined:
    section: "issue 9"
    claim: >-
      Taking each fine network's error at the reference as the intercept of a quadratic fit over
      its captures about the reference (models.cylinder_head_moments_hi_fine.reference_bias
      intercept, the default), not their mean, lowers the refined cylinder head's mean per-axis
      final RMS, at the default seeds and at other data seeds.
    experiment: table3_cylinder_head_refined
    variants:
      mean: [models.cylinder_head_moments_hi_fine.reference_bias=mean]
      data_seeds: [datasets.cylinder_head.seed=105, datasets.cylinder_head_fine_moments.seed=113, two_stage_experiments.table3_cylinder_head_refined.seed=111]
      mean_data_seeds: [models.cylinder_head_moments_hi_fine.reference_bias=mean, datasets.cylinder_head.seed=105, datasets.cylinder_head_fine_moments.seed=113, two_stage_experiments.table3_cylinder_head_refined.seed=111]
    agree_if:
      - {metric: axis_rms, of: [mean], over: baseline, axes: mean, at_least: 1.05}
      - {metric: axis_rms, of: [mean_data_seeds], over: data_seeds, axes: mean, at_least: 1.05}
      - {metric: converged, of: [mean, mean_data_seeds], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [mean], over: baseline}
      - {metric: axis_rms, of: [mean_data_seeds], over: data_seeds}
      - {metric: paper_rms, of: [baseline, mean, data_seeds, mean_data_seeds], axes: max}
      - {metric: paper_rms, of: [baseline, mean, data_seeds, mean_data_seeds], axes: median}
    why: >-
      The networks' mean error over the captures (mirrored pairs within ±0.5 mm and ±0.3°) holds,
      besides their error at the reference, the curvature of their answer over that jitter, and
      the servo settles off the reference by about as much. At ac81f0b (the mean) the two differed
      by −0.06 mm in Tx and 0.02° in Rx, about the final offsets of those axes (Tx −0.10 mm, Rx
      0.04°). Measured first the other way round at 6e0ed4f: the intercept over the mean 0.97 at
      the default seeds and 0.84 at the data seeds, the offsets smaller and the spread larger.

  reference_bias_table2:
    section: "issue 9"
    claim: >-
      The same for table 2 (models.valve_fourier.reference_bias intercept, the default): a lower
      mean per-axis final RMS than with the mean, at the default and at other data seeds.
    experiment: table2
    variants:
      mean: [models.valve_fourier.reference_bias=mean]
      data_seeds: [datasets.valve.seed=104, experiments.table2.seed=109]
      mean_data_seeds: [models.valve_fourier.reference_bias=mean, datasets.valve.seed=104, experiments.table2.seed=109]
    agree_if:
      - {metric: axis_rms, of: [mean], over: baseline, axes: mean, at_least: 1.05}
      - {metric: axis_rms, of: [mean_data_seeds], over: data_seeds, axes: mean, at_least: 1.05}
      - {metric: converged, of: [mean, mean_data_seeds], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [mean], over: baseline}
      - {metric: axis_rms, of: [mean_data_seeds], over: data_seeds}
      - {metric: paper_rms, of: [baseline, mean, data_seeds, mean_data_seeds], axes: max}
      - {metric: paper_rms, of: [baseline, mean, data_seeds, mean_data_seeds], axes: median}
    why: >-
      At ac81f0b (the mean) the intercept and the mean differed by about the final offsets of
      table 2's Tx, Tz and Ry (0.03 mm, −0.03 mm, 0.02°); with the intercept (6e0ed4f) those
      offsets were 0.00, 0.01 mm and 0.01°, and the intercept over the mean 0.91 at the default
      seeds and 0.95 at the data seeds.

  reference_bias_table1:
    section: "issue 9"
    claim: >-
      The points network's error at the reference as the quadratic intercept over its 128
      captures (models.points4_points.reference_bias intercept), not their mean, lowers table 1's
      mean per-axis final RMS.
    experiment: table1
    variants:
      intercept: [models.points4_points.reference_bias=intercept]
    agree_if:
      - {metric: axis_rms, of: [intercept], over: baseline, axes: mean, at_most: 0.95}
      - {metric: converged, of: [intercept], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [intercept], over: baseline}
      - {metric: final_t_mm, of: [baseline, intercept]}
      - {metric: final_r_deg, of: [baseline, intercept]}
    why: >-
      At 8cda53a the difference between the two predicts a third of table 1's Rx offset
      (−0.018° of −0.047°) and its Tz offset (−0.027 of −0.025 mm), but not Tx's (−0.018 against
      +0.013 mm); the captures spread over ±2 mm and ±0.12°, and the network does not fit them.

  reference_bias_table3_cylinder_head:
    section: "issue 9"
    claim: >-
      The same for the single-stage cylinder head (models.cylinder_head_moments.reference_bias
      intercept), whose captures spread over ±1 mm and ±0.6°: a lower mean per-axis final RMS.
    experiment: table3_cylinder_head
    variants:
      intercept: [models.cylinder_head_moments.reference_bias=intercept]
    agree_if:
      - {metric: axis_rms, of: [intercept], over: baseline, axes: mean, at_most: 0.95}
      - {metric: converged, of: [intercept], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [intercept], over: baseline}
      - {metric: paper_rms, of: [baseline, intercept], axes: max}
      - {metric: paper_rms, of: [baseline, intercept], axes: median}
    why: >-
      At ac81f0b the difference predicts Tz's offset (−0.74 against −0.62 mm) but the opposite sign of
      Tx's (−0.40 against +0.58 mm): the ten-move trials do not all settle at the networks'
      fixed point, so this entry may well disagree.

  captures_table3_cylinder_head:
    section: "issue 9"
    claim: >-
      With 128 captures about the reference instead of 1 024 (both fitted, reference_weight 1)
      the cylinder head's figure at the default seeds is about the same (mean per-axis RMS within
      0.8–1.25 ×); what the 1 024 buy is the figure's seed stability (seeds_table3_cylinder_head).
    experiment: table3_cylinder_head
    variants:
      c128: [datasets.cylinder_head.reference_repeats=128]
    agree_if:
      - {metric: axis_rms, of: [c128], over: baseline, axes: mean, at_most: 1.25}
      - {metric: axis_rms, of: [c128], over: baseline, axes: mean, at_least: 0.8}
      - {metric: converged, of: [c128], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [c128], over: baseline}
      - {metric: paper_rms, of: [baseline, c128], axes: max}
      - {metric: paper_rms, of: [baseline, c128], axes: median}
    why: >-
      The networks fit the captures about the reference (reference_weight). With 128 of them,
      seeds_table3_cylinder_head disagreed at fbc1a2d: the default seeds' Tx carried a 0.37 mm
      offset that another acquisition did not (0.61 ×), Tx being an axis the descriptor
      resolves poorly within ±1 mm; with 1 024, two more seed sets agreed (0.82–1.31 ×). Eight
      times the captures shrink the standard error of what the networks fit there by √8.

  seeds_reference_jitter_table3_cylinder_head:
    section: "issue 9"
    claim: >-
      Captures close about the reference make the figure hold for the method: 1 024 captures
      within ±0.25 mm and ±0.15° instead of ±1 mm and ±0.6°, retrained from other seeds, no
      axis's final RMS moves by more than 1.5 ×.
    experiment: table3_cylinder_head
    variants:
      near: [datasets.cylinder_head.reference_repeats=1024, datasets.cylinder_head.reference_jitter_mm=0.25,
             datasets.cylinder_head.reference_jitter_deg=0.15]
      near_train_seeds: [datasets.cylinder_head.reference_repeats=1024, datasets.cylinder_head.reference_jitter_mm=0.25,
                         datasets.cylinder_head.reference_jitter_deg=0.15, models.cylinder_head_moments.seed=108]
      near_data_seeds: [datasets.cylinder_head.reference_repeats=1024, datasets.cylinder_head.reference_jitter_mm=0.25,
                        datasets.cylinder_head.reference_jitter_deg=0.15, datasets.cylinder_head.seed=105, experiments.table3_cylinder_head.seed=111]
    agree_if:
      - {metric: axis_rms, of: [near_train_seeds, near_data_seeds], over: near, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [near_train_seeds, near_data_seeds], over: near, axes: min, at_least: 0.667}
      - {metric: converged, of: [near, near_train_seeds, near_data_seeds], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [near], over: baseline, axes: max}
      - {metric: axis_rms, of: [near], over: baseline, axes: mean}
      - {metric: paper_ratio, of: [near, near_train_seeds, near_data_seeds]}
      - {metric: final_t_mm, of: [baseline, near, near_train_seeds, near_data_seeds]}
      - {metric: final_r_deg, of: [baseline, near, near_train_seeds, near_data_seeds]}
    why: >-
      The seeds_reference_jitter_table2 entry for table3_cylinder_head's scene and network.

  seeds_reference_wide_table3_cylinder_head:
    section: "issue 9"
    claim: >-
      Captures spread over where the trials end make the figure hold for the method: 1 024
      captures within ±2 mm and ±1.2° instead of 128 within ±1 mm and ±0.6°, retrained from
      other seeds, no axis's final RMS moves by more than 1.5 ×.
    experiment: table3_cylinder_head
    variants:
      wide: [datasets.cylinder_head.reference_repeats=1024, datasets.cylinder_head.reference_jitter_mm=2.0,
             datasets.cylinder_head.reference_jitter_deg=1.2]
      wide_train_seeds: [datasets.cylinder_head.reference_repeats=1024, datasets.cylinder_head.reference_jitter_mm=2.0,
                         datasets.cylinder_head.reference_jitter_deg=1.2, models.cylinder_head_moments.seed=108]
      wide_data_seeds: [datasets.cylinder_head.reference_repeats=1024, datasets.cylinder_head.reference_jitter_mm=2.0,
                        datasets.cylinder_head.reference_jitter_deg=1.2, datasets.cylinder_head.seed=105,
                        experiments.table3_cylinder_head.seed=111]
    agree_if:
      - {metric: axis_rms, of: [wide_train_seeds, wide_data_seeds], over: wide, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [wide_train_seeds, wide_data_seeds], over: wide, axes: min, at_least: 0.667}
      - {metric: converged, of: [wide, wide_train_seeds, wide_data_seeds], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [wide], over: baseline, axes: max}
      - {metric: axis_rms, of: [wide], over: baseline, axes: mean}
      - {metric: paper_ratio, of: [wide, wide_train_seeds, wide_data_seeds]}
      - {metric: final_t_mm, of: [baseline, wide, wide_train_seeds, wide_data_seeds]}
      - {metric: final_r_deg, of: [baseline, wide, wide_train_seeds, wide_data_seeds]}
    why: >-
      The cylinder head's trials end 1–2 mm from the reference, and with captures within
      ±0.25 mm the subtracted mean error was not the one where they end (a +4 mm Tz offset):
      captures spread twice as wide as the default, over where the trials end.

  lbfgs_table2:
    section: "issue 13"
    claim: >-
      scipy's L-BFGS-B in float64 numpy (optimizer: lbfgsb, the default) and torch's L-BFGS
      (optimizer: lbfgs) train networks that position alike, within the seed-to-seed spread.
    experiment: table2
    variants:
      lbfgs: [models.valve_fourier.optimizer=lbfgs]
    agree_if:
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [lbfgs], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: mean}
      - {metric: final_t_mm, of: [baseline, lbfgs]}
      - {metric: final_r_deg, of: [baseline, lbfgs]}
    why: >-
      The same loss, penalty, initial weights, splits and model selection, another L-BFGS
      implementation in another precision: the networks differ as another seed's would, so the
      figure should move no more than the seeds_* entries allow (1.5 × either way, per axis).

  lbfgs_table3_valve:
    section: "issue 13"
    claim: >-
      scipy's L-BFGS-B in float64 numpy (optimizer: lbfgsb, the default) and torch's L-BFGS
      (optimizer: lbfgs) train networks that position alike, within the seed-to-seed spread.
    experiment: table3_valve
    variants:
      lbfgs: [models.valve_moments.optimizer=lbfgs]
    agree_if:
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [lbfgs], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: mean}
      - {metric: final_t_mm, of: [baseline, lbfgs]}
      - {metric: final_r_deg, of: [baseline, lbfgs]}
    why: >-
      The same loss, penalty, initial weights, splits and model selection, another L-BFGS
      implementation in another precision: the networks differ as another seed's would, so the
      figure should move no more than the seeds_* entries allow (1.5 × either way, per axis).

  lbfgs_table3_cylinder_head:
    section: "issue 13"
    claim: >-
      scipy's L-BFGS-B in float64 numpy (optimizer: lbfgsb, the default) and torch's L-BFGS
      (optimizer: lbfgs) train networks that position alike, within the seed-to-seed spread.
    experiment: table3_cylinder_head
    variants:
      lbfgs: [models.cylinder_head_moments.optimizer=lbfgs]
    agree_if:
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [lbfgs], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: mean}
      - {metric: final_t_mm, of: [baseline, lbfgs]}
      - {metric: final_r_deg, of: [baseline, lbfgs]}
    why: >-
      The same loss, penalty, initial weights, splits and model selection, another L-BFGS
      implementation in another precision: the networks differ as another seed's would, so the
      figure should move no more than the seeds_* entries allow (1.5 × either way, per axis).

  lbfgs_table4:
    section: "issue 13"
    claim: >-
      scipy's L-BFGS-B in float64 numpy (optimizer: lbfgsb, the default) and torch's L-BFGS
      (optimizer: lbfgs) train networks that position alike, within the seed-to-seed spread.
    experiment: table4
    variants:
      lbfgs: [models.cylinder_head_moments.optimizer=lbfgs, models.cylinder_head_correlation.optimizer=lbfgs]
    agree_if:
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [lbfgs], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [lbfgs], over: baseline, axes: mean}
      - {metric: final_t_mm, of: [baseline, lbfgs]}
      - {metric: final_r_deg, of: [baseline, lbfgs]}
    why: >-
      The same loss, penalty, initial weights, splits and model selection, another L-BFGS
      implementation in another precision: the networks differ as another seed's would, so the
      figure should move no more than the seeds_* entries allow (1.5 × either way, per axis).

  captures_wide_table2:
    section: "issue 9"
    claim: >-
      The valve's reference captures (1 024 within ±0.25 mm and ±0.15°, where its trials end)
      give a lower final RMS than 128 within ±1 mm and ±0.6° (the cylinder head's spread).
    experiment: table2
    variants:
      wide128: [datasets.valve.reference_repeats=128, datasets.valve.reference_jitter_mm=1.0,
                datasets.valve.reference_jitter_deg=0.6]
    agree_if:
      - {metric: axis_rms, of: [wide128], over: baseline, axes: mean, at_least: 1.0}
      - {metric: converged, of: [wide128], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [wide128], over: baseline, axes: max}
      - {metric: paper_ratio, of: [baseline, wide128]}
      - {metric: final_t_mm, of: [baseline, wide128]}
      - {metric: final_r_deg, of: [baseline, wide128]}
    why: >-
      The subtracted mean error is the networks' mean over the captures; a fit error that
      curves over ±1 mm has a mean that is not its value where the valve's trials end, a few
      tenths of a millimetre from the reference.

  captures_wide_table3_valve:
    section: "issue 9"
    claim: >-
      The valve's reference captures (1 024 within ±0.25 mm and ±0.15°, where its trials end)
      give a lower final RMS than 128 within ±1 mm and ±0.6° (the cylinder head's spread).
    experiment: table3_valve
    variants:
      wide128: [datasets.valve.reference_repeats=128, datasets.valve.reference_jitter_mm=1.0,
                datasets.valve.reference_jitter_deg=0.6]
    agree_if:
      - {metric: axis_rms, of: [wide128], over: baseline, axes: mean, at_least: 1.0}
      - {metric: converged, of: [wide128], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [wide128], over: baseline, axes: max}
      - {metric: paper_ratio, of: [baseline, wide128]}
      - {metric: final_t_mm, of: [baseline, wide128]}
      - {metric: final_r_deg, of: [baseline, wide128]}
    why: >-
      The subtracted mean error is the networks' mean over the captures; a fit error that
      curves over ±1 mm has a mean that is not its value where the valve's trials end, a few
      tenths of a millimetre from the reference.

  coverage_table2:
    section: "issue 9"
    claim: >-
      Images that change smoothly with the pose lower the final RMS: the valve's coverage on
      16 × 16 samples a pixel (the default; 4 × 4 makes the image piecewise constant in the pose
      below a quarter pixel) and the Fourier descriptor's iso-line contour (the default; the
      boundary pixels of a 2× enlargement move in half-pixel steps) each do better than the
      coarser one.
    experiment: table2
    variants:
      ss4: [scenes.valve.coverage_supersample=4]
      half_pixel_contour: [descriptors.fourier.contour=pixels, descriptors.fourier.upsample=2]
      ss4_half_pixel_contour: [scenes.valve.coverage_supersample=4, descriptors.fourier.contour=pixels,
                               descriptors.fourier.upsample=2]
    agree_if:
      - {metric: axis_rms, of: [ss4, half_pixel_contour, ss4_half_pixel_contour], over: baseline, axes: mean, at_least: 1.0}
      - {metric: converged, of: [ss4, half_pixel_contour, ss4_half_pixel_contour], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [ss4, half_pixel_contour, ss4_half_pixel_contour], over: baseline, axes: max}
      - {metric: paper_rms, of: [baseline, ss4, half_pixel_contour, ss4_half_pixel_contour], axes: max}
      - {metric: paper_rms, of: [baseline, ss4, half_pixel_contour, ss4_half_pixel_contour], axes: median}
      - {metric: final_t_mm, of: [baseline, ss4, half_pixel_contour, ss4_half_pixel_contour]}
      - {metric: final_r_deg, of: [baseline, ss4, half_pixel_contour, ss4_half_pixel_contour]}
    why: >-
      Every image of the scene is rendered again (acquisition and trials) for the ss4 variants;
      ss4_half_pixel_contour is the pipeline as it was before both became the defaults. Mean
      per-axis RMS over the default's at least 1 for each.

  coverage_table3_valve:
    section: "issue 9"
    claim: >-
      Images that change smoothly with the pose lower the final RMS: the valve's coverage on
      16 × 16 samples a pixel (the default) does better than on 4 × 4, where the image is
      piecewise constant in the pose below a quarter pixel.
    experiment: table3_valve
    variants:
      ss4: [scenes.valve.coverage_supersample=4]
    agree_if:
      - {metric: axis_rms, of: [ss4], over: baseline, axes: mean, at_least: 1.0}
      - {metric: converged, of: [ss4], at_least: 0.95}
    also_show:
      - {metric: axis_rms, of: [ss4], over: baseline, axes: max}
      - {metric: paper_rms, of: [baseline, ss4], axes: max}
      - {metric: paper_rms, of: [baseline, ss4], axes: median}
      - {metric: final_t_mm, of: [baseline, ss4]}
      - {metric: final_r_deg, of: [baseline, ss4]}
    why: >-
      As coverage_table2, for the moments network (the moments need no contour). The seeds
      entries measure the spread across seeds at the defaults.

  # Issue 29: every section-6 entry again for the robust positioners (table3_valve_robust,
  # table3_cylinder_head_robust, table4_robust: a network trained on augmented samples, then robust
  # IBVS on correlation windows; docs/robustness.md). The rules are the entries' own, unchanged;
  # the occlusion sweeps add that 95 % converge at 10 % and 20 % too. Their `baseline` is the robust
  # experiment's own unperturbed trials.
  light_direction_valve_robust:
    section: "6"
    claim: >-
      "[…] both the geometric-moment and fine-correction steps of the positioning method have shown to be very robust with respect to different perturbations such as lighting variations […]"
    experiment: table3_valve_robust
    variants:
      same_light: [datasets.valve_robust.perturbation=light_train, two_stage_experiments.table3_valve_robust.perturbation=light_train]
      moved_light: [datasets.valve_robust.perturbation=light_train, two_stage_experiments.table3_valve_robust.perturbation=light_moved]
    agree_if:
      - {metric: converged, of: moved_light, at_least: 0.95}
      - {metric: final_t_mm, of: moved_light, over: same_light, at_most: 2.0}
      - {metric: final_r_deg, of: moved_light, over: same_light, at_most: 2.0}
    also_show:
      - {metric: converged, of: same_light}
      - {metric: final_t_mm, of: [same_light, moved_light, baseline]}
      - {metric: final_r_deg, of: [same_light, moved_light, baseline]}
    why: >-
      As light_direction_valve, for the robust positioner: its reference and captures under the training light (the augmented samples under lights drawn 15° clear of it and of the moved light), trials under the training light and under the moved one.
  generalisation_valve_robust:
    section: "6"
    claim: >-
      "[…] very robust with respect to different perturbations such as […] generalization outside the range of training poses […]"
    experiment: table3_valve_robust
    variants:
      wide: ["two_stage_experiments.table3_valve_robust.ratios=[1,2,3]"]
    agree_if:
      - {metric: converged, of: wide, at_ratio: 2, at_least: 0.95}
      - {metric: final_t_mm, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
      - {metric: final_r_deg, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
    also_show:
      - {metric: converged, of: wide, at_ratio: 3}
      - {metric: final_t_mm, of: wide, at_ratio: 3}
    why: >-
      As generalisation_valve: starts within 2 × the coarse network's training ranges (±50 mm, ±30°); its partly out-of-view training samples reach farther sideways only.
  noise_valve_robust:
    section: "6"
    claim: >-
      "In subsequent tests [43], both the geometric-moment and fine-correction steps of the positioning method have shown to be very robust with respect to different perturbations such as lighting variations, […] image noise and object defects."
    experiment: table3_valve_robust
    variants:
      noise4: [sensor.noise_std_grey=4.0]
      noise8: [sensor.noise_std_grey=8.0]
    agree_if:
      - {metric: converged, of: noise8, at_least: 0.95}
      - {metric: paper_ratio, of: noise8, at_most: 1.0}
    also_show:
      - {metric: axis_std, of: [noise4, noise8], over: baseline}
    why: >-
      As noise_valve: at 4 × the read noise 95 % converge and every axis stays within the paper's table-3 std.
  defects_valve_robust:
    section: "6"
    claim: >-
      "[…] very robust with respect to different perturbations such as […] image noise and object defects."
    experiment: table3_valve_robust
    variants:
      flawed: [two_stage_experiments.table3_valve_robust.perturbation=defects_valve]
    agree_if:
      - {metric: converged, of: flawed, at_least: 0.95}
      - {metric: final_t_mm, of: flawed, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: flawed, over: baseline, at_most: 2.0}
    also_show:
      - {metric: paper_ratio, of: flawed}
    why: >-
      As defects_valve: the flaws of perturbations.defects_valve on the part the robust positioner's reference shows whole (its augmented samples drew other flaws, from other seeds).
  occlusion_start_valve_robust:
    section: "6"
    claim: >-
      "[…] particularly robust to even severe cases of partial occlusion, converging to the desired pose from initial poses in which large portions of the object were not visible […]"
    experiment: table3_valve_robust
    variants:
      half_hidden: [two_stage_experiments.table3_valve_robust.perturbation=occluded_leaving]
    agree_if:
      - {metric: converged_started, of: half_hidden, at_least: 0.95}
      - {metric: final_t_mm, of: half_hidden, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: half_hidden, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: half_hidden}
      - {metric: converged, of: half_hidden}
    why: >-
      As occlusion_start_valve: half the object hidden at the start, the plate sliding out of view from the third image on.
  occlusion_valve_robust:
    section: "6"
    claim: >-
      "[…] particularly robust to even severe cases of partial occlusion […] In fact, occlusion is basically unimportant […]"
    experiment: table3_valve_robust
    variants:
      occ10: [two_stage_experiments.table3_valve_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.1]
      occ20: [two_stage_experiments.table3_valve_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.2]
      occ30: [two_stage_experiments.table3_valve_robust.perturbation=occluded]
      occ40: [two_stage_experiments.table3_valve_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.4]
      occ50: [two_stage_experiments.table3_valve_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.5]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
      - {metric: converged, of: [occ10, occ20], at_least: 0.95}
    also_show:
      - {metric: converged, of: [occ40, occ50]}
      - {metric: final_t_mm, of: [occ10, occ20, occ30, occ40, occ50], over: baseline}
      - {metric: final_r_deg, of: [occ10, occ20, occ30, occ40, occ50], over: baseline}
      - {metric: no_start, of: [occ40, occ50]}
    why: >-
      As occlusion_valve: the plate appears after the reference was taken and stays (fixed in the world, 300 mm away, over 10–50 % of the object's image at the reference); issue 29 adds 95 % converged at 10 % and 20 %.
  outside_valve_robust:
    section: "6"
    claim: >-
      "[…] converging to the desired pose from initial poses in which large portions of the object were not visible, either because they were occluded […] or else fell outside the image boundary."
    experiment: table3_valve_robust
    variants:
      out30: [two_stage_experiments.table3_valve_robust.perturbation=start_outside]
    agree_if:
      - {metric: converged_started, of: out30, at_least: 0.95}
      - {metric: final_t_mm, of: out30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: out30, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: out30}
      - {metric: converged, of: out30}
    why: >-
      As outside_valve: each start pushed sideways until 30 % of the object's image at the reference is out of view.
  clutter_valve_robust:
    section: "6"
    claim: >-
      "The method has proven to be particularly robust to even severe cases of partial occlusion […] In fact, occlusion is basically unimportant […]"
    experiment: table3_valve_robust
    variants:
      occ30: [two_stage_experiments.table3_valve_robust.perturbation=clutter, two_stage_experiments.table3_valve_robust.reference=scene]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
    why: >-
      Issue 29's second reading of the claim: the plate (perturbations.clutter, a square over 30 % of the object's image, 300 mm away) is already in the reference image and stays; the reference is taken again in the trials' scene (reference: scene), the networks never saw it. The rule is the occlusion entries'.
  clutter_valve:
    section: "6"
    claim: >-
      "The method has proven to be particularly robust to even severe cases of partial occlusion […] In fact, occlusion is basically unimportant […]"
    experiment: table3_valve
    variants:
      occ30: [experiments.table3_valve.perturbation=clutter, experiments.table3_valve.reference=scene]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
    why: >-
      clutter_valve_robust's trials for the paper's positioner (table3_valve): the clutter already in its reference.
  heldout_valve_robust:
    section: "issue 29"
    claim: >-
      The robust positioner's section-6 figures hold on perturbations no entry drew and nobody tuned for: other plates (seeds, shapes, sizes, greys), other flaws, another light; within 1.5 × the entries' figures, at least 90 % converged.
    experiment: table3_valve_robust
    variants:
      occ30: [two_stage_experiments.table3_valve_robust.perturbation=occluded]
      plate_a: [two_stage_experiments.table3_valve_robust.perturbation=heldout_plate_a]
      plate_b: [two_stage_experiments.table3_valve_robust.perturbation=heldout_plate_b]
      plate_c: [two_stage_experiments.table3_valve_robust.perturbation=heldout_plate_c]
      plate_d: [two_stage_experiments.table3_valve_robust.perturbation=heldout_plate_d]
      plate_e: [two_stage_experiments.table3_valve_robust.perturbation=heldout_plate_e]
      flawed: [two_stage_experiments.table3_valve_robust.perturbation=defects_valve]
      other_flaws: [two_stage_experiments.table3_valve_robust.perturbation=heldout_defects_valve]
      moved_light: [datasets.valve_robust.perturbation=light_train, two_stage_experiments.table3_valve_robust.perturbation=light_moved]
      other_light: [datasets.valve_robust.perturbation=light_train, two_stage_experiments.table3_valve_robust.perturbation=heldout_light]
    agree_if:
      - {metric: converged, of: [plate_a, plate_b, plate_c, plate_d, plate_e, other_flaws, other_light], at_least: 0.9}
      - {metric: final_t_mm, of: [plate_a, plate_b, plate_c, plate_d, plate_e], over: occ30, at_most: 1.5}
      - {metric: final_r_deg, of: [plate_a, plate_b, plate_c, plate_d, plate_e], over: occ30, at_most: 1.5}
      - {metric: final_t_mm, of: other_flaws, over: flawed, at_most: 1.5}
      - {metric: final_r_deg, of: other_flaws, over: flawed, at_most: 1.5}
      - {metric: final_t_mm, of: other_light, over: moved_light, at_most: 1.5}
      - {metric: final_r_deg, of: other_light, over: moved_light, at_most: 1.5}
    also_show:
      - {metric: final_t_mm, of: [occ30, plate_a, plate_b, plate_c, plate_d, plate_e, flawed, other_flaws, moved_light, other_light], over: baseline}
    why: >-
      The perturbations heldout_* of params.yaml, defined before any was run: a square plate from another seed, a smaller disc 310 mm away of grey 80, a larger square of grey 100; the flaws from seeds 71 and 72; a light at azimuth -60°, elevation 55°; plates d and e (a disc over 20 %, 280 mm away, grey 110; a square over 30 %, 320 mm away, grey 70), defined after plate b had shown the bias that a lost window's neighbours carry, and run only with its mend. Each against the entry it varies (occ30, flawed, moved_light, the same variants as the entries').
  light_direction_cylinder_head_robust:
    section: "6"
    claim: >-
      "[…] both the geometric-moment and fine-correction steps of the positioning method have shown to be very robust with respect to different perturbations such as lighting variations […]"
    experiment: table3_cylinder_head_robust
    variants:
      same_light: [datasets.cylinder_head_robust.perturbation=light_train, two_stage_experiments.table3_cylinder_head_robust.perturbation=light_train]
      moved_light: [datasets.cylinder_head_robust.perturbation=light_train, two_stage_experiments.table3_cylinder_head_robust.perturbation=light_moved]
    agree_if:
      - {metric: converged, of: moved_light, at_least: 0.95}
      - {metric: final_t_mm, of: moved_light, over: same_light, at_most: 2.0}
      - {metric: final_r_deg, of: moved_light, over: same_light, at_most: 2.0}
    also_show:
      - {metric: converged, of: same_light}
      - {metric: final_t_mm, of: [same_light, moved_light, baseline]}
      - {metric: final_r_deg, of: [same_light, moved_light, baseline]}
    why: >-
      As light_direction_cylinder_head, for the robust positioner: its reference and captures under the training light (the augmented samples under lights drawn 15° clear of it and of the moved light), trials under the training light and under the moved one.
  generalisation_cylinder_head_robust:
    section: "6"
    claim: >-
      "[…] very robust with respect to different perturbations such as […] generalization outside the range of training poses […]"
    experiment: table3_cylinder_head_robust
    variants:
      wide: ["two_stage_experiments.table3_cylinder_head_robust.ratios=[1,2,3]"]
    agree_if:
      - {metric: converged, of: wide, at_ratio: 2, at_least: 0.95}
      - {metric: final_t_mm, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
      - {metric: final_r_deg, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
    also_show:
      - {metric: converged, of: wide, at_ratio: 3}
      - {metric: final_t_mm, of: wide, at_ratio: 3}
    why: >-
      As generalisation_cylinder_head: starts within 2 × the coarse network's training ranges (±50 mm, ±30°); its partly out-of-view training samples reach farther sideways only.
  noise_cylinder_head_robust:
    section: "6"
    claim: >-
      "In subsequent tests [43], both the geometric-moment and fine-correction steps of the positioning method have shown to be very robust with respect to different perturbations such as lighting variations, […] image noise and object defects."
    experiment: table3_cylinder_head_robust
    variants:
      noise4: [sensor.noise_std_grey=4.0]
      noise8: [sensor.noise_std_grey=8.0]
    agree_if:
      - {metric: converged, of: noise8, at_least: 0.95}
      - {metric: paper_ratio, of: noise8, at_most: 1.0}
    also_show:
      - {metric: axis_std, of: [noise4, noise8], over: baseline}
    why: >-
      As noise_cylinder_head: at 4 × the read noise 95 % converge and every axis stays within the paper's table-3 std.
  defects_cylinder_head_robust:
    section: "6"
    claim: >-
      "[…] very robust with respect to different perturbations such as […] image noise and object defects."
    experiment: table3_cylinder_head_robust
    variants:
      flawed: [two_stage_experiments.table3_cylinder_head_robust.perturbation=defects_cylinder_head]
    agree_if:
      - {metric: converged, of: flawed, at_least: 0.95}
      - {metric: final_t_mm, of: flawed, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: flawed, over: baseline, at_most: 2.0}
    also_show:
      - {metric: paper_ratio, of: flawed}
    why: >-
      As defects_cylinder_head: the flaws of perturbations.defects_cylinder_head on the part the robust positioner's reference shows whole (its augmented samples drew other flaws, from other seeds).
  occlusion_start_cylinder_head_robust:
    section: "6"
    claim: >-
      "[…] particularly robust to even severe cases of partial occlusion, converging to the desired pose from initial poses in which large portions of the object were not visible […]"
    experiment: table3_cylinder_head_robust
    variants:
      half_hidden: [two_stage_experiments.table3_cylinder_head_robust.perturbation=occluded_leaving]
    agree_if:
      - {metric: converged_started, of: half_hidden, at_least: 0.95}
      - {metric: final_t_mm, of: half_hidden, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: half_hidden, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: half_hidden}
      - {metric: converged, of: half_hidden}
    why: >-
      As occlusion_start_cylinder_head: half the object hidden at the start, the plate sliding out of view from the third image on.
  occlusion_cylinder_head_robust:
    section: "6"
    claim: >-
      "[…] particularly robust to even severe cases of partial occlusion […] In fact, occlusion is basically unimportant […]"
    experiment: table3_cylinder_head_robust
    variants:
      occ10: [two_stage_experiments.table3_cylinder_head_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.1]
      occ20: [two_stage_experiments.table3_cylinder_head_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.2]
      occ30: [two_stage_experiments.table3_cylinder_head_robust.perturbation=occluded]
      occ40: [two_stage_experiments.table3_cylinder_head_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.4]
      occ50: [two_stage_experiments.table3_cylinder_head_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.5]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
      - {metric: converged, of: [occ10, occ20], at_least: 0.95}
    also_show:
      - {metric: converged, of: [occ40, occ50]}
      - {metric: final_t_mm, of: [occ10, occ20, occ30, occ40, occ50], over: baseline}
      - {metric: final_r_deg, of: [occ10, occ20, occ30, occ40, occ50], over: baseline}
      - {metric: no_start, of: [occ40, occ50]}
    why: >-
      As occlusion_cylinder_head: the plate appears after the reference was taken and stays (fixed in the world, 300 mm away, over 10–50 % of the object's image at the reference); issue 29 adds 95 % converged at 10 % and 20 %.
  outside_cylinder_head_robust:
    section: "6"
    claim: >-
      "[…] converging to the desired pose from initial poses in which large portions of the object were not visible, either because they were occluded […] or else fell outside the image boundary."
    experiment: table3_cylinder_head_robust
    variants:
      out30: [two_stage_experiments.table3_cylinder_head_robust.perturbation=start_outside]
    agree_if:
      - {metric: converged_started, of: out30, at_least: 0.95}
      - {metric: final_t_mm, of: out30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: out30, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: out30}
      - {metric: converged, of: out30}
    why: >-
      As outside_cylinder_head: each start pushed sideways until 30 % of the object's image at the reference is out of view.
  clutter_cylinder_head_robust:
    section: "6"
    claim: >-
      "The method has proven to be particularly robust to even severe cases of partial occlusion […] In fact, occlusion is basically unimportant […]"
    experiment: table3_cylinder_head_robust
    variants:
      occ30: [two_stage_experiments.table3_cylinder_head_robust.perturbation=clutter, two_stage_experiments.table3_cylinder_head_robust.reference=scene]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
    why: >-
      Issue 29's second reading of the claim: the plate (perturbations.clutter, a square over 30 % of the object's image, 300 mm away) is already in the reference image and stays; the reference is taken again in the trials' scene (reference: scene), the networks never saw it. The rule is the occlusion entries'.
  clutter_cylinder_head:
    section: "6"
    claim: >-
      "The method has proven to be particularly robust to even severe cases of partial occlusion […] In fact, occlusion is basically unimportant […]"
    experiment: table3_cylinder_head
    variants:
      occ30: [experiments.table3_cylinder_head.perturbation=clutter, experiments.table3_cylinder_head.reference=scene]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
    why: >-
      clutter_cylinder_head_robust's trials for the paper's positioner (table3_cylinder_head): the clutter already in its reference.
  heldout_cylinder_head_robust:
    section: "issue 29"
    claim: >-
      The robust positioner's section-6 figures hold on perturbations no entry drew and nobody tuned for: other plates (seeds, shapes, sizes, greys), other flaws, another light; within 1.5 × the entries' figures, at least 90 % converged.
    experiment: table3_cylinder_head_robust
    variants:
      occ30: [two_stage_experiments.table3_cylinder_head_robust.perturbation=occluded]
      plate_a: [two_stage_experiments.table3_cylinder_head_robust.perturbation=heldout_plate_a]
      plate_b: [two_stage_experiments.table3_cylinder_head_robust.perturbation=heldout_plate_b]
      plate_c: [two_stage_experiments.table3_cylinder_head_robust.perturbation=heldout_plate_c]
      plate_d: [two_stage_experiments.table3_cylinder_head_robust.perturbation=heldout_plate_d]
      plate_e: [two_stage_experiments.table3_cylinder_head_robust.perturbation=heldout_plate_e]
      flawed: [two_stage_experiments.table3_cylinder_head_robust.perturbation=defects_cylinder_head]
      other_flaws: [two_stage_experiments.table3_cylinder_head_robust.perturbation=heldout_defects_cylinder_head]
      moved_light: [datasets.cylinder_head_robust.perturbation=light_train, two_stage_experiments.table3_cylinder_head_robust.perturbation=light_moved]
      other_light: [datasets.cylinder_head_robust.perturbation=light_train, two_stage_experiments.table3_cylinder_head_robust.perturbation=heldout_light]
    agree_if:
      - {metric: converged, of: [plate_a, plate_b, plate_c, plate_d, plate_e, other_flaws, other_light], at_least: 0.9}
      - {metric: final_t_mm, of: [plate_a, plate_b, plate_c, plate_d, plate_e], over: occ30, at_most: 1.5}
      - {metric: final_r_deg, of: [plate_a, plate_b, plate_c, plate_d, plate_e], over: occ30, at_most: 1.5}
      - {metric: final_t_mm, of: other_flaws, over: flawed, at_most: 1.5}
      - {metric: final_r_deg, of: other_flaws, over: flawed, at_most: 1.5}
      - {metric: final_t_mm, of: other_light, over: moved_light, at_most: 1.5}
      - {metric: final_r_deg, of: other_light, over: moved_light, at_most: 1.5}
    also_show:
      - {metric: final_t_mm, of: [occ30, plate_a, plate_b, plate_c, plate_d, plate_e, flawed, other_flaws, moved_light, other_light], over: baseline}
    why: >-
      The perturbations heldout_* of params.yaml, defined before any was run: a square plate from another seed, a smaller disc 310 mm away of grey 80, a larger square of grey 100; the flaws from seeds 71 and 72; a light at azimuth -60°, elevation 55°; plates d and e (a disc over 20 %, 280 mm away, grey 110; a square over 30 %, 320 mm away, grey 70), defined after plate b had shown the bias that a lost window's neighbours carry, and run only with its mend. Each against the entry it varies (occ30, flawed, moved_light, the same variants as the entries').
  light_direction_table4_robust:
    section: "6"
    claim: >-
      "[…] both the geometric-moment and fine-correction steps of the positioning method have shown to be very robust with respect to different perturbations such as lighting variations […]"
    experiment: table4_robust
    variants:
      same_light: [datasets.cylinder_head_robust.perturbation=light_train, two_stage_experiments.table4_robust.perturbation=light_train]
      moved_light: [datasets.cylinder_head_robust.perturbation=light_train, two_stage_experiments.table4_robust.perturbation=light_moved]
    agree_if:
      - {metric: converged, of: moved_light, at_least: 0.95}
      - {metric: final_t_mm, of: moved_light, over: same_light, at_most: 2.0}
      - {metric: final_r_deg, of: moved_light, over: same_light, at_most: 2.0}
    also_show:
      - {metric: converged, of: same_light}
      - {metric: final_t_mm, of: [same_light, moved_light, baseline]}
      - {metric: final_r_deg, of: [same_light, moved_light, baseline]}
    why: >-
      As light_direction_table4, for the robust positioner: its reference and captures under the training light (the augmented samples under lights drawn 15° clear of it and of the moved light), trials under the training light and under the moved one.
  generalisation_table4_robust:
    section: "6"
    claim: >-
      "[…] very robust with respect to different perturbations such as […] generalization outside the range of training poses […]"
    experiment: table4_robust
    variants:
      wide: ["two_stage_experiments.table4_robust.ratios=[1,2,3]"]
    agree_if:
      - {metric: converged, of: wide, at_ratio: 2, at_least: 0.95}
      - {metric: final_t_mm, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
      - {metric: final_r_deg, of: wide, over: baseline, at_ratio: 2, over_at_ratio: 1, at_most: 2.0}
    also_show:
      - {metric: converged, of: wide, at_ratio: 3}
      - {metric: final_t_mm, of: wide, at_ratio: 3}
    why: >-
      As generalisation_table4: starts within 2 × the coarse network's training ranges (±50 mm, ±30°); its partly out-of-view training samples reach farther sideways only.
  noise_table4_robust:
    section: "6"
    claim: >-
      "[…] both the geometric-moment and fine-correction steps of the positioning method have shown to be very robust with respect to different perturbations such as […] image noise […]"
    experiment: table4_robust
    variants:
      noise8: [sensor.noise_std_grey=8.0]
    agree_if:
      - {metric: converged, of: noise8, at_least: 0.95}
      - {metric: final_t_mm, of: noise8, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: noise8, over: baseline, at_most: 2.0}
    also_show:
      - {metric: paper_ratio, of: noise8}
    why: >-
      As noise_table4: 4 × the read noise, every dataset acquired at it, the networks retrained and the windows chosen again.
  defects_table4_robust:
    section: "6"
    claim: >-
      "[…] very robust with respect to different perturbations such as […] image noise and object defects."
    experiment: table4_robust
    variants:
      flawed: [two_stage_experiments.table4_robust.perturbation=defects_cylinder_head]
    agree_if:
      - {metric: converged, of: flawed, at_least: 0.95}
      - {metric: final_t_mm, of: flawed, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: flawed, over: baseline, at_most: 2.0}
    also_show:
      - {metric: paper_ratio, of: flawed}
    why: >-
      As defects_table4: the flaws of perturbations.defects_cylinder_head on the part the robust positioner's reference shows whole (its augmented samples drew other flaws, from other seeds).
  occlusion_start_table4_robust:
    section: "6"
    claim: >-
      "[…] particularly robust to even severe cases of partial occlusion, converging to the desired pose from initial poses in which large portions of the object were not visible […]"
    experiment: table4_robust
    variants:
      half_hidden: [two_stage_experiments.table4_robust.perturbation=occluded_leaving]
    agree_if:
      - {metric: converged_started, of: half_hidden, at_least: 0.95}
      - {metric: final_t_mm, of: half_hidden, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: half_hidden, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: half_hidden}
      - {metric: converged, of: half_hidden}
    why: >-
      As occlusion_start_table4: half the object hidden at the start, the plate sliding out of view from the third image on.
  occlusion_table4_robust:
    section: "6"
    claim: >-
      "[…] particularly robust to even severe cases of partial occlusion […] In fact, occlusion is basically unimportant […]"
    experiment: table4_robust
    variants:
      occ10: [two_stage_experiments.table4_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.1]
      occ20: [two_stage_experiments.table4_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.2]
      occ30: [two_stage_experiments.table4_robust.perturbation=occluded]
      occ40: [two_stage_experiments.table4_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.4]
      occ50: [two_stage_experiments.table4_robust.perturbation=occluded, perturbations.occluded.occluder.fraction=0.5]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
      - {metric: converged, of: [occ10, occ20], at_least: 0.95}
    also_show:
      - {metric: converged, of: [occ40, occ50]}
      - {metric: final_t_mm, of: [occ10, occ20, occ30, occ40, occ50], over: baseline}
      - {metric: final_r_deg, of: [occ10, occ20, occ30, occ40, occ50], over: baseline}
      - {metric: no_start, of: [occ40, occ50]}
    why: >-
      As occlusion_table4: the plate appears after the reference was taken and stays (fixed in the world, 300 mm away, over 10–50 % of the object's image at the reference); issue 29 adds 95 % converged at 10 % and 20 %.
  outside_table4_robust:
    section: "6"
    claim: >-
      "[…] converging to the desired pose from initial poses in which large portions of the object were not visible, either because they were occluded […] or else fell outside the image boundary."
    experiment: table4_robust
    variants:
      out30: [two_stage_experiments.table4_robust.perturbation=start_outside]
    agree_if:
      - {metric: converged_started, of: out30, at_least: 0.95}
      - {metric: final_t_mm, of: out30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: out30, over: baseline, at_most: 2.0}
    also_show:
      - {metric: no_start, of: out30}
      - {metric: converged, of: out30}
    why: >-
      As outside_table4: each start pushed sideways until 30 % of the object's image at the reference is out of view.
  clutter_table4_robust:
    section: "6"
    claim: >-
      "The method has proven to be particularly robust to even severe cases of partial occlusion […] In fact, occlusion is basically unimportant […]"
    experiment: table4_robust
    variants:
      occ30: [two_stage_experiments.table4_robust.perturbation=clutter, two_stage_experiments.table4_robust.reference=scene]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
    why: >-
      Issue 29's second reading of the claim: the plate (perturbations.clutter, a square over 30 % of the object's image, 300 mm away) is already in the reference image and stays; the reference is taken again in the trials' scene (reference: scene), the networks never saw it. The rule is the occlusion entries'.
  clutter_table4:
    section: "6"
    claim: >-
      "The method has proven to be particularly robust to even severe cases of partial occlusion […] In fact, occlusion is basically unimportant […]"
    experiment: table4
    variants:
      occ30: [two_stage_experiments.table4.perturbation=clutter, two_stage_experiments.table4.reference=scene]
    agree_if:
      - {metric: converged, of: occ30, at_least: 0.95}
      - {metric: final_t_mm, of: occ30, over: baseline, at_most: 2.0}
      - {metric: final_r_deg, of: occ30, over: baseline, at_most: 2.0}
    why: >-
      clutter_table4_robust's trials for the paper's positioner (table4): the clutter already in its reference.
  heldout_table4_robust:
    section: "issue 29"
    claim: >-
      The robust positioner's section-6 figures hold on perturbations no entry drew and nobody tuned for: other plates (seeds, shapes, sizes, greys), other flaws, another light; within 1.5 × the entries' figures, at least 90 % converged.
    experiment: table4_robust
    variants:
      occ30: [two_stage_experiments.table4_robust.perturbation=occluded]
      plate_a: [two_stage_experiments.table4_robust.perturbation=heldout_plate_a]
      plate_b: [two_stage_experiments.table4_robust.perturbation=heldout_plate_b]
      plate_c: [two_stage_experiments.table4_robust.perturbation=heldout_plate_c]
      plate_d: [two_stage_experiments.table4_robust.perturbation=heldout_plate_d]
      plate_e: [two_stage_experiments.table4_robust.perturbation=heldout_plate_e]
      flawed: [two_stage_experiments.table4_robust.perturbation=defects_cylinder_head]
      other_flaws: [two_stage_experiments.table4_robust.perturbation=heldout_defects_cylinder_head]
      moved_light: [datasets.cylinder_head_robust.perturbation=light_train, two_stage_experiments.table4_robust.perturbation=light_moved]
      other_light: [datasets.cylinder_head_robust.perturbation=light_train, two_stage_experiments.table4_robust.perturbation=heldout_light]
    agree_if:
      - {metric: converged, of: [plate_a, plate_b, plate_c, plate_d, plate_e, other_flaws, other_light], at_least: 0.9}
      - {metric: final_t_mm, of: [plate_a, plate_b, plate_c, plate_d, plate_e], over: occ30, at_most: 1.5}
      - {metric: final_r_deg, of: [plate_a, plate_b, plate_c, plate_d, plate_e], over: occ30, at_most: 1.5}
      - {metric: final_t_mm, of: other_flaws, over: flawed, at_most: 1.5}
      - {metric: final_r_deg, of: other_flaws, over: flawed, at_most: 1.5}
      - {metric: final_t_mm, of: other_light, over: moved_light, at_most: 1.5}
      - {metric: final_r_deg, of: other_light, over: moved_light, at_most: 1.5}
    also_show:
      - {metric: final_t_mm, of: [occ30, plate_a, plate_b, plate_c, plate_d, plate_e, flawed, other_flaws, moved_light, other_light], over: baseline}
    why: >-
      The perturbations heldout_* of params.yaml, defined before any was run: a square plate from another seed, a smaller disc 310 mm away of grey 80, a larger square of grey 100; the flaws from seeds 71 and 72; a light at azimuth -60°, elevation 55°; plates d and e (a disc over 20 %, 280 mm away, grey 110; a square over 30 %, 320 mm away, grey 70), defined after plate b had shown the bias that a lost window's neighbours carry, and run only with its mend. Each against the entry it varies (occ30, flawed, moved_light, the same variants as the entries').

  seeds_table3_valve_robust:
    section: "issue 29"
    claim: >-
      A robust positioner's figure describes the method, not one trained network: retrained from
      other seeds (the coarse networks' initial weights; the acquisition, its augmentation draws,
      the windows law built from it, and the trials), no axis's final RMS moves by more than 1.5 ×.
    experiment: table3_valve_robust
    variants:
      train_seeds: [models.valve_moments_robust.seed=145]
      data_seeds: [datasets.valve_robust.seed=141, augmentations.robust_valve.seed=143, two_stage_experiments.table3_valve_robust.seed=110]
    agree_if:
      - {metric: axis_rms, of: [train_seeds, data_seeds], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [train_seeds, data_seeds], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [train_seeds, data_seeds], at_least: 0.95}
    also_show:
      - {metric: arrived, of: [baseline, train_seeds, data_seeds]}
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds], axes: max}
      - {metric: final_t_mm, of: [baseline, train_seeds, data_seeds]}
      - {metric: final_r_deg, of: [baseline, train_seeds, data_seeds]}
    why: >-
      train_seeds: every coarse network of the ensemble from other initial weights and batches;
      data_seeds: another acquisition and other augmentation draws (so other windows and other
      light variants for the fine stage) and other trial starts, with seeds no tested
      perturbation uses. Each axis's RMS (offset and spread) within 1.5 × of the default seeds', either way.

  seeds_table3_cylinder_head_robust:
    section: "issue 29"
    claim: >-
      A robust positioner's figure describes the method, not one trained network: retrained from
      other seeds (the coarse networks' initial weights; the acquisition, its augmentation draws,
      the windows law built from it, and the trials), no axis's final RMS moves by more than 1.5 ×.
    experiment: table3_cylinder_head_robust
    variants:
      train_seeds: [models.cylinder_head_moments_robust.seed=148]
      data_seeds: [datasets.cylinder_head_robust.seed=142, augmentations.robust_cylinder_head.seed=144, two_stage_experiments.table3_cylinder_head_robust.seed=111]
    agree_if:
      - {metric: axis_rms, of: [train_seeds, data_seeds], over: baseline, axes: max, at_most: 1.5}
      - {metric: axis_rms, of: [train_seeds, data_seeds], over: baseline, axes: min, at_least: 0.667}
      - {metric: converged, of: [train_seeds, data_seeds], at_least: 0.95}
    also_show:
      - {metric: arrived, of: [baseline, train_seeds, data_seeds]}
      - {metric: paper_rms, of: [baseline, train_seeds, data_seeds], axes: max}
      - {metric: final_t_mm, of: [baseline, train_seeds, data_seeds]}
      - {metric: final_r_deg, of: [baseline, train_seeds, data_seeds]}
    why: >-
      train_seeds: every coarse network of the ensemble from other initial weights and batches;
      data_seeds: another acquisition and other augmentation draws (so other windows and other
      light variants for the fine stage) and other trial starts, with seeds no tested
      perturbation uses. Each axis's RMS (offset and spread) within 1.5 × of the default seeds', either way.

plots:
  training_set:
    title: Final error against training-set size (one 10 000-pose acquisition per scene)
    x_label: training-set size (poses)
    log_x: true
    series:
      training_set_valve: {n500: 500, n750: 750, n1000: 1000, n3000: 3000, n10000: 10000}
      training_set_cylinder_head: {n500: 500, n750: 750, n1000: 1000, n3000: 3000, n10000: 10000}
  hidden_units:
    title: Final error against hidden units
    x_label: hidden units
    series:
      hidden_valve: {h10: 10, h20: 20, baseline: 30, h40: 40, h50: 50, h60: 60}
      hidden_cylinder_head: {h10: 10, h20: 20, h30: 30, h40: 40, baseline: 50, h60: 60}

  occlusion:
    title: Final error and converged fraction against the share of the object's image occluded
    x_label: share of the object's image under the plate (left camera, reference pose)
    panels: [final_t_mm, final_r_deg, converged]
    x_from: occluded_fraction
    series:
      occlusion_valve: {baseline: 0.0, occ10: 0.1, occ20: 0.2, occ30: 0.3, occ40: 0.4, occ50: 0.5}
      occlusion_cylinder_head: {baseline: 0.0, occ10: 0.1, occ20: 0.2, occ30: 0.3, occ40: 0.4, occ50: 0.5}
      occlusion_table4: {baseline: 0.0, occ10: 0.1, occ20: 0.2, occ30: 0.3, occ40: 0.4, occ50: 0.5}
      occlusion_valve_fourier: {baseline: 0.0, occ10: 0.1, occ20: 0.2, occ30: 0.3, occ40: 0.4, occ50: 0.5}
      occlusion_valve_robust: {baseline: 0.0, occ10: 0.1, occ20: 0.2, occ30: 0.3, occ40: 0.4, occ50: 0.5}
      occlusion_cylinder_head_robust: {baseline: 0.0, occ10: 0.1, occ20: 0.2, occ30: 0.3, occ40: 0.4, occ50: 0.5}
      occlusion_table4_robust: {baseline: 0.0, occ10: 0.1, occ20: 0.2, occ30: 0.3, occ40: 0.4, occ50: 0.5}
