"""NEAT benchmarks users recognise: XOR, single pole, double pole without velocities (docs/neat.md).

Usage::

    python tools/bench_neat.py xor --seeds 100                 # ours, then neat-python if installed
    python tools/bench_neat.py pole --seeds 50
    python tools/bench_neat.py double_pole --seeds 20 --generations 400
    python tools/bench_neat.py xor --seeds 10 --set sigma_w=0.05 --set target_species=5
    python tools/bench_neat.py xor --only ours --json out.json

Each run: population 150 (``--population``), at most ``--generations`` generations, stop at the first
generation holding a solution; evaluations count whole generations (as the NEAT paper does). Reported per
algorithm: runs solved, mean / median evaluations of the solved runs, hidden neurons and enabled
connections of the solutions, and CPU time per generation (``time.process_time``, evaluation included).

* ``xor``: inputs x1, x2 (+ a bias input), one sigmoid output; fitness ``(4 - sum |o - y|)^2``; solved when
  every output is on the right side of 0.5. NEAT paper: 100/100, 4,755 evaluations, 2.35 hidden neurons.
* ``pole``: one pole with velocities (Markov, 4 inputs), fitness = steps balanced, at most 100,000;
  solved at 100,000 steps.
* ``double_pole``: two poles without velocities (3 inputs: x, th1, th2), Gruau et al.'s fitness over
  1000-step episodes; the best network of each generation is then run for 100,000 steps, solved if it
  balances them. NEAT paper: ~33,184 evaluations (its generalization test is reported, not required).

Pole dynamics: :mod:`neuro.benchmarks` (Wieland's equations, RK4, 0.01 s per step). neat-python (optional,
``pip install neat-python`` or the ``bench`` extra) runs its own algorithm with the configuration of its XOR
example (feed_forward false for the poles); its genomes are evaluated by the same compiled episode
(converted to dense weights: neat-python's node ``sigmoid(5 (bias + sum w x))`` is our
``F(g (z + b))`` with ``g = 5``), XOR by its own FeedForwardNetwork.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from neuro import benchmarks as B  # noqa: E402
from neuro._kernels import activate_ref  # noqa: E402
from neuro.neat import NEAT  # noqa: E402

TASKS = ("xor", "pole", "double_pole")


# ----------------------------------------------------------------------------------------------------
# Tasks on dense arrays (shared by both algorithms)


def _pole_eval(W, gain, bias, act, u0, bias_input, task, max_steps):
    n_poles, markov = (1, True) if task == "pole" else (2, False)
    return B.pole_episode(W, gain, bias, act, u0, 0, bias_input, n_poles, markov, max_steps,
                          B.initial_state(n_poles))


def _fitness_pole(arrs, task):
    """``(fitness, solved_candidate)`` of one network on the pole task."""
    if task == "pole":
        steps, _ = _pole_eval(*arrs, task, B.MAX_STEPS)
        return float(steps), steps >= B.MAX_STEPS
    steps, jig = _pole_eval(*arrs, task, 1000)
    return B.gruau_fitness(steps, jig), False


def _balances(arrs, task):
    steps, _ = _pole_eval(*arrs, task, B.MAX_STEPS)
    return steps >= B.MAX_STEPS


# ----------------------------------------------------------------------------------------------------
# Ours


def run_ours(task: str, seed: int, population: int, generations: int, overrides: dict) -> dict:
    n_in = 2 if task == "xor" else B.n_pole_inputs(*((1, True) if task == "pole" else (2, False)))
    kw = dict(overrides)
    kw.setdefault("recurrent", task == "double_pole")
    neat = NEAT.for_network(n_in, 1, population_size=population, **kw)
    rng = np.random.default_rng(seed)
    cpu = 0.0
    for gen in range(generations):
        t0 = time.process_time()
        genomes = neat.ask(rng)
        fit = np.empty(len(genomes))
        solved = -1
        if task == "xor":
            for i, g in enumerate(genomes):
                f, ok = B.xor_fitness(neat.network(g).activate(B.XOR_X)[:, 0])
                fit[i] = f
                if ok and solved < 0:
                    solved = i
        else:
            arrays = []
            for i, g in enumerate(genomes):
                net = neat.decode(g)
                arrs = (net.W, net.gain, net.bias, net.activation.astype(np.float64),
                        activate_ref(net.activation, net.gain * net.bias), neat.spec.bias_input)
                arrays.append(arrs)
                fit[i], ok = _fitness_pole(arrs, task)
                if ok and solved < 0:
                    solved = i
            if task == "double_pole":
                best = int(np.argmax(fit))
                if _balances(arrays[best], task):
                    solved = best
        neat.tell(fit)
        cpu += time.process_time() - t0
        if solved >= 0:
            g = neat.population[solved]
            return {"seed": seed, "solved": True, "generations": gen + 1,
                    "evaluations": (gen + 1) * population, "hidden": g.n_hidden, "connections": g.n_enabled,
                    "cpu_per_generation": cpu / (gen + 1), "species": len(neat.species)}
    return {"seed": seed, "solved": False, "generations": generations,
            "evaluations": generations * population,
            "hidden": None, "connections": None, "cpu_per_generation": cpu / generations,
            "species": len(neat.species)}


# ----------------------------------------------------------------------------------------------------
# neat-python

NP_CONFIG = """
[NEAT]
fitness_criterion     = max
fitness_threshold     = 1e30
pop_size              = {pop}
reset_on_extinction   = False
no_fitness_termination = True

