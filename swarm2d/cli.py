"""The ``swarm2d`` command line: the parser and the entry point (the commands: :mod:`swarm2d.commands`).

Examples::

    swarm2d evolve quick_communication -n 2            # a bundled config by name
    swarm2d evolve task_switching --set algorithm.population_size=100 --out runs/ts
    swarm2d evolve task_switching -r                   # resume runs/task_switching
    swarm2d evolve task_switching --max-time 2h        # a budget of generation time (resumable)
    swarm2d evolve communication --init-from runs/told # go on from another run's population
    swarm2d select runs/ts                             # the genome to report, on validation trials
    swarm2d eval runs/ts --trials 50                   # per-task fitness statistics
    swarm2d render runs/ts --gif                       # recreated 2D frames of one episode
    swarm2d -f task_switching -r -n 20 -v              # the thesis's own command line (Table 3.2)
    swarm2d study quick_task_switching --vary topology.learning_rule.decay=0,0.01 --seeds 3 -n 2
    swarm2d ablate runs/comm --clamp IR_receiver=0     # does the swarm need its messages?

Every error a user can cause (a bad config, checkpoint, trace or argument) is one line on stderr and exit
code 2; Ctrl-C or SIGTERM during ``evolve`` writes a checkpoint first and exits with 130.

The commands: ``evolve`` (:mod:`swarm2d.commands.evolve`), ``eval``, ``render``, ``analyze``, ``select``
(:mod:`swarm2d.commands.post`), ``transfer`` and
``ablate`` (:mod:`swarm2d.commands.transfer`), ``study``
(:mod:`swarm2d.commands.study`), ``experiments`` and ``config convert`` (:mod:`swarm2d.commands.tools`).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from swarm2d.commands.common import close_log
from swarm2d.commands.evolve import cmd_evolve
from swarm2d.commands.post import cmd_analyze, cmd_eval, cmd_render, cmd_select
from swarm2d.commands.study import cmd_study
from swarm2d.commands.tools import cmd_config_convert, cmd_experiments
from swarm2d.commands.transfer import cmd_ablate, cmd_transfer
from swarm2d.config import BOUNDS
from swarm2d.errors import run_command
from swarm2d.runfiles import default_run_dir
from swarm2d.validation import MAX_SEED, backend_arg, clamp_arg, duration_arg, int_arg


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) instead of usage + error."""

    def error(self, message: str):  # noqa: D102
        from swarm2d.errors import one_line
        sub = self.prog.partition(" ")[2]
        where = f"{sub}: " if sub else ""
        self.exit(2, one_line(f"swarm2d: error: {where}{message} (see {self.prog} --help)") + "\n")


