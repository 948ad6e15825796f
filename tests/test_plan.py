"""Planning: the pure search on a known graph, symbolic decoding, goal validation, the samplers
on an untrained model, and one end-to-end `gentp plan --execute` on the debug preset."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from click.testing import CliRunner

from gentp_cli.plan.sampler import GroundedSampler, SamplerConfig, best_per_key, central_per_key, observed_cells
from gentp_cli.plan.search import Candidate, bfs
from gentp_cli.plan.symbolic import GoalMask, atom_keys, fixture_atoms, flatten, state_key, truth_and_confidence
from gentp_cli.symbols import BINARY, UNARY, parse_goal

# ------------------------------------------------------------------------------ the pure search
# A finite graph: state -> [(action, next, confidence)]; the goal is state "G".
GRAPH = {
    "s": [("a", "x", 0.9), ("b", "y", 0.5), ("c", "G", 0.3)],
    "x": [("d", "G", 0.9), ("e", "s", 0.99), ("f", "y", 0.9)],
    "y": [("g", "G", 0.99), ("h", "x", 0.9)],
    "G": [("i", "s", 1.0)],
}


class GraphSampler:
    def __init__(self, graph=GRAPH):
        self.graph, self.evaluations, self.expanded = graph, 0, []

    def expand(self, state):
        self.expanded.append(state)
        out = []
        for act, nxt, conf in self.graph.get(state, []):
            self.evaluations += 1
            out.append(Candidate(act, 0, act, nxt, nxt, nxt, conf))
        return out


def _search(max_depth, **kw):
    s = GraphSampler()
    return bfs("s", "s", "s", lambda sym: sym == "G", s, max_depth, **kw), s


def test_search_finds_the_most_confident_plan_at_the_shallowest_depth():
    res, _ = _search(1)
    assert res.found and [c.skill for c in res.plan] == ["c"] and res.confidence == pytest.approx(0.3)
    res, _ = _search(3, stop_at_goal_depth=False)
    assert [c.skill for c in res.plan] == ["a", "d"] and res.confidence == pytest.approx(0.81)


def test_search_respects_the_depth_and_says_when_nothing_is_found():
    graph = {"s": [("a", "x", 0.9)], "x": [("b", "y", 0.9)], "y": [("c", "G", 0.9)]}
    s = GraphSampler(graph)
    res = bfs("s", "s", "s", lambda sym: sym == "G", s, 2)
    assert not res.found and res.plan == () and res.depth_reached == 2 and res.nodes_expanded == 2
    res = bfs("s", "s", "s", lambda sym: sym == "G", GraphSampler(graph), 3)
    assert [c.skill for c in res.plan] == ["a", "b", "c"] and res.confidence == pytest.approx(0.9 ** 3)


def test_the_best_partial_plan_satisfies_most_literals_then_is_shortest_then_most_confident():
    graph = {"s": [("a", "x", 0.9), ("b", "p", 0.5), ("c", "r", 0.6)], "x": [("d", "q", 0.9), ("e", "q2", 0.8)],
             "p": [("f", "G", 0.9)]}
    literals = {"p": 1, "q": 1, "q2": 2, "r": 1, "G": 3}.get    # how many of the goal's 3 literals hold
    res = bfs("s", "s", "s", lambda sym: sym == "G", GraphSampler(graph), 1, progress=lambda sym: literals(sym, 0))
    assert not res.found and [c.skill for c in res.partial] == ["c"]        # r and p tie: r is more confident
    res = bfs("s", "s", "s", lambda sym: sym == "G", GraphSampler({"s": graph["s"], "x": graph["x"]}), 2,
              progress=lambda sym: literals(sym, 0))
    assert not res.found and [c.skill for c in res.partial] == ["a", "e"]   # 2 literals beat a shorter plan's 1
    res = bfs("s", "s", "s", lambda sym: sym == "G", GraphSampler(graph), 1)
    assert res.partial == ()                                                # no progress function, no partial plan
    nothing = {"s": [("a", "x", 0.9)], "x": [("b", "s", 0.9)]}
    res = bfs("s", "s", "s", lambda sym: sym == "G", GraphSampler(nothing), 3, progress=lambda sym: 0)
    assert res.partial == ()                                                # nothing improves on the start


def test_partial_executes_the_partial_plan_then_searches_again_within_the_step_budget(monkeypatch):
    from types import SimpleNamespace
    from gentp_cli.plan import closed_loop
    from gentp_cli.plan.planner import SearchConfig
    from gentp_cli.plan.search import SearchResult
    from gentp_cli.sim.skills import SkillResult
    done, searches = [], []

    def execute(env, frame, skill, pixel):
        done.append(skill)
        return SkillResult(skill, pixel, None, "A", True, "ok", 1)

    def search_again(answer):
        def plan_from_frame(lm, frame, names, goal, sampler, search, seed, n_roles=None, **kw):
            searches.append(search.max_depth)
            return answer(), {}
        return plan_from_frame

    def row(skill):
        return {"skill": skill, "target": "A", "pixel": [0, 0]}

    def rows(res, names, frame, kind):
        return [row(c.skill) for c in res.plan]

    def cand(skill):
        return Candidate(skill, 0, (0, 0), None, skill, skill, 0.9)

    def result(found, plan=(), partial=()):
        return SearchResult(plan if found else (), 0.5, found, 1, 1, 0.0, False, 1, [], partial)

    monkeypatch.setattr(closed_loop, "skills", SimpleNamespace(execute=execute))
    monkeypatch.setattr(closed_loop, "step_rows", rows)
    monkeypatch.setattr(closed_loop, "goal_holds", lambda env, goal: len(done) >= 4 and done[-1] == "place")
    monkeypatch.setattr(closed_loop, "execute_steps", lambda env, r, goal: {"success": len(done) >= 4})
    env = SimpleNamespace(observe=lambda: SimpleNamespace(rgb=None))
    lm = SimpleNamespace(model=SimpleNamespace(param_kind="pixel"))
    cfg = SimpleNamespace(replan=False, partial=True, sampler=None, seed=0)
    search = SearchConfig(max_depth=4)
    # the partial plan (2 steps), then a search from the real frame with the 2 steps left finds the rest
    monkeypatch.setattr(closed_loop, "plan_from_frame",
                        search_again(lambda: result(True, (cand("pick"), cand("place")))))
    out = closed_loop.execute_or_replan(env, lm, [], None, [row("pick"), row("place")], cfg, search, [])
    assert done == ["pick", "place", "pick", "place"] and searches == [2] and out["replans"] == 1 and out["success"]
    # a search that finds neither a plan nor a partial plan ends the episode
    done.clear(), searches.clear()
    monkeypatch.setattr(closed_loop, "plan_from_frame", search_again(lambda: result(False)))
    out = closed_loop.execute_or_replan(env, lm, [], None, [row("pick")], cfg, search, [])
    assert done == ["pick"] and searches == [3] and not out["success"]
    # partial plans that never reach the goal stop at the budget
    done.clear(), searches.clear()
    monkeypatch.setattr(closed_loop, "plan_from_frame", search_again(lambda: result(False, partial=(cand("pick"),))))
    closed_loop.execute_or_replan(env, lm, [], None, [row("pick")], cfg, search, [])
    assert done == ["pick"] * 4 and searches == [3, 2, 1]


def test_reground_executes_later_steps_at_the_pixel_chosen_on_the_frame_of_now(monkeypatch):
    """The first step of every plan runs at its planned pixel (it was chosen on that frame); each
    later one at the regrounded pixel, which the step records beside the one it replaced; a pair
    with no candidate at the frame of now keeps its planned pixel."""
    from types import SimpleNamespace
    from gentp_cli.plan import closed_loop
    from gentp_cli.plan.planner import SearchConfig
    from gentp_cli.sim.skills import SkillResult
    done, asked = [], []

    def execute(env, frame, skill, pixel):
        done.append((skill, tuple(pixel)))
        return SkillResult(skill, pixel, None, "A", True, "ok", 1)

    def reground(lm, frame, names, row, scfg, seed, n_roles, **kw):
        asked.append(row["skill"])
        return None if row["skill"] == "pour" else [9, 9]

    monkeypatch.setattr(closed_loop, "skills", SimpleNamespace(execute=execute))
    monkeypatch.setattr(closed_loop, "reground_pixel", reground)
    monkeypatch.setattr(closed_loop, "goal_holds", lambda env, goal: False)
    monkeypatch.setattr(closed_loop, "execute_steps", lambda env, r, goal, on_step=None: (
        [execute(env, None, x["skill"], x["pixel"]) for x in r], {"success": False})[1])
    env = SimpleNamespace(observe=lambda: SimpleNamespace(rgb=None))
    lm = SimpleNamespace(model=SimpleNamespace(param_kind="pixel"))
    cfg = SimpleNamespace(replan=False, partial=False, reground=True, sampler=None, seed=0)
    rows = [{"skill": k, "target": "A", "pixel": [1, 1]} for k in ("pick", "place", "pour")]
    out = closed_loop.execute_or_replan(env, lm, [], None, rows, cfg, SearchConfig(max_depth=4), [])
    assert done == [("pick", (1, 1)), ("place", (9, 9)), ("pour", (1, 1))] and asked == ["place", "pour"]
    assert out["regrounded"] == 1 and [s.get("planned_pixel") for s in out["steps"]] == [None, [1, 1], None]
    done.clear()
    out = closed_loop.execute_or_replan(env, lm, [], None, rows, SimpleNamespace(**{**vars(cfg), "reground": False}),
                                        SearchConfig(max_depth=4), [])
    assert [p for _, p in done] == [(1, 1)] * 3                          # off: every planned pixel


def test_a_failed_step_is_retried_at_once_from_the_real_frame_avoiding_its_pixel(monkeypatch):
    """With --retries K a step the simulator reports failed drops the rest of the plan and searches
    again at once, told to avoid that (skill, target, pixel), with the step budget grown by the failed
    step; after K retries a failure is followed by the rest of the plan, as without retries."""
    from types import SimpleNamespace
    from gentp_cli.plan import closed_loop
    from gentp_cli.plan.planner import SearchConfig
    from gentp_cli.plan.search import SearchResult
    from gentp_cli.sim.skills import SkillResult
    done, searches = [], []
    fail_at = {(1, 1)}                                        # a pick here closes on nothing

    def execute(env, frame, skill, pixel):
        done.append((skill, tuple(pixel)))
        ok = not (skill == "pick" and tuple(pixel) in fail_at)
        return SkillResult(skill, tuple(pixel), None, "A" if ok else None, ok, "ok" if ok else "nothing grasped", 1)

    def plan_from_frame(lm, frame, names, goal, sampler, search, seed, n_roles=None, avoid=(), avoid_radius=0.0,
                        holding=None):
        searches.append((search.max_depth, [tuple(map(tuple, [a[:2], a[2]])) for a in avoid], avoid_radius))
        assert holding is False                               # the failed pick left the gripper empty
        px = (1, 1) if not avoid else (5, 5)                  # the model's second choice once told
        return SearchResult((Candidate("pick", 0, px, None, "k", "k", 0.9),
                             Candidate("place", 1, (7, 7), None, "g", "g", 0.9)), 0.8, True, 1, 1, 0.0, False, 2, []), {}

    def rows(res, names, frame, kind):
        return [{"skill": c.skill, "target": "A" if c.target == 0 else "sink", "pixel": list(c.param)} for c in res.plan]

    monkeypatch.setattr(closed_loop, "skills", SimpleNamespace(execute=execute))
    monkeypatch.setattr(closed_loop, "plan_from_frame", plan_from_frame)
    monkeypatch.setattr(closed_loop, "step_rows", rows)
    monkeypatch.setattr(closed_loop, "goal_holds", lambda env, goal: bool(done) and done[-1] == ("place", (7, 7))
                        and done[-2] == ("pick", (5, 5)))
    monkeypatch.setattr(closed_loop, "execute_steps", lambda env, r, goal, on_step=None: (
        [execute(env, None, x["skill"], x["pixel"]) for x in r], {"success": closed_loop.goal_holds(env, goal)})[1])
    env = SimpleNamespace(observe=lambda: SimpleNamespace(rgb=None), held=None)
    lm = SimpleNamespace(model=SimpleNamespace(param_kind="pixel"))
    plan = [{"skill": "pick", "target": "A", "pixel": [1, 1]}, {"skill": "place", "target": "sink", "pixel": [7, 7]}]
    cfg = SimpleNamespace(replan=False, partial=False, reground=False, retries=1, sampler=None, seed=0)
    out = closed_loop.execute_or_replan(env, lm, [], None, plan, cfg, SearchConfig(max_depth=2), [])
    assert done == [("pick", (1, 1)), ("pick", (5, 5)), ("place", (7, 7))] and out["success"]
    assert searches == [(2, [(("pick", "A"), (1, 1))], closed_loop.AVOID_RADIUS_PX)]  # 2 steps left of 3
    assert out["retried"] == 1 and out["replans"] == 1 and [s["success"] for s in out["steps"]] == [False, True, True]
    # without retries the failed pick is followed by the place, and the budget stays at 2 steps
    done.clear(), searches.clear()
    out = closed_loop.execute_or_replan(env, lm, [], None, plan, SimpleNamespace(**{**vars(cfg), "retries": 0}),
                                        SearchConfig(max_depth=2), [])
    assert done == [("pick", (1, 1)), ("place", (7, 7))] and searches == [] and not out["success"]
    # a retry that fails again, with no retry left, runs on through its plan within the grown budget
    done.clear(), searches.clear()
    fail_at.add((5, 5))
    out = closed_loop.execute_or_replan(env, lm, [], None, plan, cfg, SearchConfig(max_depth=2), [])
    assert done == [("pick", (1, 1)), ("pick", (5, 5)), ("place", (7, 7))] and out["retried"] == 1


def test_closest_candidate_predicts_the_planned_state_most_closely_then_is_most_confident():
    from gentp_cli.plan.reground import closest_candidate
    names = ["A", "B"]
    keys = atom_keys(names)

    def cand(atoms, conf):
        return Candidate("pick", 0, (0, 0), None, None, np.array([k in atoms for k in keys]), conf)

    planned = ["InHand(A)", "Cooked(A)"]
    near, far, near_sure = cand({"InHand(A)"}, 0.9), cand({"OnTop(A,B)"}, 0.99), cand({"InHand(A)"}, 0.95)
    assert closest_candidate([far, near], names, planned) is near
    assert closest_candidate([far, near, near_sure], names, planned) is near_sure
    assert closest_candidate([cand(set(planned), 0.1), near_sure], names, planned).confidence == 0.1
    assert closest_candidate([], names, planned) is None


def test_merge_dedups_states_and_keeps_the_best_plan():
    plain, sp = _search(3, merge=False, stop_at_goal_depth=False)
    merged, sm = _search(3, merge=True, stop_at_goal_depth=False)
    assert [c.skill for c in merged.plan] == [c.skill for c in plain.plan] == ["a", "d"]
    assert merged.nodes_expanded < plain.nodes_expanded
    assert len(set(sm.expanded)) == len(sm.expanded)            # no state expanded twice
    assert "s" not in sm.expanded[1:]                             # the root is never re-expanded


def _random_graph(seed: int, states: int = 12, fanout: int = 4) -> dict:
    """A random graph over s, n0..n{states-1} and the goal G, confidences in (0, 1]."""
    rng = np.random.default_rng(seed)
    names = ["s", "G"] + [f"n{i}" for i in range(states)]
    return {a: [(f"{a}>{b}", b, float(rng.uniform(0.05, 1.0)))
                for b in rng.choice(names, size=fanout, replace=False)] for a in names}


@pytest.mark.parametrize("merge,stop", [(True, True), (False, True), (False, False)])
def test_bound_returns_the_unbounded_plan_and_expands_fewer_nodes(merge, stop):
    saved = 0
    for seed in range(40):
        graph = _random_graph(seed)
        runs = [bfs("s", "s", "s", lambda sym: sym == "G", GraphSampler(graph), 4, merge=merge,
                    stop_at_goal_depth=stop, bound=b) for b in (False, True)]
        plain, bounded = runs
        assert bounded.found == plain.found and bounded.confidence == pytest.approx(plain.confidence)
        assert [c.skill for c in bounded.plan] == [c.skill for c in plain.plan]
        if stop:                                                    # same levels; the goal level is cut short
            assert bounded.nodes_expanded + bounded.bounded == plain.nodes_expanded
        assert bounded.nodes_expanded <= plain.nodes_expanded
        saved += plain.nodes_expanded - bounded.nodes_expanded
    assert saved > 0                                                # it does skip nodes


class BatchGraphSampler(GraphSampler):
    """A GraphSampler that records the batches it is asked to expand."""

    def __init__(self, graph=GRAPH):
        super().__init__(graph)
        self.batches = []

    def expand_many(self, states):
        self.batches.append(len(states))
        return [self.expand(s) for s in states]


@pytest.mark.parametrize("bound", [False, True])
def test_batched_levels_return_the_plan_of_one_node_at_a_time(bound):
    for seed in range(40):
        graph = _random_graph(seed)
        one = bfs("s", "s", "s", lambda sym: sym == "G", GraphSampler(graph), 4, bound=bound)
        sampler = BatchGraphSampler(graph)
        many = bfs("s", "s", "s", lambda sym: sym == "G", sampler, 4, bound=bound, batch=3)
        assert many.found == one.found and many.confidence == pytest.approx(one.confidence)
        assert [c.skill for c in many.plan] == [c.skill for c in one.plan]
        assert max(sampler.batches) <= 3 and sum(sampler.batches) == many.nodes_expanded
        if not bound:
            assert many.nodes_expanded == one.nodes_expanded
        else:                                     # a batch may expand a node that its own goal would bound
            assert many.nodes_expanded >= one.nodes_expanded
            assert many.nodes_expanded + many.bounded == one.nodes_expanded + one.bounded
    assert 3 in sampler.batches


class TowardGraphSampler(BatchGraphSampler):
    """Told the goal, it drops the candidates that do not satisfy it (as a sampler may: plan/search.py)."""

    def __init__(self, graph=GRAPH):
        super().__init__(graph)
        self.toward = 0

    def expand_many(self, states, toward=None, left=1):
        out = super().expand_many(states)
        if toward is None or left > 1:
            return out
        self.toward += len(states)
        return [[c for c in cands if toward(c.symbols)] for cands in out]


@pytest.mark.parametrize("merge", [False, True])
def test_narrowing_the_last_level_to_the_goal_keeps_the_plan_and_the_partial_plan(merge):
    literals = {"n0": 2, "n1": 1, "n2": 1}                              # few states near the goal
    progress = lambda sym: 3 if sym == "G" else literals.get(sym, 0)   # noqa: E731
    saved, unfound = 0, 0
    for seed in range(40):
        graph = _random_graph(seed, fanout=3)
        goal = lambda sym: sym == "G"                                      # noqa: E731
        full_s, narrow_s = BatchGraphSampler(graph), TowardGraphSampler(graph)
        full = bfs("s", "s", "s", goal, full_s, 3, merge=merge, progress=progress, batch=2)
        narrow = bfs("s", "s", "s", goal, narrow_s, 3, merge=merge, progress=progress, batch=2, toward=goal)
        assert narrow.found == full.found and narrow.confidence == pytest.approx(full.confidence)
        assert [c.skill for c in narrow.plan] == [c.skill for c in full.plan]
        if not full.found:                            # the partial plan is what a failed search returns
            assert [c.skill for c in narrow.partial] == [c.skill for c in full.partial]
        assert narrow.nodes_expanded == full.nodes_expanded
        saved += narrow_s.toward > 0 and narrow.found
        unfound += not full.found and len(full.partial) == 3
    assert saved > 0 and unfound > 0                  # plans found narrowed; partial plans of the last level redone


class LookaheadGraphSampler(BatchGraphSampler):
    """Told the goal and the steps left, it drops the candidates farther than that from G."""

    def __init__(self, graph):
        super().__init__(graph)
        self.dropped = 0
        self.dist, frontier, d = {"G": 0}, {"G"}, 0            # steps to G, breadth-first backwards
        while frontier:
            d += 1
            frontier = {a for a, edges in graph.items()
                        if a not in self.dist and any(b in frontier for _, b, _ in edges)}
            self.dist.update(dict.fromkeys(frontier, d))

    def expand_many(self, states, toward=None, left=1):
        out = super().expand_many(states)
        if toward is None:
            return out
        kept = [[c for c in cands if self.dist.get(c.state, 99) <= left - 1] for cands in out]
        self.dropped += sum(map(len, out)) - sum(map(len, kept))
        return kept


@pytest.mark.parametrize("merge", [False, True])
def test_lookahead_keeps_the_plan_and_reruns_for_the_partial_plan(merge):
    literals = {"n0": 2, "n1": 1, "n2": 1}
    progress = lambda sym: 3 if sym == "G" else literals.get(sym, 0)   # noqa: E731
    goal = lambda sym: sym == "G"                                      # noqa: E731
    dropped, reran = 0, 0
    for seed in range(40):
        graph = _random_graph(seed, fanout=2)
        plain = bfs("s", "s", "s", goal, BatchGraphSampler(graph), 3, merge=merge, progress=progress, batch=2)
        s = LookaheadGraphSampler(graph)
        ahead = bfs("s", "s", "s", goal, s, 3, merge=merge, progress=progress, batch=2, toward=goal, lookahead=True)
        assert ahead.found == plain.found and ahead.confidence == pytest.approx(plain.confidence)
        assert [c.skill for c in ahead.plan] == [c.skill for c in plain.plan]
        if not plain.found:
            assert [c.skill for c in ahead.partial] == [c.skill for c in plain.partial]
            reran += len(plain.partial) > 0
        dropped += s.dropped
    assert dropped > 0 and reran > 0


def test_bound_skips_the_nodes_that_cannot_beat_the_plan_found():
    # Level 1 is x (0.9), y (0.5): x gives G at 0.81, so y (0.5 <= 0.81) is not expanded.
    graph = {"s": [("a", "x", 0.9), ("b", "y", 0.5)], "x": [("d", "G", 0.9)], "y": [("g", "G", 0.99)]}
    sb = GraphSampler(graph)
    res = bfs("s", "s", "s", lambda sym: sym == "G", sb, 3)
    assert sb.expanded == ["s", "x"] and res.bounded == 1 and [c.skill for c in res.plan] == ["a", "d"]
    full = bfs("s", "s", "s", lambda sym: sym == "G", GraphSampler(graph), 3, bound=False)
    assert full.nodes_expanded == 3 and [c.skill for c in full.plan] == ["a", "d"]


def test_beam_expands_at_most_beam_nodes_per_level_and_can_miss_the_best_plan():
    graph = {"s": [("a", "x", 0.9), ("b", "y", 0.8)], "x": [("c", "z", 0.5)], "y": [("d", "G", 0.9)],
             "z": [("e", "G", 0.9)]}
    full = bfs("s", "s", "s", lambda sym: sym == "G", GraphSampler(graph), 3)
    assert [c.skill for c in full.plan] == ["b", "d"] and full.nodes_expanded == 3
    sb = GraphSampler(graph)
    narrow = bfs("s", "s", "s", lambda sym: sym == "G", sb, 3, beam=1)
    assert sb.expanded == ["s", "x", "z"]                           # the most confident node of each level
    assert [c.skill for c in narrow.plan] == ["a", "c", "e"] and narrow.confidence == pytest.approx(0.405)
    wide = bfs("s", "s", "s", lambda sym: sym == "G", GraphSampler(graph), 3, beam=2)
    assert [c.skill for c in wide.plan] == ["b", "d"]



def test_beam_with_goal_progress_keeps_the_node_nearer_the_goal():
    # Goal "AB" (two literals): "x" is more confident but satisfies none, "y" satisfies one.
    graph = {"s": [("a", "x", 0.9), ("b", "yA", 0.5)], "x": [("c", "z", 0.9)], "yA": [("d", "AB", 0.9)],
             "z": [("e", "AB", 0.9)]}
    done = lambda sym: sum(ch in sym for ch in "AB")             # noqa: E731  literals satisfied
    by_conf = bfs("s", "s", "s", lambda sym: sym == "AB", GraphSampler(graph), 2, beam=1)
    assert not by_conf.found                                      # kept x, whose subtree needs 3 steps
    sp = GraphSampler(graph)
    by_goal = bfs("s", "s", "s", lambda sym: sym == "AB", sp, 2, beam=1, progress=done)
    assert sp.expanded == ["s", "yA"] and [c.skill for c in by_goal.plan] == ["b", "d"]
    assert GoalMask(np.array([0, 2]), np.array([True, False])).progress(np.array([True, True, True])) == 1

def test_ties_prefer_the_shorter_plan_and_goal_at_root_is_the_empty_plan():
    graph = {"s": [("a", "x", 1.0), ("b", "G", 0.9)], "x": [("c", "G", 0.9)]}
    res = bfs("s", "s", "s", lambda sym: sym == "G", GraphSampler(graph), 3, stop_at_goal_depth=False)
    assert [c.skill for c in res.plan] == ["b"]
    res = bfs("G", "G", "G", lambda sym: sym == "G", GraphSampler(), 3)
    assert res.found and res.plan == () and res.nodes_expanded == 0


def test_time_limit_stops_the_search():
    ticks = iter(range(1000))
    res = bfs("s", "s", "s", lambda sym: False, GraphSampler(), 10, merge=False, time_limit=3.5,
              clock=lambda: float(next(ticks)))
    assert res.timed_out and not res.found and res.nodes_expanded <= 4


def test_best_per_key_keeps_the_best_row_per_group_and_state():
    groups = np.array([0, 0, 0, 1, 1])
    keys = [b"a", b"a", b"b", b"a", b"a"]
    assert best_per_key(groups, keys, np.array([0.1, 0.7, 0.2, 0.9, 0.3])) == [1, 2, 3]


def test_central_per_key_keeps_the_pixel_nearest_the_middle_of_its_state():
    groups = np.array([0, 0, 0, 0, 0, 1])
    keys = [b"a", b"a", b"a", b"b", b"a", b"a"]
    pixels = np.array([[0, 0], [10, 10], [20, 20], [90, 90], [11, 9], [5, 5]])
    # state a of group 0: (0,0), (10,10), (20,20), (11,9) -> mean (10.25, 9.75): row 1; b and group 1 alone
    assert central_per_key(groups, keys, pixels) == [1, 3, 5]


def test_central_per_key_equals_the_per_state_loop_with_ties():
    """The vectorized choice equals the plain loop (mean pixel of each (group, key), nearest row, the
    first on ties, in order of first appearance) on random rows with many ties."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        P = int(rng.integers(1, 60))
        groups, pixels = rng.integers(0, 3, P), rng.integers(0, 4, (P, 2))
        keys = [bytes([int(v)]) for v in rng.integers(0, 3, P)]
        members: dict = {}
        for i, gk in enumerate(zip(groups.tolist(), keys)):
            members.setdefault(gk, []).append(i)
        want = [rows[int(np.argmin(((pixels[rows] - pixels[rows].mean(axis=0)) ** 2).sum(axis=1)))]
                for rows in members.values()]
        assert central_per_key(groups, keys, pixels) == want
    assert central_per_key(np.zeros(0, dtype=int), [], np.zeros((0, 2))) == []



