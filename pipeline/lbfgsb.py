"""Full-batch training of the MLP with scipy's L-BFGS-B, in float64 numpy (``optimizer: lbfgsb``).

The same problem as ``optimizer: lbfgs`` (:mod:`pipeline.training`): the mean squared error of
the standardised outputs plus ``weight_decay`` × the sum of the squared weights (biases not
penalised), from the same initial weights (torch's layer initialisation under the network's
seed). scipy's L-BFGS-B (Byrd, Lu, Nocedal & Zhu 1995; the Fortran code of Zhu et al. 1997)
keeps its curvature history across the whole run; an *epoch* is 20 of its iterations, torch's
``max_iter`` for one ``LBFGS.step``, so ``epochs`` means about the same amount of optimisation
in both. The model of the epoch with the lowest validation RMS is kept, as for every optimiser.

The loss and its gradient are hand-written backpropagation through ``hidden`` layers: for
networks of a few hundred weights on a thousand samples, a deep-learning library's per-call
overhead (tens of µs an operation, in torch's autograd and its L-BFGS loop over the history)
is several times the arithmetic, which numpy's matrix products do in a few µs.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import scipy.optimize

from pipeline.model import ACTIVATIONS

ITERATIONS_PER_EPOCH = 20  # torch.optim.LBFGS(max_iter=20): one step, one epoch
HISTORY = 50  # the curvature pairs kept (torch's history_size in the lbfgs optimiser)

# each activation's derivative, from the pre-activation z and the activation a = f(z)
# (the activations themselves are the servo's, pipeline.model.ACTIVATIONS)
DERIVATIVES: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    "tanh": lambda z, a: 1.0 - a * a,
    "relu": lambda z, a: (z > 0).astype(np.float64),
    "sigmoid": lambda z, a: a * (1.0 - a),
    "sine": lambda z, a: np.cos(z),
}


class FlatMLP:
    """An MLP's layers ``[(W (out, in), b (out,)), …]`` as one float64 parameter vector."""

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray]], activation: str) -> None:
        if activation not in DERIVATIVES:
            raise ValueError(f"unknown activation {activation!r}")
        self.shapes = [(np.shape(w), np.shape(b)) for w, b in layers]
        self.activation = activation

    def pack(self, layers: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
        return np.concatenate([np.asarray(a, dtype=np.float64).ravel() for w, b in layers for a in (w, b)])

    def unpack(self, theta: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        out, i = [], 0
        for ws, bs in self.shapes:
            nw, nb = ws[0] * ws[1], bs[0]
            out.append((theta[i : i + nw].reshape(ws), theta[i + nw : i + nw + nb]))
            i += nw + nb
        return out

    def _layer_values(self, theta: np.ndarray, x: np.ndarray) -> tuple[list, list, list, np.ndarray]:
        """Each layer's ``(W, b)`` and input, the hidden layers' pre-activations, and the outputs."""
        f = ACTIVATIONS[self.activation]
        layers = self.unpack(theta)
        inputs, pre = [], []
        a = x
        for k, (w, b) in enumerate(layers):
            inputs.append(a)
            a = a @ w.T + b
            if k < len(layers) - 1:
                pre.append(a)
                a = f(a)
        return layers, inputs, pre, a

    def forward(self, theta: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Outputs (N, out) of inputs ``x (N, in)``."""
        return self._layer_values(theta, x)[3]

    def rms(self, theta: np.ndarray, x: np.ndarray, y: np.ndarray) -> float:
        """RMS over every output of every sample (the training loss without the penalty, rooted)."""
        return math.sqrt(float(np.mean((self.forward(theta, x) - y) ** 2)))

    def loss_and_gradient(
        self,
        theta: np.ndarray,
        x: np.ndarray,
        y: np.ndarray,
        weight_decay: float,
        sample_weight: np.ndarray | None = None,
    ) -> tuple[float, np.ndarray]:
        """``mean((f(x) - y)²) + weight_decay · Σ W²`` and its gradient with respect to ``theta``.

        ``sample_weight`` (N,): the mean is weighted, ``Σ_i w_i Σ_j e_ij² / (out · Σ_i w_i)``.
        """
        df = DERIVATIVES[self.activation]
        layers, inputs, pre, a = self._layer_values(theta, x)  # inputs[k + 1] is f(pre[k])
        err = a - y
        penalty = weight_decay * sum(float(np.sum(w * w)) for w, _ in layers)
        if sample_weight is None:
            loss = float(np.mean(err * err)) + penalty
            delta = err * (2.0 / err.size)  # d loss / d output
        else:
            w = sample_weight[:, None] / (float(np.sum(sample_weight)) * err.shape[1])
            loss = float(np.sum(w * err * err)) + penalty
            delta = err * (2.0 * w)
        grads: list[tuple[np.ndarray, np.ndarray]] = []
        for k in range(len(layers) - 1, -1, -1):
            w, _ = layers[k]
            grads.append((delta.T @ inputs[k] + 2.0 * weight_decay * w, delta.sum(axis=0)))
            if k > 0:
                delta = (delta @ w) * df(pre[k - 1], inputs[k])
        grads.reverse()
        return loss, self.pack(grads)


def minimise(
    mlp: FlatMLP,
    theta0: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    weight_decay: float,
    epochs: int,
    on_epoch: Callable[[int, np.ndarray], None],
    sample_weight: np.ndarray | None = None,
) -> None:
    """Run L-BFGS-B from ``theta0`` for at most ``epochs`` × 20 iterations, calling
    ``on_epoch(epoch, theta)`` after every 20 (and at the end, if it ended between). scipy stops
    earlier once the loss no longer decreases (its ``ftol``, relative). ``sample_weight``: see
    :meth:`FlatMLP.loss_and_gradient`."""
    iteration = 0
    last_epoch = 0

    def callback(intermediate_result: scipy.optimize.OptimizeResult) -> None:
        nonlocal iteration, last_epoch
        iteration += 1
        if iteration % ITERATIONS_PER_EPOCH == 0:
            last_epoch = iteration // ITERATIONS_PER_EPOCH
            on_epoch(last_epoch, intermediate_result.x)

    result = scipy.optimize.minimize(
        mlp.loss_and_gradient,
        theta0,
        args=(x, y, weight_decay, sample_weight),
        jac=True,
        method="L-BFGS-B",
        callback=callback,
        options={"maxiter": epochs * ITERATIONS_PER_EPOCH, "maxcor": HISTORY},
    )
    if iteration % ITERATIONS_PER_EPOCH and last_epoch < epochs:  # converged between two epochs
        on_epoch(last_epoch + 1, result.x)
