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

import numba as nb
import numpy as np

from backends.nrt import borrow
from backends.rays import KIND_ROBOT
from swarm2d.sensing.base import SectorParams
from swarm2d.sensing.tables import REDUCE_SENDER

SELECTION_SCHEMES = ("cyclic", "random")
#: the layout key of the ``IR_receiver``'s stimulus (the hold buffer).
IR_MSG_KEY = "IR_receiver:msg"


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
    """The IR medium's state: the ``(N, S, M)`` hold buffer, the links and the cyclic counter.

    The links (:attr:`sender`) are found by the fused sensor pass at step 2 of the tick (its
    ``REDUCE_SENDER`` client, :func:`add_medium_rows`); step 5 then :meth:`deliver` s through them.

    Args:
        params: the receivers' :class:`IRReceiverParams`.
        send_range: ``(N,)`` range of each robot's transmitter (0 for robots without one).
    """

    def __init__(self, params: IRReceiverParams, send_range: np.ndarray):
        self.params = params
        self.sp = params.sector()
        self.send_range = np.asarray(send_range, dtype=np.float64)
        n = self.send_range.size
        s, m = params.n_sectors, params.msg_length
        self.held = np.zeros((n, s, m))
        self.sender = np.full((n, s), -1, dtype=np.int64)
        """``(N, S)`` strongest visible sender per sector at the last routing (-1 none)."""
        self.selected = np.zeros(n, dtype=np.int64)
        """``(N,)`` sector read at the last routing."""
        self._cycle = 0
        self._no_u = np.zeros(n)  # the cyclic scheme draws no uniforms

    def reset(self) -> None:
        """Empty the hold buffer and restart the cyclic order at sector 1."""
        self.held[:] = 0.0
        self.sender[:] = -1
        self.selected[:] = 0
        self._cycle = 0

    def deliver(self, messages: np.ndarray | None, rng: np.random.Generator | None) -> None:
        """Step 5: this tick's ``messages`` ``(N, M)`` (None: nobody transmits) through the links in
        :attr:`sender` into the hold buffer; ``rng`` draws the random selection scheme's choice (None: the
        first sector with a sender).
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
        deliver_batch(sender[None], messages[None], u.reshape(1, n), cycle, self.held[None],
                      self.selected[None])


def add_medium_rows(medium: IRMedium, plan) -> None:
    """The medium's ``REDUCE_SENDER`` client of the fused pass (after the layout's): per receiver sector
    the strongest visible sender among the other robots within both ranges (no noise, no column)."""
    sp = medium.sp
    reach = np.minimum(medium.params.range, medium.send_range)
    plan.sector(sp, [(KIND_ROBOT, k, medium.send_range[k] > 0, 0.0, float(reach[k])) for k in range(plan.n)],
                REDUCE_SENDER, -1, noisy=False)


# ---------------------------------------------------------------------------------------------------------
# step 5 kernels (numba, with numpy twins bound by tests/sensing/test_kernels.py)
# ---------------------------------------------------------------------------------------------------------
@nb.njit(cache=True)
def pick_random_sector(sender, u, out_selected):
    """Random selection scheme: a uniform choice among the sectors that have a sender.

    ``u`` ``(N,)`` uniforms in [0, 1); a receiver with no sender at all picks any sector (which then reads
    zeros). ``out_selected`` ``(N,)`` int64.
    """
    n_sec = sender.shape[1]
    for i in range(sender.shape[0]):
        c = 0
        for j in range(n_sec):
            if sender[i, j] >= 0:
                c += 1
        if c == 0:
            out_selected[i] = min(int(u[i] * n_sec), n_sec - 1)
            continue
        pick = min(int(u[i] * c), c - 1)
        for j in range(n_sec):
            if sender[i, j] >= 0:
                if pick == 0:
                    out_selected[i] = j
                    break
                pick -= 1


def pick_random_sector_ref(sender, u, out_selected):
    """Numpy twin of :func:`pick_random_sector`."""
    n_sec = sender.shape[1]
    for i in range(sender.shape[0]):
        have = np.flatnonzero(sender[i] >= 0)
        if have.size == 0:
            out_selected[i] = min(int(u[i] * n_sec), n_sec - 1)
        else:
            out_selected[i] = have[min(int(u[i] * have.size), have.size - 1)]


@nb.njit(cache=True)
def hold_update(sender, messages, selected, held):
    """Sample-and-hold: sector ``selected[i]`` of receiver ``i`` takes its sender's message (zeros if none).

    ``sender`` ``(N, S)``; ``messages`` ``(N, M)``; ``selected`` ``(N,)``; ``held`` ``(N, S, M)`` updated in
    place (the other sectors keep their last value).
    """
    for i in range(held.shape[0]):
        j = selected[i]
        s = sender[i, j]
        for m in range(held.shape[2]):
            held[i, j, m] = messages[s, m] if s >= 0 else 0.0


def hold_update_ref(sender, messages, selected, held):
    """Numpy twin of :func:`hold_update`."""
    rows = np.arange(held.shape[0])
    s = sender[rows, selected]
    held[rows, selected] = np.where((s >= 0)[:, None], messages[np.maximum(s, 0)], 0.0)


@nb.njit(cache=True)
def deliver_batch(sender, messages, u, cycle, held, selected):
    """Step 5 of ``B`` worlds: each receiver's sector (cyclic ``cycle % S`` when ``cycle >= 0``, else
    :func:`pick_random_sector` with the uniforms ``u`` ``(B, N)``), then :func:`hold_update`.

    ``sender`` ``(B, N, S)``; ``messages`` ``(B, N, M)``; ``held`` ``(B, N, S, M)``; ``selected``
    ``(B, N)`` int64 (written). The per-world views are of borrowed arrays (:func:`backends.nrt.borrow`:
    no atomic reference counts).
    """
    for b in range(sender.shape[0]):
        if cycle >= 0:
            for i in range(selected.shape[1]):
                selected[b, i] = cycle % sender.shape[2]
        else:
            pick_random_sector(borrow(sender)[b], borrow(u)[b], borrow(selected)[b])
        hold_update(borrow(sender)[b], borrow(messages)[b], borrow(selected)[b], borrow(held)[b])


def deliver_batch_ref(sender, messages, u, cycle, held, selected):
    """Numpy twin of :func:`deliver_batch`."""
    for b in range(sender.shape[0]):
        if cycle >= 0:
            selected[b, :] = cycle % sender.shape[2]
        else:
            pick_random_sector_ref(sender[b], u[b], selected[b])
        hold_update_ref(sender[b], messages[b], selected[b], held[b])


#: kernel name -> (numba kernel, numpy twin); the tests bind every pair.
PAIRS = {
    "pick_random_sector": (pick_random_sector, pick_random_sector_ref),
    "hold_update": (hold_update, hold_update_ref),
    "deliver_batch": (deliver_batch, deliver_batch_ref),
}

__all__ = ["IRReceiverParams", "IRMedium", "SELECTION_SCHEMES", "IR_RECEIVER_ORIGINAL", "IR_MSG_KEY",
           "add_medium_rows", "deliver_batch", "PAIRS"]
