"""The parts of a CTRNN topology (thesis section 3.1.5, Appendix A ``topology``): frozen dataclasses
parsed by :meth:`neuro.topology.Topology.from_config`, and the codes and defaults they use.

Index conventions: :mod:`neuro.topology`.
"""

from __future__ import annotations

from dataclasses import dataclass

BIAS_THESIS = 0
"""``u = F(g (v + b))``, thesis Eq. 2.2 / 2.8 (default)."""
BIAS_ORIGINAL = 1
"""``u = F(g v + b)``, as the original code computed it."""
BIAS_MODES = {"thesis": BIAS_THESIS, "original": BIAS_ORIGINAL}

TIMING_THESIS = 0
"""Hebbian update at every step k >= 1 from the activities of the same step (Eq. 2.13 with u(t))."""
TIMING_ORIGINAL = 1
"""Hebbian update from the third step on, from the previous step's activities (the original code)."""
HEBBIAN_TIMINGS = {"thesis": TIMING_THESIS, "original": TIMING_ORIGINAL}

#: ``learning_rule.mode``: ``clip`` (thesis Eq. 2.13 then a hard clip, the default) or ``bounded`` (the
#: update scaled by the distance to the bound it points to; docs/neuro.md section 3). Values are the
#: kernel's ``opts[1]`` codes (:data:`neuro._kernels.LEARN_CLIP`, ``LEARN_BOUNDED``).
HEBBIAN_MODES = {"clip": 1, "bounded": 2}

#: Default softmax temperature of ``SoftmaxDecoding`` (the original code's ``softmax(5 * u)``).
SOFTMAX_TEMPERATURE = 0.2
DECODING_SCHEMES = ("IdentityDecoding", "SoftmaxDecoding", "HeavisideDecoding")

DEFAULT_ETA = 5e-3
"""Hebbian learning rate eta (thesis Table 4.2)."""
DEFAULT_WEIGHT_BOUND = 6.0
"""Weights are clipped to +-this after each Hebbian update (the original code's clip)."""


# ----------------------------------------------------------------------------------------------------
# Parts


@dataclass(frozen=True)
class Stimulus:
    """One input ensemble bound to a sensor.

    Attributes:
        name: ensemble name in the config (``"I1"``).
        sensor: sensor name, may contain ``':'`` (``"IR_receiver:msg"``).
        n: number of input nodes (observation columns).
        start: first observation column; the block is ``obs[:, start:stop]``.
        stop: one past the last column.
    """

    name: str
    sensor: str
    n: int
    start: int
    stop: int

    @property
    def columns(self) -> slice:
        """Slice of this stimulus in the observation vector ``phi`` (and in ``x = [phi, u]``)."""
        return slice(self.start, self.stop)


@dataclass(frozen=True)
class Ensemble:
    """One ensemble of firing-rate neurons (thesis Eq. 2.1-2.2).

    Attributes:
        name: ensemble name.
        n: number of neurons.
        start: first neuron index (0-based among the ``H`` neurons).
        stop: one past the last neuron index.
        activation: ``"sigmoid"`` (Eq. 2.3) or ``"tanh"`` (Eq. 2.4).
        tau: fixed initial time constant, s, or ``None`` to draw it (see :class:`InitBounds`).
        gain: fixed initial gain or ``None`` to draw it.
        bias: fixed initial bias or ``None`` to draw it.
        is_motor: ``True`` if an output reads this ensemble (``N_M``), else hidden (``N_H``).
    """

    name: str
    n: int
    start: int
    stop: int
    activation: str
    tau: float | None
    gain: float | None
    bias: float | None
    is_motor: bool

    @property
    def neurons(self) -> slice:
        """Slice of this ensemble's neurons in ``u`` / ``v`` / rows of ``W``."""
        return slice(self.start, self.stop)


@dataclass(frozen=True)
class Decoder:
    """How an output's motor activities become an action (thesis section 3.1.3).

    Attributes:
        scheme: ``"IdentityDecoding"`` (the activities, floats), ``"SoftmaxDecoding"`` (a category
            ``k`` sampled with probability ``softmax(u / temperature)_k``) or ``"HeavisideDecoding"``
            (``1`` where ``u >= threshold``, else ``0``).
        temperature: softmax temperature (> 0). Default :data:`SOFTMAX_TEMPERATURE` = 1/5, the original
            code's (it sampled grasp/drop from ``softmax(5 * u)``; the thesis gives no temperature). With
            sigmoid activities in [0, 1] the least likely of 3 categories keeps probability
            ``1 / (1 + 2 e^(1/T))``: 0.34 % per tick at T = 1/5, 15.5 % at T = 1.
        threshold: Heaviside threshold, default 0.5.
        is_cat: the config's ``is_cat`` flag (categorical action), kept for the actuators.
    """

    scheme: str
    temperature: float = SOFTMAX_TEMPERATURE
    threshold: float = 0.5
    is_cat: bool = False


@dataclass(frozen=True)
class Output:
    """One output: a motor ensemble bound to an actuator.

    Attributes:
        name: output name (``"outA"``); the key of its decoded action.
        ensemble: name of the motor ensemble read.
        actuator: actuator name (``"joint_velocity_actuator"``).
        enc: the config's ``enc`` string (``"real"``), kept verbatim.
        start: first neuron index of the ensemble.
        stop: one past the last.
        decoder: the decoder of this output.
    """

    name: str
    ensemble: str
    actuator: str
    enc: str
    start: int
    stop: int
    decoder: Decoder

    @property
    def neurons(self) -> slice:
        """Slice of the motor neurons this output reads."""
        return slice(self.start, self.stop)


