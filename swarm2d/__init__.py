"""swarm2d: evolutionary swarm robotics (CTRNN + NEAT + ABCD Hebbian learning) on 2D and 3D worlds."""

__version__ = "0.1.0"