def _roof_and_floor() -> tuple[np.ndarray, np.ndarray]:
    """A 4-column grid of candidate pixels over two surfaces, as the microwave's roof (image rows 0-12,
    z 0.45) above its cavity floor (rows 16-28, z 0.02), 4 cm apart in x and y on each: (P, 2) pixels,
    (P, 3) world points."""
    pixels = np.array([[r, c] for r in range(0, 29, 4) for c in range(0, 13, 4)])
    z = np.where(pixels[:, 0] <= 12, 0.45, 0.02)
    points = np.stack([pixels[:, 1] * 0.01, pixels[:, 0] * 0.01, z], axis=1)
    return pixels, points


def test_region_keeps_the_middle_of_the_surface_the_most_confident_pixel_is_on():
    from gentp_cli.plan.regions import region_central_per_key
    pixels, points = _roof_and_floor()
    groups, keys = np.zeros(len(pixels), dtype=int), [b"goal"] * len(pixels)
    # central: the middle of both surfaces is the roof's front edge (row 12 or 16), not on either's middle
    assert pixels[central_per_key(groups, keys, pixels)[0]][0] in (12, 16)
    for best, rows in ((30, range(16, 29)), (3, range(0, 13))):           # the floor's / the roof's
        scores = np.full(len(pixels), 0.9)
        scores[best] = 0.95
        [i] = region_central_per_key(groups, keys, pixels, points, scores)
        assert pixels[i][0] in rows and pixels[i][0] in (4, 8, 20, 24)    # inside that surface, not its edge


