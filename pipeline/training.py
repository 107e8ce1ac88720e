"""The training loop: seeded, deterministic, with model selection on a validation split.

Inputs and outputs are standardised with the training part's mean and std; the loss is the
mean squared error of the standardised outputs, so every axis counts alike. A
``validation_fraction`` of the training split is held out; the weights of the epoch with the
lowest validation RMS are kept (the paper stopped "when no further decrease in the RMS output
error for the test set could be achieved"; we keep the test set for the final figure only).

Extra samples (``x_extra``: the captures about the reference, ``reference_weight``) join the
fitted part only, weighted so that together they count ``extra_weight`` times as much as it;
the normalisation, the validation part and every RMS of the learning curve stay those of the
training split, so ``extra_weight`` 0 is the paper's training exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch
from threadpoolctl import threadpool_limits
from torch import nn
from tqdm import tqdm

from pipeline import lbfgsb
from pipeline.errors import TrainingError
from pipeline.geometry import AXES
from pipeline.model import Network
from pipeline.optim import Quickprop

if TYPE_CHECKING:
    from pipeline.model import NeuralModelConfig as ModelConfig


LOWER = "; lower its learning_rate or weight_decay"


class Sine(nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.sin(x)


TORCH_ACTIVATIONS: dict[str, type[nn.Module]] = {"tanh": nn.Tanh, "relu": nn.ReLU, "sigmoid": nn.Sigmoid, "sine": Sine}


def build_mlp(n_inputs: int, hidden: list[int], n_outputs: int, activation: str) -> nn.Sequential:
    """``n_inputs → hidden… (activation) → n_outputs (linear)``, the paper's 3-layer network."""
    layers: list[nn.Module] = []
    width = n_inputs
    for h in hidden:
        layers += [nn.Linear(width, h), TORCH_ACTIVATIONS[activation]()]
        width = h
    layers.append(nn.Linear(width, n_outputs))
    return nn.Sequential(*layers)


def layer_weights(network: nn.Sequential) -> list[tuple[np.ndarray, np.ndarray]]:
    """The ``(weight (out, in), bias (out,))`` of each linear layer, as float32 arrays."""
    return [
        (m.weight.detach().cpu().numpy().copy(), m.bias.detach().cpu().numpy().copy())
        for m in network
        if isinstance(m, nn.Linear)
    ]


@dataclass
class TrainResult:
    network: Network
    curve: list[dict[str, float]]  # one row per logged epoch
    best_epoch: int


def _std(a: np.ndarray) -> np.ndarray:
    s = a.std(axis=0)
    return np.where(s > 1e-12, s, 1.0)


def rms_per_axis(pred: np.ndarray, target: np.ndarray) -> dict[str, float]:
    """RMS error per axis (mm, deg) of displacement predictions (N, 6)."""
    err = np.sqrt(np.mean((pred - target) ** 2, axis=0))
    return {a: float(e) for a, e in zip(AXES, err)}


