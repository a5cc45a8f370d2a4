"""The ``swarm2d`` commands, one module per family (the parser and entry point: :mod:`swarm2d.cli`).

    common.py    CLIError, the experiment and executor of the arguments, eval tables, task names, the log
    evolve.py    swarm2d evolve (Ctrl-C / SIGTERM: checkpoint, exit 130)
    post.py      swarm2d eval, render, analyze (post-evaluation of a run's best genome)
    transfer.py  swarm2d transfer (statistics: swarm2d.transfer)
    study.py     swarm2d study (statistics, tables, figures: swarm2d.study)
    tools.py     swarm2d experiments, swarm2d config convert

Every command is ``cmd_<name>(args) -> exit code``, run behind :func:`swarm2d.errors.run_command`; what
it reads and writes in a run directory goes through :mod:`swarm2d.runfiles`.
"""