def test_region_on_one_surface_is_the_central_pixel_and_unknown_points_stand_alone():
    from gentp_cli.plan.regions import linked_components, region_central_per_key
    pixels, points = _roof_and_floor()
    flat = points.copy()
    flat[:, 2] = 0.02                                                      # one surface
    groups = np.array([0] * 20 + [1] * (len(pixels) - 20))
    keys = [b"a" if i % 3 else b"b" for i in range(len(pixels))]          # interleaved states
    scores = np.random.default_rng(0).random(len(pixels))
    assert region_central_per_key(groups, keys, pixels, flat, scores) == central_per_key(groups, keys, pixels)
    blind = points.copy()
    blind[3] = np.nan                                                      # the most confident row sees no surface
    scores = np.full(len(pixels), 0.9)
    scores[3], scores[30] = 0.99, 0.95
    [i] = region_central_per_key(np.zeros(len(pixels), dtype=int), [b"g"] * len(pixels), pixels, blind, scores)
    assert pixels[i][0] in (20, 24)                                        # the floor's, the next most confident
    labels = linked_components(np.array([[0, 0, 0], [0.01, 0, 0], [np.nan, 0, 0], [1, 1, 1.0]]), 0.02)
    assert labels[0] == labels[1] and len(set(labels.tolist())) == 3         # the NaN row and the far one alone


def test_region_patches_cached_per_group_points_choose_as_uncached(monkeypatch):
    import gentp_cli.plan.regions as regions
    pixels, points = _roof_and_floor()
    groups = np.array([0] * 20 + [1] * (len(pixels) - 20))
    keys = [b"a" if i % 3 else b"b" for i in range(len(pixels))]
    scores = np.random.default_rng(1).random(len(pixels))
    plain = regions.region_central_per_key(groups, keys, pixels, points, scores)
    calls = []
    real = regions.surface_patches
    monkeypatch.setattr(regions, "surface_patches", lambda pts, link: calls.append(len(pts)) or real(pts, link))
    cache: dict = {}
    for _ in range(3):                                                     # three nodes, the same cells
        assert regions.region_central_per_key(groups, keys, pixels, points, scores, cache=cache) == plain
    assert sorted(calls) == sorted([20, len(pixels) - 20])                 # each group's patches once
    moved = points.copy()
    moved[0, 2] += 0.5                                                     # other points: computed anew
    regions.region_central_per_key(groups, keys, pixels, moved, scores, cache=cache)
    assert len(calls) == 3 and len(cache) == 3


def test_a_sampler_sees_the_world_point_of_every_pixel_of_the_frame(untrained):
    from gentp_cli.sim.camera import Frame
    depth = np.full((8, 8), 0.6, np.float32)
    depth[2, 3] = 0.0                                                      # no surface seen there
    K = np.array([[10.0, 0, 4], [0, 10.0, 4], [0, 0, 1]])
    extrinsic = np.array([[1.0, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 1]])   # 1 m above, looking down
    frame = Frame(np.zeros((8, 8, 3), np.uint8), depth, np.zeros((8, 8), np.int32), K, extrinsic, {})
    s = GroundedSampler(untrained, 4, ("pick",), SamplerConfig(pixel_choice="region"))
    assert s.points_at(np.array([[1, 1]])) is None                         # region falls back to central
    s.see(frame)
    pts = s.points_at(np.array([[1, 1], [5, 6], [2, 3]]))
    assert np.allclose(pts[:2], [frame.pixel_to_world((1, 1)), frame.pixel_to_world((5, 6))])
    assert np.allclose(pts[:2, 2], 0.4) and np.isnan(pts[2]).all()

# ---------------------------------------------------------------------------- symbolic decoding
def test_flatten_matches_the_atom_order_and_goal_mask():
    names = ["food", "bowl", "stove"]
    n, K = 3, 5
    unary = torch.full((1, K, len(UNARY)), -3.0)
    binary = torch.full((1, K, K, len(BINARY)), -3.0)
    unary[0, 0, UNARY.index("Cooked")] = 2.0
    binary[0, 0, 1, BINARY.index("OnTop")] = 4.0
    logits = flatten(unary, binary, n)
    keys = atom_keys(names)
    assert logits.shape == (1, len(keys)) == (1, n * len(UNARY) + n * (n - 1) * len(BINARY))
    truth, conf = truth_and_confidence(logits)
    assert sorted(k for k, t in zip(keys, truth[0]) if t) == ["Cooked(food)", "OnTop(food,bowl)"]
    assert 0.5 < conf[0] < 1.0
    assert GoalMask.build(parse_goal("Cooked(food) & OnTop(food, bowl)", names), names)(truth[0])
    assert not GoalMask.build(parse_goal("Cooked(food) & !OnTop(food, bowl)", names), names)(truth[0])
    assert state_key(truth[0]) != state_key(~truth[0])
    _, sure = truth_and_confidence(logits * 10)
    assert sure[0] > conf[0]


# ------------------------------------------------------------------------------ invariants
def _truth(names, atoms):
    keys = atom_keys(names)
    t = np.zeros(len(keys), dtype=bool)
    t[[keys.index(a) for a in atoms]] = True
    return t


@pytest.mark.parametrize("atoms, broken", [
    (["OnTop(A,sink)", "Inside(A,sink)", "OnTop(B,counter)", "OnTop(sink,counter)"], []),
    (["InHand(bowl)", "Inside(A,bowl)", "OnTop(B,A)", "OnTop(B,counter)"], []),       # a held bowl may hold food
    (["InHand(A)", "InHand(B)"], ["one_held"]),
    (["InHand(A)", "OnTop(A,sink)"], ["held_rests"]),
    (["InHand(A)", "Inside(A,bowl)"], ["held_rests"]),
    (["OnTop(A,B)", "OnTop(B,A)"], ["mutual"]),
    (["Inside(A,bowl)", "Inside(bowl,A)"], ["mutual"]),
    (["OnTop(A,B)", "OnTop(A,sink)", "OnTop(A,counter)"], ["supports"]),
    (["OnTop(A,sink)", "Inside(A,bowl)", "OnTop(A,counter)", "InHand(A)"], ["held_rests", "supports"]),
])
def test_invariants_name_each_impossible_state(atoms, broken):
    from gentp_cli.plan.invariants import Invariants
    names = ["A", "B", "bowl", "sink", "counter"]
    inv = Invariants.build(len(names))
    t = _truth(names, atoms)
    assert inv.explain(t) == broken
    assert inv.ok(np.stack([t, np.zeros_like(t)])).tolist() == [not broken, True]


# --------------------------------------------------------------------- the grounded sampler
@pytest.fixture(scope="module")
def untrained():
    from gentp_cli.models.representation import Representation
    from gentp_cli.models.transition import GroundedTransition
    from gentp_cli.train.config import ModelConfig, TransitionConfig
    torch.manual_seed(0)
    return GroundedTransition(Representation(ModelConfig()), TransitionConfig()).eval()


def test_grounded_sampler_one_pixel_per_state_and_pixelwise_keeps_all(untrained):
    torch.manual_seed(1)
    x = torch.randn(1, 16, untrained.rep.dim)
    x[:, 4:] = 0
    skills = ("pick", "place")
    pruned = GroundedSampler(untrained, 4, skills, SamplerConfig(max_pixels=8, threshold=0.0))
    cands = pruned.expand(x)
    assert pruned.evaluations == 2 * 4 * 8
    seen = {(c.skill, c.target, c.key) for c in cands}
    assert len(seen) == len(cands)                                # one pixel per (skill, target, state)
    assert all(0 <= c.param[0] < 128 and 0 <= c.param[1] < 128 and c.state.shape[:2] == (1, 4) for c in cands)
    full = GroundedSampler(untrained, 4, skills, SamplerConfig(max_pixels=8, threshold=0.0, pixelwise=True))
    assert len(full.expand(x)) == full.evaluations >= pruned.evaluations
    # the batched pass equals the model's own per-(skill, target) transition_all_pixels
    c = cands[0]
    xn, pix = untrained.transition_all_pixels(x, skills.index(c.skill), c.target, threshold=0.0)
    row = [i for i, p in enumerate(pix.tolist()) if tuple(p) == c.param][0]
    assert torch.allclose(xn[row:row + 1, :4], c.state, atol=1e-4)


def test_goal_states_of_a_skill_and_target_become_one_candidate_at_their_central_pixel(untrained):
    from gentp_cli.plan.symbolic import GoalMask
    torch.manual_seed(1)
    x = torch.randn(1, 16, untrained.rep.dim)
    x[:, 4:] = 0
    cfg = SamplerConfig(max_pixels=32 * 32, threshold=0.0)                     # every cell, no stride
    rows = GroundedSampler(untrained, 4, ("pick", "place"), SamplerConfig(threshold=0.0, pixelwise=True)).expand(x)
    first = rows[0].symbols
    k = int(np.flatnonzero(first)[0]) if first.any() else 0
    goal = GoalMask(np.array([k]), np.array([bool(first[k])]))                  # an atom of one row's state
    reach = [c for c in rows if bool(c.symbols[k]) == bool(first[k])]
    plain = GroundedSampler(untrained, 4, ("pick", "place"), cfg)
    aimed = GroundedSampler(untrained, 4, ("pick", "place"), cfg)
    aimed.require_goal(goal)
    p, a = plain.expand(x), aimed.expand(x)
    goal_of = lambda cs: [c for c in cs if bool(c.symbols[k]) == bool(first[k])]   # noqa: E731
    groups = {(c.skill, c.target) for c in reach}
    assert len(goal_of(a)) == len(groups) < len(goal_of(p))         # one goal candidate per (skill, target)
    for c in goal_of(a):                                            # at the pixel nearest their mean
        pix = np.array([r.param for r in reach if (r.skill, r.target) == (c.skill, c.target)], dtype=float)
        d = ((pix - pix.mean(axis=0)) ** 2).sum(axis=1)
        assert ((np.array(c.param) - pix.mean(axis=0)) ** 2).sum() == pytest.approx(d.min())
    other = lambda cs: sorted((c.skill, c.target, c.param) for c in cs if bool(c.symbols[k]) != bool(first[k]))  # noqa: E731
    assert other(a) == other(p)                                     # the other states are as before


