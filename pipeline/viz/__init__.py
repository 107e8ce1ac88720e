"""Rerun views of the pipeline.

- :mod:`.trials`: the servo trials of an experiment, one recording per trial
  (``recordings/trials/<experiment>.rrd``, written by the evaluate stage);
- :mod:`.acquisition`: an acquisition MCAP as a Rerun recording
  (``python -m pipeline acquisition-rrd <dataset>``);
- :mod:`.layout`: the default layouts (blueprints) of both; :mod:`.style`: colours and names;
  :mod:`.overlay`: a controller's marks as Rerun archetypes;
- :mod:`.rrd`: writing ``.rrd`` files whose bytes depend only on what was logged;
- :mod:`.screenshot`: screenshots of the viewer, headless (``python -m pipeline screenshot``).

Nothing is imported here, so a stage depends only on the modules it uses (dvc.yaml deps).
"""
