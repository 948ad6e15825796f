"""Branch and bound vs the plain merged search on goals given on the command line: same plans, nodes skipped.

    python benchmarks/bound_check.py CKPT "OnTop(B, sink)" ...
"""
import sys
from pathlib import Path
from gentp_cli.plan.planner import SearchConfig, load_planner_model, plan_from_frame
from gentp_cli.plan.sampler import SamplerConfig
from gentp_cli.sim.oracle_bench import make_env
from gentp_cli.sim.spec import load_spec
from gentp_cli.symbols import parse_goal
spec = load_spec("rearrangement"); names = list(spec.names)
lm = load_planner_model(Path(sys.argv[1]), "rearrangement", len(names))
env = make_env("rearrangement", "seen"); frames = []
for r in range(5):
    env.reset(seed=r); frames.append(env.observe())
env.close()
for g in sys.argv[2:]:
    goal = parse_goal(g, names)
    for bound in (False, True):
        out = []
        for r, f in enumerate(frames):
            res, _ = plan_from_frame(lm, f, names, goal, SamplerConfig(), SearchConfig(4, True, 30.0, 0, bound), r, n_roles=len(spec.roles))
            out.append((round(res.seconds, 2), res.found, res.nodes_expanded, res.bounded, len(res.plan), round(res.confidence, 3)))
        print(g, "bound" if bound else "no bound", out, flush=True)