def test_fixture_atoms_are_held_at_their_observed_values(untrained):
    names = ["A", "B", "sink", "counter"]                         # 2 roles, 2 fixtures
    static = fixture_atoms(names, 2)
    keys = atom_keys(names)
    held = {k for k, s in zip(keys, static) if s}
    assert "OnTop(sink,counter)" in held and "Cooked(sink)" in held
    assert not held & {"OnTop(A,sink)", "OnTop(sink,A)", "InHand(A)", "Inside(B,counter)"}
    torch.manual_seed(2)
    x = torch.randn(1, 16, untrained.rep.dim)
    x[:, 4:] = 0
    root = torch.full((len(keys),), -3.0)
    root[keys.index("OnTop(sink,counter)")] = 5.0
    free = GroundedSampler(untrained, 4, ("pick",), SamplerConfig(max_pixels=8, threshold=0.0))
    fixed = GroundedSampler(untrained, 4, ("pick",), SamplerConfig(max_pixels=8, threshold=0.0))
    fixed.hold_static(torch.from_numpy(static), root)
    a, b = free.expand(x), fixed.expand(x)
    truth = np.stack([c.symbols for c in b])
    assert truth[:, static].sum(0).tolist() == [len(b) * (k == "OnTop(sink,counter)") for k, s in zip(keys, static) if s]
    assert len({c.key for c in b}) <= len({c.key for c in a})       # fewer distinct states, never more
    sa = {(c.skill, c.target, c.param): c.symbols for c in a}
    same = [(c, sa[(c.skill, c.target, c.param)]) for c in b if (c.skill, c.target, c.param) in sa]
    assert same and all(np.array_equal(c.symbols[~static], t[~static]) for c, t in same)   # the rest untouched


def test_held_static_decoding_runs_the_heads_where_an_atom_is_free_and_matches_the_full_decoding(untrained):
    names = ["A", "B", "C", "sink", "counter", "stove"]            # 3 roles, 3 fixtures
    static = torch.from_numpy(fixture_atoms(names, 3))
    torch.manual_seed(3)
    x = torch.randn(5, len(names), untrained.rep.dim)
    root = torch.randn(len(atom_keys(names)))
    s = GroundedSampler(untrained, len(names), ("pick",), SamplerConfig())
    full = flatten(*untrained.decode_symbols(x), len(names))
    s.hold_static(static, root)
    slots, _, left, right, _ = s._free
    assert slots.tolist() == [0, 1, 2]                              # unary heads on the roles only
    assert len(left) == 6 * 5 - 3 * 2                               # off-diagonal pairs minus fixture-fixture
    held = s.logits(x)
    assert torch.allclose(held[:, ~static], full[:, ~static], atol=1e-5)
    assert torch.equal(held[:, static], root[static].expand(5, -1))


@pytest.mark.parametrize("given, kept", [
    ({"InHand(A)": 3, "OnTop(A,sink)": 1}, ["InHand(A)"]),                     # holding is likelier
    ({"InHand(A)": 1, "OnTop(A,sink)": 3}, ["OnTop(A,sink)"]),                 # resting is likelier
    ({"InHand(A)": 2, "InHand(B)": 4}, ["InHand(B)"]),
    ({"OnTop(A,counter)": 2, "OnTop(A,sink)": 4}, ["OnTop(A,sink)"]),          # one fixture
    ({"OnTop(A,counter)": 2, "OnTop(A,B)": 4}, ["OnTop(A,B)", "OnTop(A,counter)"]),
    ({"OnTop(A,B)": 2, "OnTop(B,A)": 1}, ["OnTop(A,B)"]),
    ({"OnTop(A,B)": 3, "OnTop(A,bowl)": 2, "Inside(A,bowl)": 5, "OnTop(A,sink)": 1}, ["Inside(A,bowl)", "OnTop(A,B)",
                                                                                 "OnTop(A,bowl)"]),
    ({"OnTop(A,sink)": 2, "Inside(A,sink)": 3, "OnTop(B,counter)": 1}, ["Inside(A,sink)", "OnTop(A,sink)",
                                                                         "OnTop(B,counter)"]),
])
def test_projection_keeps_the_most_likely_possible_state(given, kept):
    from gentp_cli.plan.invariants import Invariants
    names = ["A", "B", "bowl", "sink", "counter"]
    keys = atom_keys(names)
    logits = np.full((1, len(keys)), -4.0)
    for k, v in given.items():
        logits[0, keys.index(k)] = v
    truth, conf = Invariants.build(len(names), 3).project(logits)
    assert sorted(k for k, t in zip(keys, truth[0]) if t) == sorted(kept)
    _, raw = truth_and_confidence(torch.from_numpy(logits))
    assert conf[0] == pytest.approx(raw[0]) if len(kept) == len(given) else conf[0] < raw[0]


def test_required_invariants_decode_only_possible_states(untrained):
    from gentp_cli.plan.invariants import Invariants
    torch.manual_seed(3)
    x = torch.randn(1, 16, untrained.rep.dim)
    x[:, 5:] = 0
    inv = Invariants.build(5, 3)
    every = SamplerConfig(max_pixels=16, threshold=0.0, pixelwise=True)
    free, strict = GroundedSampler(untrained, 5, ("pick", "place"), every), GroundedSampler(untrained, 5, ("pick", "place"), every)
    strict.require(inv)
    a, b = free.expand(x), strict.expand(x)
    assert len(a) == len(b) and all(inv.ok(c.symbols[None])[0] for c in b)
    possible = [inv.ok(c.symbols[None])[0] for c in a]
    assert 0 < strict.repaired == possible.count(False)         # an untrained model predicts impossible states
    for c, d, ok in zip(a, b, possible):
        assert (c.skill, c.target, c.param) == (d.skill, d.target, d.param)
        if ok:
            assert c.key == d.key and d.confidence == pytest.approx(c.confidence)
        else:
            assert c.key != d.key and d.confidence < c.confidence


def _random_node(model, seed: int, n: int = 4) -> torch.Tensor:
    """A seeded random state (1, 16, D) with n valid slots (the rest zero)."""
    torch.manual_seed(seed)
    x = torch.randn(1, 16, model.rep.dim)
    x[:, n:] = 0
    return x


def test_preconditions_skip_what_the_data_never_saw_succeed():
    from gentp_cli.plan.preconditions import Preconditions, hand_cell
    held = np.array([False, True, False])
    assert [hand_cell(held, t) for t in range(3)] == [2, 1, 2] and hand_cell(np.zeros(3, bool), 1) == 0
    counts = np.zeros((3, 3, 2, 2), dtype=np.int64)             # (skill, hand cell, kind, [successes, attempts])
    counts[0, :, 0] = [[525, 669], [0, 3], [0, 153]]             # pick an object: never with something else held
    counts[0, :, 1] = [[0, 838], [0, 0], [0, 275]]               # pick a fixture: never
    counts[1, :, 0] = [[0, 506], [8, 27], [173, 213]]            # place: never with an empty hand
    counts[1, :, 1] = [[0, 716], [0, 0], [231, 433]]
    counts[2, :, 0] = [[1, 1000], [0, 0], [0, 544]]              # pour: 0.1 % is "never"
    pre = Preconditions(counts)
    assert pre.possible()[0].tolist() == [[True, False], [True, True], [False, False]]
    assert pre.possible()[2].tolist() == [[False, True], [True, True], [False, True]]   # unvisited cells stay open
    fixture = np.array([False, False, True])
    assert pre.allowed(held, fixture).tolist() == [False, True, False, True, True, True, False, True, True]
    assert pre.allowed(np.zeros(3, bool), fixture).tolist() == [True, True, False] + [False] * 5 + [True]


def _picks_fail_holding_another() -> np.ndarray:
    """Precondition counts (skill, hand cell, kind, [successes, attempts]): every (skill, hand) works
    half the time, but a pick never succeeds while another name is held."""
    counts = np.zeros((3, 3, 2, 2), dtype=np.int64)
    counts[..., 1] = 100
    counts[..., 0] = 50
    counts[0, 2] = [0, 100]
    return counts


def test_sampler_with_preconditions_evaluates_only_allowed_pairs(untrained):
    from gentp_cli.plan.preconditions import Preconditions
    names = ["A", "B", "sink", "counter"]
    keys = atom_keys(names)
    x = _random_node(untrained, 4)
    counts = _picks_fail_holding_another()
    counts[2] = [0, 100]                                         # pour never works (and is not asked)
    root = torch.full((len(keys),), -5.0)
    root[keys.index("InHand(B)")] = 5.0                          # every node predicts B held
    held = torch.tensor([k.startswith("InHand") for k in keys])
    cfg = SamplerConfig(max_pixels=8, threshold=0.0)
    s = GroundedSampler(untrained, 4, ("place", "pick"), cfg)       # not in SKILLS order
    s.hold_static(held, root)
    s.require_preconditions(Preconditions(counts), np.array([False, False, True, True]))
    cands = s.expand(x)
    assert {c.target for c in cands if c.skill == "pick"} == {1}      # only B itself may be picked
    assert {c.target for c in cands if c.skill == "place"} == {0, 1, 2, 3}
    assert s.evaluations == 5 * 8


