"""Small hand-built specs and genomes for the NEAT operator tests."""

from __future__ import annotations

import numpy as np

from neuro.neat import KIND_HIDDEN, KIND_MOTOR, Genome, NeatSpec, NeuronSpec, SynapseSpec
from neuro.network import ACT_SIGMOID, ACT_TANH

BOUNDS = (("weight", -4.0, 4.0), ("bias", -3.0, 3.0), ("tau", -0.9, 1.2), ("hebbian", -2.0, 2.0))
"""Appendix A's populations.p1 bounds."""


def small_spec(bounds=BOUNDS, trainable: bool = True) -> NeatSpec:
    """2 inputs, one hidden neuron (tau fixed initial 0.5 s) and one tanh motor neuron.

    Node ids: inputs 0, 1; hidden 2; motor 3. Candidate synapses in order (innovations 4..8):
    0->2, 1->2, 2->3, 0->3, 1->3.
    """
    return NeatSpec(
        n_inputs=2,
        neurons=(NeuronSpec("H", "hidden", ACT_SIGMOID, (("tau", 0.5),)),
                 NeuronSpec("M", "motor", ACT_TANH)),
        synapses=(SynapseSpec(0, 0, 1.0, trainable), SynapseSpec(1, 0, 1.0, trainable),
                  SynapseSpec(2, 1, 1.0, trainable), SynapseSpec(0, 1, 1.0, trainable),
                  SynapseSpec(1, 1, 1.0, trainable)),
        bounds=bounds,
    )


def make_genome(nodes: dict[int, list[float]], conns: list[tuple], node_keys=("bias",),
                conn_keys=("weight",)) -> Genome:
    """Genome from ``{node id: params}`` and ``[(innov, pre, post, enabled, [params]), ...]``.

    Node 2 (and every id in the initial range ``< 4``) is hidden or motor as in :func:`small_spec`;
    larger ids are added hidden neurons. Connections are trainable.
    """
    ids = sorted(nodes)
    conns = sorted(conns)
    return Genome(
        node_id=np.array(ids, dtype=np.int64),
        node_kind=np.array([KIND_MOTOR if i == 3 else KIND_HIDDEN for i in ids], dtype=np.int8),
        node_act=np.array([ACT_TANH if i == 3 else ACT_SIGMOID for i in ids], dtype=np.int8),
        node_x=np.array([nodes[i] for i in ids], dtype=np.float64).reshape(len(ids), len(node_keys)),
        conn_innov=np.array([c[0] for c in conns], dtype=np.int64),
        conn_pre=np.array([c[1] for c in conns], dtype=np.int64),
        conn_post=np.array([c[2] for c in conns], dtype=np.int64),
        conn_enabled=np.array([c[3] for c in conns], dtype=bool),
        conn_trainable=np.ones(len(conns), dtype=bool),
        conn_x=np.array([c[4] for c in conns], dtype=np.float64).reshape(len(conns), len(conn_keys)),
        node_keys=tuple(node_keys), conn_keys=tuple(conn_keys),
    )