[DefaultGenome]
activation_default      = sigmoid
activation_mutate_rate  = 0.0
activation_options      = sigmoid
aggregation_default     = sum
aggregation_mutate_rate = 0.0
aggregation_options     = sum
bias_init_mean          = 0.0
bias_init_stdev         = 1.0
bias_max_value          = 30.0
bias_min_value          = -30.0
bias_mutate_power       = 0.5
bias_mutate_rate        = 0.7
bias_replace_rate       = 0.1
compatibility_disjoint_coefficient = 1.0
compatibility_weight_coefficient   = 0.5
conn_add_prob           = 0.5
conn_delete_prob        = 0.5
enabled_default         = True
enabled_mutate_rate     = 0.01
feed_forward            = {ff}
initial_connection      = full_direct
node_add_prob           = 0.2
node_delete_prob        = 0.2
num_hidden              = 0
num_inputs              = {n_in}
num_outputs             = 1
response_init_mean      = 1.0
response_init_stdev     = 0.0
response_max_value      = 30.0
response_min_value      = -30.0
response_mutate_power   = 0.0
response_mutate_rate    = 0.0
response_replace_rate   = 0.0
weight_init_mean        = 0.0
weight_init_stdev       = 1.0
weight_max_value        = 30
weight_min_value        = -30
weight_mutate_power     = 0.5
weight_mutate_rate      = 0.8
weight_replace_rate     = 0.1

[DefaultSpeciesSet]
compatibility_threshold = 3.0

[DefaultStagnation]
species_fitness_func = max
max_stagnation       = 20
species_elitism      = 2

[DefaultReproduction]
elitism            = 2
survival_threshold = 0.2
"""
"""neat-python's XOR example configuration (``examples/xor/config-feedforward``), sized per task."""


def _np_dense(genome, config):
    """A neat-python genome as our dense arrays (outputs first, then hidden nodes by key)."""
    gc = config.genome_config
    n_in = len(gc.input_keys)
    keys = list(gc.output_keys) + sorted(k for k in genome.nodes if k not in gc.output_keys)
    col = {k: n_in + i for i, k in enumerate(keys)}
    for j, k in enumerate(gc.input_keys):
        col[k] = j
    H = len(keys)
    W = np.zeros((H, n_in + H))
    for (a, b), c in genome.connections.items():
        if c.enabled and b in col and a in col:
            W[col[b] - n_in, col[a]] += c.weight
    resp = np.array([genome.nodes[k].response for k in keys])
    gain = 5.0 * resp
    bias = np.array([genome.nodes[k].bias for k in keys]) / np.where(resp == 0, 1.0, resp)
    act = np.zeros(H)
    return W, gain, bias, act, np.zeros(H), False