def test_observed_cells_prefer_cells_wholly_inside_the_mask():
    mask = np.zeros((128, 128), dtype=bool)
    mask[10:20, 40:47] = True                                     # rows 10..19, cols 40..46
    cells = observed_cells(mask, 32).tolist()
    assert cells and all(mask[4 * (c // 32):4 * (c // 32) + 4, 4 * (c % 32):4 * (c % 32) + 4].all() for c in cells)
    thin = np.zeros((128, 128), dtype=bool)
    thin[50, 60:70] = True                                        # no cell even half covered
    assert observed_cells(thin, 32) is not None and observed_cells(np.zeros_like(thin), 32) is None


def _four_name_frame(a_rows: slice, a_cols: slice):
    """Names A, B (roles), sink, counter (fixtures), their observed masks (A's at ``a_rows``,
    ``a_cols``) and a frame holding them with depth everywhere."""
    from types import SimpleNamespace
    names = ["A", "B", "sink", "counter"]                         # 2 roles, 2 fixtures
    masks = {nm: np.zeros((128, 128), dtype=bool) for nm in names}
    masks["A"][a_rows, a_cols] = True
    masks["B"][100:108, 8:16] = True
    masks["sink"][8:24, 100:120] = True
    masks["counter"][60:90, 40:90] = True
    return names, masks, SimpleNamespace(masks=masks, depth=np.ones((128, 128), np.float32))


def test_observed_masks_give_the_root_cells_and_the_fixture_cells_at_every_depth(untrained):
    names, masks, frame = _four_name_frame(slice(8, 16), slice(8, 16))
    root = _random_node(untrained, 3)
    s = GroundedSampler(untrained, 4, ("pick",), SamplerConfig(max_pixels=64, threshold=0.0, pixelwise=True))
    s.observe(root, frame, names, n_roles=2)

    def pixels(x):
        out = {}
        for c in s.expand(x):
            out.setdefault(names[c.target], set()).add(c.param)
        return out

    at_root = pixels(root)
    for nm in names:
        assert at_root[nm] and all(masks[nm][r, c] for r, c in at_root[nm]), nm
    deeper = pixels(root.clone())                                 # another node: roles from f_seg
    assert all(masks["sink"][r, c] for r, c in deeper["sink"]) and all(masks["counter"][r, c] for r, c in deeper["counter"])
    assert not all(masks["A"][r, c] for r, c in deeper["A"])      # the untrained f_seg is not A's mask


def test_a_model_without_f_seg_gets_no_observed_masks_its_candidates_stay_the_whole_map():
    """Ours w.o. seg: the observed masks would hand it the segmentation the ablation removes, so
    observe() leaves its candidates as the paper's, every cell of the map, at the root and for fixtures."""
    from gentp_cli.models.representation import Representation
    from gentp_cli.models.transition import GroundedTransition
    from gentp_cli.train.config import ModelConfig, TransitionConfig
    torch.manual_seed(0)
    no_seg = GroundedTransition(Representation(ModelConfig(seg=False)), TransitionConfig()).eval()
    names, masks, frame = _four_name_frame(slice(8, 16), slice(8, 16))
    root = _random_node(no_seg, 3)
    s = GroundedSampler(no_seg, 4, ("pick",), SamplerConfig(max_pixels=4096, threshold=0.0, pixelwise=True))
    s.observe(root, frame, names, n_roles=2)
    per_target: dict[str, set] = {}
    for c in s.expand(root):
        per_target.setdefault(names[c.target], set()).add(tuple(c.param))
    assert set(per_target) == set(names)
    assert all(len(p) == no_seg.cfg.map_size ** 2 for p in per_target.values())   # every cell, on the mask or not


def test_the_root_leaves_out_a_failed_pairs_pixels_near_where_it_failed(untrained):
    """avoid_at_root: at the root node only, a (skill, target)'s candidates within the radius of its
    failed pixel go (other pairs and other nodes keep theirs); when all would go, all stay."""
    root = _random_node(untrained, 4)
    cfg = SamplerConfig(max_pixels=1024, threshold=0.0, pixelwise=True)

    def params(radius=None, node=None):
        s = GroundedSampler(untrained, 4, ("pick", "place"), cfg)
        if radius is not None:
            s.avoid_at_root(root, [("pick", 1, (64, 64))], radius)
        out = {}
        for c in s.expand(root if node is None else node):
            out.setdefault((c.skill, c.target), set()).add(tuple(c.param))
        return out

    base, avoided = params(), params(10.0)
    near = {p for p in base[("pick", 1)] if np.hypot(p[0] - 64, p[1] - 64) <= 10.0}
    assert near and avoided[("pick", 1)] == base[("pick", 1)] - near
    assert all(avoided[k] == base[k] for k in base if k != ("pick", 1))
    assert params(10.0, root.clone()) == params(node=root.clone())           # not the root: unchanged
    assert params(1000.0) == base                                             # all would go: all stay


def test_a_retry_on_a_small_object_falls_back_to_the_cells_half_inside_its_mask(untrained):
    """Observed masks: when the failed cell was the target's only cell wholly inside its mask, the
    retry's candidates are its cells at least half inside, less the failed one."""
    names, _, frame = _four_name_frame(slice(8, 12), slice(8, 14))   # A: cell (2, 2) whole, (2, 3) half
    root = _random_node(untrained, 3)

    def picks_of_a(avoid):
        s = GroundedSampler(untrained, 4, ("pick",), SamplerConfig(max_pixels=64, threshold=0.0, pixelwise=True))
        s.observe(root, frame, names, n_roles=2)
        if avoid:
            s.avoid_at_root(root, [("pick", 0, (10, 10))], 3.0)
        return {c.param for c in s.expand(root) if c.target == 0}

    assert picks_of_a(False) == {(10, 10)} and picks_of_a(True) == {(10, 14)}


def backproject_all(frame, mask: np.ndarray) -> np.ndarray:
    """The world points (P, 3) of a mask's pixels, in np.argwhere order."""
    from gentp_cli.sim.camera import backproject
    rc = np.argwhere(mask)
    return backproject(rc, frame.depth[rc[:, 0], rc[:, 1]], frame.K, frame.extrinsic).astype(np.float32)


def test_daf_roots_leave_out_a_failed_pairs_sampled_points_near_where_it_failed():
    from types import SimpleNamespace
    from gentp_cli.models.daf import DAFModel
    from gentp_cli.models.representation import Representation
    from gentp_cli.plan.sampler import DAFSampler
    from gentp_cli.train.config import ModelConfig, TransitionConfig
    torch.manual_seed(0)
    model = DAFModel(Representation(ModelConfig()), TransitionConfig()).eval()
    names = ["A", "B", "sink", "counter"]
    masks = {nm: np.zeros((128, 128), dtype=bool) for nm in names}
    for i, nm in enumerate(names):
        masks[nm][10 + 25 * i:30 + 25 * i, 20:60] = True
    frame = SimpleNamespace(masks=masks, depth=np.ones((128, 128), np.float32),
                            K=np.array([[100.0, 0, 64], [0, 100.0, 64], [0, 0, 1]]), extrinsic=np.eye(4)[:3])
    root = _random_node(model, 1)
    cfg = SamplerConfig(max_pixels=400, pixelwise=True)

    def points(avoid: bool) -> dict[str, set]:
        s = DAFSampler(model, 4, ("pick",), cfg, frame, names, seed=0)
        if avoid:
            s.avoid_at_root(root, [("pick", 0, (20, 40))], 6.0)
        out = {nm: set() for nm in names}
        for c in s.expand(root):
            out[names[c.target]].add(tuple(np.round(np.asarray(c.param, dtype=np.float64), 6)))
        return out

    base, avoided = points(False), points(True)
    gone = {tuple(np.round(np.asarray(p, dtype=np.float64), 6)) for p, (r, c) in zip(
        backproject_all(frame, masks["A"]), np.argwhere(masks["A"])) if np.hypot(r - 20, c - 40) <= 6.0}
    assert len(base["A"]) == masks["A"].sum() and gone and avoided["A"] == base["A"] - gone
    assert all(avoided[nm] == base[nm] for nm in names[1:])


def test_an_object_predicted_where_it_was_observed_snaps_to_its_observed_cells(untrained):
    from types import SimpleNamespace
    names = ["A", "sink"]
    masks = {"A": np.zeros((128, 128), dtype=bool), "sink": np.zeros((128, 128), dtype=bool)}
    masks["A"][40:48, 40:48] = True                               # map cells rows/cols 10..11
    masks["sink"][80:100, 80:100] = True
    frame = SimpleNamespace(masks=masks, depth=np.ones((128, 128), np.float32))
    s = GroundedSampler(untrained, 2, ("pick",), SamplerConfig(threshold=0.5))
    s.observe(torch.zeros(1, 16, untrained.rep.dim), frame, names, n_roles=1)
    seen = sorted(s.seen_cells[0].tolist())

    def predicted_at(row: int) -> torch.Tensor:
        p = torch.zeros(2, 32 * 32)
        p[0, [row * 32 + 10, row * 32 + 11, (row + 1) * 32 + 10, (row + 1) * 32 + 11]] = 1.0
        p[1, 0] = 1.0
        return p

    assert sorted(s._cells([0, 1], predicted_at(11), at_root=False)[0].tolist()) == seen      # one cell off: unmoved
    moved = s._cells([0, 1], predicted_at(20), at_root=False)[0].tolist()
    assert sorted(moved) == [20 * 32 + 10, 20 * 32 + 11, 21 * 32 + 10, 21 * 32 + 11]   # moved: f_seg's cells
    assert sorted(s._cells([0, 1], predicted_at(20), at_root=False)[1].tolist()) == sorted(s.seen_cells[1].tolist())


def test_occlusion_leaves_out_the_cells_of_an_unmoved_object_that_a_moved_one_now_covers(untrained):
    from types import SimpleNamespace
    names = ["A", "B", "sink"]
    masks = {nm: np.zeros((128, 128), dtype=bool) for nm in names}
    masks["A"][40:48, 40:56] = True                               # map cells rows 10-11, cols 10-13
    masks["B"][100:108, 40:48] = True                             # rows 25-26, cols 10-11
    masks["sink"][20:60, 20:80] = True
    frame = SimpleNamespace(masks=masks, depth=np.ones((128, 128), np.float32))
    cells = lambda rows, cols: [r * 32 + c for r in rows for c in cols]   # noqa: E731

    def sampler(occlusion: bool) -> GroundedSampler:
        s = GroundedSampler(untrained, 3, ("pick",), SamplerConfig(threshold=0.5, occlusion=occlusion))
        s.observe(torch.zeros(1, 16, untrained.rep.dim), frame, names, n_roles=2)
        return s

    def predicted(b_cols) -> torch.Tensor:                        # A where it was; B moved onto A's cols
        p = torch.zeros(3, 32 * 32)
        p[0, cells((10, 11), range(10, 14))] = 1.0
        p[1, cells((10, 11), b_cols)] = 1.0
        p[2, cells(range(5, 15), range(5, 20))] = 1.0
        return p

    on, off = sampler(True), sampler(False)
    assert sorted(on.seen_cells[0].tolist()) == cells((10, 11), range(10, 14))
    assert sorted(on._cells([0], predicted((10, 11)), False)[0].tolist()) == cells((10, 11), (12, 13))
    assert sorted(off._cells([0], predicted((10, 11)), False)[0].tolist()) == cells((10, 11), range(10, 14))
    covered = on._cells([0], predicted(range(10, 14)), False)[0].tolist()     # all covered: all kept
    assert sorted(covered) == cells((10, 11), range(10, 14))
    held = on._cells([0], predicted((10, 11)), False, held=np.array([False, True, False]))[0].tolist()
    assert sorted(held) == cells((10, 11), range(10, 14))                     # a held B covers nothing
    assert sorted(on._cells([0], predicted((10, 11)), True)[0].tolist()) == cells((10, 11), range(10, 14))
    torch.manual_seed(5)
    x = torch.randn(1, 16, untrained.rep.dim)
    x[:, 3:] = 0
    assert {c.target for c in on.expand(x)} == {0, 1, 2}          # the batched path: masks of every object


# ------------------------------------------------------------------------------- the CLI
def _cli():
    from gentp_cli.cli import main
    from gentp_cli.cli_plan import register
    register(main)
    return main


def _write_untrained(folder: Path, model, method="ours", **over) -> Path:
    from gentp_cli.train.checkpoint import CONFIG, MODEL, save_model, vocabulary
    folder.mkdir(parents=True, exist_ok=True)
    save_model(folder / MODEL, model)
    cfg = {"kind": "transition", "method": method, "model": model.rep.cfg.to_dict(), "train": model.cfg.to_dict(),
           "vocabulary": vocabulary(), "data": {"root": "none"}}
    cfg.update(over)
    (folder / CONFIG).write_text(json.dumps(cfg))
    return folder


@pytest.mark.parametrize("goal, fragment", [
    ("Burnt(A)", "valid predicates"), ("OnTop(A)", "takes 2 arguments"), ("InHand(food)", "valid names"),
    ("InHand(A) & !InHand(A)", "contradictory"), ("  ", "goal is empty")])
def test_bad_goals_are_one_line_exit_2(goal, fragment, tmp_path):
    r = CliRunner().invoke(_cli(), ["plan", "--task", "rearrangement", "--goal", goal, "--model", str(tmp_path)])
    assert r.exit_code == 2 and fragment in r.output and len(r.output.strip().splitlines()) == 1
    assert "Traceback" not in r.output


def test_foreign_checkpoints_are_one_line_exit_2(untrained, tmp_path):
    bad = _write_untrained(tmp_path / "voc", untrained, vocabulary={"unary": ["Hot"], "binary": [], "skills": []})
    r = CliRunner().invoke(_cli(), ["plan", "--task", "rearrangement", "--goal", "InHand(A)", "--model", str(bad)])
    assert r.exit_code == 2 and "predicates" in r.output and len(r.output.strip().splitlines()) == 1
    rep = _write_untrained(tmp_path / "rep", untrained, kind="representation")
    r = CliRunner().invoke(_cli(), ["plan", "--task", "rearrangement", "--goal", "InHand(A)", "--model", str(rep)])
    assert r.exit_code == 2 and "transition checkpoint" in r.output


def test_plan_execute_end_to_end(untrained, tmp_path, built_assets):
    """Also: a model of data rendered with --held-tilt executes with that tilt and says so."""
    ckpt = _write_untrained(tmp_path / "ours", untrained, data={"root": "none", "held_tilt": 1.2})
    out = tmp_path / "plan"
    r = CliRunner().invoke(_cli(), ["plan", "--task", "rearrangement", "--goal", "InHand(A)", "--model", str(ckpt),
                                    "--max-depth", "1", "--execute", "--out", str(out), "--max-pixels", "4",
                                    "--no-narrow"])
    assert r.exit_code == 0, r.output
    rep = json.loads((out / "plan.json").read_text())
    assert rep["nodes_expanded"] == 1 and rep["model_evaluations"] > 0 and rep["held_tilt"] == 1.2
    assert rep["config"]["narrow"] is False and rep["config"]["merge"] is True
    from gentp_cli.sim.code_digest import sim_digest
    from gentp_cli.train.checkpoint import model_digest
    assert rep["model_sha256"] == model_digest(ckpt) and rep["sim_sha256"] == sim_digest() and rep["spec_sha256"]
    assert ("no plan found" in r.output) or ("execution" in rep and "goal" in r.output)


def test_a_regrounded_pick_aims_at_where_the_target_is_now(untrained, envs):
    """A pick planned on one scene, executed in another where A lies elsewhere: the planned pixel
    misses A, the regrounded one is on A's mask of now (the observed cells of the frame of now); a
    planned pixel that is still on A is kept."""
    from gentp_cli.plan.planner import LoadedModel
    from gentp_cli.plan.reground import reground_pixel
    env = envs.get("rearrangement")
    names = list(env.task.names)

    def a_pixel(seed):
        env.reset(seed=seed)
        f = env.observe()
        rc = np.argwhere(f.masks["A"] & (f.depth > 0))
        return f, [int(v) for v in rc[len(rc) // 2]]

    _, stale = a_pixel(0)
    frame = next(f for f in (a_pixel(s)[0] for s in range(1, 20)) if not f.masks["A"][tuple(stale)])
    lm = LoadedModel(untrained, "ours", {}, Path("untrained"))
    row = {"skill": "pick", "target": "A", "pixel": stale, "predicted": ["InHand(A)"]}
    pixel = reground_pixel(lm, frame, names, row, SamplerConfig(max_pixels=8), 0, len(env.task.roles))
    assert pixel is not None and pixel != stale
    r, c = pixel
    assert frame.masks["A"][max(r - 1, 0):r + 2, max(c - 1, 0):c + 2].any()   # a map cell of A's mask
    on_a = [int(v) for v in np.argwhere(frame.masks["A"] & (frame.depth > 0))[0]]
    assert reground_pixel(lm, frame, names, {**row, "pixel": on_a}, SamplerConfig(max_pixels=8), 0,
                          len(env.task.roles)) is None                       # still on A: kept


def test_execute_steps_reports_ground_truth(envs):
    from gentp_cli.plan.execute import execute_steps
    env = envs.get("rearrangement")
    env.reset(seed=0)
    frame = env.observe()
    rc = np.argwhere(frame.masks["A"] & (frame.depth > 0))
    pixel = [int(v) for v in rc[len(rc) // 2]]
    goal = parse_goal("InHand(A)", env.task.names)
    ex = execute_steps(env, [{"step": 1, "skill": "pick", "target": "A", "pixel": pixel}], goal)
    assert ex["steps"][0]["hit"] == "A"
    assert ex["success"] == ex["steps"][0]["success"] == ("InHand(A)" in ex["final_true_atoms"])


def test_a_trial_counts_as_this_evals_only_with_its_search_settings():
    """A trial from before a setting existed ran with that setting's old value (off); a trial run
    with --reground (or --retries) is not a trial of an eval without it, and the other way round."""
    from dataclasses import asdict
    from gentp_cli.plan.evaluate import ADDED_SAMPLER_SETTINGS, EvalConfig, same_settings, search_settings
    plain = search_settings(EvalConfig("cooking", ()))
    old = {k: v for k, v in plain.items() if k not in ("reground", "partial", "narrow", "retries")}
    old["sampler"] = {k: v for k, v in asdict(SamplerConfig()).items() if k not in ADDED_SAMPLER_SETTINGS}
    assert same_settings(old, {**plain, "sampler": {**plain["sampler"], **ADDED_SAMPLER_SETTINGS}})
    # and settings asked for by an older version (a chain started before the field) match a new trial
    assert same_settings({**plain, "sampler": {**plain["sampler"], **ADDED_SAMPLER_SETTINGS}}, old)
    rg = search_settings(EvalConfig("cooking", (), reground=True))
    assert same_settings({**plain}, plain) and not same_settings({**rg}, plain) and not same_settings({**plain}, rg)
    rt = search_settings(EvalConfig("cooking", (), retries=1))
    assert rt["retries"] == 1 and not same_settings(rt, plain) and not same_settings(old, rt)


def test_eval_jobs_go_episode_by_episode_so_a_partial_run_covers_every_cell(monkeypatch):
    """Two models x two object sets x two episodes: episode 5 of every cell comes before any episode 6,
    every job names all of JOB_FIELDS, and no id repeats."""
    from gentp_cli.plan import evaluate
    monkeypatch.setattr(evaluate, "_model_fields", lambda m, cfg, n: {
        "preset": "debug", "model": str(m), "model_sha256": "x", "method": m.name, "train_seed": 0, "per_layout": 0})
    cfg = evaluate.EvalConfig("cooking", (Path("/m/ours"), Path("/m/daf")), objects=("seen", "unseen1"), trials=2, seed=5)
    jobs = evaluate.trial_jobs(cfg, "Cooked(food)")
    order = [(j["episode"], j["objects"], j["method"]) for j in jobs]
    assert order == [(5, "seen", "ours"), (5, "seen", "daf"), (5, "unseen1", "ours"), (5, "unseen1", "daf"),
                     (6, "seen", "ours"), (6, "seen", "daf"), (6, "unseen1", "ours"), (6, "unseen1", "daf")]
    assert len({j["id"] for j in jobs}) == 8 and all(set(evaluate.JOB_FIELDS) <= set(j) for j in jobs)
    assert jobs[0]["id"] == evaluate.trial_id("ours", Path("/m/ours"), "seen", 5)


def test_eval_summary_is_mean_and_std_over_training_seeds(tmp_path):
    from gentp_cli.plan.evaluate import read_trials, summarize
    rows = [{"preset": "small", "task": "cooking", "method": "ours", "objects": "seen", "train_seed": s,
             "success": ok} for s, ok in [(0, True), (0, True), (1, True), (1, False)]]
    path = tmp_path / "trials.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows) + '{"torn": ')
    got = summarize(read_trials(path))["small.cooking.ours.seen"]
    assert got["mean"] == pytest.approx(0.75) and got["std"] == pytest.approx(0.25) and got["trials"] == 4


def test_eval_summary_names_model_folders_pooled_into_one_seed():
    from gentp_cli.plan.evaluate import summarize
    rows = [{"task": "rearrangement", "method": "ours", "objects": "seen", "train_seed": 0, "model": m,
             "success": ok} for m, ok in [("runs/a", True), ("runs/b", False), ("runs/a", True)]]
    rows.append({"task": "rearrangement", "method": "ours", "objects": "seen", "train_seed": 1, "model": "runs/c",
                 "success": True})
    got = summarize(rows)["unknown.rearrangement.ours.seen"]
    assert got["pooled"] == {"0": ["runs/a", "runs/b"]} and got["seeds"] == 2
    assert "pooled" not in summarize(rows[:1] + rows[2:])["unknown.rearrangement.ours.seen"]


def test_an_atom_a_step_changes_in_at_most_1_percent_of_its_tries_is_not_its_effect():
    from gentp_cli.plan.effects import MIN_ATTEMPTS, Effects
    changed = np.zeros((1, 3, 2), dtype=np.int64)
    attempts = np.array([[823, 809, MIN_ATTEMPTS - 1]])
    changed[0, 0, 0], changed[0, 1, 0], changed[0, 1, 1] = 2, 110, 8        # 0.24%, 13.6%, 0.99%
    may = Effects(changed, attempts).may_change()                        # rows: (skill, target)
    assert may.tolist() == [[False, False], [True, False], [True, True]]  # the rarely tried: anything


def test_effects_keep_the_parent_value_of_atoms_the_data_never_saw_change(untrained):
    from gentp_cli.data.schema import SKILLS
    names = ["A", "B", "sink", "counter"]
    keys = atom_keys(names)
    x = _random_node(untrained, 5)
    cfg = SamplerConfig(max_pixels=8, threshold=0.0)
    free = GroundedSampler(untrained, 4, ("place", "pick"), cfg)
    free_cands = free.expand(x)
    may = np.zeros((len(SKILLS) * 4, len(keys)), dtype=bool)            # nothing may change ...
    a = keys.index("InHand(A)")
    may[SKILLS.index("pick") * 4 + 0, a] = True                        # ... but picking A may change InHand(A)
    s = GroundedSampler(untrained, 4, ("place", "pick"), cfg)           # not in SKILLS order
    s.require_effects(may)
    cands = s.expand(x)
    with torch.no_grad():
        root = s.decode(x)[0][0]
    others = np.arange(len(keys)) != a
    for c in cands:
        if c.skill == "pick" and c.target == 0:
            assert np.array_equal(c.symbols[others], root[others])
        else:
            assert np.array_equal(c.symbols, root)                      # the parent's state, unchanged
    assert len({c.key for c in cands}) <= 2 < len({c.key for c in free_cands})
    # a kept value carries down: a child of a kept node decodes as the root where nothing may change
    deeper = s.expand(next(c for c in cands if c.skill == "place").state)
    assert deeper and all(np.array_equal(d.symbols, root) for d in deeper if not (d.skill == "pick" and d.target == 0))


def test_frame_counts_only_atoms_of_names_neither_targeted_nor_held():
    from gentp_cli.plan.frame import PREDICATES, step_counts
    N, U, B = 4, len(UNARY), len(BINARY)
    unary, binary = np.zeros((2, N, U), dtype=np.int8), np.zeros((2, N, N, B), dtype=np.int8)
    binary[:, np.arange(N), np.arange(N)] = -1                        # the diagonal is no atom
    unary[:, 1, UNARY.index("InHand")] = 1                            # name 1 held, target 0: bystanders 2, 3
    unary[1, 2, UNARY.index("Cooked")] = 1                            # a bystander changes
    binary[1, 2, 3, BINARY.index("OnTop")] = 1                        # a bystander relation changes
    binary[1, 0, 2, BINARY.index("Inside")] = 1                       # the target's relation: not counted
    unary[1, 0, UNARY.index("Soaked")] = 1                            # the target's own atom: not counted
    changed, seen = step_counts(unary, binary, np.array([0]))
    want = dict.fromkeys(PREDICATES, 0)
    want.update(Cooked=1, OnTop=1)
    assert dict(zip(PREDICATES, changed[0].tolist())) == want
    assert seen[0].tolist() == [2] * U + [2] * B                      # 2 names, 2 ordered pairs of them
    # a second step, target 2, that releases name 1: held at its start, so 0 and 3 are its bystanders
    unary, binary = np.concatenate([unary, unary[1:]]), np.concatenate([binary, binary[1:]])
    unary[2, 1, UNARY.index("InHand")] = 0                            # not counted: held at the start
    binary[2, 0, 3, BINARY.index("OnTop")] = 1                        # counted
    changed, seen = step_counts(unary, binary, np.array([0, 2]))
    assert changed[1, PREDICATES.index("OnTop")] == 1 and changed[1].sum() == 1
    assert seen[1].tolist() == [2] * U + [2] * B


def test_frame_keeps_the_bystander_atoms_of_the_parent(untrained):
    from gentp_cli.data.schema import SKILLS
    from gentp_cli.plan.frame import PREDICATES
    from gentp_cli.plan.symbolic import atom_arguments, held_names_index
    names = ["A", "B", "sink", "counter"]
    args, _ = atom_arguments(4)
    x = _random_node(untrained, 5)
    cfg = SamplerConfig(max_pixels=8, threshold=0.0)
    free = GroundedSampler(untrained, 4, ("place", "pick"), cfg)
    s = GroundedSampler(untrained, 4, ("place", "pick"), cfg)
    hold = np.ones((len(SKILLS), len(PREDICATES)), dtype=bool)
    hold[SKILLS.index("place"), PREDICATES.index("Inside")] = False      # a place may move Inside of anything
    s.require_frame(hold)
    with torch.no_grad():
        root = s.decode(x)[0][0]
    held = root[held_names_index(4)]
    inside = np.array([k.startswith("Inside") for k in atom_keys(names)])

    def bystanders(c):
        touched = held.copy()
        touched[c.target] = True
        by = ~args[:, touched].any(axis=1)
        return by & ~inside if c.skill == "place" else by

    cands, free_cands = s.expand(x), free.expand(x)
    assert all(np.array_equal(c.symbols[bystanders(c)], root[bystanders(c)]) for c in cands)
    assert any(not np.array_equal(c.symbols[bystanders(c)], root[bystanders(c)]) for c in free_cands)
    deeper = s.expand(cands[0].state)                                  # the kept values carry down
    assert deeper and all(np.array_equal(d.symbols[bystanders(d) & bystanders(cands[0])],
                                         root[bystanders(d) & bystanders(cands[0])]) for d in deeper)


def test_target_frame_counts_the_targets_own_atoms_when_it_is_not_held():
    from gentp_cli.plan.frame import own_counts
    N, U = 3, len(UNARY)
    unary = np.zeros((3, N, U), dtype=np.int8)
    unary[1:, 0, UNARY.index("InHand")] = 1                           # step 0 picks name 0 ...
    unary[2, 1, UNARY.index("Soaked")] = 1                            # step 1 targets name 1 and soaks it
    unary[2, 0, UNARY.index("Cooked")] = 1                            # the held name 0 cooks: not its target
    changed, seen = own_counts(unary, np.array([0, 1]))
    assert changed.tolist() == [[0, 0, 1], [0, 1, 0]] and seen.tolist() == [[1] * U, [1] * U]
    unary[1, 1, UNARY.index("InHand")] = 1                            # a target held at the step's start
    changed, seen = own_counts(unary, np.array([0, 1]))
    assert seen[1].tolist() == [0] * U and changed[1].sum() == 0


def test_target_frame_keeps_the_picked_targets_own_atoms_of_the_parent(untrained):
    from gentp_cli.data.schema import SKILLS
    from gentp_cli.plan.frame import PREDICATES
    from gentp_cli.plan.symbolic import atom_arguments, held_names_index
    args, pred = atom_arguments(4)
    x = _random_node(untrained, 5)
    cfg = SamplerConfig(max_pixels=8, threshold=0.0)
    hold = np.zeros((len(SKILLS), len(PREDICATES)), dtype=bool)        # no bystander kept
    own = np.zeros((len(SKILLS), len(UNARY)), dtype=bool)
    own[SKILLS.index("pick"), UNARY.index("Cooked")] = True            # a pick never cooks its target
    s, free = (GroundedSampler(untrained, 4, ("place", "pick"), cfg) for _ in range(2))
    s.require_frame(hold, own)
    free.require_frame(hold)
    with torch.no_grad():
        root = s.decode(x)[0][0]
    held = root[held_names_index(4)]

    def cooked_of_target(c) -> np.ndarray:
        return args[:, c.target] & (pred == UNARY.index("Cooked"))

    picks = [c for c in s.expand(x) if c.skill == "pick" and not held[c.target]]
    assert picks and all(np.array_equal(c.symbols[cooked_of_target(c)], root[cooked_of_target(c)]) for c in picks)
    truth = root[None]                                                 # which atoms each (skill, target) copies
    groups = torch.arange(2 * 4)                                       # skill-major: place 0-3, pick 4-7
    kept, kept_free = (t.kept(truth, torch.zeros(8, dtype=torch.long), groups).numpy() for t in (s, free))
    for g in range(8):
        skill, target = ("place", "pick")[g // 4], g % 4
        mine = args[:, target] & (pred == UNARY.index("Cooked"))
        assert kept[g][mine].all() == (skill == "pick" and not held[target]) and not kept_free[g][mine].any()
        assert not kept[g][args[:, target] & (pred == UNARY.index("InHand"))].any()   # InHand stays the model's
    assert not held.all()


def test_target_pairs_count_the_targets_relations_with_free_names():
    """A step's relations between its target and a name neither held nor on a held name, per side and
    value before; a name resting on the held name travels with the hand and is not counted."""
    from gentp_cli.plan.frame import pair_counts
    N, U, top = 4, len(UNARY), BINARY.index("OnTop")
    unary = np.zeros((2, N, U), dtype=np.int8)
    binary = np.zeros((2, N, N, len(BINARY)), dtype=np.int8)
    for i in range(N):
        binary[:, i, i] = -1
    unary[0, 1, UNARY.index("InHand")] = 1                            # name 1 held, name 2 on it
    binary[0, 2, 1, top] = 1
    binary[1, 0, 3, top] = 1                                          # the place on 3 puts 0 (free) on it
    binary[1, 2, 3, top] = 1                                          # and 2 (carried) too
    changed, seen = pair_counts(unary, binary, np.array([3]))
    assert seen[0, top].tolist() == [[1, 0], [1, 0]]                  # only name 0 is free, both sides
    assert changed[0, top].tolist() == [[1, 0], [0, 0]]               # false -> true on (x, target)
    unary[0, 3, UNARY.index("InHand")] = 1                            # a held target: nothing counted
    assert pair_counts(unary, binary, np.array([3]))[1].sum() == 0


def test_target_pairs_keep_a_relation_of_the_target_with_a_free_name(untrained):
    """With the target-pair frame a place keeps OnTop(x, target) of the node for a free x, not for a
    held x (which the place moves) nor for a name resting on the held one."""
    from gentp_cli.data.schema import SKILLS
    from gentp_cli.plan.frame import PREDICATES, carried_names, pair_masks
    from gentp_cli.plan.symbolic import held_names_index
    n = 4
    keys = atom_keys(["a", "b", "c", "d"])
    hold = np.zeros((len(SKILLS), len(PREDICATES)), dtype=bool)
    pairs = np.zeros((len(SKILLS), len(BINARY), 2, 2), dtype=bool)
    pairs[SKILLS.index("place"), BINARY.index("OnTop"), 0, :] = True  # a place keeps OnTop(x, target)
    masks = pair_masks(pairs, n, [SKILLS.index("place"), SKILLS.index("pick")])
    on_d = [keys.index(f"OnTop({x},d)") for x in "abc"]
    assert masks[:, 3][:, on_d].all() and masks[:, 3].sum() == 2 * 3     # place on d: OnTop(a|b|c, d) only
    assert not masks[:, n:].any()                                      # pick keeps nothing
    truth = np.zeros((1, len(keys)), dtype=bool)
    truth[0, held_names_index(n)[1]] = True                            # b held, c on b
    truth[0, keys.index("OnTop(c,b)")] = True
    assert carried_names(truth, n).tolist() == [[False, True, True, False]]
    s = GroundedSampler(untrained, n, ("place", "pick"), SamplerConfig(max_pixels=8, threshold=0.0))
    s.require_frame(hold, None, pairs)
    kept = s.kept(truth, torch.zeros(1, dtype=torch.long), torch.tensor([3])).numpy()[0]   # place on d
    assert kept[keys.index("OnTop(a,d)")] and not kept[keys.index("OnTop(b,d)")] and not kept[keys.index("OnTop(c,d)")]
    assert not kept[keys.index("OnTop(d,a)")] and not kept[keys.index("OnTop(a,c)")]


def test_held_pairs_count_the_held_names_relations_with_names_apart_from_the_target():
    """A place of held A (0) on B (1), which lies in the sink (2) on the counter (3): A's relations
    with the stove (4) are counted, not those with B, the sink or the counter (what B rests on,
    directly or through the sink), nor with C (5) resting on A (it travels with the hand)."""
    from gentp_cli.plan.frame import held_pair_counts, resting_on
    N, U, top = 6, len(UNARY), BINARY.index("OnTop")
    unary = np.zeros((2, N, U), dtype=np.int8)
    binary = np.zeros((2, N, N, len(BINARY)), dtype=np.int8)
    for i in range(N):
        binary[:, i, i] = -1
    unary[0, 0, UNARY.index("InHand")] = 1
    binary[:, 1, 2, top] = binary[:, 2, 3, top] = binary[:, 4, 3, top] = binary[:, 5, 0, top] = 1
    binary[1, 0, 1, top] = binary[1, 0, 2, top] = 1                   # A lands on B, touching the sink
    rest = resting_on((binary[0] == 1).any(axis=-1))
    assert rest[1].tolist() == [False, False, True, True, False, False]   # B: on the sink, so on the counter
    changed, seen = held_pair_counts(unary, binary, np.array([1]))
    assert seen[0, top].tolist() == [[1, 0], [1, 0]] and changed[0, top].sum() == 0   # only (A, stove)
    binary[1, 0, 4, top] = 1                                          # ... and on the stove
    assert held_pair_counts(unary, binary, np.array([1]))[0][0, top].tolist() == [[1, 0], [0, 0]]
    unary[0, 0, UNARY.index("InHand")] = 0                            # nothing held: nothing counted
    assert held_pair_counts(unary, binary, np.array([1]))[1].sum() == 0


def test_held_pairs_keep_the_held_names_relations_with_names_apart_from_the_target(untrained):
    """With the held-pair frame a place of held a on b, which lies on c, keeps OnTop(a, d) of the
    node, not OnTop(a, b) nor OnTop(a, c) (what the place may put a on), nor relations of b."""
    from gentp_cli.data.schema import SKILLS
    from gentp_cli.plan.frame import PREDICATES, held_masks, node_apart
    from gentp_cli.plan.symbolic import held_names_index
    n = 4
    keys = atom_keys(["a", "b", "c", "d"])
    hold = np.zeros((len(SKILLS), len(PREDICATES)), dtype=bool)
    held = np.zeros((len(SKILLS), len(BINARY), 2, 2), dtype=bool)
    held[SKILLS.index("place"), BINARY.index("OnTop"), 0, 0] = True  # a place keeps a false OnTop(held, x)
    masks = held_masks(held, n, [SKILLS.index("place"), SKILLS.index("pick")])
    assert masks.shape == (2, 2, 2, len(keys)) and masks[0, 0, 0].sum() == n * (n - 1) and masks.sum() == n * (n - 1)
    truth = np.zeros((1, len(keys)), dtype=bool)
    truth[0, held_names_index(n)[0]] = True                            # a held, b on c
    truth[0, keys.index("OnTop(b,c)")] = True
    assert node_apart(truth, n)[0, 1].tolist() == [False, False, False, True]   # apart from b: d only
    s = GroundedSampler(untrained, n, ("place", "pick"), SamplerConfig(max_pixels=8, threshold=0.0))
    s.require_frame(hold, None, None, held)
    kept = s.kept(truth, torch.zeros(1, dtype=torch.long), torch.tensor([1])).numpy()[0]   # place on b
    assert kept[keys.index("OnTop(a,d)")] and kept.sum() == 1
    assert not s.kept(truth, torch.zeros(1, dtype=torch.long), torch.tensor([n + 1])).numpy().any()  # pick b


def _framed_sampler(model) -> GroundedSampler:
    """A sampler over 4 names (2 fixtures) with the invariants and every (skill, predicate) framed."""
    from gentp_cli.data.schema import SKILLS
    from gentp_cli.plan.frame import PREDICATES
    from gentp_cli.plan.invariants import Invariants
    s = GroundedSampler(model, 4, ("pick", "place"), SamplerConfig(max_pixels=8, threshold=0.3))
    s.require(Invariants.build(4, 2))
    s.require_frame(np.ones((len(SKILLS), len(PREDICATES)), dtype=bool))
    return s


def test_toward_a_goal_the_sampler_skips_only_pairs_that_copy_a_false_goal_atom(untrained):
    from gentp_cli.plan.symbolic import atom_arguments, held_names_index
    x = _random_node(untrained, 3)
    full_s, narrow_s = _framed_sampler(untrained), _framed_sampler(untrained)
    full = full_s.expand(x)
    with torch.no_grad():
        root, held = full_s.node_logits(x)[0].numpy(), full_s.decode(x)[0][0]
    changed = [(c, a) for c in full for a in np.flatnonzero(c.symbols & (root <= 0))]
    assert changed                                             # some candidate makes a false atom true
    c, a = changed[0]
    args, _ = atom_arguments(4)
    touched = held[held_names_index(4)]
    touched[c.target] = True
    b = np.flatnonzero((root > 0) & ~args[:, touched].any(axis=1))[0]     # true, and copied by c's pair
    goal = GoalMask(np.array([a, b]), np.array([True, True]))
    narrow = narrow_s.expand_many([x], toward=goal)[0]
    rows = lambda cs: [(c.skill, c.target, c.param, c.key) for c in cs]     # noqa: E731
    kept = {(d.skill, d.target) for d in narrow}
    assert rows(narrow) == [r for r in rows(full) if r[:2] in kept]        # the pairs kept, as in full
    assert rows([c]) and rows([c])[0] in rows(narrow)                      # the goal candidate is there
    assert all(not goal(d.symbols) for d in full if (d.skill, d.target) not in kept)
    assert narrow_s.evaluations < full_s.evaluations                       # and pairs were skipped


def test_coverable_asks_whether_k_target_names_touch_every_atom_left():
    from gentp_cli.plan.reach import coverable
    names = np.array([[1, 0, 0, 0], [0, 1, 1, 0], [0, 0, 1, 1]], dtype=bool)   # A; (B, sink); (sink, counter)
    atoms = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 1], [1, 1, 1]], dtype=bool)
    assert coverable(atoms, names, 0).tolist() == [True, False, False, False, False]
    assert coverable(atoms, names, 1).tolist() == [True, True, False, True, False]    # sink hits both pairs
    assert coverable(atoms, names, 2).tolist() == [True, True, True, True, True]      # A and sink


def test_lookahead_skips_only_pairs_whose_children_cannot_reach_the_goal_next(untrained):
    from gentp_cli.plan.symbolic import atom_arguments, held_names_index
    args, _ = atom_arguments(4)
    x = _random_node(untrained, 3)
    full_s, ahead_s = _framed_sampler(untrained), _framed_sampler(untrained)
    with torch.no_grad():
        root = full_s.node_logits(x)[0].numpy()
    may_hold = root[held_names_index(4)] > 0
    free = [a for a in np.flatnonzero(root <= 0) if not args[a, may_hold].any()]
    a, b = next((a, b) for a in free for b in free if not (args[a] & args[b]).any())   # false, disjoint names
    goal = GoalMask(np.array([a, b]), np.array([True, True]))
    full, ahead = full_s.expand(x), ahead_s.expand_many([x], toward=goal, left=2)[0]
    kept = {(c.skill, c.target) for c in ahead}
    skipped = [c for c in full if (c.skill, c.target) not in kept]
    assert skipped and ahead_s.evaluations < full_s.evaluations
    assert all(c.target not in np.flatnonzero(args[a] | args[b]) for c in skipped)   # they touch neither atom
    assert not any(goal(d.symbols) for c in skipped for d in full_s.expand(c.state))  # nor can their children


def test_kept_slots_and_pairs_are_not_decoded_and_the_logits_are_those_of_the_full_decoding(untrained):
    names = ["A", "B", "sink", "counter"]
    s = GroundedSampler(untrained, 4, ("pick", "place"), SamplerConfig())
    root = torch.randn(len(atom_keys(names)), generator=torch.manual_seed(2))
    s.hold_static(torch.from_numpy(fixture_atoms(names, 2)), root)
    torch.manual_seed(3)
    x = torch.randn(6, 4, untrained.rep.dim)
    keep = torch.rand(6, len(atom_keys(names))) < 0.5
    keep[:3, 4 * len(UNARY):] = True                         # rows 0-2: every binary atom kept
    keep[3:5, :4 * len(UNARY)] = True                        # rows 3-4: every unary atom kept
    parent = torch.randn(6, len(atom_keys(names)))
    with torch.no_grad():
        full = torch.where(keep, parent, s.logits(x))
        fast = s.next_logits(x, (keep, parent))
    assert torch.allclose(fast, full, atol=1e-5)


def test_effect_features_at_cells_equal_the_full_map():
    from gentp_cli.models.transition import SkillEffectDecoder
    torch.manual_seed(4)
    aff = SkillEffectDecoder(16, 3, 8, 16, 4).eval()
    skill, x = torch.tensor([0, 2, 1]), torch.randn(3, 16)
    rows = torch.tensor([0, 0, 1, 2, 2, 1])
    cells = torch.tensor([0, 15, 255, 240, 17, 100])              # corners (zero padding) and the inside
    full = aff(skill, x).flatten(1, 2)                            # (3, 256, 8)
    assert torch.allclose(aff.at(aff.hidden(skill, x), rows, cells), full[rows, cells], atol=1e-5)


def test_a_batch_of_nodes_expands_as_each_node_alone(untrained):
    from gentp_cli.data.schema import SKILLS
    from gentp_cli.plan.invariants import Invariants
    from gentp_cli.plan.preconditions import Preconditions
    names = ["A", "B", "sink", "counter"]
    keys = atom_keys(names)
    counts = np.zeros((3, 3, 2, 2), dtype=np.int64)
    counts[..., 1], counts[..., 0] = 100, 50
    counts[0, 2] = [0, 100]                                      # no pick while another name is held
    may = np.random.default_rng(0).random((len(SKILLS) * 4, len(keys))) < 0.5

    def sampler():
        s = GroundedSampler(untrained, 4, ("pick", "place"), SamplerConfig(max_pixels=8, threshold=0.3))
        s.hold_static(torch.from_numpy(fixture_atoms(names, 2)), torch.randn(len(keys), generator=torch.manual_seed(6)))
        s.require(Invariants.build(4, 2))
        s.require_preconditions(Preconditions(counts), np.array([False, False, True, True]))
        s.require_effects(may)
        s.require_frame(np.random.default_rng(1).random((len(SKILLS), len(BINARY) + len(UNARY))) < 0.7)
        return s

    one, many = sampler(), sampler()
    roots = [_random_node(untrained, seed) for seed in (7, 8, 9)]
    children = [one.expand(roots[0])[0].state, many.expand(roots[0])[0].state]   # a node with kept logits
    alone = [one.expand(x) for x in roots + children[:1]]
    batched = many.expand_many(roots + children[1:])
    assert [len(a) for a in alone] == [len(b) for b in batched] and all(alone)
    for a, b in zip(alone, batched):
        assert [(c.skill, c.target, c.param, c.key) for c in a] == [(c.skill, c.target, c.param, c.key) for c in b]
        assert np.allclose([c.confidence for c in a], [c.confidence for c in b], atol=1e-5)
    assert one.evaluations == many.evaluations and many.forward_passes < one.forward_passes


def test_the_explored_object_set_is_the_models_exploration_instances_and_bad_sets_name_the_valid_ones(
        built_assets, tmp_path):
    """``--objects explored`` fills the roles with the instances the model's exploration data used
    (in their order there); without that data, or for an unknown set, one UserError naming what is valid."""
    from types import SimpleNamespace

    from gentp_cli.errors import UserError
    from gentp_cli.plan.object_sets import episode_objects
    data = tmp_path / "explore"
    data.mkdir()
    (data / "manifest.json").write_text(json.dumps({"config": {"objects": ["household_can_00", "household_box_00",
                                                                          "towel_0"]}}))
    lm = SimpleNamespace(data_root=data, path=tmp_path / "model", config={"data": {"root": str(data)}})
    assert episode_objects("explored", lm) == ["household_can_00", "household_box_00", "towel_0"]
    assert episode_objects("unseen2", lm) == "unseen2"
    with pytest.raises(UserError, match="exploration data of .* on disk"):
        episode_objects("explored", SimpleNamespace(data_root=None, path=tmp_path / "model", config={}))
    with pytest.raises(UserError, match="unknown object set 'unseen9'.*seen.*unseen1.*explored"):
        episode_objects("unseen9", lm)


def _last_step_sampler(model) -> GroundedSampler:
    """:func:`_framed_sampler` with the target-pair frame and the preconditions of the Rearrangement
    data (a pick only with the hand empty and on an object, a place only holding another name)."""
    from gentp_cli.plan.preconditions import Preconditions
    s = _framed_sampler(model)
    s.require_frame(np.ones((3, len(UNARY) + len(BINARY)), dtype=bool), None,
                    np.ones((3, len(BINARY), 2, 2), dtype=bool))
    counts = np.zeros((3, 3, 2, 2), dtype=np.int64)            # (skill, hand cell, kind, [successes, attempts])
    counts[..., 1] = 100
    counts[0, 0, 0, 0] = 80                                     # pick: an object, the hand empty
    counts[1, 2, :, 0] = 80                                     # place: holding another name
    s.require_preconditions(Preconditions(counts), np.array([False, False, True, True]))
    return s


def test_one_step_before_the_last_the_sampler_skips_pairs_no_single_step_can_finish(untrained, monkeypatch):
    """Sound (no skipped pair has a grandchild that reaches the goal) and sharper than covering names."""
    import gentp_cli.plan.sampler as sampler_module
    from gentp_cli.plan.symbolic import atom_arguments, held_names_index
    args, _ = atom_arguments(4)
    x = _random_node(untrained, 3)
    full_s = _last_step_sampler(untrained)
    with torch.no_grad():
        root = full_s.node_logits(x)[0].numpy()
    may_hold = root[held_names_index(4)] > 0
    free = [a for a in np.flatnonzero(root <= 0) if not args[a, may_hold].any()]
    goals = [GoalMask(np.array([a, b]), np.array([True, True])) for a in free for b in free
             if a < b and not (args[a] & args[b]).any()]                       # false, disjoint names
    assert goals

    def kept_pairs(goal, sharper: bool) -> set:
        s = _last_step_sampler(untrained)
        if not sharper:
            monkeypatch.setattr(sampler_module, "finishable", lambda stuck, *a: np.ones(len(stuck), dtype=bool))
        out = {(c.skill, c.target) for c in s.expand_many([x], toward=goal, left=2)[0]}
        monkeypatch.undo()
        return out

    goal = next((g for g in goals if kept_pairs(g, True) < kept_pairs(g, False)), None)
    assert goal is not None, "the two-step check skips nothing the name cover keeps"
    full = full_s.expand(x)
    kept = kept_pairs(goal, True)
    skipped = [c for c in full if (c.skill, c.target) not in kept]
    assert skipped
    for c in skipped:                                                        # nor can their grandchildren
        assert not goal(c.symbols)
        assert not any(goal(d.symbols) for d in full_s.expand(c.state))


def test_finishable_is_what_the_samplers_own_rules_leave_the_last_step(untrained):
    """reach.finishable, from LastStep's tables, against the sampler's kept() and preconditions run on
    the weakest next state: every atom not surely false true, one name (or none) held."""
    from gentp_cli.data.schema import SKILLS
    from gentp_cli.plan.preconditions import Preconditions
    from gentp_cli.plan.reach import finishable
    from gentp_cli.plan.symbolic import held_names_index
    rng = np.random.default_rng(0)
    n, A = 4, len(atom_keys(["A", "B", "sink", "counter"]))
    s = _last_step_sampler(untrained)
    s.require_effects(rng.random((len(SKILLS) * n, A)) < 0.9)
    s.require_frame(rng.random((3, len(UNARY) + len(BINARY))) < 0.9, rng.random((3, len(UNARY))) < 0.7,
                    rng.random((3, len(BINARY), 2, 2)) < 0.9)
    counts = np.zeros((3, 3, 2, 2), dtype=np.int64)
    counts[..., 1], counts[..., 0] = 100, 80 * (rng.random((3, 3, 2)) < 0.4)      # every cell, open or not
    s.require_preconditions(Preconditions(counts), np.array([False, False, True, True]))
    pre, fixture = s.preconditions
    held_at = held_names_index(n)
    P = 1000
    want = np.stack([rng.choice(A if p % 2 else n * len(UNARY), 2, replace=False) for p in range(P)])
    sure = rng.random((P, A)) < 0.6
    stuck = np.take_along_axis(sure, want, axis=1)
    may = rng.random((P, n)) < 0.5
    got = np.array([finishable(stuck[p:p + 1], sure[p:p + 1], may[p:p + 1], want[p], s.last_step())[0]
                    for p in range(P)])
    groups = torch.arange(len(s.skills) * n)
    rows = [SKILLS.index(k) for k in s.skills]
    for p in range(P):
        ok = not stuck[p].any()
        for h in [-1, *np.flatnonzero(may[p])]:
            truth = ~sure[p]
            truth[held_at] = False
            if h >= 0:
                truth[held_at[h]] = True
            keep = s.kept(truth[None], torch.zeros(len(groups), dtype=torch.long), groups).numpy()
            allowed = pre.allowed(truth[held_at], fixture).reshape(len(SKILLS), n)[rows].reshape(-1)
            ok |= any(allowed[g] and not (stuck[p] & keep[g, want[p]]).any() for g in range(len(groups)))
        assert got[p] == ok, p
    assert got.any() and not got.all()


def test_hand_state_rules_out_every_inhand_atom_only_when_the_gripper_is_empty():
    from gentp_cli.plan.hand import with_hand_state
    names = ["A", "B", "sink", "counter"]
    keys = atom_keys(names)
    logits = torch.randn(2, len(keys))
    logits[:, keys.index("InHand(A)")] = 3.0                     # the image says A is held
    empty = with_hand_state(logits, len(names), holding=False)
    inhand = [i for i, k in enumerate(keys) if k.startswith("InHand(")]
    assert len(inhand) == len(names) and (empty[:, inhand] < 0).all()
    others = [i for i in range(len(keys)) if i not in inhand]
    assert torch.equal(empty[:, others], logits[:, others])     # nothing else changes
    assert logits[0, keys.index("InHand(A)")] == 3.0            # the input is not modified
    for holding in (True, None):                                # holding something, or not known
        assert torch.equal(with_hand_state(logits, len(names), holding), logits)


def test_hand_full_reads_the_most_likely_role_as_held_only_when_the_gripper_holds_one_read_as_none():
    from gentp_cli.plan.hand import with_held_object
    names = ["A", "towel", "sink", "counter"]
    keys = atom_keys(names)
    inhand = [keys.index(f"InHand({m})") for m in names]
    logits = torch.full((3, len(keys)), -4.0)
    logits[:, inhand] = torch.tensor([[-3.0, -1.0, -2.0, -5.0],      # nothing read as held: the towel most likely
                                      [-3.0, -1.0, 0.5, -5.0],       # the sink is likeliest, but a fixture
                                      [2.0, -1.0, -2.0, -5.0]])      # A is read as held: kept
    out = with_held_object(logits, len(names), holding=True, n_roles=2)
    assert out[0, keys.index("InHand(towel)")] > 0 and out[1, keys.index("InHand(towel)")] > 0
    assert torch.equal(out[2], logits[2])
    changed = (out != logits).nonzero().tolist()
    assert changed == [[0, keys.index("InHand(towel)")], [1, keys.index("InHand(towel)")]]   # nothing else
    for holding in (False, None):                                   # empty, or not known
        assert torch.equal(with_held_object(logits, len(names), holding, 2), logits)


def test_a_root_read_with_a_full_hand_lets_the_preconditions_rule_out_picks(untrained):
    """A retry after a refused place reads the frame with the towel hidden in the gripper as nothing
    held and would begin with "pick towel" ("already holding"); read with the grasp state, it places."""
    from gentp_cli.plan.hand import with_held_object
    from gentp_cli.plan.preconditions import Preconditions
    names = ["A", "B", "sink", "counter"]
    keys = atom_keys(names)
    x = _random_node(untrained, 5)
    counts = _picks_fail_holding_another()
    counts[0, 1] = [0, 100]                                      # a pick never runs holding its target
    counts[0, :, 1] = [0, 100]                                   # a fixture is never picked
    counts[1, 0] = [0, 100]                                      # place fails with an empty hand
    root = torch.full((1, len(keys)), -5.0)
    root[0, keys.index("InHand(B)")] = -1.0                      # B hides under the hand: read as not held

    def pairs(logits):
        s = GroundedSampler(untrained, 4, ("pick", "place"), SamplerConfig(max_pixels=4, threshold=0.0))
        s.require_preconditions(Preconditions(counts), np.array([False, False, True, True]))
        s.read_as(x, logits)
        return {(c.skill, names[c.target]) for c in s.expand(x)}

    assert {k for k, _ in pairs(root)} == {"pick"}               # an empty hand: only picks
    held = pairs(with_held_object(root, 4, holding=True, n_roles=2))
    assert held and {k for k, _ in held} == {"place"}


def test_a_root_read_with_an_empty_hand_lets_the_preconditions_allow_picks(untrained):
    """rep-hybrid seed 1 reads InHand(towel) off Rearrangement start frames; the preconditions then
    allow only places at the root. Read with the grasp state (nothing held), every object may be picked."""
    from gentp_cli.plan.hand import with_hand_state
    from gentp_cli.plan.preconditions import Preconditions
    names = ["A", "B", "sink", "counter"]
    keys = atom_keys(names)
    x = _random_node(untrained, 5)
    counts = _picks_fail_holding_another()
    counts[0, :, 1] = [0, 100]                                   # a fixture is never picked
    counts[1, 0] = [0, 100]                                      # place fails with an empty hand
    root = torch.full((1, len(keys)), -5.0)
    root[0, keys.index("InHand(B)")] = 5.0                       # the image says B is held

    def pairs(logits):
        s = GroundedSampler(untrained, 4, ("pick", "place"), SamplerConfig(max_pixels=4, threshold=0.0))
        s.require_preconditions(Preconditions(counts), np.array([False, False, True, True]))
        s.read_as(x, logits)
        return {(c.skill, names[c.target]) for c in s.expand(x)}

    assert {t for k, t in pairs(root) if k == "pick"} == {"B"}   # B "held": only B itself may be picked
    emptied = pairs(with_hand_state(root, 4, holding=False))
    assert {t for k, t in emptied if k == "pick"} == {"A", "B"} and not any(k == "place" for k, _ in emptied)
