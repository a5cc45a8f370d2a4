"""Upper bounds on the sizes a config or a command-line argument may ask for (:data:`BOUNDS`), checked where
a value is parsed (a group's ``num_instances``) and across sections (:func:`swarm2d.config.check_bounds`:
totals, the episode's positions)."""

from __future__ import annotations

from swarm2d.errors import ConfigError

#: upper bounds on the sizes a config or an argument may ask for (name -> bound, inclusive)
BOUNDS: dict[str, int] = {
    "population_size": 100_000,
    "generations": 1_000_000,
    "evaluation_steps": 1_000_000,
    "num_evaluations": 10_000,
    "robots": 1_000,
    "cubes": 1_000,
    "lights": 100,
    "ground_areas": 100,
    "neurons_per_ensemble": 10_000,
    "neurons": 20_000,
    "stimulus_width": 10_000,
    "trials": 100_000,
    "episode_positions": 50_000_000,
}
"""Bounds that keep memory and time predictable (the same bounds are in ``experiments/schema.json`` as
``maximum``). ``episode_positions`` bounds ``evaluation_steps * (robots + cubes + lights)``: an episode keeps
every tick's positions (16 bytes each), so this caps one episode's trajectory memory at 800 MB."""


def bound(value: int, key: str, path: str) -> None:
    """Raise :class:`ConfigError` at ``path`` when ``value`` is above ``BOUNDS[key]``."""
    if value > BOUNDS[key]:
        digits = str(value)
        shown = digits if len(digits) <= 15 else f"{digits[0]}.{digits[1:3]}e+{len(digits) - 1}"
        raise ConfigError(path, f"{shown} is above the supported maximum {BOUNDS[key]} ({key}: a bound that "
                                f"keeps memory and time predictable)")
