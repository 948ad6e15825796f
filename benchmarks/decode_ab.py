"""A/B: the 4-step search-time goal, old full decoding vs free-slot decoding, same model and frames."""
import sys, time, statistics
from pathlib import Path
import torch
from gentp_cli.plan import sampler as S
from gentp_cli.plan.evaluate import SEARCH_TIME_GOALS
from gentp_cli.plan.planner import SearchConfig, load_planner_model, plan_from_frame
from gentp_cli.plan.sampler import SamplerConfig
from gentp_cli.plan.symbolic import flatten
from gentp_cli.sim.oracle_bench import make_env
from gentp_cli.sim.spec import load_spec
from gentp_cli.symbols import parse_goal
new_logits = S._Base.logits
def old_logits(self, x_next):
    logits = flatten(*self.model.decode_symbols(x_next), self.n)
    if self.static is not None:
        cols, root = self.static
        logits[:, cols] = root[cols]
    return logits
ck, k = Path(sys.argv[1]), int(sys.argv[2])
spec = load_spec("rearrangement"); names = list(spec.names)
lm = load_planner_model(ck, "rearrangement", len(names))
env = make_env("rearrangement", "seen"); frames = []
for r in range(5):
    env.reset(seed=r); frames.append(env.observe())
env.close()
goal = parse_goal(SEARCH_TIME_GOALS[k], names)
for rep in range(2):
    for name, fn in (("full", old_logits), ("free", new_logits)):
        S._Base.logits = fn
        ts, nodes = [], []
        for r, f in enumerate(frames):
            res, _ = plan_from_frame(lm, f, names, goal, SamplerConfig(), SearchConfig(k, True, 60.0, 0, True), r, n_roles=len(spec.roles))
            ts.append(res.seconds); nodes.append(res.nodes_expanded)
        print(name, f"median {statistics.median(ts):.3f} s, mean {statistics.mean(ts):.3f} s, nodes {nodes}, "
              f"per node {sum(ts)/sum(nodes)*1000:.1f} ms", flush=True)
