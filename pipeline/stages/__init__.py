"""The pipeline's stages, each a function over the library called by ``python -m pipeline``.

acquire → featurize → train → evaluate → report; ``dvc.yaml`` declares their inputs,
params and outputs. Output paths are fixed by the contract in DESIGN.md (:mod:`pipeline.paths`).
"""