def run_neat_python(task: str, seed: int, population: int, generations: int) -> dict:
    import neat

    n_in = 2 if task == "xor" else B.n_pole_inputs(*((1, True) if task == "pole" else (2, False)))
    text = NP_CONFIG.format(pop=population, ff="True" if task == "xor" else "False", n_in=n_in)
    with tempfile.NamedTemporaryFile("w", suffix=".cfg", delete=False) as fh:
        fh.write(text)
    try:
        config = neat.Config(neat.DefaultGenome, neat.DefaultReproduction, neat.DefaultSpeciesSet,
                             neat.DefaultStagnation, fh.name)
    finally:
        os.unlink(fh.name)
    pop = neat.Population(config, seed=seed)
    found: dict = {}

    def evaluate(genomes, cfg):
        best, best_f = None, -np.inf
        for _, g in genomes:
            if task == "xor":
                net = neat.nn.FeedForwardNetwork.create(g, cfg)
                o = np.array([net.activate(x)[0] for x in B.XOR_X.tolist()])
                g.fitness, ok = B.xor_fitness(o)
            else:
                arrs = _np_dense(g, cfg)
                g.fitness, ok = _fitness_pole(arrs, task)
                if g.fitness > best_f:
                    best, best_f = arrs, g.fitness
            if ok and "g" not in found:
                found["g"] = g
        if task == "double_pole" and "g" not in found and best is not None and _balances(best, task):
            found["g"] = max((g for _, g in genomes), key=lambda g: g.fitness)

    cpu = 0.0
    for gen in range(generations):
        t0 = time.process_time()
        pop.run(evaluate, 1)
        cpu += time.process_time() - t0
        if "g" in found:
            g = found["g"]
            gc = config.genome_config
            hidden = sum(1 for k in g.nodes if k not in gc.output_keys)
            return {"seed": seed, "solved": True, "generations": gen + 1,
                    "evaluations": (gen + 1) * population,
                    "hidden": hidden, "connections": sum(1 for c in g.connections.values() if c.enabled),
                    "cpu_per_generation": cpu / (gen + 1), "species": len(pop.species.species)}
    return {"seed": seed, "solved": False, "generations": generations,
            "evaluations": generations * population,
            "hidden": None, "connections": None, "cpu_per_generation": cpu / generations,
            "species": len(pop.species.species)}


# ----------------------------------------------------------------------------------------------------


def summarize(name: str, results: list[dict]) -> str:
    ok = [r for r in results if r["solved"]]
    lines = [f"{name}: solved {len(ok)}/{len(results)}"]
    if ok:
        ev = np.array([r["evaluations"] for r in ok])
        lines.append(f"  evaluations to solve: mean {ev.mean():.0f}, median {np.median(ev):.0f}, "
                     f"min {ev.min()}, max {ev.max()}")
        lines.append(f"  solutions: hidden neurons mean {np.mean([r['hidden'] for r in ok]):.2f}, "
                     f"enabled connections mean {np.mean([r['connections'] for r in ok]):.2f}")
    cpu = np.array([r["cpu_per_generation"] for r in results])
    lines.append(f"  CPU time per generation (process time, evaluation included): "
                 f"mean {1e3 * cpu.mean():.1f} ms, median {1e3 * np.median(cpu):.1f} ms")
    return "\n".join(lines)


def _parse_set(items: list[str]) -> dict:
    out = {}
    for it in items:
        key, _, val = it.partition("=")
        try:
            out[key] = json.loads(val)
        except json.JSONDecodeError:
            out[key] = val
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("task", choices=TASKS)
    ap.add_argument("--seeds", type=int, default=20, help="runs, seeds 0..N-1")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--population", type=int, default=150)
    ap.add_argument("--generations", type=int, default=None,
                    help="generation limit (default 150 for xor, 100 for pole, 400 for double_pole)")
    ap.add_argument("--only", choices=("ours", "neat-python"), default=None)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a NEAT.for_network / NeatParams argument (JSON value)")
    ap.add_argument("--json", default=None, help="write the per-run results here")
    ap.add_argument("-v", "--verbose", action="store_true", help="one line per run")
    args = ap.parse_args(argv)
    gens = args.generations or {"xor": 150, "pole": 100, "double_pole": 400}[args.task]
    overrides = _parse_set(args.set)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    algos = []
    if args.only != "neat-python":
        algos.append(("swarm2d NEAT", lambda s: run_ours(args.task, s, args.population, gens, overrides)))
    if args.only != "ours":
        try:
            import neat  # noqa: F401
            algos.append(("neat-python", lambda s: run_neat_python(args.task, s, args.population, gens)))
        except ImportError:
            print("neat-python is not installed (pip install neat-python): skipped")
    report = {"task": args.task, "population": args.population, "generations": gens,
              "overrides": overrides, "results": {}}
    print(f"{args.task}: {args.seeds} seeds, population {args.population}, <= {gens} generations", flush=True)
    results: dict[str, list] = {name: [] for name, _ in algos}
    for s in seeds:  # interleaved, so that both see the same machine load
        for name, fn in algos:
            r = fn(s)
            results[name].append(r)
            if args.verbose:
                print(f"  {name} seed {s}: {r}", flush=True)
    for name, _ in algos:
        report["results"][name] = results[name]
        print(summarize(name, results[name]), flush=True)
    if args.json:
        tmp = args.json + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(report, fh, indent=1)
        os.replace(tmp, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
