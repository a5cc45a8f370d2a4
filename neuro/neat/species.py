"""NEAT's speciation and selection (thesis section 2.2.3, Eq. 2.11-2.12, Algorithm 1).

Speciation is compiled (:mod:`neuro.neat.kernels`, numba with numpy twins) on packed genomes
(:func:`pack_genomes`); :func:`distance` is the numpy reference of Eq. 2.11.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from neuro.neat.genome import Genome
from neuro.neat.operators import match_sorted
from neuro.neat.spec import NeatParams

__all__ = ["distance", "Species", "pack_genomes", "speciate", "adjusted_fitness", "offspring_counts",
           "tournament_select", "tournament_win_probability"]

# ----------------------------------------------------------------------------------------------------
# Speciation (thesis section 2.2.3)


def _max_innov(g: Genome) -> int:
    m = int(g.node_id[-1]) if g.n_nodes else -1
    return max(m, int(g.conn_innov[-1])) if g.n_connections else m


def distance(g1: Genome, g2: Genome, c1: float, c2: float, c3: float, normalize: bool = False,
             genes: str = "all") -> float:
    """Compatibility distance, Eq. 2.11: ``delta = c1 E + c2 D + c3 (1/d_c) ||theta1 - theta2||_1``.

    ``E`` and ``D`` count excess and disjoint genes, node genes and connection genes alike (one
    innovation counter; input nodes are shared by all genomes and not counted). A gene is excess if its
    number is above the other genome's largest number, else disjoint. ``theta1, theta2`` gather the
    normalized parameters of the matching genes (node parameters, connection weights and, on trainable
    synapses, A-D), and ``d_c`` is their count (the dimension of theta), so the last term is the mean
    absolute difference in ``[0, 1]``; it is 0 when nothing is shared.

    With ``normalize=True`` (not Eq. 2.11; the NEAT paper and the original code) ``E`` and ``D`` are
    divided by ``N``, the gene count of the larger genome. ``genes="connections"`` (the NEAT paper) leaves
    the node genes out of ``E``, ``D``, theta and ``N``.

    This is the plain-numpy reference; :func:`speciate` runs the compiled
    :func:`neuro.neat.kernels.block_distance` (tested equal).
    """
    if genes == "connections":
        g1, g2 = _without_nodes(g1), _without_nodes(g2)
    n1, n2 = match_sorted(g1.node_id, g2.node_id)
    k1, k2 = match_sorted(g1.conn_innov, g2.conn_innov)
    common = n1.size + k1.size
    unmatched = (g1.n_nodes + g1.n_connections - common) + (g2.n_nodes + g2.n_connections - common)
    m = min(_max_innov(g1), _max_innov(g2))
    E = int(np.count_nonzero(g1.node_id > m) + np.count_nonzero(g1.conn_innov > m)
            + np.count_nonzero(g2.node_id > m) + np.count_nonzero(g2.conn_innov > m))
    D = unmatched - E
    total = float(np.abs(g1.node_x[n1] - g2.node_x[n2]).sum())
    dc = n1.size * g1.node_x.shape[1]
    if k1.size:
        dx = np.abs(g1.conn_x[k1] - g2.conn_x[k2])
        if dx.shape[1] > 1:
            tr = g1.conn_trainable[k1]
            total += float(dx[:, 0].sum() + dx[tr, 1:].sum())
            dc += k1.size + 4 * int(tr.sum())
        else:
            total += float(dx.sum())
            dc += k1.size
    term = total / dc if dc else 0.0
    if normalize:
        N = max(g1.n_nodes + g1.n_connections, g2.n_nodes + g2.n_connections, 1)
        return (c1 * E + c2 * D) / N + c3 * term
    return c1 * E + c2 * D + c3 * term


def _without_nodes(g: Genome) -> Genome:
    z = np.zeros(0, dtype=np.int64)
    return Genome(z, z.astype(np.int8), z.astype(np.int8), np.zeros((0, g.node_x.shape[1])), g.conn_innov,
                  g.conn_pre, g.conn_post, g.conn_enabled, g.conn_trainable, g.conn_x, g.node_keys,
                  g.conn_keys)


@dataclass(eq=False)
class Species:
    """One niche (section 2.2.3).

    Attributes:
        id: unique species number (never reused).
        representative: the genome distances to the niche are measured from.
        members: indices into the current population.
        born: generation it appeared in.
    """

    id: int
    representative: Genome
    members: list[int]
    born: int = 0
    best_fitness: float = -math.inf
    last_improved: int = 0

    def to_dict(self) -> dict:
        """JSON-able dict."""
        return {"id": self.id, "representative": self.representative.to_dict(),
                "members": list(self.members), "born": self.born,
                "best_fitness": self.best_fitness, "last_improved": self.last_improved}

    @classmethod
    def from_dict(cls, d: Mapping) -> Species:
        """Inverse of :meth:`to_dict` (states written before stagnation tracking load too)."""
        return cls(id=int(d["id"]), representative=Genome.from_dict(d["representative"]),
                   members=[int(i) for i in d["members"]], born=int(d["born"]),
                   best_fitness=float(d.get("best_fitness", -math.inf)),
                   last_improved=int(d.get("last_improved", d["born"])))


def pack_genomes(genomes: Sequence[Genome], genes: str = "all"
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pack genomes for the speciation kernels (:mod:`neuro.neat.kernels`): ``(keys, vals, cells, offs)``.

    Genome ``b`` is block ``offs[b]:offs[b + 1]``: its gene innovation numbers ascending (node ids and
    connection innovations; only connections with ``genes="connections"``), their normalized parameters
    ``(T, P)`` and the number of leading parameters that count in Eq. 2.11's theta (node genes: all;
    connections: the weight, plus A-D on trainable synapses). Each genome's block is cached on it.
    """
    blocks = []
    for g in genomes:
        b = g.__dict__.get("_packed")
        if b is None or b[0] != genes:
            b = (genes,) + _pack_one(g, genes)
            g.__dict__["_packed"] = b
        blocks.append(b)
    P = max([1] + [b[2].shape[1] for b in blocks])
    sizes = np.array([b[1].shape[0] for b in blocks], dtype=np.int64)
    offs = np.zeros(len(blocks) + 1, dtype=np.int64)
    np.cumsum(sizes, out=offs[1:])
    T = int(offs[-1])
    keys = np.empty(T, dtype=np.int64)
    vals = np.zeros((T, P))
    cells = np.empty(T, dtype=np.int64)
    for b, (_, k, v, c) in zip(range(len(blocks)), blocks, strict=True):
        a0, a1 = offs[b], offs[b + 1]
        keys[a0:a1] = k
        vals[a0:a1, :v.shape[1]] = v
        cells[a0:a1] = c
    return keys, vals, cells, offs


