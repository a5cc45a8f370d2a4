"""Small builders for hand-made networks in the neuro tests."""

from __future__ import annotations

import numpy as np

from neuro.network import NetworkParams
from neuro.topology import Topology


def tiny_topology(n_inputs: int, n_neurons: int, *, dt: float = 0.1, eta: float = 5e-3, bound: float = 6.0,
                  timing: str = "thesis", bias_mode: str = "thesis", learn: bool = True, mode: str = "clip",
                  decay: float = 0.0) -> Topology:
    """Stimulus ``S`` (``n_inputs`` columns), ensemble ``N`` (``n_neurons``), output ``o`` reading N."""
    cfg = {
        "dt": dt,
        "bias_mode": bias_mode,
        "stimuli": {"S": {"n": n_inputs, "sensor": "s"}},
        "ensembles": {"N": {"n": n_neurons}},
        "outputs": {"o": {"ensemble": "N", "actuator": "a"}},
        "synapses": {"S-N": {"pre": "S", "post": "N"}, "N-N": {"pre": "N", "post": "N"}},
    }
    if learn:
        cfg["learning_rule"] = {"rule": "generalized_hebbian", "eta": eta, "weight_bound": bound,
                                "timing": timing, "mode": mode, "decay": decay}
    return Topology.from_config(cfg)


def network(W, n_inputs: int, *, tau=1.0, gain=1.0, bias=0.0, act=0, A=0.0, B=0.0, C=0.0, D=0.0,
            mask=None, plastic=None) -> NetworkParams:
    """A NetworkParams from a dense ``(H, I + H)`` W; scalars broadcast; mask defaults to ``W != 0``."""
    W = np.asarray(W, dtype=np.float64)
    H = W.shape[0]
    mask = (W != 0) if mask is None else np.asarray(mask, dtype=bool)
    plastic = mask.copy() if plastic is None else (np.asarray(plastic, dtype=bool) & mask)

    def full(x, shape):
        return np.where(mask, np.broadcast_to(np.asarray(x, dtype=np.float64), shape), 0.0) \
            if len(shape) == 2 else np.broadcast_to(np.asarray(x, dtype=np.float64), shape).copy()

    p = NetworkParams(W=np.where(mask, W, 0.0), mask=mask, tau=full(tau, (H,)), gain=full(gain, (H,)),
                      bias=full(bias, (H,)),
                      activation=np.broadcast_to(np.asarray(act, dtype=np.int8), (H,)).copy(),
                      A=full(A, W.shape), B=full(B, W.shape), C=full(C, W.shape), D=full(D, W.shape),
                      plastic=plastic, n_inputs=n_inputs)
    p.validate()
    return p


def random_network(rng: np.random.Generator, n_inputs: int, n_neurons: int, *, density: float = 0.6,
                   plastic_share: float = 0.7) -> NetworkParams:
    """A random network with mixed activations, some fixed synapses, tau in [0.3, 30] s."""
    shape = (n_neurons, n_inputs + n_neurons)
    mask = rng.random(shape) < density
    return network(rng.uniform(-5, 5, shape), n_inputs, mask=mask, plastic=rng.random(shape) < plastic_share,
                   tau=2 * 10 ** rng.uniform(-0.8, 1.2, n_neurons), gain=rng.uniform(0.05, 5, n_neurons),
                   bias=rng.uniform(-1.5, 1.5, n_neurons), act=rng.integers(0, 2, n_neurons),
                   A=rng.uniform(-2, 2, shape), B=rng.uniform(-2, 2, shape), C=rng.uniform(-2, 2, shape),
                   D=rng.uniform(-2, 2, shape))
