"""The three pixel-parameterized skills of the paper: pick, place and pour.

A pixel of the observation becomes a 3D point through depth; the skill moves the Panda with
``pd_ee_pose`` through travel heights that clear the fixtures and returns a
:class:`SkillResult` (success or a failure reason). Skills never raise on a bad parameter.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .. import symbols
from .camera import Frame
from .clearance import approach_waypoints, reachable_route, travel_height
from .effects import apply_effects
from .geometry import grasp_candidates, held_offset, pour_plans
from .grasp import attach, detach
from .motion import CLOSED, OPEN, Mover, down, nearest_yaw, reachable, rehome, rot_axis, tcp
from .state import gather_state

SKILLS = ("pick", "place", "pour")
RELEASE_GAP = 0.02       # held object's bottom above the target point at release
PRE_GRASP = 0.08         # m above the grasp pose where the final, slow descent starts
PLACE_TOL = 0.02         # m: how close the release pose must be reached
GUARD_XY = 0.03          # m: a final descent stopped by contact this near the release pose (across)
GUARD_Z = 0.05           # m: and at most this far above it releases there (a guarded place)
TILT_STEP = 0.07         # rad per control step while pouring (slow, so contents slide out gently)
WORLD_X = np.array([1.0, 0.0, 0.0])
SHOW_SETTLE = 10         # physics steps after turning the hand to show the held object
LEVEL_STEPS = 80         # physics steps to turn it back into the home posture
FAILURES = ("pixel outside image", "no surface", "unreachable", "blocked", "already holding",
            "nothing grasped", "not holding", "not a container")


@dataclass(frozen=True)
class SkillResult:
    """What one skill did: ``reason`` is ``ok`` on success, else one of :data:`FAILURES`."""

    skill: str
    pixel: tuple[int, int]
    point: tuple[float, float, float] | None
    target: str | None
    success: bool
    reason: str
    steps: int
    effects: tuple[tuple[str, str], ...] = ()

    def to_dict(self) -> dict:
        return asdict(self)


def execute(env, frame: Frame, skill: str, pixel: tuple[int, int]) -> SkillResult:
    """Run ``skill`` at ``pixel`` of ``frame`` (the observation it was chosen on)."""
    if skill not in SKILLS:
        return SkillResult(skill, tuple(pixel), None, None, False, f"unknown skill (valid: {', '.join(SKILLS)})", 0)
    h, w = frame.shape
    try:
        r, c = int(pixel[0]), int(pixel[1])
    except (TypeError, ValueError, IndexError, OverflowError):
        return SkillResult(skill, (-1, -1), None, None, False, "pixel outside image", 0)
    if not (0 <= r < h and 0 <= c < w):
        return SkillResult(skill, (r, c), None, None, False, "pixel outside image", 0)
    if not frame.depth[r, c] > 0:
        return SkillResult(skill, (r, c), None, None, False, "no surface", 0)
    point = frame.pixel_to_world((r, c))
    target = frame.name_at((r, c))
    mover = Mover(env)
    level_hand(env)
    ok, reason = {"pick": _pick, "place": _place, "pour": _pour}[skill](env, mover, point, target)
    effects = tuple(apply_effects(env))
    show_held(env, mover)
    return SkillResult(skill, (r, c), tuple(float(v) for v in point), target, ok, reason, mover.steps, effects)


def hides_under_hand(env) -> bool:
    """Whether the held object is one the camera cannot see at the home pose: not a vessel (a held
    bowl or pan shows beside the hand) and carrying nothing (turning it would spill what rests on it)."""
    state = gather_state(env)
    body = state.bodies.get(env.held) if env.held is not None else None
    if body is None or body.cavity is not None or body.support is not None:
        return False
    return not any(symbols.holds(state, p, (n, env.held)) for n in state.bodies if n != env.held
                   for p in ("OnTop", "Inside"))


def show_held(env, mover: Mover) -> None:
    """At the home pose, turn the hand by ``env.held_tilt`` about the world x axis when the held
    object would hide under it (``benchmarks/held_view_probe.py``: pointing down, a held food shows
    none of its pixels; turned 1.2 rad, 94%), so that the next frame can show it Cooked or Soaked.
    A no-op when ``held_tilt`` is 0 (the default) or nothing hides."""
    if env.held_tilt == 0.0 or env.showing or not hides_under_hand(env):
        return
    p, R = tcp(env)
    mover.move(p, rot_axis(WORLD_X, -env.held_tilt) @ R, tol=0.03)
    env.settle(SHOW_SETTLE)
    env.showing = True


def level_hand(env) -> None:
    """Undo :func:`show_held` before a skill moves: the arm back in its canonical home posture."""
    if env.showing:
        rehome(env, LEVEL_STEPS)
        env.showing = False


def _route(env, xy: np.ndarray, R: np.ndarray) -> list[np.ndarray]:
    """TCP positions from the TCP to straight above ``xy`` at the travel height: straight up, then
    across; when the arm cannot reach one of them with rotation ``R``, the lower L-shaped route
    around the fixtures (clearance.lower_route) if there is one."""
    p, _ = tcp(env)
    h = max(travel_height(env, p[:2], np.asarray(xy[:2])), p[2])
    return reachable_route(env, [np.array([p[0], p[1], h]), np.array([xy[0], xy[1], h])], p, xy, R, h)


def _go_home(env, mover: Mover) -> None:
    """Lift, travel to the home pose, then settle the joints into the canonical home posture
    (so that IK starts every skill from the same arm configuration)."""
    _, R = tcp(env)
    for p in _route(env, env.home_tcp, R):
        mover.move(p, R, tol=0.03)
    mover.move(env.home_tcp, R, tol=0.03)
    rehome(env)


def _pick(env, mover: Mover, point: np.ndarray, target: str | None) -> tuple[bool, str]:
    """Top-down grasp at ``point``; a blocked descent retries the next grasp candidate, and when
    every one is blocked the first is tried once more as a guarded grasp (:func:`stopped_above`)."""
    if env.held is not None:
        return False, "already holding"
    reason = "unreachable"
    candidates = grasp_candidates(env, point, target)
    for grasp_p, yaw in candidates:
        ok, reason = _try_grasp(env, mover, grasp_p, down(nearest_yaw(yaw, tcp(env)[1])), target=target)
        if ok or reason != "blocked":
            break
    if not ok and reason == "blocked":
        grasp_p, yaw = candidates[0]
        ok, reason = _try_grasp(env, mover, grasp_p, down(nearest_yaw(yaw, tcp(env)[1])), guarded=True,
                                target=target)
    if not ok:
        _go_home(env, mover)
        return False, reason
    mover.move(np.array([*tcp(env)[0][:2], tcp(env)[0][2] + PRE_GRASP]), tcp(env)[1], tol=0.03)
    _go_home(env, mover)
    return True, "ok"


def _try_grasp(env, mover: Mover, grasp_p: np.ndarray, R: np.ndarray, guarded: bool = False,
               target: str | None = None) -> tuple[bool, str]:
    """Descend to ``grasp_p`` (``guarded``: or until contact just above it, :func:`stopped_above`)
    and close; attaches what the fingers hold: the clicked ``target`` when they hold it among
    others (food in a pan: both touch the fingers), else the first in actor order. Ends above the
    grasp."""
    route = _route(env, grasp_p, R)
    above = route[-1]
    pre = np.array([grasp_p[0], grasp_p[1], min(above[2], grasp_p[2] + PRE_GRASP)])
    if not all(reachable(env, p, R) for p in (above, pre, grasp_p)):
        return False, "unreachable"
    if not mover.path([(p, R) for p in route] + [(pre, R)], tol=0.008) or \
            not (mover.path([(grasp_p, R)]) or guarded and stopped_above(tcp(env)[0], grasp_p)):
        mover.move(pre, R, tol=0.03)
        return False, "blocked"
    mover.gripper(CLOSED, steps=10)
    grasped = [role for role, a in env.actors.items() if bool(env.agent.is_grasping(a)[0])]
    if not grasped:
        mover.gripper(OPEN)
        mover.move(pre, R, tol=0.03)
        return False, "nothing grasped"
    attach(env, target if target in grasped else grasped[0])
    return True, "ok"


def stopped_above(p: np.ndarray, release: np.ndarray) -> bool:
    """Did a descent to the TCP pose ``release`` stop on contact just above it (within ``GUARD_XY``
    across, at most ``GUARD_Z`` above)? A place then lets go there and a pick closes there, as a
    guarded move would: the held object meets a sloping bowl wall before its bottom is
    ``RELEASE_GAP`` above the clicked point (a steak in a bowl: 171 of 493 places into the bowl of
    the small Cooking data were "blocked"), an open finger meets the pan's rim before the TCP is
    down beside the food in it (23 of 126 picks of food in the pan; a pick closes early only when
    every grasp candidate's full descent was blocked)."""
    d = np.asarray(p, dtype=float) - np.asarray(release, dtype=float)
    return bool(np.hypot(d[0], d[1]) <= GUARD_XY and -PLACE_TOL <= d[2] <= GUARD_Z)


def stopped_inside(env, target: str | None) -> bool:
    """Is the held object's centre inside ``target``'s cavity? A place whose entry from the side
    (into a covered cavity: the microwave's) stops on contact lets go there: the object is in, as
    far as the arm could carry it. Without this a release point at the back of the microwave gave
    up: in session 30's Rearrangement data (``--floor-share 0.5``) 54 of the 58 places in the back
    half of its cavity were "blocked", and in 6 of 7 such stops traced (session 33) the held object
    was already inside. ``benchmarks/cavity_place_bench.py`` measures the change (``yaw`` vs ``after``)."""
    if target is None or env.held is None:
        return False
    state = gather_state(env)
    body, held = state.bodies.get(target), state.bodies.get(env.held)
    return body is not None and held is not None and body.cavity is not None and body.cavity.contains(held.box.centre)


def _place(env, mover: Mover, point: np.ndarray, target: str | None) -> tuple[bool, str]:
    """Carry the held object over ``point`` and lower it until its bottom is ``RELEASE_GAP`` above
    (or it stops on contact just above: :func:`stopped_above`; or, entering a covered cavity from
    the side, stops with the object inside it: :func:`stopped_inside`), then let go."""
    if env.held is None:
        return False, "not holding"
    _, R_now = tcp(env)
    waypoints, back, side = approach_waypoints(env, point, held_offset(env), R_now, RELEASE_GAP)
    if not all(reachable(env, p, R) for p, R in waypoints):
        return False, "unreachable"
    if not mover.path(waypoints, tol=PLACE_TOL) and not stopped_above(tcp(env)[0], waypoints[-1][0]) \
            and not (side and stopped_inside(env, target)):
        _go_home(env, mover)
        return False, "blocked"
    detach(env)
    mover.gripper(OPEN, steps=8)
    env.settle(30)
    for p, R in back:
        mover.move(p, R, tol=0.03)
    _go_home(env, mover)
    return True, "ok"


def _pour(env, mover: Mover, point: np.ndarray, target: str | None) -> tuple[bool, str]:
    """Carry the held container over ``point``, tilt it until it empties, level it again."""
    if env.held is None:
        return False, "not holding"
    plans = pour_plans(env, point, target)
    if plans is None:
        return False, "not a container"
    for over, R_level, R_tilt in plans:
        route = _route(env, over, R_level)
        above = np.array([over[0], over[1], max(route[-1][2], over[2])])
        waypoints = [(p, R_level) for p in route[:-1]] + [(above, R_level), (over, R_level)]
        if all(reachable(env, p, R) for p, R in waypoints) and reachable(env, over, R_tilt):
            break
    else:
        return False, "unreachable"
    if not mover.path(waypoints, tol=PLACE_TOL):
        _go_home(env, mover)
        return False, "blocked"
    mover.move(over, R_tilt, tol=0.03, rot_step=TILT_STEP)
    env.settle(40)
    mover.move(over, R_level, tol=0.03)
    _go_home(env, mover)
    return True, "ok"