@threadpool_limits.wrap(limits=1)  # numpy's BLAS too: a pool of networks already fills the cores, and
# threaded BLAS on matrices this small runs several times slower than one thread
def train_network(
    cfg: ModelConfig,
    seed: int,
    x_train: np.ndarray,
    y_train: np.ndarray,
    x_test: np.ndarray,
    y_test: np.ndarray,
    progress: bool = True,
    label: str = "train",
    x_extra: np.ndarray | None = None,
    y_extra: np.ndarray | None = None,
    extra_weight: float = 0.0,
) -> TrainResult:
    """One network of ``cfg``'s architecture and optimiser, from ``seed`` (its initial weights,
    its validation split and, for the stochastic optimisers, its batches); ``x_extra``,
    ``y_extra``, ``extra_weight``: see the module docstring."""
    torch.manual_seed(seed)
    torch.set_num_threads(1)  # bit-identical results whatever the machine's core count
    torch.use_deterministic_algorithms(True)
    rng = np.random.default_rng(seed)

    n = len(x_train)
    order = rng.permutation(n)
    n_val = int(round(cfg.validation_fraction * n))
    val_idx, fit_idx = order[:n_val], order[n_val:]
    if len(fit_idx) < 2:
        raise TrainingError(
            f"{label}: validation_fraction {cfg.validation_fraction:g} of {n} usable training samples "
            f"leaves {len(fit_idx)} to fit"
        )
    x_fit, y_fit = x_train[fit_idx], y_train[fit_idx]

    in_mean, in_std = x_fit.mean(axis=0), _std(x_fit)
    out_mean, out_std = y_fit.mean(axis=0), _std(y_fit)

    def standard(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return (x - in_mean) / in_std, (y - out_mean) / out_std

    # (inputs, outputs) standardised, float64: the fitting part, the validation part, the test set
    splits = [standard(x_fit, y_fit)]
    splits.append(standard(x_train[val_idx], y_train[val_idx]) if n_val else splits[0])
    splits.append(standard(x_test, y_test))
    norms = (in_mean, in_std, out_mean, out_std)
    # the fitted rows with their weights: the training part's (1 each), then the extra samples'
    extra = None
    if extra_weight > 0 and x_extra is not None and len(x_extra):
        xe, ye = standard(np.asarray(x_extra, dtype=np.float64), np.asarray(y_extra, dtype=np.float64))
        w = np.concatenate([np.ones(len(x_fit)), np.full(len(xe), extra_weight * len(x_fit) / len(xe))])
        extra = (np.concatenate([splits[0][0], xe]), np.concatenate([splits[0][1], ye]), w)

    net = build_mlp(x_train.shape[1], list(cfg.hidden), 6, cfg.activation)
    if cfg.optimizer == "lbfgsb":  # numpy and scipy from torch's initial weights (pipeline/lbfgsb.py)
        return _train_lbfgsb(cfg, net, splits, norms, progress, label, extra)
    (xf, yf), (xv, yv), (xt, yt) = [
        (torch.as_tensor(x, dtype=torch.float32), torch.as_tensor(y, dtype=torch.float32)) for x, y in splits
    ]
    loss_fn = nn.MSELoss()
    # what the optimiser fits: the training part, or it and the extra samples, weighted
    xw, yw, ww = (xf, yf, None) if extra is None else tuple(torch.as_tensor(a, dtype=torch.float32) for a in extra)

    def fit_loss(idx: torch.Tensor | None = None) -> torch.Tensor:
        """The fitted rows' loss (those of ``idx``, a batch, or all)."""
        x, y = (xw, yw) if idx is None else (xw[idx], yw[idx])
        if ww is None:
            return loss_fn(net(x), y)
        w = ww if idx is None else ww[idx]
        return ((net(x) - y) ** 2 * w[:, None]).sum() / (w.sum() * y.shape[1])

    def rms(x: torch.Tensor, y: torch.Tensor) -> float:
        with torch.no_grad():
            return float(torch.sqrt(loss_fn(net(x), y)))

    weights = [p for name, p in net.named_parameters() if name.endswith("weight")]
    biases = [p for name, p in net.named_parameters() if not name.endswith("weight")]
    full_batch = cfg.optimizer in ("lbfgs", "quickprop")  # one step a pass over the training set
    if cfg.optimizer == "adam":
        opt: torch.optim.Optimizer = torch.optim.Adam(
            net.parameters(), lr=cfg.learning_rate, weight_decay=cfg.weight_decay
        )
    elif cfg.optimizer == "sgd":
        opt = torch.optim.SGD(net.parameters(), lr=cfg.learning_rate, momentum=0.9, weight_decay=cfg.weight_decay)
    elif cfg.optimizer == "lbfgs":
        opt = torch.optim.LBFGS(
            net.parameters(), lr=cfg.learning_rate, max_iter=20, history_size=50, line_search_fn="strong_wolfe"
        )
    elif cfg.optimizer == "quickprop":
        # Weight decay on the weights only, as the L-BFGS penalty: biases are not shrunk.
        opt = Quickprop(
            [{"params": weights, "weight_decay": cfg.weight_decay}, {"params": biases, "weight_decay": 0.0}],
            lr=cfg.learning_rate,
            max_growth=cfg.max_growth_factor,
        )
    else:  # pragma: no cover - config validation forbids it
        raise ValueError(cfg.optimizer)
    sched = None
    if cfg.optimizer in ("adam", "sgd"):
        sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=cfg.epochs)

    gen = torch.Generator().manual_seed(seed)
    batch = min(cfg.batch_size, len(xw))
    best: tuple[float, int, dict[str, torch.Tensor] | None] = (math.inf, 0, None)
    curve: list[dict[str, float]] = []
    log_every = max(1, cfg.epochs // 200)
    bar = tqdm(range(1, cfg.epochs + 1), desc=label, unit="epoch", disable=not progress, mininterval=0.5, leave=False)
    for epoch in bar:
        net.train()
        if full_batch:

            def closure() -> torch.Tensor:
                opt.zero_grad()
                loss = fit_loss()
                if cfg.weight_decay and cfg.optimizer == "lbfgs":  # L-BFGS has no weight decay: an L2 penalty
                    loss = loss + cfg.weight_decay * sum((w**2).sum() for w in weights)
                loss.backward()
                return loss

            opt.step(closure)  # type: ignore[arg-type]  # torch types the closure's loss as a float; L-BFGS takes the tensor
        else:
            perm = torch.randperm(len(xw), generator=gen)
            for i in range(0, len(xw), batch):
                idx = perm[i : i + batch]
                opt.zero_grad()
                loss = fit_loss(idx)
                loss.backward()
                opt.step()
            assert sched is not None
            sched.step()
        net.eval()
        val = rms(xv, yv)
        if not math.isfinite(val):
            raise TrainingError(f"{label}: training diverged at epoch {epoch} (validation RMS {val}){LOWER}")
        if val < best[0]:
            best = (val, epoch, {k: v.clone() for k, v in net.state_dict().items()})
        if epoch % log_every == 0 or epoch == cfg.epochs:
            row = {"epoch": epoch, "train_rms": rms(xf, yf), "validation_rms": val, "test_rms": rms(xt, yt)}
            curve.append(row)
            bar.set_postfix(val=f"{val:.4f}", best=f"{best[0]:.4f}@{best[1]}", refresh=False)
    bar.close()
    assert best[2] is not None
    net.load_state_dict(best[2])
    return TrainResult(Network(layer_weights(net), cfg.activation, *norms), curve, best[1])


def _train_lbfgsb(
    cfg: ModelConfig,
    net: nn.Sequential,
    splits: list[tuple[np.ndarray, np.ndarray]],
    norms: tuple[np.ndarray, ...],
    progress: bool,
    label: str,
    extra: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> TrainResult:
    """:func:`train_network` with ``optimizer: lbfgsb``: the same splits, normalisation, initial
    weights, penalty, model selection and learning curve, in float64 numpy; ``extra``: the
    fitted rows and their weights, if there are extra samples."""
    (xf, yf), (xv, yv), (xt, yt) = splits
    layers = [(w.astype(np.float64), b.astype(np.float64)) for w, b in layer_weights(net)]
    mlp = lbfgsb.FlatMLP(layers, cfg.activation)
    best: tuple[float, int, np.ndarray | None] = (math.inf, 0, None)
    curve: list[dict[str, float]] = []
    log_every = max(1, cfg.epochs // 200)
    bar = tqdm(total=cfg.epochs, desc=label, unit="epoch", disable=not progress, mininterval=0.5, leave=False)

    def on_epoch(epoch: int, theta: np.ndarray) -> None:
        nonlocal best
        val = mlp.rms(theta, xv, yv)
        if not math.isfinite(val):
            raise TrainingError(f"{label}: training diverged at epoch {epoch} (validation RMS {val}){LOWER}")
        if val < best[0]:
            best = (val, epoch, theta.copy())
        if epoch % log_every == 0 or epoch == cfg.epochs:
            curve.append(
                {
                    "epoch": epoch,
                    "train_rms": mlp.rms(theta, xf, yf),
                    "validation_rms": val,
                    "test_rms": mlp.rms(theta, xt, yt),
                }
            )
            bar.set_postfix(val=f"{val:.4f}", best=f"{best[0]:.4f}@{best[1]}", refresh=False)
        bar.update(epoch - bar.n)

    try:
        xs, ys, ws = (xf, yf, None) if extra is None else extra
        lbfgsb.minimise(mlp, mlp.pack(layers), xs, ys, cfg.weight_decay, cfg.epochs, on_epoch, ws)
    finally:
        bar.close()
    if best[2] is None:  # converged within the first epoch's iterations: nothing was judged
        raise TrainingError(f"{label}: L-BFGS-B stopped before its first epoch{LOWER}")
    weights = [(w.astype(np.float32), b.astype(np.float32)) for w, b in mlp.unpack(best[2])]
    return TrainResult(Network(weights, cfg.activation, *norms), curve, best[1])