@dataclass(frozen=True)
class SynapseBlock:
    """A block of candidate synapses from every node of ``pre`` to every neuron of ``post``.

    Attributes:
        name: block name (``"I1-H"``).
        pre: stimulus or ensemble name (presynaptic).
        post: ensemble name (postsynaptic).
        trainable: the learning rule may change these weights (``NetworkParams.plastic``).
        p: probability that each candidate synapse exists in an initial network.
        pre_start, pre_stop: presynaptic columns in ``x = [phi, u]``.
        post_start, post_stop: postsynaptic neuron indices (rows of ``W``).
    """

    name: str
    pre: str
    post: str
    trainable: bool
    p: float
    pre_start: int
    pre_stop: int
    post_start: int
    post_stop: int

    @property
    def size(self) -> int:
        """Number of candidate synapses in the block."""
        return (self.pre_stop - self.pre_start) * (self.post_stop - self.post_start)


@dataclass(frozen=True)
class LearningRule:
    """The synaptic learning rule (thesis Eq. 2.13-2.14).

    Attributes:
        rule: ``"generalized_hebbian"`` or ``"none"`` (no lifetime learning).
        eta: learning rate (default 5e-3, thesis Table 4.2).
        weight_bound: plastic weights are clipped to ``[-weight_bound, weight_bound]`` after each update.
        timing: ``"thesis"`` or ``"original"``, see :data:`TIMING_THESIS`, :data:`TIMING_ORIGINAL`.
        reward: the config's ``reward`` (only ``None`` is supported: the rule is unsupervised).
        mode: ``"clip"`` (default, the thesis: ``w = clip(w + dw, -b, b)``) or ``"bounded"`` (soft
            bound: ``w = clip(w + dw (1 - sign(dw) w / b), -b, b)``), :data:`HEBBIAN_MODES`.
        decay: weight decay ``lambda`` per network step, ``w += dw - lambda w`` (default 0: none; in
            [0, 1]). Not in the thesis; docs/neuro.md section 3.
    """

    rule: str = "generalized_hebbian"
    eta: float = DEFAULT_ETA
    weight_bound: float = DEFAULT_WEIGHT_BOUND
    timing: str = "thesis"
    reward: None = None
    mode: str = "clip"
    decay: float = 0.0

    @property
    def enabled(self) -> bool:
        """Whether the Hebbian update runs at all (``rule: none``, or ``eta`` and ``decay`` both 0: no)."""
        return self.rule == "generalized_hebbian" and (self.eta != 0.0 or self.decay != 0.0)

    @property
    def mode_code(self) -> int:
        """The kernel's ``opts[1]``: 0 when disabled, else :data:`HEBBIAN_MODES` of :attr:`mode`."""
        return HEBBIAN_MODES[self.mode] if self.enabled else 0


@dataclass(frozen=True)
class Node:
    """One node of the network graph (thesis Eq. 2.5), for genome builders such as NEAT.

    Attributes:
        column: index in ``x = [phi, u]`` (``0..I+H-1``), i.e. the column of ``W`` it feeds.
        neuron: neuron index ``0..H-1`` (row of ``W``), ``-1`` for an input node.
        kind: ``"input"``, ``"hidden"`` or ``"motor"``.
        group: the stimulus or ensemble it belongs to.
        activation: activation code (``ACT_SIGMOID``/``ACT_TANH``), ``-1`` for an input node.
    """

    column: int
    neuron: int
    kind: str
    group: str
    activation: int


@dataclass(frozen=True)
class CandidateSynapse:
    """One candidate synapse of the initial topology.

    Attributes:
        pre_column: presynaptic column in ``x = [phi, u]``.
        post_neuron: postsynaptic neuron (row of ``W``).
        block: name of the :class:`SynapseBlock` it comes from.
        p: probability it exists in an initial network.
        trainable: whether it is plastic.
    """

    pre_column: int
    post_neuron: int
    block: str
    p: float
    trainable: bool


@dataclass(frozen=True)
class InitBounds:
    """Ranges initial parameters are drawn from uniformly by :func:`init_params`.

    Defaults are thesis Table 4.1, except ``gain`` (fixed at 1, because the Appendix A experiment
    does not evolve gains: a drawn gain would be a frozen random number) and the Hebbian range.

    Attributes:
        weight: ``(min, max)`` of synaptic weights.
        log_tau: ``(min, max)`` of ``log10(tau / 2)`` (Eq. 4.11: ``tau = 2 * 10**y``), so the default
            ``(-0.8, 1.2)`` gives tau in [0.317, 31.7] s, drawn log-uniformly.
        bias: ``(min, max)`` of biases.
        gain: ``(min, max)`` of gains.
        hebbian: ``(min, max)`` of each of A, B, C, D (plastic synapses only).
    """

    weight: tuple[float, float] = (-5.0, 5.0)
    log_tau: tuple[float, float] = (-0.8, 1.2)
    bias: tuple[float, float] = (-1.5, 1.5)
    gain: tuple[float, float] = (1.0, 1.0)
    hebbian: tuple[float, float] = (-2.0, 2.0)

