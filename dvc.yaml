# acquire → featurize → train → evaluate → report. Each stage is a thin command over the
# library in pipeline/; its code, params and outputs are declared here, nothing hidden.
# Stage names are <stage>@<key> for each key of the params section it iterates over, e.g.
# acquire@points4, train@points4_points, evaluate@table1. A recording made elsewhere
# (params `imports`) has its own two stages, import@<name> and featurize_import@<name>, because
# only they depend on the foreign file (DESIGN.md). train and evaluate take both.
#
# deps: each stage's data, and its code: the modules its command imports (the stage module,
# what that imports, and the scene, descriptor and controller modules it looks up by name), a
# subpackage as one entry where the stage imports all of it. A foreach stage's items share one
# list, the union over the names their params may give (DVC cannot look a scene's kind up by
# its name). tests/stage_deps.py computes the lists (`python tests/stage_deps.py --write`
# rewrites them here) and tests/test_dvc_deps.py checks that they are exact, so an edit reruns
# the stages that run the edited code and no other: the servo loop reruns evaluate and domain,
# a plot style evaluate alone. The cost: dvc.lock lists every stage's code entries, and DVC
# rewrites it after every stage (docs/speed.md).

stages:
  acquire:
    foreach: ${datasets}
    do:
      cmd: python -m pipeline acquire ${key}
      deps:
        - pipeline/__init__.py
        - pipeline/__main__.py
        - pipeline/ablations/__init__.py
        - pipeline/ablations/guard.py
        - pipeline/boundary.py
        - pipeline/camera.py
        - pipeline/cli.py
        - pipeline/config.py
        - pipeline/controllers/__init__.py
        - pipeline/descriptors/__init__.py
        - pipeline/errors.py
        - pipeline/files.py
        - pipeline/geometry.py
        - pipeline/io.py
        - pipeline/kernels.py
        - pipeline/parallel.py
        - pipeline/paths.py
        - pipeline/perturbations
        - pipeline/portable_math.py
        - pipeline/recording/__init__.py
        - pipeline/recording/importer.py
        - pipeline/recording/ros2_msgs.py
        - pipeline/recording/topics.py
        - pipeline/recording/writer.py
        - pipeline/registry.py
        - pipeline/render.py
        - pipeline/robots/__init__.py
        - pipeline/robots/backends.py
        - pipeline/robots/base.py
        - pipeline/robots/checked.py
        - pipeline/robots/sim.py
        - pipeline/runs.py
        - pipeline/scenes
        - pipeline/servo/__init__.py
        - pipeline/servo/settings.py
        - pipeline/settings.py
        - pipeline/stages/__init__.py
        - pipeline/stages/acquire.py
      params:
        - camera
        - sensor
        - robot
        - scenes.${item.scene}
        - datasets.${key}
        - perturbations.${item.perturbation}
        - augmentations.${item.augment}
      outs:
        - recordings/acquire/${key}.mcap

  featurize:
    foreach: ${datasets}
    do:
      cmd: python -m pipeline featurize ${key}
      deps:
        - "recordings/acquire/${key}.mcap"
        - pipeline/__init__.py
        - pipeline/__main__.py
        - pipeline/ablations/__init__.py
        - pipeline/ablations/guard.py
        - pipeline/boundary.py
        - pipeline/camera.py
        - pipeline/cli.py
        - pipeline/config.py
        - pipeline/controllers/__init__.py
        - pipeline/dataset.py
        - pipeline/descriptors
        - pipeline/errors.py
        - pipeline/files.py
        - pipeline/geometry.py
        - pipeline/io.py
        - pipeline/kernels.py
        - pipeline/marks.py
        - pipeline/parallel.py
        - pipeline/paths.py
        - pipeline/portable_math.py
        - pipeline/recording/__init__.py
        - pipeline/recording/reader.py
        - pipeline/recording/topics.py
        - pipeline/registry.py
        - pipeline/runs.py
        - pipeline/scenes/__init__.py
        - pipeline/servo/__init__.py
        - pipeline/servo/settings.py
        - pipeline/settings.py
        - pipeline/stages/__init__.py
        - pipeline/stages/featurize.py
      params:
        - camera.width_px
        - camera.height_px
        - descriptors
        - datasets.${key}.descriptors
      outs:
        - data/features/${key}

  import:
    foreach: ${imports}
    do:
      cmd: python -m pipeline acquire ${key}
      deps:
        - "${item.path}"
        - pipeline/__init__.py
        - pipeline/__main__.py
        - pipeline/ablations/__init__.py
        - pipeline/ablations/guard.py
        - pipeline/boundary.py
        - pipeline/camera.py
        - pipeline/cli.py
        - pipeline/config.py
        - pipeline/controllers/__init__.py
        - pipeline/descriptors/__init__.py
        - pipeline/errors.py
        - pipeline/files.py
        - pipeline/geometry.py
        - pipeline/io.py
        - pipeline/kernels.py
        - pipeline/parallel.py
        - pipeline/paths.py
        - pipeline/perturbations
        - pipeline/portable_math.py
        - pipeline/recording/__init__.py
        - pipeline/recording/importer.py
        - pipeline/recording/ros2_msgs.py
        - pipeline/recording/topics.py
        - pipeline/recording/writer.py
        - pipeline/registry.py
        - pipeline/render.py
        - pipeline/robots/__init__.py
        - pipeline/robots/backends.py
        - pipeline/robots/base.py
        - pipeline/robots/checked.py
        - pipeline/robots/sim.py
        - pipeline/runs.py
        - pipeline/scenes
        - pipeline/servo/__init__.py
        - pipeline/servo/settings.py
        - pipeline/settings.py
        - pipeline/stages/__init__.py
        - pipeline/stages/acquire.py
      params:
        - camera
        - imports.${key}
      outs:
        - recordings/acquire/${key}.mcap

  featurize_import:
    foreach: ${imports}
    do:
      cmd: python -m pipeline featurize ${key}
      deps:
        - "recordings/acquire/${key}.mcap"
        - pipeline/__init__.py
        - pipeline/__main__.py
        - pipeline/ablations/__init__.py
        - pipeline/ablations/guard.py
        - pipeline/boundary.py
        - pipeline/camera.py
        - pipeline/cli.py
        - pipeline/config.py
        - pipeline/controllers/__init__.py
        - pipeline/dataset.py
        - pipeline/descriptors
        - pipeline/errors.py
        - pipeline/files.py
        - pipeline/geometry.py
        - pipeline/io.py
        - pipeline/kernels.py
        - pipeline/marks.py
        - pipeline/parallel.py
        - pipeline/paths.py
        - pipeline/portable_math.py
        - pipeline/recording/__init__.py
        - pipeline/recording/reader.py
        - pipeline/recording/topics.py
        - pipeline/registry.py
        - pipeline/runs.py
        - pipeline/scenes/__init__.py
        - pipeline/servo/__init__.py
        - pipeline/servo/settings.py
        - pipeline/settings.py
        - pipeline/stages/__init__.py
        - pipeline/stages/featurize.py
      params:
        - camera.width_px
        - camera.height_px
        - descriptors
        - imports.${key}.descriptors
      outs:
        - data/features/${key}

  train:
    foreach: ${models}
    do:
      cmd: python -m pipeline train ${key}
      deps:
        - "data/features/${item.dataset}"
        - pipeline/__init__.py
        - pipeline/__main__.py
        - pipeline/ablations/__init__.py
        - pipeline/ablations/guard.py
        - pipeline/boundary.py
        - pipeline/camera.py
        - pipeline/cli.py
        - pipeline/config.py
        - pipeline/controllers/__init__.py
        - pipeline/dataset.py
        - pipeline/descriptors/__init__.py
        - pipeline/errors.py
        - pipeline/files.py
        - pipeline/fitting.py
        - pipeline/geometry.py
        - pipeline/io.py
        - pipeline/kernels.py
        - pipeline/lbfgsb.py
        - pipeline/model.py
        - pipeline/model_file.py
        - pipeline/optim.py
        - pipeline/parallel.py
        - pipeline/paths.py
        - pipeline/registry.py
        - pipeline/runs.py
        - pipeline/scenes/__init__.py
        - pipeline/servo/__init__.py
        - pipeline/servo/settings.py
        - pipeline/settings.py
        - pipeline/stages/__init__.py
        - pipeline/stages/train.py
        - pipeline/training.py
      params:
        - models.${key}
      outs:
        - data/models/${key}.safetensors
        - data/models/${key}.json
        - data/metrics/train/${key}.json
      metrics:
        - data/metrics/summary/${key}.json
      plots:
        - data/plots/train/${key}.csv

  # build: every analytic peer in one stage (each builds in about a second, less than DVC's
  # bookkeeping for a stage of its own). DVC cannot list deps and outs from params: they name
  # every analytic_models entry's dataset and files, and tests/test_dvc_deps.py checks that they do.
  # The windows laws also read their datasets' recordings (the captures about the reference, whose
  # windows' places they average) and their augmentations (the light variants they draw).
  build:
    cmd: python -m pipeline build
    deps:
      - data/features/points4
      - data/features/valve
      - data/features/valve_fine
      - data/features/cylinder_head
      - data/features/cylinder_head_fine
      - data/features/valve_robust
      - data/features/cylinder_head_robust
      - recordings/acquire/valve_robust.mcap
      - recordings/acquire/cylinder_head_robust.mcap
      - pipeline/__init__.py
      - pipeline/__main__.py
      - pipeline/ablations/__init__.py
      - pipeline/ablations/guard.py
      - pipeline/boundary.py
      - pipeline/camera.py
      - pipeline/cli.py
      - pipeline/config.py
      - pipeline/controllers/__init__.py
      - pipeline/controllers/global_match.py
      - pipeline/controllers/ibvs.py
      - pipeline/controllers/interaction.py
      - pipeline/controllers/interface.py
      - pipeline/controllers/pbvs.py
      - pipeline/controllers/photometric.py
      - pipeline/controllers/pnp.py
      - pipeline/controllers/point_features.py
      - pipeline/controllers/reference.py
      - pipeline/controllers/twist.py
      - pipeline/controllers/window_features.py
      - pipeline/controllers/windows.py
      - pipeline/dataset.py
      - pipeline/descriptors/__init__.py
      - pipeline/descriptors/correlation.py
      - pipeline/descriptors/points.py
      - pipeline/errors.py
      - pipeline/files.py
      - pipeline/geometry.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/marks.py
      - pipeline/model.py
      - pipeline/model_file.py
      - pipeline/parallel.py
      - pipeline/paths.py
      - pipeline/perturbations
      - pipeline/portable_math.py
      - pipeline/recording/__init__.py
      - pipeline/recording/reader.py
      - pipeline/recording/topics.py
      - pipeline/registry.py
      - pipeline/render.py
      - pipeline/robots/__init__.py
      - pipeline/robots/base.py
      - pipeline/runs.py
      - pipeline/scenes/__init__.py
      - pipeline/scenes/cylinder_head
      - pipeline/scenes/points4.py
      - pipeline/scenes/valve.py
      - pipeline/servo/__init__.py
      - pipeline/servo/settings.py
      - pipeline/settings.py
      - pipeline/stages/__init__.py
      - pipeline/stages/build.py
    params:
      - descriptors.points
      - descriptors.correlation
      - sensor
      - analytic_models
      - datasets.valve_robust  # the windows laws' light variants: drawn as their dataset's augmentation draws
      - datasets.cylinder_head_robust
      - augmentations
    outs:
      - data/models/points4_ibvs.safetensors
      - data/models/points4_ibvs.json
      - data/models/points4_pbvs.safetensors
      - data/models/points4_pbvs.json
      - data/models/valve_photometric.safetensors
      - data/models/valve_photometric.json
      - data/models/valve_photometric_mono.safetensors
      - data/models/valve_photometric_mono.json
      - data/models/cylinder_head_photometric.safetensors
      - data/models/cylinder_head_photometric.json
      - data/models/cylinder_head_photometric_mono.safetensors
      - data/models/cylinder_head_photometric_mono.json
      - data/models/cylinder_head_fine_photometric.safetensors
      - data/models/cylinder_head_fine_photometric.json
      - data/models/valve_windows.safetensors
      - data/models/valve_windows.json
      - data/models/cylinder_head_windows.safetensors
      - data/models/cylinder_head_windows.json
      - data/models/valve_fine_photometric.safetensors
      - data/models/valve_fine_photometric.json
      - data/models/cylinder_head_fine_ibvs.safetensors
      - data/models/cylinder_head_fine_ibvs.json

  evaluate:
    foreach: ${experiments}
    do:
      cmd: python -m pipeline evaluate ${key}
      deps:
        - "data/models/${item.model}.safetensors"
        - "data/models/${item.model}.json"
        - pipeline/__init__.py
        - pipeline/__main__.py
        - pipeline/ablations/__init__.py
        - pipeline/ablations/guard.py
        - pipeline/arrival.py
        - pipeline/boundary.py
        - pipeline/camera.py
        - pipeline/cli.py
        - pipeline/config.py
        - pipeline/controllers
        - pipeline/dataset.py
        - pipeline/descriptors
        - pipeline/errors.py
        - pipeline/files.py
        - pipeline/geometry.py
        - pipeline/io.py
        - pipeline/kernels.py
        - pipeline/marks.py
        - pipeline/metrics.py
        - pipeline/model.py
        - pipeline/model_file.py
        - pipeline/parallel.py
        - pipeline/paths.py
        - pipeline/perturbations
        - pipeline/portable_math.py
        - pipeline/provenance.py
        - pipeline/recording/__init__.py
        - pipeline/recording/reader.py
        - pipeline/recording/topics.py
        - pipeline/registry.py
        - pipeline/render.py
        - pipeline/robots/__init__.py
        - pipeline/robots/backends.py
        - pipeline/robots/base.py
        - pipeline/robots/checked.py
        - pipeline/robots/sim.py
        - pipeline/runner.py
        - pipeline/runs.py
        - pipeline/scenes
        - pipeline/servo
        - pipeline/settings.py
        - pipeline/stages/__init__.py
        - pipeline/stages/evaluate.py
        - pipeline/stages/positioners.py
        - pipeline/stages/setups.py
        - pipeline/trials.py
        - pipeline/viz/__init__.py
        - pipeline/viz/glyphs.py
        - pipeline/viz/layout.py
        - pipeline/viz/overlay.py
        - pipeline/viz/rig.py
        - pipeline/viz/rrd.py
        - pipeline/viz/style.py
        - pipeline/viz/trials.py
      params:
        - camera
        - sensor
        - robot
        - descriptors
        - servo
        - arrival
        - scenes.${item.scene}
        - perturbations.${item.perturbation}
        - experiments.${key}
      outs:
        - data/trials/${key}.parquet
        - recordings/trials/${key}.rrd
        - data/metrics/evaluate/${key}.json
      metrics:
        - data/metrics/summary/${key}

  evaluate_two_stage:
    foreach: ${two_stage_experiments}
    do:
      cmd: python -m pipeline evaluate ${key}
      deps:
        - "data/models/${item.model}.safetensors"
        - "data/models/${item.model}.json"
        - "data/models/${item.fine_model}.safetensors"
        - "data/models/${item.fine_model}.json"
        - pipeline/__init__.py
        - pipeline/__main__.py
        - pipeline/ablations/__init__.py
        - pipeline/ablations/guard.py
        - pipeline/arrival.py
        - pipeline/boundary.py
        - pipeline/camera.py
        - pipeline/cli.py
        - pipeline/config.py
        - pipeline/controllers
        - pipeline/dataset.py
        - pipeline/descriptors
        - pipeline/errors.py
        - pipeline/files.py
        - pipeline/geometry.py
        - pipeline/io.py
        - pipeline/kernels.py
        - pipeline/marks.py
        - pipeline/metrics.py
        - pipeline/model.py
        - pipeline/model_file.py
        - pipeline/parallel.py
        - pipeline/paths.py
        - pipeline/perturbations
        - pipeline/portable_math.py
        - pipeline/provenance.py
        - pipeline/recording/__init__.py
        - pipeline/recording/reader.py
        - pipeline/recording/topics.py
        - pipeline/registry.py
        - pipeline/render.py
        - pipeline/robots/__init__.py
        - pipeline/robots/backends.py
        - pipeline/robots/base.py
        - pipeline/robots/checked.py
        - pipeline/robots/sim.py
        - pipeline/runner.py
        - pipeline/runs.py
        - pipeline/scenes
        - pipeline/servo
        - pipeline/settings.py
        - pipeline/stages/__init__.py
        - pipeline/stages/evaluate.py
        - pipeline/stages/positioners.py
        - pipeline/stages/setups.py
        - pipeline/trials.py
        - pipeline/viz/__init__.py
        - pipeline/viz/glyphs.py
        - pipeline/viz/layout.py
        - pipeline/viz/overlay.py
        - pipeline/viz/rig.py
        - pipeline/viz/rrd.py
        - pipeline/viz/style.py
        - pipeline/viz/trials.py
      params:
        - camera
        - sensor
        - robot
        - descriptors
        - servo
        - arrival
        - scenes.${item.scene}
        - perturbations.${item.perturbation}
        - two_stage_experiments.${key}
      outs:
        - data/trials/${key}.parquet
        - recordings/trials/${key}.rrd
        - data/metrics/evaluate/${key}.json
      metrics:
        - data/metrics/summary/${key}

  # track: the tracking experiments (docs/tracking.md), a stage an entry. deps: every model file
  # (DVC cannot list a foreach item's positioners) and, as code, the modules its command imports
  # (the import closure of pipeline/stages/track.py; tests/test_dvc_deps.py checks it).
  track:
    foreach: ${tracking_experiments}
    do:
      cmd: python -m pipeline track ${key}
      deps:
        - data/models
        - pipeline/__init__.py
        - pipeline/__main__.py
        - pipeline/ablations/__init__.py
        - pipeline/ablations/guard.py
        - pipeline/arrival.py
        - pipeline/boundary.py
        - pipeline/camera.py
        - pipeline/cli.py
        - pipeline/config.py
        - pipeline/controllers
        - pipeline/dataset.py
        - pipeline/descriptors
        - pipeline/errors.py
        - pipeline/files.py
        - pipeline/geometry.py
        - pipeline/io.py
        - pipeline/kernels.py
        - pipeline/marks.py
        - pipeline/metrics.py
        - pipeline/model.py
        - pipeline/model_file.py
        - pipeline/parallel.py
        - pipeline/paths.py
        - pipeline/perturbations
        - pipeline/portable_math.py
        - pipeline/provenance.py
        - pipeline/recording/__init__.py
        - pipeline/recording/reader.py
        - pipeline/recording/topics.py
        - pipeline/registry.py
        - pipeline/render.py
        - pipeline/robots
        - pipeline/runs.py
        - pipeline/scenes
        - pipeline/servo
        - pipeline/settings.py
        - pipeline/stages/__init__.py
        - pipeline/stages/positioners.py
        - pipeline/stages/track.py
        - pipeline/tracking
        - pipeline/viz
      params:
        - camera
        - sensor
        - robot
        - descriptors
        - velocity_robot
        - tracking
        - scenes.${item.scene}
        - targets.${item.target}
        - tracking_experiments.${key}
      outs:
        - data/tracking/${key}.parquet
        - recordings/tracking/${key}.rrd
        - data/metrics/tracking/${key}.json
        - data/plots/tracking/${key}.png

  # bounds: every entry in one stage (a few seconds in all)
  bounds:
    cmd: python -m pipeline bounds
    deps:
      - pipeline/__init__.py
      - pipeline/__main__.py
      - pipeline/ablations/__init__.py
      - pipeline/ablations/guard.py
      - pipeline/boundary.py
      - pipeline/bounds.py
      - pipeline/camera.py
      - pipeline/cli.py
      - pipeline/config.py
      - pipeline/controllers/__init__.py
      - pipeline/descriptors/__init__.py
      - pipeline/errors.py
      - pipeline/files.py
      - pipeline/geometry.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/parallel.py
      - pipeline/paths.py
      - pipeline/perturbations/__init__.py
      - pipeline/perturbations/defects.py
      - pipeline/perturbations/lighting.py
      - pipeline/perturbations/occluder.py
      - pipeline/perturbations/starts.py
      - pipeline/portable_math.py
      - pipeline/registry.py
      - pipeline/render.py
      - pipeline/robots/__init__.py
      - pipeline/robots/base.py
      - pipeline/runs.py
      - pipeline/scenes
      - pipeline/servo/__init__.py
      - pipeline/servo/settings.py
      - pipeline/settings.py
      - pipeline/stages/__init__.py
      - pipeline/stages/bounds.py
    params:
      - camera
      - sensor.noise_std_grey
      - robot.repeatability_mm
      - robot.repeatability_deg
      - servo
      - scenes
      - datasets
      - experiments
      - two_stage_experiments
      - bounds
    outs:
      - data/metrics/bounds

  # domain: every entry in one stage; deps every model file and params section the entries'
  # experiments may name (DVC cannot list them per entry)
  domain:
    cmd: python -m pipeline domain
    deps:
      - data/models
      - pipeline/__init__.py
      - pipeline/__main__.py
      - pipeline/ablations/__init__.py
      - pipeline/ablations/guard.py
      - pipeline/arrival.py
      - pipeline/boundary.py
      - pipeline/camera.py
      - pipeline/cli.py
      - pipeline/config.py
      - pipeline/controllers
      - pipeline/dataset.py
      - pipeline/descriptors
      - pipeline/errors.py
      - pipeline/files.py
      - pipeline/geometry.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/marks.py
      - pipeline/metrics.py
      - pipeline/model.py
      - pipeline/model_file.py
      - pipeline/parallel.py
      - pipeline/paths.py
      - pipeline/perturbations
      - pipeline/portable_math.py
      - pipeline/provenance.py
      - pipeline/recording/__init__.py
      - pipeline/recording/reader.py
      - pipeline/recording/topics.py
      - pipeline/registry.py
      - pipeline/render.py
      - pipeline/robots/__init__.py
      - pipeline/robots/backends.py
      - pipeline/robots/base.py
      - pipeline/robots/checked.py
      - pipeline/robots/sim.py
      - pipeline/runner.py
      - pipeline/runs.py
      - pipeline/scenes
      - pipeline/servo
      - pipeline/settings.py
      - pipeline/stages/__init__.py
      - pipeline/stages/domain.py
      - pipeline/stages/positioners.py
      - pipeline/stages/setups.py
      - pipeline/trials.py
    params:
      - camera
      - sensor
      - robot
      - descriptors
      - servo
      - arrival
      - scenes
      - perturbations
      - experiments
      - two_stage_experiments
      - convergence_domains
    outs:
      - data/metrics/domain

  report:
    cmd: python -m pipeline report
    deps:
      - data/metrics/evaluate
      - data/metrics/bounds
      - data/metrics/domain
      - pipeline/__init__.py
      - pipeline/__main__.py
      - pipeline/ablations/__init__.py
      - pipeline/ablations/guard.py
      - pipeline/boundary.py
      - pipeline/camera.py
      - pipeline/cli.py
      - pipeline/config.py
      - pipeline/controllers/__init__.py
      - pipeline/descriptors/__init__.py
      - pipeline/errors.py
      - pipeline/files.py
      - pipeline/geometry.py
      - pipeline/io.py
      - pipeline/kernels.py
      - pipeline/paper.py
      - pipeline/parallel.py
      - pipeline/paths.py
      - pipeline/registry.py
      - pipeline/robots/__init__.py
      - pipeline/robots/base.py
      - pipeline/runs.py
      - pipeline/scenes/__init__.py
      - pipeline/servo/__init__.py
      - pipeline/servo/settings.py
      - pipeline/settings.py
      - pipeline/stages/__init__.py
      - pipeline/stages/report.py
    params:
      - sensor
      - robot
      - servo
      - bounds
      - experiments
      - two_stage_experiments
      - convergence_domains
    outs:
      # persist: DVC does not empty data/tables before the stage runs, so that
      # data/tables/ablations.md (python -m pipeline ablations; in .dvcignore) survives it.
      - data/tables:
          persist: true

plots:
  - data/plots/train:
      template: linear
      x: epoch
      y: [train_rms, validation_rms, test_rms]
      title: "learning curves (RMS of the standardised outputs)"