def _pack_one(g: Genome, genes: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    Pn, Pc = g.node_x.shape[1], g.conn_x.shape[1]
    c_cells = np.ones(g.n_connections, dtype=np.int64)
    if Pc > 1:
        c_cells += 4 * g.conn_trainable.astype(np.int64)
    if genes == "connections":
        return g.conn_innov.copy(), g.conn_x.copy(), c_cells
    P = max(Pn, Pc, 1)
    keys = np.concatenate([g.node_id, g.conn_innov])
    vals = np.zeros((keys.size, P))
    vals[:g.n_nodes, :Pn] = g.node_x
    vals[g.n_nodes:, :Pc] = g.conn_x
    cells = np.concatenate([np.full(g.n_nodes, Pn, dtype=np.int64), c_cells])
    order = np.argsort(keys, kind="stable")
    return keys[order], vals[order], cells[order]


def speciate(population: Sequence[Genome], species: Sequence[Species], params: NeatParams,
             next_id: int, generation: int = 0, *, threshold: float | None = None,
             use_numba: bool = True) -> tuple[list[Species], int]:
    """Assign every genome to a niche (section 2.2.3 steps i-iv); deterministic (no randomness).

    (i) distances (Eq. 2.11) to the representatives of the existing species, in species order, and of the
    species created earlier in this pass; (ii) the genome joins the nearest one if that distance is below
    ``compatib_thresh`` (first of equals), else founds a new species as its representative; (iii) each
    surviving old species takes as new representative the member nearest to its previous one (first of
    equals); (iv) species left without members are extinct and dropped.

    Compiled: the genomes are packed (:func:`pack_genomes`) and the pass runs in
    :func:`neuro.neat.kernels.assign_species` (``use_numba=False``: its numpy twin).

    Args:
        threshold: ``delta_t`` to use instead of ``params.compatib_thresh`` (the adjusted one).

    Returns:
        ``(species, next_id)``: the non-empty species, old ones first in their order then new ones, and
        the next unused species id.
    """
    from neuro.neat import kernels as K

    thr = params.compatib_thresh if threshold is None else float(threshold)
    reps = [s.representative for s in species]
    keys, vals, cells, offs = pack_genomes(list(reps) + list(population), params.distance_genes)
    N, R = len(population), len(reps)
    assign = np.zeros(N, dtype=np.int64)
    new_rep = np.zeros(R, dtype=np.int64)
    fn = K.assign_species if use_numba else K.assign_species_ref
    n_new = int(fn(keys, vals, cells, offs, R, float(params.c1), float(params.c2), float(params.c3), thr,
                   bool(params.normalize_structure), assign, new_rep))
    members: list[list[int]] = [[] for _ in range(R + n_new)]
    for i, k in enumerate(assign.tolist()):
        members[k].append(i)
    out = []
    for k, s in enumerate(species):
        if members[k]:
            out.append(Species(id=s.id, representative=population[int(new_rep[k])], members=members[k],
                               born=s.born, best_fitness=s.best_fitness, last_improved=s.last_improved))
    for k in range(R, R + n_new):
        out.append(Species(id=next_id, representative=population[members[k][0]], members=members[k],
                           born=generation, last_improved=generation))
        next_id += 1
    return out, next_id


# ----------------------------------------------------------------------------------------------------
# Offspring allocation and selection


def adjusted_fitness(fitness: np.ndarray) -> np.ndarray:
    """Non-negative fitness for Eq. 2.12: NaN/inf become the lowest value; a negative minimum is shifted to 0.

    ``f_adj = where(finite, f, lo) - lo`` with ``lo = min(0, min of the finite values)`` (0 if none is
    finite). Positive fitness (the thesis's fitness functions) is left unchanged.
    """
    f = np.asarray(fitness, dtype=np.float64)
    ok = np.isfinite(f)
    lo = min(0.0, float(f[ok].min())) if ok.any() else 0.0
    return np.where(ok, f, lo) - lo


def offspring_counts(mean_fitness: np.ndarray, population_size: int) -> np.ndarray:
    """Offspring per species, Eq. 2.12: ``n_off,i = floor(F_i / F_tot * lambda)``.

    ``F_i`` is the mean (adjusted, non-negative) fitness of species ``i``, i.e. the sum of its members'
    explicitly shared fitness (NEAT paper), and ``F_tot = sum_i F_i`` is the sum of the shared fitness of
    the whole population, so the shares add up to lambda. The ``lambda - sum floor(...)`` places left by
    the floors go one each to the species with the largest fractional parts (ties: lower index first).
    If ``F_tot = 0`` every species gets the same share.

    Args:
        mean_fitness: ``(S,)`` non-negative species means.
        population_size: lambda.

    Returns:
        ``(S,)`` int64 summing to ``population_size``.
    """
    F = np.asarray(mean_fitness, dtype=np.float64)
    S = F.shape[0]
    if S == 0:
        return np.zeros(0, dtype=np.int64)
    tot = float(F.sum())
    share = (F / tot if tot > 0 else np.full(S, 1.0 / S)) * population_size
    n = np.floor(share).astype(np.int64)
    rest = population_size - int(n.sum())
    if rest > 0:
        frac = share - n
        n[np.argsort(-frac, kind="stable")[:rest]] += 1
    return n


def tournament_select(fitness: np.ndarray, k: int, n_winners: int, rng: np.random.Generator) -> np.ndarray:
    """Tournament selection, Algorithm 1: ``n_winners`` tournaments of ``min(k, n)`` distinct individuals.

    Each tournament draws its members uniformly without replacement (one ``rng.choice(n, k,
    replace=False)`` call per tournament); the winner is the fittest (NaN lowest; among equals the one drawn
    first). Winners may repeat across tournaments.

    Args:
        fitness: ``(n,)`` fitness of the candidates.
        k: tournament size K.
        n_winners: mu, the number of tournaments.
        rng: the only source of randomness.

    Returns:
        ``(n_winners,)`` int64 indices into ``fitness``.
    """
    f = np.asarray(fitness, dtype=np.float64)
    f = np.where(np.isnan(f), -np.inf, f)
    n = f.shape[0]
    kk = min(int(k), n)
    out = np.empty(n_winners, dtype=np.int64)
    for t in range(n_winners):
        T = rng.choice(n, size=kk, replace=False)
        out[t] = T[int(np.argmax(f[T]))]
    return out


def tournament_win_probability(n: int, k: int) -> np.ndarray:
    """``(n,)`` probability that the rank-``r`` individual (0 = best, distinct fitness) wins a tournament of
    ``k`` distinct members drawn from ``n``: ``C(n - 1 - r, k - 1) / C(n, k)``."""
    k = min(k, n)
    return np.array([math.comb(n - 1 - r, k - 1) / math.comb(n, k) for r in range(n)])
