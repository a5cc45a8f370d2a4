"""The file and listing commands: ``swarm2d experiments`` and ``swarm2d config convert``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from swarm2d.commands.common import CLIError
from swarm2d.runfiles import write_json_atomic


def cmd_experiments(args) -> int:
    """``swarm2d experiments``: the bundled configs (package data), one line each."""
    from swarm2d.config import EXPERIMENTS_DIR, bundled_experiments
    found = bundled_experiments()
    width = max((len(n) for n in found), default=0)
    for name, desc in found.items():
        line = desc.split("; ")[0].split(". ")[0].rstrip(".")
        line = line if len(line) <= 100 else line[:97].rstrip() + "..."
        print(f"{name:<{width}}  {line}")
    if args.verbose:
        print(f"({EXPERIMENTS_DIR})")
    return 0


def cmd_config_convert(args) -> int:
    """``swarm2d config convert FILE [-o OUT]``: a config in the original implementation's spelling
    rewritten in swarm2d's (swarm2d/legacy.py), validated, to OUT (atomically) or stdout."""
    from swarm2d.config import Experiment, load_raw, read_json
    from swarm2d.legacy import is_original
    cfg, path = load_raw(args.file)  # translated there (the notes go to stderr)
    if not is_original(read_json(path)):
        print(f"swarm2d: note: {path}: no key in the original implementation's spelling; written unchanged",
              file=sys.stderr)
    Experiment.from_dict(cfg, name=path.stem, source=str(path))  # the converted file must validate
    if args.output:
        try:
            write_json_atomic(Path(args.output), cfg)
        except OSError as exc:
            raise CLIError(f"{args.output}: cannot write the converted config: {exc.strerror}") from None
        print(f"wrote {args.output}", file=sys.stderr)
    else:
        print(json.dumps(cfg, indent=1))
    return 0
