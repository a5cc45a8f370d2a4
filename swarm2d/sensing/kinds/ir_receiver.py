"""``IR_receiver``: the receiver of the IR medium (thesis section 3.4, :mod:`swarm2d.sensing.ir`).

Its stimulus ``IR_receiver:msg`` is the hold buffer ``(N, S * M)`` (sector-major) plus ``N(0, sigma^2)``
noise, clipped to [0, 1] with ``clip``. The medium itself (who hears whom) is the fused pass's
``REDUCE_SENDER`` client, added for every robot group with an ``IR_receiver`` whether or not its
stimulus is in the layout.
"""

from __future__ import annotations

from swarm2d import checks
from swarm2d.sensing.base import SECTOR_KEYS, SensorKind, parse_sector
from swarm2d.sensing.ir import IR_RECEIVER_ORIGINAL, SELECTION_SCHEMES, IRReceiverParams
from swarm2d.sensing.tables import READ_HELD

PRESETS = {"thesis": IRReceiverParams(), "original": IRReceiverParams(**IR_RECEIVER_ORIGINAL)}


def parse(key, d, path, preset):
    checks.keys(d, path, (*SECTOR_KEYS, "msg_length", "selection_scheme"))
    base = PRESETS[preset]
    sec = parse_sector(d, path, base.sector())
    kw = dict(
        n_sectors=sec.n_sectors,
        range=sec.range,
        lambda_rho=sec.lambda_rho,
        lambda_phi=sec.lambda_phi,
        phi_exponent=sec.phi_exponent,
        noise_sigma=sec.noise_sigma,
        occlusion=sec.occlusion,
        self_occlusion=sec.self_occlusion,
        clip=sec.clip,
        half_aperture=sec.half_aperture if "half_aperture" in d else None,
    )
    if "msg_length" in d:
        kw["msg_length"] = checks.num(d["msg_length"], f"{path}.msg_length", lo=1, integer=True)
    if "selection_scheme" in d:
        kw["selection_scheme"] = checks.choice(d["selection_scheme"], f"{path}.selection_scheme",
                                               SELECTION_SCHEMES)
    return IRReceiverParams(**kw)


def add_rows(p: IRReceiverParams, column, plan):
    """One ``READ_HELD`` scalar: the hold buffer plus noise."""
    plan.scalar(READ_HELD, column, width=p.n_sectors * p.msg_length, sigma=p.noise_sigma, clip=p.clip)


KIND = SensorKind(name="ir_receiver", keys=("IR_receiver",), params=IRReceiverParams, presets=PRESETS,
                  parse=parse, width=lambda p: p.n_sectors * p.msg_length, add_rows=add_rows,
                  stimuli=(":msg",))

__all__ = ["KIND"]
