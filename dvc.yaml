# acquire → featurize → train → evaluate → report. Each stage is a thin command over the
# library in pipeline/; its code, params and outputs are declared here, nothing hidden.
# Stage names are <stage>@<key> for each key of the params section it iterates over, e.g.
# acquire@points4, train@points4_points, evaluate@table1. A recording made elsewhere
# (params `imports`) has its own two stages, import@<name> and featurize_import@<name>, because
# only they depend on the foreign file (DESIGN.md). train and evaluate take both.
#
# deps: each stage's data, and the whole pipeline/ package as its code. That covers the import
# closure of its command (checked by tests/test_dvc_deps.py): every stage reads params.yaml
# through pipeline/config.py, whose registries import every camera, robot, scene, descriptor and
# controller module, so most edits re-run every stage anyway. One entry, not the 30-odd modules
# of each closure, halves dvc.lock, which DVC re-reads and rewrites after every stage
# (docs/speed.md). The cost: an edit of a module only later stages import (report, metrics,
# viz) also re-runs the earlier ones.

stages:
  acquire:
    foreach: ${datasets}
    do:
      cmd: python -m pipeline acquire ${key}
      deps: [pipeline]
      params:
        - camera
        - sensor
        - robot
        - scenes.${item.scene}
        - datasets.${key}
        - perturbations.${item.perturbation}
      outs:
        - recordings/acquire/${key}.mcap

  featurize:
    foreach: ${datasets}
    do:
      cmd: python -m pipeline featurize ${key}
      deps: ["recordings/acquire/${key}.mcap", pipeline]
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
      deps: ["${item.path}", pipeline]
      params:
        - camera
        - imports.${key}
      outs:
        - recordings/acquire/${key}.mcap

  featurize_import:
    foreach: ${imports}
    do:
      cmd: python -m pipeline featurize ${key}
      deps: ["recordings/acquire/${key}.mcap", pipeline]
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
      deps: ["data/features/${item.dataset}", pipeline]
      params:
        - descriptors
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
  build:
    cmd: python -m pipeline build
    deps: [data/features/points4, data/features/valve, data/features/valve_fine, data/features/cylinder_head,
           data/features/cylinder_head_fine, pipeline]
    params:
      - descriptors.points
      - descriptors.correlation
      - sensor
      - analytic_models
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
      - data/models/valve_fine_photometric.safetensors
      - data/models/valve_fine_photometric.json
      - data/models/cylinder_head_fine_ibvs.safetensors
      - data/models/cylinder_head_fine_ibvs.json

  evaluate:
    foreach: ${experiments}
    do:
      cmd: python -m pipeline evaluate ${key}
      deps: ["data/models/${item.model}.safetensors", "data/models/${item.model}.json", pipeline]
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
      deps: ["data/models/${item.model}.safetensors", "data/models/${item.model}.json",
             "data/models/${item.fine_model}.safetensors", "data/models/${item.fine_model}.json", pipeline]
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

  # bounds: every entry in one stage (a few seconds in all)
  bounds:
    cmd: python -m pipeline bounds
    deps: [pipeline]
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
    deps: [data/models, pipeline]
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
    deps: [data/metrics/evaluate, data/metrics/bounds, data/metrics/domain, pipeline]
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
