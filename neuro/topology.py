"""CTRNN topologies from the thesis configuration schema (thesis section 3.1.5, Appendix A ``topology``).

A topology is the *structure* every genome of an experiment starts from: the input ensembles bound to
sensors (``stimuli``), the firing-rate ensembles (``ensembles``), which of them drive actuators
(``outputs`` and their ``decoding``), the blocks of candidate synapses between ensembles with their
connection probability ``p`` and ``trainable`` flag, and the learning rule (Eq. 2.13-2.14).

Index conventions (shared with :class:`neuro.network.NetworkParams`):

* The observation vector ``phi`` (``I`` columns) is the concatenation of the stimuli **in config order**,
  each stimulus occupying ``n`` consecutive columns (:attr:`Stimulus.columns`).
* Neurons ``0..H-1`` are the ensembles' neurons **in config order** (:attr:`Ensemble.neurons`). An
  ensemble named by an ``outputs`` entry is a motor ensemble, every other one is hidden (thesis
  section 2.1.2, ``N_M`` and ``N_H``).
* The presynaptic vector is ``x = [phi, u]`` of length ``I + H``: column ``j < I`` is input ``j``,
  column ``I + k`` is neuron ``k``. ``W[post_neuron, pre_column]``.

:mod:`neuro.topology_parts` holds the parts (:class:`~neuro.topology_parts.Stimulus`,
:class:`~neuro.topology_parts.Ensemble`, ...) and their codes. :func:`init_params` draws an initial
:class:`~neuro.network.NetworkParams` from a topology; NEAT reuses
:attr:`Topology.nodes` and :meth:`Topology.candidate_synapses` to build its initial genomes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from neuro.checks import CheckError, Checks, did_you_mean
from neuro.network import ACT_SIGMOID, ACTIVATIONS, NetworkParams
from neuro.topology_parts import (
    BIAS_MODES,
    DECODING_SCHEMES,
    DEFAULT_ETA,
    DEFAULT_WEIGHT_BOUND,
    HEBBIAN_MODES,
    HEBBIAN_TIMINGS,
    SOFTMAX_TEMPERATURE,
    CandidateSynapse,
    Decoder,
    Ensemble,
    InitBounds,
    LearningRule,
    Node,
    Output,
    Stimulus,
    SynapseBlock,
)


class TopologyError(CheckError):
    """An invalid topology config: ``path`` and ``message``; ``str()`` is the one line ``path: message``."""



# ----------------------------------------------------------------------------------------------------
# Validation (the shared validators of neuro.checks, raising TopologyError)

_check = Checks(TopologyError)


# ----------------------------------------------------------------------------------------------------
# Topology


_TOP_REQUIRED = ("stimuli", "ensembles", "outputs", "synapses")
_TOP_OPTIONAL = ("dt", "time_scale", "neuron_model", "synapse_model", "decoding", "learning_rule",
                 "bias_mode")


@dataclass(frozen=True)
class Topology:
    """A validated CTRNN topology (thesis Appendix A ``topology`` block).

    Build with :meth:`from_config`. All tuples keep config order.

    Attributes:
        dt: Euler step of the network, s (Eq. 2.9), default 0.1.
        time_scale: the config's ``time_scale`` (> 0), kept for the world; neuro does not apply it.
        neuron_model: ``"rate_model"`` (Eq. 2.1-2.2), the only model implemented.
        synapse_model: ``"static_synapse"``, the only model implemented.
        stimuli: input ensembles, in observation-column order.
        ensembles: neuron ensembles, in neuron-index order.
        outputs: outputs, in config order.
        synapses: candidate synapse blocks, in config order.
        learning_rule: the Hebbian rule settings.
        bias_mode: ``"thesis"`` (``F(g (v + b))``, Eq. 2.2) or ``"original"`` (``F(g v + b)``).
    """

    dt: float
    time_scale: float
    neuron_model: str
    synapse_model: str
    stimuli: tuple[Stimulus, ...]
    ensembles: tuple[Ensemble, ...]
    outputs: tuple[Output, ...]
    synapses: tuple[SynapseBlock, ...]
    learning_rule: LearningRule = field(default_factory=LearningRule)
    bias_mode: str = "thesis"

    # -- construction ---------------------------------------------------------------------------------

    @classmethod
    def from_config(cls, cfg: Mapping, path: str = "topology") -> Topology:
        """Validate a ``topology`` config object and build the topology.

        Args:
            cfg: the parsed JSON object (the value of ``"topology"``).
            path: JSON path prefix used in error messages.

        Raises:
            TopologyError: one line ``<json path>: <what is wrong>`` (with a did-you-mean suggestion
                for unknown keys and names).
        """
        cfg = _check.keys(cfg, path, _TOP_REQUIRED + _TOP_OPTIONAL, _TOP_REQUIRED)
        dt = _check.num(cfg.get("dt", 0.1), f"{path}.dt", lo=0.0, lo_open=True)
        time_scale = _check.num(cfg.get("time_scale", 1.0), f"{path}.time_scale", lo=0.0, lo_open=True)
        neuron_model = _check.choice(cfg.get("neuron_model", "rate_model"), f"{path}.neuron_model",
                                     ("rate_model",))
        synapse_model = _check.choice(cfg.get("synapse_model", "static_synapse"), f"{path}.synapse_model",
                                      ("static_synapse",))
        bias_mode = _check.choice(cfg.get("bias_mode", "thesis"), f"{path}.bias_mode", tuple(BIAS_MODES))

        # stimuli
        spath = f"{path}.stimuli"
        stimuli_cfg = _check.obj(cfg["stimuli"], spath)
        if not stimuli_cfg:
            raise _check.fail(spath, "expected at least one stimulus")
        stimuli: list[Stimulus] = []
        col = 0
        for name, s in stimuli_cfg.items():
            p = f"{spath}.{name}"
            s = _check.keys(s, p, ("n", "sensor"), ("n", "sensor"))
            n = _check.num(s["n"], f"{p}.n", lo=1, integer=True)
            stimuli.append(Stimulus(name=str(name), sensor=_check.string(s["sensor"], f"{p}.sensor"), n=n,
                                    start=col, stop=col + n))
            col += n
        n_inputs = col

        # outputs first (they decide which ensembles are motor), validated against ensembles below
        opath = f"{path}.outputs"
        outputs_cfg = _check.obj(cfg["outputs"], opath)
        if not outputs_cfg:
            raise _check.fail(opath, "expected at least one output")
        ens_cfg = _check.obj(cfg["ensembles"], f"{path}.ensembles")
        if not ens_cfg:
            raise _check.fail(f"{path}.ensembles", "expected at least one ensemble")
        motor_names: set[str] = set()
        for oname, o in outputs_cfg.items():
            p = f"{opath}.{oname}"
            o = _check.keys(o, p, ("ensemble", "actuator", "enc"), ("ensemble", "actuator"))
            ename = _check.string(o["ensemble"], f"{p}.ensemble")
            if ename not in ens_cfg:
                raise _check.fail(f"{p}.ensemble",
                                  f"unknown ensemble '{ename}'{did_you_mean(ename, ens_cfg)}")
            if ename in motor_names:
                raise _check.fail(f"{p}.ensemble", f"ensemble '{ename}' is already read by another output")
            motor_names.add(ename)

        # ensembles
        ensembles: list[Ensemble] = []
        k = 0
        for name, e in ens_cfg.items():
            p = f"{path}.ensembles.{name}"
            if name in stimuli_cfg:
                raise _check.fail(p, f"name '{name}' is already used by a stimulus")
            e = _check.keys(e, p, ("n", "params"), ("n",))
            n = _check.num(e["n"], f"{p}.n", lo=1, integer=True)
            prm = _check.keys(e.get("params", {}), f"{p}.params", ("activation", "tau", "gain", "bias"))
            act = _check.choice(prm.get("activation", "sigmoid"), f"{p}.params.activation",
                                ("sigmoid", "tanh"))
            tau = _check.num(prm["tau"], f"{p}.params.tau", lo=0.0, lo_open=True) if "tau" in prm else None
            gain = _check.num(prm["gain"], f"{p}.params.gain") if "gain" in prm else None
            bias = _check.num(prm["bias"], f"{p}.params.bias") if "bias" in prm else None
            ensembles.append(Ensemble(name=str(name), n=n, start=k, stop=k + n, activation=act, tau=tau,
                                      gain=gain, bias=bias, is_motor=name in motor_names))
            k += n
        ens_by_name = {e.name: e for e in ensembles}
        stim_by_name = {s.name: s for s in stimuli}

        # decoding
        dpath = f"{path}.decoding"
        dec_cfg = _check.obj(cfg.get("decoding", {}), dpath)
        for dname in dec_cfg:
            if dname not in outputs_cfg:
                raise _check.fail(f"{dpath}.{dname}",
                                  f"unknown output '{dname}'{did_you_mean(dname, outputs_cfg)}")
        outputs: list[Output] = []
        for oname, o in outputs_cfg.items():
            p = f"{opath}.{oname}"
            ens = ens_by_name[o["ensemble"]]
            decoder = _parse_decoder(dec_cfg.get(oname), f"{dpath}.{oname}")
            outputs.append(Output(name=str(oname), ensemble=ens.name, actuator=_check.string(o["actuator"],
                                  f"{p}.actuator"), enc=_check.string(o.get("enc", "real"), f"{p}.enc"),
                                  start=ens.start, stop=ens.stop, decoder=decoder))

        # synapses
        sypath = f"{path}.synapses"
        syn_cfg = _check.obj(cfg["synapses"], sypath)
        blocks: list[SynapseBlock] = []
        seen: dict[tuple[str, str], str] = {}
        node_names = list(stim_by_name) + list(ens_by_name)
        for sname, s in syn_cfg.items():
            p = f"{sypath}.{sname}"
            s = _check.keys(s, p, ("pre", "post", "trainable", "p"), ("pre", "post"))
            pre = _check.string(s["pre"], f"{p}.pre")
            post = _check.string(s["post"], f"{p}.post")
            if pre in stim_by_name:
                pre_start, pre_stop = stim_by_name[pre].start, stim_by_name[pre].stop
            elif pre in ens_by_name:
                pre_start, pre_stop = n_inputs + ens_by_name[pre].start, n_inputs + ens_by_name[pre].stop
            else:
                raise _check.fail(f"{p}.pre",
                                  f"unknown stimulus or ensemble '{pre}'{did_you_mean(pre, node_names)}")
            if post not in ens_by_name:
                hint = (" (a stimulus cannot be postsynaptic)" if post in stim_by_name
                        else did_you_mean(post, ens_by_name))
                raise _check.fail(f"{p}.post", f"unknown ensemble '{post}'{hint}")
            if (pre, post) in seen:
                raise _check.fail(p, f"duplicates synapse block '{seen[(pre, post)]}' ({pre} -> {post})")
            seen[(pre, post)] = str(sname)
            trainable = _check.boolean(s.get("trainable", True), f"{p}.trainable")
            prob = _check.num(s.get("p", 1.0), f"{p}.p", lo=0.0, hi=1.0)
            ens = ens_by_name[post]
            blocks.append(SynapseBlock(name=str(sname), pre=pre, post=post, trainable=trainable, p=prob,
                                       pre_start=pre_start, pre_stop=pre_stop, post_start=ens.start,
                                       post_stop=ens.stop))

        rule = _parse_learning_rule(cfg.get("learning_rule"), f"{path}.learning_rule")
        return cls(dt=dt, time_scale=time_scale, neuron_model=neuron_model, synapse_model=synapse_model,
                   stimuli=tuple(stimuli), ensembles=tuple(ensembles), outputs=tuple(outputs),
                   synapses=tuple(blocks), learning_rule=rule, bias_mode=bias_mode)

    # -- sizes and lookups ----------------------------------------------------------------------------

    @property
    def n_inputs(self) -> int:
        """``I``: observation columns (sum of the stimuli's ``n``)."""
        return self.stimuli[-1].stop

    @property
    def n_neurons(self) -> int:
        """``H``: firing-rate neurons of the initial network (hidden + motor)."""
        return self.ensembles[-1].stop

    @property
    def n_candidate_synapses(self) -> int:
        """Number of candidate synapses (the synapse count when every ``p`` is 1)."""
        return sum(b.size for b in self.synapses)

    @property
    def bias_mode_code(self) -> int:
        """:data:`BIAS_THESIS` or :data:`BIAS_ORIGINAL`."""
        return BIAS_MODES[self.bias_mode]

    @property
    def timing_code(self) -> int:
        """:data:`TIMING_THESIS` or :data:`TIMING_ORIGINAL`."""
        return HEBBIAN_TIMINGS[self.learning_rule.timing]

    def stimulus(self, name: str) -> Stimulus:
        """The stimulus called ``name`` (``KeyError`` with a suggestion if unknown)."""
        for s in self.stimuli:
            if s.name == name:
                return s
        raise KeyError(f"unknown stimulus '{name}'{did_you_mean(name, [s.name for s in self.stimuli])}")

    def ensemble(self, name: str) -> Ensemble:
        """The ensemble called ``name`` (``KeyError`` with a suggestion if unknown)."""
        for e in self.ensembles:
            if e.name == name:
                return e
        raise KeyError(f"unknown ensemble '{name}'{did_you_mean(name, [e.name for e in self.ensembles])}")

    def output(self, name: str) -> Output:
        """The output called ``name`` (``KeyError`` with a suggestion if unknown)."""
        for o in self.outputs:
            if o.name == name:
                return o
        raise KeyError(f"unknown output '{name}'{did_you_mean(name, [o.name for o in self.outputs])}")

    @property
    def nodes(self) -> tuple[Node, ...]:
        """All ``I + H`` nodes in column order: inputs first, then neurons (ensemble order)."""
        out = [Node(column=j, neuron=-1, kind="input", group=s.name, activation=-1)
               for s in self.stimuli for j in range(s.start, s.stop)]
        I = self.n_inputs
        for e in self.ensembles:
            code = ACTIVATIONS[e.activation]
            kind = "motor" if e.is_motor else "hidden"
            out.extend(Node(column=I + k, neuron=k, kind=kind, group=e.name, activation=code)
                       for k in range(e.start, e.stop))
        return tuple(out)

    def candidate_synapses(self) -> tuple[CandidateSynapse, ...]:
        """Candidate synapses: blocks in config order; inside a block pre-major, then post.

        This is also the order :func:`init_params` draws them in.
        """
        return tuple(CandidateSynapse(pre_column=j, post_neuron=i, block=b.name, p=b.p, trainable=b.trainable)
                     for b in self.synapses for j in range(b.pre_start, b.pre_stop)
                     for i in range(b.post_start, b.post_stop))

    def activation_codes(self) -> np.ndarray:
        """``(H,)`` int8 activation codes of the initial neurons."""
        act = np.full(self.n_neurons, ACT_SIGMOID, dtype=np.int8)
        for e in self.ensembles:
            act[e.neurons] = ACTIVATIONS[e.activation]
        return act

    def full_structure(self) -> tuple[np.ndarray, np.ndarray]:
        """``(mask, plastic)``, both ``(H, I + H)`` bool: every candidate synapse present (all ``p`` = 1)."""
        H, C = self.n_neurons, self.n_inputs + self.n_neurons
        mask = np.zeros((H, C), dtype=bool)
        plastic = np.zeros((H, C), dtype=bool)
        for b in self.synapses:
            mask[b.post_start:b.post_stop, b.pre_start:b.pre_stop] = True
            plastic[b.post_start:b.post_stop, b.pre_start:b.pre_stop] = b.trainable
        return mask, plastic


def _parse_decoder(d: Any, path: str) -> Decoder:
    if d is None:
        return Decoder(scheme="IdentityDecoding")
    d = _check.keys(d, path, ("scheme", "params"), ("scheme",))
    scheme = _check.choice(d["scheme"], f"{path}.scheme", DECODING_SCHEMES)
    prm = _check.obj(d.get("params", {}), f"{path}.params")
    optional = {"IdentityDecoding": ("is_cat",), "SoftmaxDecoding": ("is_cat", "temperature"),
                "HeavisideDecoding": ("is_cat", "threshold")}[scheme]
    _check.keys(prm, f"{path}.params", optional)
    is_cat = _check.boolean(prm.get("is_cat", scheme != "IdentityDecoding"), f"{path}.params.is_cat")
    temperature = _check.num(prm.get("temperature", SOFTMAX_TEMPERATURE), f"{path}.params.temperature",
                             lo=0.0, lo_open=True)
    threshold = _check.num(prm.get("threshold", 0.5), f"{path}.params.threshold")
    return Decoder(scheme=scheme, temperature=temperature, threshold=threshold, is_cat=is_cat)


def _parse_learning_rule(d: Any, path: str) -> LearningRule:
    if d is None:
        return LearningRule(rule="none")
    d = _check.keys(d, path, ("rule", "eta", "weight_bound", "timing", "reward", "mode", "decay"), ("rule",))
    rule = _check.choice(d["rule"], f"{path}.rule", ("generalized_hebbian", "none"))
    eta = _check.num(d.get("eta", DEFAULT_ETA), f"{path}.eta", lo=0.0)
    bound = _check.num(d.get("weight_bound", DEFAULT_WEIGHT_BOUND), f"{path}.weight_bound", lo=0.0,
                       lo_open=True)
    timing = _check.choice(d.get("timing", "thesis"), f"{path}.timing", tuple(HEBBIAN_TIMINGS))
    mode = _check.choice(d.get("mode", "clip"), f"{path}.mode", tuple(HEBBIAN_MODES))
    decay = _check.num(d.get("decay", 0.0), f"{path}.decay", lo=0.0, hi=1.0)
    if d.get("reward") is not None:
        raise _check.fail(f"{path}.reward",
                    f"expected null (only the unsupervised rule is implemented), got {d['reward']!r}")
    return LearningRule(rule=rule, eta=eta, weight_bound=bound, timing=timing, mode=mode, decay=decay)


# ----------------------------------------------------------------------------------------------------
# Initial networks


def init_params(topology: Topology, rng: np.random.Generator,
                bounds: InitBounds | None = None) -> NetworkParams:
    """Draw an initial network of ``topology``.

    Draw order (so results are reproducible from the generator state): one uniform per candidate
    synapse in :meth:`Topology.candidate_synapses` order decides existence (``u < p``); then, for the
    existing synapses in that same order, the weights ``(S,)``; then A, B, C, D ``(4, S_plastic)`` for the
    plastic ones; then per neuron ``(H,)`` each of log-tau, gain and bias (the whole vector is drawn even
    where an ensemble fixes the value, and the fixed value overrides it).

    Args:
        topology: the structure.
        rng: numpy Generator, the only source of randomness.
        bounds: uniform ranges (defaults: :class:`InitBounds`). Tau is log-uniform (Eq. 4.11).

    Returns:
        A validated :class:`NetworkParams` with ``H = topology.n_neurons`` and ``I = topology.n_inputs``.
    """
    b = bounds or InitBounds()
    H, I = topology.n_neurons, topology.n_inputs
    cands = topology.candidate_synapses()
    exists = rng.random(len(cands)) < np.array([c.p for c in cands])
    mask = np.zeros((H, I + H), dtype=bool)
    plastic = np.zeros((H, I + H), dtype=bool)
    rows = np.array([c.post_neuron for c in cands], dtype=np.int64)[exists]
    cols = np.array([c.pre_column for c in cands], dtype=np.int64)[exists]
    train = np.array([c.trainable for c in cands], dtype=bool)[exists]
    mask[rows, cols] = True
    plastic[rows[train], cols[train]] = True
    W = np.zeros((H, I + H))
    W[rows, cols] = rng.uniform(b.weight[0], b.weight[1], size=rows.size)
    abcd = np.zeros((4, H, I + H))
    pr, pc = rows[train], cols[train]
    abcd[:, pr, pc] = rng.uniform(b.hebbian[0], b.hebbian[1], size=(4, pr.size))
    tau = 2.0 * 10.0 ** rng.uniform(b.log_tau[0], b.log_tau[1], size=H)
    gain = rng.uniform(b.gain[0], b.gain[1], size=H)
    bias = rng.uniform(b.bias[0], b.bias[1], size=H)
    for e in topology.ensembles:
        if e.tau is not None:
            tau[e.neurons] = e.tau
        if e.gain is not None:
            gain[e.neurons] = e.gain
        if e.bias is not None:
            bias[e.neurons] = e.bias
    params = NetworkParams(W=W, mask=mask, tau=tau, gain=gain, bias=bias,
                           activation=topology.activation_codes(), A=abcd[0].copy(), B=abcd[1].copy(),
                           C=abcd[2].copy(), D=abcd[3].copy(), plastic=plastic, n_inputs=I)
    params.validate()
    return params
