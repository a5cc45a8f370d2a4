"""The compiled form of one CTRNN: dense, padded arrays (the phenotype).

Every genome representation (NEAT genomes, flat ES vectors through the query system) compiles to a
:class:`NetworkParams`; the controllers and kernels in :mod:`neuro` only ever see these arrays.

Conventions (thesis section 2.1.2):

* ``I`` input nodes (stimuli placeholders, Eq. 2.5) and ``H`` firing-rate neurons (hidden and motor).
* ``W`` is the lower block of the thesis adjacency matrix, ``W = [W_I | W_N]`` with shape ``(H, I + H)``:
  row ``i`` holds the synapses *into* neuron ``i``; columns ``0..I-1`` are the inputs, columns
  ``I..I+H-1`` the neurons. So the somatic current is ``I(t) = W[:, :I] @ phi(t) + W[:, I:] @ u(t-1)``.
* ``mask`` marks existing synapses; weights and Hebbian parameters outside it are zero and stay zero.
* Neurons are ordered as the topology's ensembles are declared; neurons added by NEAT are appended after
  the initial ones, so the output ensembles keep their indices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ACT_SIGMOID = 0
ACT_TANH = 1
ACT_IDENTITY = 2
ACT_RELU = 3
ACT_SIN = 4
ACT_GAUSS = 5
ACT_ABS = 6
ACT_CLAMPED = 7
ACTIVATIONS = {"sigmoid": ACT_SIGMOID, "tanh": ACT_TANH, "identity": ACT_IDENTITY, "relu": ACT_RELU,
               "sin": ACT_SIN, "gauss": ACT_GAUSS, "abs": ACT_ABS, "clamped": ACT_CLAMPED}
"""Activation name -> code. Sigmoid (Eq. 2.3) and tanh (Eq. 2.4) are the thesis's; the others, for NEAT
on general problems (neat-python's names): identity ``z``, relu ``max(z, 0)``, sin ``sin z``, gauss
``exp(-z^2)``, abs ``|z|``, clamped ``min(max(z, -1), 1)``. Computed by :func:`neuro._kernels.activate`
(numba) and :func:`neuro._kernels.activate_ref` (numpy)."""


@dataclass(frozen=True, eq=False)
class NetworkParams:
    """Parameters of one CTRNN (thesis Eq. 2.6-2.9) with a generalized ABCD Hebbian rule (Eq. 2.13-2.14).

    Attributes:
        W: ``(H, I + H)`` float64, synaptic weights ``[W_I | W_N]`` (post-synaptic neuron on rows).
        mask: ``(H, I + H)`` bool, which synapses exist.
        tau: ``(H,)`` float64, membrane time constants, s (> 0).
        gain: ``(H,)`` float64, gains ``g``.
        bias: ``(H,)`` float64, biases ``beta``.
        activation: ``(H,)`` int8, activation code per neuron (:data:`ACTIVATIONS`).
        A, B, C, D: ``(H, I + H)`` float64 each, Hebbian rule parameters per synapse (zero off the mask).
        plastic: ``(H, I + H)`` bool, synapses the learning rule may change (``trainable`` and in mask).
        n_inputs: ``I``.
    """

    W: np.ndarray
    mask: np.ndarray
    tau: np.ndarray
    gain: np.ndarray
    bias: np.ndarray
    activation: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    plastic: np.ndarray
    n_inputs: int

    @property
    def n_neurons(self) -> int:
        """``H``, the number of firing-rate neurons."""
        return int(self.tau.shape[0])

    def validate(self) -> None:
        """Raise ``ValueError`` if shapes or values are inconsistent."""
        H, I = self.n_neurons, self.n_inputs
        for name in ("W", "mask", "A", "B", "C", "D", "plastic"):
            arr = getattr(self, name)
            if arr.shape != (H, I + H):
                raise ValueError(f"NetworkParams.{name} has shape {arr.shape}, expected {(H, I + H)}")
        for name in ("tau", "gain", "bias", "activation"):
            if getattr(self, name).shape != (H,):
                shape = getattr(self, name).shape
                raise ValueError(f"NetworkParams.{name} has shape {shape}, expected {(H,)}")
        if np.any(self.tau <= 0):
            raise ValueError("NetworkParams.tau must be > 0")
        if np.any(self.W[~self.mask] != 0):
            raise ValueError("NetworkParams.W has non-zero weights outside the synapse mask")
