"""Alg. 2: breadth-first search over predicted states with accumulated confidence.

Pure bookkeeping: the search knows nothing of tensors or simulators. A :class:`Sampler` turns a
state into :class:`Candidate` next states (Alg. 1); the search keeps, level by level, every
candidate whose predicted symbols satisfy the goal and returns the one with the highest
accumulated confidence (the product of the candidates' confidences along the plan; ties: the
shorter plan, then the earlier found).

Options beyond the paper (``merge``, ``stop_at_goal_depth`` and ``bound`` default on in ``gentp plan``,
``beam`` off; all off gives the paper's Alg. 2):

* ``merge``: a candidate whose symbolic state key was already reached at the same or a smaller
  depth is not expanded again (within one level only the highest-confidence one is kept). Goal
  candidates are still recorded before merging, so merging never loses a plan of the level.
* ``stop_at_goal_depth``: finish the level on which a goal plan was first found and stop (the
  shallowest plans win; the paper's table grows with the plan length, so it stops too).
* ``beam``: after merging, keep only ``beam`` nodes of each level (0: all): with a ``progress``
  function (symbols -> how many of the goal's literals hold) those that satisfy most of the goal,
  ties by confidence; without one, the most confident. Goal candidates are recorded before
  pruning, so a goal plan of the level is never lost; the cost grows linearly with the depth
  instead of exponentially, at the price of completeness.
* ``bound`` (branch and bound): each level is expanded most confident node first, and once a goal
  plan is found, a node whose accumulated confidence is no higher than that plan's is not expanded
  (nor, the level being sorted, any after it): a step's confidence is at most 1, so none of its
  descendants could beat the plan, and on a tie the plan found first (shorter or earlier) wins anyway.
  The plan returned is the one the unbounded search returns (up to exact ties in confidence; with
  ``merge`` on and ``stop_at_goal_depth`` off, a state reached only through skipped nodes may still be
  expanded at a later depth); the nodes expanded, the tree and the partial plan are those of the
  search that ran. ``SearchResult.bounded`` counts the nodes skipped.

With ``batch`` > 1 the nodes of a level are expanded ``batch`` at a time, in the same order, through
the sampler's ``expand_many`` (one set of larger forward passes; the same plans).

With ``toward`` (the goal as the sampler reads it, e.g. a :class:`~.symbolic.GoalMask`) the last
level (depth ``max_depth - 1``, whose children are only tested for the goal) is expanded through
``expand_many(states, toward, 1)``: the sampler may skip the candidates it knows cannot satisfy the
goal (:meth:`~.sampler._Base.reachable`: a (skill, target) that copies a false goal atom from its
node). The goal plans are the same; when none is found and a partial plan is wanted, the last
level is expanded again in full for it, so the partial plan is the same too (up to exact ties).

With ``lookahead`` as well, every level is expanded through ``expand_many(states, toward, k)``, k
the steps left: the sampler may skip candidates that cannot reach the goal within them (plan/reach.py).
Those are never goal plans, so the plans found are those of the search without lookahead, except
that merge no longer lets such a node stand for a symbolic state that another node, one that can
still reach the goal, also reaches (or mark it as reached). When no plan is found and a partial
plan is wanted, the search runs again without lookahead (narrowing the last level only), so that
the partial plan is the one the other candidates would give.

A ``time_limit`` (seconds, checked between node expansions) ends the search with
``timed_out=True`` and the best plan found so far.

With a ``progress`` function the result also holds the best *partial* plan: among the candidates
that satisfy more of the goal's literals than the root, those satisfying most, then the shortest,
then the most confident (``SearchResult.partial``; empty when no candidate improves on the root).
``gentp plan/eval --partial`` execute it when no plan reaches the goal, and search again.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Hashable, Protocol, Sequence


@dataclass(frozen=True)
class Candidate:
    """One sampled next state: the skill at ``param`` on slot ``target`` gives ``state``.

    ``key`` identifies the predicted symbolic state (hashable), ``symbols`` is whatever the goal
    test reads (e.g. a bool vector), ``confidence`` in (0, 1]."""

    skill: str
    target: int
    param: Any
    state: Any
    key: Hashable
    symbols: Any
    confidence: float
    extra: dict = field(default_factory=dict, compare=False)


class Sampler(Protocol):
    """Alg. 1: ``expand(state) -> candidates``; counts its model evaluations in ``evaluations``.

    A sampler may also have ``expand_many(states) -> [candidates]``, which the search then uses to
    expand ``batch`` nodes at once (:func:`expand_all`)."""

    evaluations: int

    def expand(self, state: Any) -> list[Candidate]:
        ...


@dataclass
class Node:
    state: Any
    depth: int
    plan: tuple[Candidate, ...]
    confidence: float
    key: Hashable
    id: int = 0
    parent: int = -1
    symbols: Any = None


@dataclass
class SearchResult:
    """The best goal plan (empty with ``found=False`` when none), and what the search cost."""

    plan: tuple[Candidate, ...]
    confidence: float
    found: bool
    nodes_expanded: int
    evaluations: int
    seconds: float
    timed_out: bool
    depth_reached: int
    tree: list[dict] = field(default_factory=list)
    partial: tuple[Candidate, ...] = ()
    """The best plan towards the goal (most literals, shortest, most confident; see the module docstring)."""
    bounded: int = 0
    """Nodes not expanded because they could not beat the goal plan already found (``bound``)."""


def expand_all(sampler: Sampler, states: list[Any], toward: Any = None, left: int = 1) -> list[list[Candidate]]:
    """Expand several states: in one batch with the sampler's ``expand_many`` when it has one
    (told ``toward``, the goal, and ``left``, the steps left: only candidates that may satisfy it
    within them are wanted, when given)."""
    many = getattr(sampler, "expand_many", None)
    if many is None:
        return [sampler.expand(s) for s in states]
    return many(states) if toward is None else many(states, toward, left)


def better(a: tuple[float, int, int], b: tuple[float, int, int] | None) -> bool:
    """Is result a = (confidence, length, order) better than b? Higher confidence, then shorter, then earlier."""
    if b is None:
        return True
    return (a[0], -a[1], -a[2]) > (b[0], -b[1], -b[2])


def prune(level: list[Node], beam: int, progress: Callable[[Any], float] | None) -> list[Node]:
    """The ``beam`` nodes to keep: most goal progress first (when given), then most confident; stable."""
    if progress is None:
        return sorted(level, key=lambda n: -n.confidence)[:beam]
    return sorted(level, key=lambda n: (-progress(n.symbols), -n.confidence))[:beam]


def better_partial(partial: tuple[Candidate, ...], rank: tuple, node: Node, c: Candidate,
                   progress: Callable[[Any], float]) -> tuple[tuple[Candidate, ...], tuple]:
    """The partial plan (and its rank) after seeing candidate ``c`` of ``node``: most goal literals,
    then shortest, then most confident; a tie keeps the one seen first."""
    new = (progress(c.symbols), -(len(node.plan) + 1), node.confidence * c.confidence)
    return (node.plan + (c,), new) if new > rank else (partial, rank)


def bfs(root_state: Any, root_key: Hashable, root_symbols: Any, goal: Callable[[Any], bool], sampler: Sampler,
        max_depth: int, merge: bool = True, stop_at_goal_depth: bool = True, time_limit: float | None = None,
        keep_tree: bool = False, clock: Callable[[], float] = time.perf_counter, beam: int = 0,
        progress: Callable[[Any], float] | None = None, bound: bool = True, batch: int = 1,
        toward: Any = None, lookahead: bool = False) -> SearchResult:
    """Search plans of at most ``max_depth`` skills from ``root_state``; see the module docstring.

    ``batch`` nodes of a level are expanded together (:func:`expand_all`); the time limit and the
    bound are checked between batches, so a node that a goal plan found earlier in its own batch
    would have bounded is expanded all the same (the plan is the same, ``nodes_expanded`` may grow).
    ``toward`` and ``lookahead``: see the module docstring.

    An already satisfied goal returns the empty plan with ``found=True`` and confidence 1."""
    t0 = clock()
    root = Node(root_state, 0, (), 1.0, root_key)
    e0 = sampler.evaluations
    if goal(root_symbols):
        return SearchResult((), 1.0, True, 0, 0, 0.0, False, 0)
    seen: dict[Hashable, int] = {root_key: 0}
    level, best, best_rank, expanded, timed_out, depth, order = [root], None, None, 0, False, 0, 0
    bounded = 0
    tree: list[dict] = []
    next_id = 1
    partial: tuple[Candidate, ...] = ()
    partial_rank = None if progress is None else (progress(root_symbols), 0, 0.0)    # what a partial plan must beat
    narrowed: list[Node] = []                    # last-level nodes expanded toward the goal only
    while level and depth < max_depth and not timed_out:
        nxt: dict[Hashable, Node] | list[Node] = {} if merge else []
        aim = toward if depth == max_depth - 1 or lookahead else None
        if bound:
            level = sorted(level, key=lambda n: -n.confidence)                  # stable: ties keep their order
        i = 0
        while i < len(level):
            if time_limit is not None and clock() - t0 > time_limit:
                timed_out = True
                break
            chunk = level[i:i + batch]
            if bound and best is not None:               # sorted: a prefix of the chunk may beat the plan found
                chunk = [nd for nd in chunk if nd.confidence > best.confidence]
                if not chunk:
                    bounded += len(level) - i            # no node left can
                    break
            i += len(chunk)
            expanded += len(chunk)
            if aim is not None and depth == max_depth - 1:
                narrowed += chunk
            for node, cands in zip(chunk, expand_all(sampler, [nd.state for nd in chunk], aim, max_depth - depth)):
                for c in cands:
                    conf = node.confidence * c.confidence
                    child = Node(c.state, depth + 1, node.plan + (c,), conf, c.key, next_id, node.id, c.symbols)
                    next_id += 1
                    is_goal = goal(c.symbols)
                    if keep_tree:
                        tree.append({"id": child.id, "parent": node.id, "depth": depth + 1, "skill": c.skill,
                                     "target": c.target, "confidence": conf, "goal": bool(is_goal)})
                    if is_goal:
                        rank = (conf, len(child.plan), order)
                        order += 1
                        if better(rank, best_rank):
                            best, best_rank = child, rank
                    elif partial_rank is not None:
                        partial, partial_rank = better_partial(partial, partial_rank, node, c, progress)
                    if merge:
                        if seen.get(c.key, depth + 2) <= depth:
                            continue                      # reached at a smaller depth already
                        old = nxt.get(c.key)
                        if old is None or conf > old.confidence:
                            nxt[c.key] = child
                    else:
                        nxt.append(child)
        depth += 1
        level = list(nxt.values()) if merge else nxt
        if beam > 0 and len(level) > beam:
            level = prune(level, beam, progress)
        if merge:
            for n in level:
                seen.setdefault(n.key, depth)
        if best is not None and stop_at_goal_depth:
            break
    if best is None and partial_rank is not None and lookahead and toward is not None and max_depth > 1 \
            and not timed_out:                                     # the partial plan of the search narrowed last
        left = None if time_limit is None else max(0.0, time_limit - (clock() - t0))
        again = bfs(root_state, root_key, root_symbols, goal, sampler, max_depth, merge, stop_at_goal_depth, left,
                    keep_tree, clock, beam, progress, bound, batch, toward, lookahead=False)
        again.nodes_expanded += expanded
        again.bounded += bounded
        again.evaluations, again.seconds = sampler.evaluations - e0, clock() - t0
        return again
    if best is None and partial_rank is not None and narrowed:     # the partial plan of the full last level
        for j in range(0, len(narrowed), batch):
            if time_limit is not None and clock() - t0 > time_limit:
                timed_out = True
                break
            chunk = narrowed[j:j + batch]
            for node, cands in zip(chunk, expand_all(sampler, [nd.state for nd in chunk])):
                for c in cands:
                    partial, partial_rank = better_partial(partial, partial_rank, node, c, progress)
    plan = best.plan if best is not None else ()
    return SearchResult(plan, best.confidence if best is not None else 0.0, best is not None, expanded,
                        sampler.evaluations - e0, clock() - t0, timed_out, depth, tree, partial, bounded)
