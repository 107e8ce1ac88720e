"""Ablations: the paper's side claims, each tested by params edits run as DVC experiments.

- :mod:`~pipeline.ablations.definitions`: ``ablations.yaml`` (typed, checked against
  ``params.yaml``) and the variants it expands to;
- :mod:`~pipeline.ablations.rules`: the figures and the agree/disagree rules, pure functions
  of the metrics;
- :mod:`~pipeline.ablations.exps`: ``dvc exp`` / ``dvc queue``: queue, wait, collect;
- :mod:`~pipeline.ablations.report`: ``data/tables/ablations.md`` and the README plots.

``python -m pipeline ablations run`` does it all; ``python -m pipeline ablations report``
rewrites the table and plots from the experiments already stored.
"""
