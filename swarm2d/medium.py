"""The IR communication medium (thesis section 3.4): who hears whom, sector by sector.

Each robot's transmitter emits an ``M``-vector ``m_TX^r(t) in [0, 1]^M`` isotropically. Receiver ``i`` has
``S`` sectors (half-aperture ``pi / S`` by default, 45 deg for 4 sectors). In sector ``j`` the candidate
senders are the other robots within both the receiver's range and the sender's range and within the
sector's aperture; the one with the strongest normalized signal (the Eq. 3.3 form,
``exp(-lambda_rho rho - lambda_phi phi^p)``) whose ray from the receiver's sector device is unobstructed is
``r_j``; ``m_RX,j = m_TX^{r_j}`` (the value itself is not attenuated), zeros when there is none.

Only one sector is read per cycle: ``cyclic`` reads sectors 1, 2, ..., S, 1, ... (one per tick, the same
phase for every robot, sector 1 at the first tick after reset), ``random`` picks uniformly among the
sectors that have a sender. The other sectors hold their last value (sample-and-hold); a robot never
hears itself. Routing happens at step 5 of the tick, so messages sent at tick ``t`` are read by the
``IR_receiver`` at tick ``t + 1``, with ``N(0, sigma^2)`` noise added to the whole ``S x M`` block.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swarm2d import _kernels as K
from swarm2d.sensors import SectorParams, WorldView

SELECTION_SCHEMES = ("cyclic", "random")


@dataclass(frozen=True)
class IRReceiverParams:
    """The ``IR_receiver`` sensor.

    Attributes:
        n_sectors: receiver sectors ``N_RX``.
        range: receiver range (centre distance).
        msg_length: ``M``, must equal the transmitter's.
        selection_scheme: ``cyclic`` (thesis) or ``random``.
        lambda_rho, lambda_phi, phi_exponent: signal strength used only to choose the strongest sender
            (thesis: Eq. 3.3 constants 0.5, 1.5, phi^2; original code 0.7, 1, phi).
        half_aperture: sector half-aperture, rad (None: ``pi / n_sectors``).
        noise_sigma: noise on the reading fed to the controller (the original's 0.05; the thesis gives no
            value).
        occlusion: the ray from the receiver's device to the sender must be unobstructed.
        self_occlusion: the receiver's own body blocks senders behind the device.
        clip: clip the noisy reading to [0, 1].
    """

    n_sectors: int = 4
    range: float = 5.0
    msg_length: int = 1
    selection_scheme: str = "cyclic"
    lambda_rho: float = 0.5
    lambda_phi: float = 1.5
    phi_exponent: float = 2.0
    half_aperture: float | None = None
    noise_sigma: float = 0.05
    occlusion: bool = True
    self_occlusion: bool = True
    clip: bool = True

    def sector(self) -> SectorParams:
        """The geometric constants as :class:`SectorParams`."""
        ap = math.pi / self.n_sectors if self.half_aperture is None else self.half_aperture
        return SectorParams(n_sectors=self.n_sectors, range=self.range, lambda_rho=self.lambda_rho,
                            lambda_phi=self.lambda_phi, phi_exponent=self.phi_exponent, half_aperture=ap,
                            noise_sigma=self.noise_sigma, occlusion=self.occlusion,
                            self_occlusion=self.self_occlusion, clip=self.clip)


IR_RECEIVER_ORIGINAL = dict(lambda_rho=0.7, lambda_phi=1.0, phi_exponent=1.0, clip=False, range=5.0)


class IRMedium:
    """Routes transmitter messages to receiver sectors; keeps the ``(N, S, M)`` hold buffer.

    Args:
        params: the receivers' :class:`IRReceiverParams`.
        send_range: ``(N,)`` range of each robot's transmitter (0 for robots without one).
    """

    def __init__(self, params: IRReceiverParams, send_range: np.ndarray):
        self.params = params
        self.sp = params.sector()
        self._pvec = self.sp.vector()
        self.send_range = np.asarray(send_range, dtype=np.float64)
        n = self.send_range.size
        s, m = params.n_sectors, params.msg_length
        self.held = np.zeros((n, s, m))
        self.sender = np.full((n, s), -1, dtype=np.int64)
        """``(N, S)`` strongest visible sender per sector at the last routing (-1 none)."""
        self.selected = np.zeros(n, dtype=np.int64)
        """``(N,)`` sector read at the last routing."""
        self._value = np.zeros((n, s, n))
        self._cand = np.zeros((n, s, n), dtype=np.bool_)
        self._max_range = np.minimum(params.range, self.send_range)[None, :].repeat(n, axis=0)
        self._valid = ~np.eye(n, dtype=np.bool_) & (self.send_range > 0)[None, :]
        self._codes = np.full(n, K.TARGET_ROBOT, dtype=np.int64)
        self._index = np.arange(n, dtype=np.int64)
        self._ends = np.zeros((n, n, 2))
        self._height2 = np.zeros(n)
        self._cycle = 0
        self._no_u = np.zeros(n)  # the cyclic scheme draws no uniforms
        self._view: WorldView | None = None

    def reset(self) -> None:
        """Empty the hold buffer and restart the cyclic order at sector 1."""
        self.held[:] = 0.0
        self.sender[:] = -1
        self.selected[:] = 0
        self._cycle = 0
        self._view = None

    def request(self, view: WorldView) -> None:
        """Compute candidate links for ``view``'s poses and register their rays (step 2 of the tick)."""
        ends = self._ends
        ends[:] = view.poses[None, :, :2]
        K.sector_candidates(view.poses, view.radius, ends, self._valid, self._height2,
                            self._max_range, self._pvec, self._value, self._cand)
        if self.sp.occlusion:
            view.rays.request(self, view.devices(self.params.n_sectors), ends, self._cand, self._codes,
                              self._index)
        self._view = view

    def links(self, view: WorldView) -> np.ndarray:
        """``(N, S)`` strongest visible sender per receiver sector at ``view`` (-1 for none)."""
        if self._view is not view:
            self.request(view)
        vis = view.rays.visible(self) if self.sp.occlusion else self._cand
        K.strongest_sender(self._value, vis, self.sender)
        return self.sender

    def route(self, view: WorldView, messages: np.ndarray | None, rng: np.random.Generator | None) -> None:
        """Step 5: route this tick's ``messages`` ``(N, M)`` (None: nobody transmits) into the hold buffer.

        ``rng`` draws the random selection scheme's choice (None: the first sector with a sender).
        """
        self.links(view)
        self.deliver(messages, rng)

    def deliver(self, messages: np.ndarray | None, rng: np.random.Generator | None) -> None:
        """The second half of :meth:`route`: this tick's ``messages`` through the links in :attr:`sender`.

        The world's fused sensor pass (:class:`swarm2d.sensors.SensePlan`) fills :attr:`sender` at step 2
        from the sensed view, exactly as :meth:`links` would; step 5 then only delivers.
        """
        sender = self.sender
        n = sender.shape[0]
        if messages is None:
            sender[:] = -1
            messages = np.zeros((n, self.params.msg_length))
        elif messages.dtype != np.float64 or not messages.flags.c_contiguous:
            messages = np.ascontiguousarray(messages, dtype=np.float64)
        if self.params.selection_scheme == "cyclic":
            cycle, u = self._cycle, self._no_u
            self._cycle += 1
        else:
            cycle = -1
            u = rng.random(n) if rng is not None else np.zeros(n)
        # one world of the batched kernel (swarm2d.batch.WorldBatch.deliver runs the same for B worlds)
        K.deliver_batch(sender[None], messages[None], u.reshape(1, n), cycle, self.held[None],
                        self.selected[None])


class IRReceiverSensor:
    """The ``IR_receiver:msg`` stimulus: the hold buffer ``(N, S * M)`` (sector-major) plus noise."""

    key = "IR_receiver:msg"

    def __init__(self, params: IRReceiverParams):
        self.params = params
        self.width = params.n_sectors * params.msg_length

    def request(self, view):
        return None

    def read(self, view, rng, out):
        out[...] = view.ir_heard.reshape(view.n_robots, -1)
        if rng is not None and self.params.noise_sigma > 0:
            out += rng.standard_normal(out.shape) * self.params.noise_sigma
        if self.params.clip:
            np.clip(out, 0.0, 1.0, out=out)


__all__ = ["IRReceiverParams", "IRMedium", "IRReceiverSensor", "SELECTION_SCHEMES", "IR_RECEIVER_ORIGINAL"]
