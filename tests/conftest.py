"""Shared fixtures for the simulator and CLI tests.

Building a kitchen env costs about a second and the first render of a process several more
(lavapipe compiles its shaders), so envs are built once per session, one per (task, layout,
objects), and every test starts with its own seeded ``reset``. Oracle episodes are cached too,
so the oracle test and the effect tests read the same run.

Sim fixtures skip (with the command to run) when the object library is not built.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gentp_cli.paths import REPO_ROOT, assets_dir

GENTP = Path(sys.executable).with_name("gentp")


def _library_built() -> bool:
    return (assets_dir() / "manifest.json").is_file()


@pytest.fixture(scope="session")
def built_assets() -> Path:
    """The real object library folder; skips when it has not been built."""
    if not _library_built():
        pytest.skip(f"object library not built at {assets_dir()}: run `gentp assets build`")
    return assets_dir()


class EnvPool:
    """One KitchenEnv per (task, layout, objects), built on first use and closed at the end."""

    def __init__(self):
        self.envs: dict[tuple, object] = {}

    def get(self, task: str, layout: str | None = None, objects="seen", held_tilt: float = 0.0):
        from gentp_cli.sim.oracle_bench import make_env
        key = (task, layout, objects if isinstance(objects, str) else tuple(objects), held_tilt)
        if key not in self.envs:
            self.envs[key] = make_env(task, objects, layout=layout, held_tilt=held_tilt)
        return self.envs[key]

    def close(self) -> None:
        for env in self.envs.values():
            env.close()
        self.envs.clear()


@pytest.fixture(scope="session")
def envs(built_assets):
    """``envs.get(task, layout=None, objects="seen", held_tilt=0.0)``: a shared, session-wide env."""
    pool = EnvPool()
    yield pool
    pool.close()


@pytest.fixture(scope="session")
def oracle_episodes(envs):
    """``oracle_episodes(task, layout=None, seed=0)``: a cached oracle Episode."""
    from gentp_cli.sim.episode import run_oracle_episode
    cache: dict[tuple, object] = {}

    def get(task: str, layout: str | None = None, seed: int = 0):
        key = (task, layout, seed)
        if key not in cache:
            cache[key] = run_oracle_episode(envs.get(task, layout), seed)
        return cache[key]

    return get


@pytest.fixture(scope="session")
def quickstart(built_assets, tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """``gentp quickstart --root ROOT`` run once (about 2 min): (ROOT, the finished process).

    The whole debug chain on Cooking with real data, models and trials; the quickstart test reads
    its output and the Ray test evaluates its model again on the other backend."""
    root = tmp_path_factory.mktemp("quickstart") / "qs"
    return root, run_gentp(["quickstart", "--root", str(root)], timeout=900)


@pytest.fixture()
def assets_copy(built_assets, tmp_path) -> Path:
    """A private copy of the built library (14 MB), for tests that import meshes into it."""
    dst = tmp_path / "assets"
    shutil.copytree(built_assets, dst)
    return dst


# ------------------------------------------------------------------------------------ helpers
def describe_episode(ep) -> str:
    """One line per step: skill, target, outcome and the atoms true afterwards."""
    lines = [f"seed {ep.seed} layout {ep.layout} instances {ep.instances}"]
    for s in ep.steps:
        r = s.result
        true = sorted(k for k, v in s.truth_after.items() if v)
        lines.append(f"  {r.skill} {r.target} at {r.pixel}: {r.reason} -> {', '.join(true)}")
    return "\n".join(lines)


def robot_base_xy(env) -> np.ndarray:
    return env.agent.robot.pose.p[0, :2].cpu().numpy().astype(float)


def actor_poses(env) -> dict[str, np.ndarray]:
    """role -> (7,) position and quaternion of every role object."""
    return {role: np.concatenate([a.pose.p[0].cpu().numpy(), a.pose.q[0].cpu().numpy()]).astype(float)
            for role, a in env.actors.items()}


def run_gentp(args: list[str], env: dict[str, str] | None = None, cwd: Path | None = None,
              timeout: float = 300) -> subprocess.CompletedProcess:
    """Run the installed ``gentp`` console script; stdout/stderr captured as text."""
    full_env = {**os.environ, **(env or {})}
    return subprocess.run([str(GENTP), *args], capture_output=True, text=True, env=full_env,
                          cwd=str(cwd or REPO_ROOT), timeout=timeout)


def assert_user_error(proc: subprocess.CompletedProcess, *fragments: str) -> str:
    """The process failed as bad input must: status 2, exactly one stderr line starting
    ``gentp: error:`` that contains every fragment, and no traceback. Returns the line."""
    err_lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    context = f"exit {proc.returncode}\n--- stderr ---\n{proc.stderr[-3000:]}\n--- stdout ---\n{proc.stdout[-1000:]}"
    assert "Traceback" not in proc.stderr, context
    assert proc.returncode == 2, context
    assert len(err_lines) == 1, context
    line = err_lines[0]
    assert line.startswith("gentp: error:"), context
    for frag in fragments:
        assert frag in line, f"{frag!r} not in {line!r}"
    return line


def pytest_configure(config):
    # ManiSkill 3.0.1 with NumPy 2 warns on every control step (mani_skill/agents/base_agent.py);
    # it is upstream noise, not ours.
    config.addinivalue_line("filterwarnings", "ignore:__array_wrap__ must accept context:DeprecationWarning")
