"""One episode of a task: reset, run a sequence of (skill, target) steps with oracle pixels,
and read the goal from the ground-truth predicates."""

from __future__ import annotations

from dataclasses import dataclass, field

from .. import symbols
from .camera import Frame
from .oracle import oracle_pixel
from .skills import SkillResult, execute


@dataclass
class Step:
    """One executed skill with the frame it was chosen on and the truth after it."""

    frame: Frame
    result: SkillResult
    truth_after: dict[str, bool]


@dataclass
class Episode:
    seed: int
    instances: dict[str, str]
    layout: str
    truth_before: dict[str, bool]
    steps: list[Step] = field(default_factory=list)
    final_frame: Frame | None = None
    success: bool = False


def truth(env) -> dict[str, bool]:
    """Every predicate over the task's names, now."""
    return symbols.evaluate(env.symbolic_state(), env.task.names)


def reset_episode(env, seed: int, **options) -> None:
    """Reset for the episode ``seed`` with the scene rebuilt (``reconfigure``), so that what happens
    in it depends on the seed and the code alone. A plain reset keeps the physics scene of the
    episode before: the same pick and place from the same start (poses equal to 1e-7) then end up
    to 4 mm apart after another episode ran in between, and a Rearrangement trial of the small
    preset went from "blocked" to "nothing grasped" to a success by what ran before it in the
    worker (thirty-fourth session). A rebuild costs ~0.19 s against ~0.12 s for a plain reset."""
    env.reset(seed=seed, options={**options, "reconfigure": True})


def run_oracle_episode(env, seed: int) -> Episode:
    """Reset with ``seed`` (:func:`reset_episode`) and execute the spec's ground-truth plan."""
    reset_episode(env, seed)
    goal = symbols.parse_goal(env.task.goal, env.task.names)
    ep = Episode(seed=seed, instances={r: i.name for r, i in env.assignment.items()},
                 layout=env.layout.name, truth_before=truth(env))
    for step in env.task.oracle:
        frame = env.observe()
        pixel = oracle_pixel(env, frame, step.skill, step.target)
        if pixel is None:
            pixel = (-1, -1)
        result = execute(env, frame, step.skill, pixel)
        ep.steps.append(Step(frame, result, truth(env)))
    ep.final_frame = env.observe()
    ep.success = goal.satisfied(truth(env))
    return ep