# -- parser ----------------------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="swarm2d", description="Evolutionary swarm robotics: CTRNN + NEAT + Hebbian learning.")
    p.add_argument("-f", "--cfg", help="thesis-style: config to evolve (or to eval with -e, render with -R)")
    p.add_argument("-e", "--eval", action="store_true", help="thesis-style: evaluate the run of -f")
    p.add_argument("-R", "--render", action="store_true", help="thesis-style: render the run of -f")
    _common(p, top=True)
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    e = sub.add_parser("evolve", help="evolve controllers for an experiment config")
    e.add_argument("config", help="config file or bundled name (e.g. quick_communication)")
    _common(e)
    e.add_argument("--generations", type=int_arg(1, BOUNDS["generations"]),
                   help="override algorithm.generations")
    _clamp(e, "evolve with a stimulus clamped (a control, e.g. IR_receiver=0: no messages; "
              "wireless_transmitter=task@0: robot 0 sends the task)")
    e.add_argument("--max-time", type=duration_arg, metavar="DURATION",
                   help="also stop (checkpointed, resumable) once the generations took this long in all, "
                        "resumed ones included: 5400, 90m, 2h, 1h30m")
    e.add_argument("--init-from", metavar="RUN",
                   help="start from another run's newest checkpoint (a run directory or a checkpoint file): "
                        "its population, bred on under this config (incremental evolution)")
    e.set_defaults(func=cmd_evolve)

    v = _post(sub, "eval", "post-evaluate a run's best genome (or a genome file)", cmd_eval)
    v.add_argument("--csv", help="write per-trial scores to this CSV file")

    r = _post(sub, "render", "record one episode and draw it as 2D (or 3D) frames", cmd_render,
              trials=False, schedule=True)
    r.add_argument("--stride", type=int_arg(1, BOUNDS["evaluation_steps"]), default=20,
                   help="draw every k-th tick")
    r.add_argument("--gif", action="store_true", help="also write an animated GIF")
    r.add_argument("--fps", type=int_arg(1, 1000), default=20)
    r.add_argument("--episode", type=int_arg(0, BOUNDS["trials"] - 1), default=0,
                   help="which post-evaluation trial to record")
    r.add_argument("--camera", default="oblique", choices=("oblique", "top"), help="3D backends: camera")

    an = _post(sub, "analyze", "post-evaluate a run and write the thesis's analysis figures", cmd_analyze,
               schedule=True)
    an.add_argument("--no-lesion", action="store_true",
                    help="skip the lesion test (the trials again with the IR receivers clamped at 0)")

    sl = _post(sub, "select", "pick the genome to report: the best-ever and the newest population's best "
               "on validation trials", cmd_select, clamp=False)
    sl.add_argument("--candidates", type=int_arg(0, 10_000), default=10,
                    help="best genomes of the newest checkpoint's population to try besides the best-ever")

    t = _post(sub, "transfer", "evaluate a genome on pymunk2d and pybullet3d side by side", cmd_transfer)
    t.add_argument("--backends", default="pymunk2d,pybullet3d")

    a = _post(sub, "ablate", "lesion test: the genome with and without clamped stimuli, on the same seeds",
              cmd_ablate, clamp=False)
    _clamp(a, "e.g. IR_receiver=0 (every robot), task_sensor=-1@0; several: all at once", required=True)

    x = sub.add_parser("experiments", help="list the bundled experiment configs")
    _common(x)
    x.set_defaults(func=cmd_experiments)
    c = sub.add_parser("config", help="config file tools")
    csub = c.add_subparsers(dest="config_command", parser_class=_Parser, required=True)
    cc = csub.add_parser("convert",
                         help="rewrite a config of the original implementation in swarm2d's spelling")
    cc.add_argument("file", help="config file (or bundled name)")
    cc.add_argument("-o", "--output", help="output file (default: stdout)")
    cc.set_defaults(func=cmd_config_convert)
    p.add_argument("--version", action="version", version=f"swarm2d {_version()}")
    st = sub.add_parser("study", help="evolve every variant x seed, post-evaluate, compare (U tests)")
    st.add_argument("config", help="config file or bundled name")
    st.add_argument("--vary", action="append", default=[], metavar="KEY=V1,V2,...",
                    help="a config key and its values (JSON); several --vary: their cross product; "
                         "none: the config's seeds alone")
    st.add_argument("--seeds", type=int, default=3, help="runs per variant, run seeds SEED..SEED+K-1")
    st.add_argument("--post-trials", type=int, default=50, help="fresh trials of each run's best genome")
    st.add_argument("--post-seed", type=int, default=0, help="seed of the post-evaluation trials (as eval)")
    st.add_argument("--post-genome", choices=("best", "centre"), default="best",
                    help="what each run contributes: its best-ever genome, or (ES strategies) the centre of "
                         "its last search distribution (the best-ever where the strategy has none)")
    st.add_argument("--post-set", action="append", default=[], metavar="PATH=VALUE",
                    help="override a config value of the post-evaluation only (JSON), e.g. "
                         "'algorithm.fitness_params={}' to score variants of the fitness with the thesis's")
    st.add_argument("--generations", type=int, help="override algorithm.generations")
    st.add_argument("--max-time", type=duration_arg, metavar="DURATION",
                    help="each run's budget of generation time (as evolve --max-time): compare at equal time")
    st.add_argument("--init-from", metavar="RUN",
                    help="every run starts from this run's newest checkpoint (as evolve --init-from)")
    _clamp(st, "every run with a stimulus clamped (as evolve --clamp)")
    _common(st)
    st.set_defaults(func=cmd_study)
    return p


def _version() -> str:
    from swarm2d import __version__
    return __version__


def _post(sub, name: str, help_text: str, func, *, trials: bool = True, schedule: bool = False,
          clamp: bool = True):
    """A post-evaluation subcommand: a run directory or genome file, trials, episode schedule, clamps."""
    p = sub.add_parser(name, help=help_text)
    p.add_argument("run", help="run directory or genome JSON file")
    if clamp:
        _clamp(p, "a lesion: the stimulus reads VALUE (on the listed robots, default all), e.g. "
                  "IR_receiver=0")
    if trials:
        p.add_argument("--trials", type=int_arg(1, BOUNDS["trials"]), default=50)
    if schedule:
        p.add_argument("--steps", type=int_arg(1, BOUNDS["evaluation_steps"]),
                       help="episode length (ticks), e.g. 8000")
        p.add_argument("--slots", type=int_arg(1, 10_000), help="task slots (e.g. 4 for A-B-A-B)")
    _common(p)
    p.set_defaults(func=func)
    return p


def _clamp(p: argparse.ArgumentParser, help_text: str, required: bool = False) -> None:
    """``--clamp STIMULUS=VALUE[@ROBOTS]``, repeatable (:class:`swarm2d.config.Clamp`)."""
    p.add_argument("--clamp", type=clamp_arg, action="append", default=None if required else [],
                   required=required, metavar="STIMULUS=VALUE[@ROBOTS]", help=help_text)


def _common(p: argparse.ArgumentParser, top: bool = False) -> None:
    d = argparse.SUPPRESS if not top else None
    p.add_argument("-n", "--ncpu", type=int_arg(1, 1024), default=d if not top else 1,
                   help="worker processes")
    p.add_argument("-r", "--resume", action="store_true", default=d if not top else False,
                   help="resume the run's newest checkpoint")
    p.add_argument("-v", "--verbose", action="store_true", default=d if not top else False)
    p.add_argument("--seed", type=int_arg(0, MAX_SEED), default=d)
    p.add_argument("--out", default=d, help="run / output directory")
    p.add_argument("--backend", type=backend_arg, default=d,
                   help="kinematic, numba2d (fast, compiled episodes), pymunk2d (2D) or pybullet3d (3D)")
    p.add_argument("--executor", choices=("serial", "process", "mpi", "dask"), default=d)
    p.add_argument("--set", action="append", metavar="PATH=VALUE", default=d,
                   help="override a config value (JSON), e.g. algorithm.population_size=50")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a bad argument (2, one line already printed)
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    if args.command is None:
        if not args.cfg:
            parser.print_help()
            return 2
        args.config = args.cfg
        if args.eval or args.render:
            args.run = args.out or str(default_run_dir(Path(args.cfg).stem))
            args.trials, args.csv, args.stride, args.gif, args.fps = 50, None, 20, False, 20
            args.episode, args.steps, args.slots, args.camera = 0, None, None, "oblique"
            args.func = cmd_eval if args.eval else cmd_render
        else:
            args.generations = args.max_time = None
            args.func = cmd_evolve
    for key, default in (("seed", None), ("out", None), ("backend", None), ("executor", None), ("set", None),
                         ("ncpu", 1), ("resume", False), ("verbose", False)):
        if not hasattr(args, key):
            setattr(args, key, default)
    if args.func is not cmd_evolve and args.seed is None:
        args.seed = 0  # post-evaluation seeds; evolve takes the config's seed (or 0)
    # the error boundary of every command, those added later included (swarm2d/errors.py)
    try:
        return run_command(args.func, args)
    finally:
        close_log()


if __name__ == "__main__":
    raise SystemExit(main())
