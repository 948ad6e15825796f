"""The simulated kitchen as a user sees it: every task spec gives a working env, seeds reproduce
scenes exactly, the camera's depth agrees with the world, every skill outcome (success and each
failure reason) happens where it should, effects recolour objects, and the oracle plan solves
every task and layout -- also with an imported mesh.

One env per (task, layout) is shared by the session (see conftest.py); each test resets it with
its own seed first.
"""

from __future__ import annotations

import hashlib

import gymnasium as gym
import numpy as np
import pytest
import trimesh

from conftest import actor_poses, describe_episode, robot_base_xy
from gentp_cli import symbols
from gentp_cli.sim import camera
from gentp_cli.sim.effects import COOKED_RGB
from gentp_cli.sim.oracle import drop_pixel, oracle_pixel, pour_pixel
from gentp_cli.sim.clearance import travel_height
from gentp_cli.sim.geometry import held_offset
from gentp_cli.sim.motion import reachable, tcp
from gentp_cli.sim.skills import FAILURES, RELEASE_GAP, SkillResult, execute
from gentp_cli.sim.spec import list_specs, load_spec

pytestmark = pytest.mark.sim

ORACLE_CASES = [("rearrangement", None), ("cleaning", None), ("cooking", "l1"), ("cooking", "l2"),
                ("cooking", "l3")]
REACH_LIMIT = 0.9       # m from the robot base (xy): beyond this the Panda cannot reach the counter
BOX_TOL = 0.005         # m: back-projected mask points lie in their body's box grown by this
DEPTH_TOL = 0.005       # m: rendered depth vs the true distance of a known surface point
MAX_REST_SPEED = 0.01   # m/s: an object moving faster than this after reset has not settled
MAX_REST_SPIN = 1.0     # rad/s


def _truth(env) -> dict[str, bool]:
    return symbols.evaluate(env.symbolic_state(), env.task.names)


def _middle(mask: np.ndarray) -> tuple[int, int]:
    """The pixel of ``mask`` nearest its centroid."""
    rc = np.argwhere(mask)
    assert len(rc), "empty mask"
    return tuple(int(v) for v in rc[np.argmin(((rc - rc.mean(0)) ** 2).sum(1))])


def _check_result(r: SkillResult) -> None:
    assert isinstance(r, SkillResult)
    assert r.success == (r.reason == "ok"), r
    assert r.success or r.reason in FAILURES, r


def _pick(env, role: str) -> SkillResult:
    frame = env.observe()
    pixel = oracle_pixel(env, frame, "pick", role)
    assert pixel is not None, f"{role} is not visible"
    r = execute(env, frame, "pick", pixel)
    assert r.success, f"oracle pick of {role} failed: {r}"
    return r


def _counter_pixels(env, frame, lo: float, hi: float, clearance: float = 0.0) -> np.ndarray:
    """Counter pixels whose surface point is ``lo``..``hi`` m (xy) from the robot base and at
    least ``clearance`` m (xy) from every other body's box."""
    pix, pts = camera.depth_points(frame, frame.masks["counter"])
    dist = np.linalg.norm(pts[:, :2] - robot_base_xy(env), axis=1)
    keep = (dist > lo) & (dist < hi)
    if clearance > 0:
        for name, body in env.symbolic_state().bodies.items():
            if name == "counter":
                continue
            nearest = np.clip(pts[:, :2], body.box.lo[:2], body.box.hi[:2])
            keep &= np.linalg.norm(pts[:, :2] - nearest, axis=1) > clearance
    return pix[keep]


# ------------------------------------------------------------------------- specs and registration
def test_every_spec_loads_registers_and_makes_an_env(built_assets):
    from gentp_cli.sim.registration import register_all
    assert {load_spec(n).env_id for n in list_specs()} <= set(register_all())
    specs = list_specs()
    assert {"rearrangement", "cleaning", "cooking"} <= set(specs)
    for name, path in specs.items():
        spec = load_spec(name)
        assert spec.name == name and spec.path == path
        assert spec.env_id in gym.registry, f"{spec.env_id} ({path}) is not registered"
        env = gym.make(spec.env_id, objects="seen")
        try:
            env.reset(seed=0)
            kitchen = env.unwrapped
            assert kitchen.task.name == name
            assert set(kitchen.assignment) == set(spec.roles)
            assert all(kitchen.assignment[r].category == c for r, c in spec.roles.items())
            truth = _truth(kitchen)
            init = symbols.parse_goal(spec.init, spec.names)
            assert init.satisfied(truth), f"{name}: init '{spec.init}' is false after reset; true: " \
                                          f"{symbols.format_state(truth)}"
            info = kitchen.evaluate()
            assert "success" in info and not bool(info["success"][0]), f"{name}: goal already true at reset"
            assert set(truth) <= set(info)
        finally:
            env.close()


@pytest.mark.parametrize("task", ["rearrangement", "cleaning", "cooking"])
def test_reset_gives_a_settled_scene_where_init_holds(envs, task):
    """Over several seeds: the spec's init formula is true and nothing is still moving when
    ``reset`` returns (the first observation shows the scene the planner will act on)."""
    env = envs.get(task)
    init = symbols.parse_goal(env.task.init, env.task.names)
    problems = []
    for seed in range(8):
        env.reset(seed=seed)
        truth = _truth(env)
        if not init.satisfied(truth):
            wrong = [str(l) for l in init.literals if bool(truth.get(l.key(), False)) != l.positive]
            problems.append(f"seed {seed} [{env.layout.name}]: init literal(s) false: {', '.join(wrong)}")
        for role, actor in env.actors.items():
            v = float(np.linalg.norm(actor.linear_velocity[0].cpu().numpy()))
            w = float(np.linalg.norm(actor.angular_velocity[0].cpu().numpy()))
            if v > MAX_REST_SPEED or w > MAX_REST_SPIN:
                problems.append(f"seed {seed}: {role} ({env.assignment[role].name}) still moving after reset: "
                                f"{v:.3f} m/s, {w:.2f} rad/s")
    assert not problems, "\n".join(problems)


# ---------------------------------------------------------------------------------- determinism
def _dirty(env) -> None:
    """Leave the scene changed: a flag set, an object grasped (if the pick works) and moved."""
    from gentp_cli.sim.effects import set_flag
    role = next(r for r, c in env.task.roles.items() if c in ("food", "household", "towel"))
    set_flag(env, role, "cooked", True)
    frame = env.observe()
    execute(env, frame, "pick", oracle_pixel(env, frame, "pick", role))


def _snapshot(env, seed: int):
    env.reset(seed=seed)
    frame = env.observe()
    return (actor_poses(env), {r: i.name for r, i in env.assignment.items()},
            hashlib.sha256(frame.rgb.tobytes()).hexdigest(), hashlib.sha256(frame.seg.tobytes()).hexdigest())


@pytest.mark.parametrize("task, layout", [("cooking", None), ("rearrangement", None)])
def test_seeded_reset_is_deterministic(envs, task, layout):
    env = envs.get(task, layout)
    poses1, inst1, rgb1, seg1 = _snapshot(env, 11)
    poses2, inst2, _, _ = _snapshot(env, 12)
    _dirty(env)
    poses3, inst3, rgb3, seg3 = _snapshot(env, 11)
    assert inst1 == inst3
    for role in poses1:
        np.testing.assert_allclose(poses3[role], poses1[role], atol=1e-6, err_msg=role)
    assert rgb1 == rgb3, "same seed, different RGB image"
    assert seg1 == seg3, "same seed, different segmentation"
    assert env.held is None and not any(f["cooked"] or f["soaked"] for f in env.flags.values())
    moved = [r for r in poses1 if not np.allclose(poses1[r][:3], poses2[r][:3], atol=1e-3)]
    assert moved, "seeds 11 and 12 give the same object poses"


def test_a_fresh_env_reproduces_a_seeded_scene(envs):
    from gentp_cli.sim.oracle_bench import make_env
    shared = _snapshot(envs.get("cleaning"), 5)
    fresh_env = make_env("cleaning", "seen")
    try:
        fresh = _snapshot(fresh_env, 5)
    finally:
        fresh_env.close()
    assert shared[1] == fresh[1]
    for role in shared[0]:
        np.testing.assert_allclose(fresh[0][role], shared[0][role], atol=1e-6, err_msg=role)
    assert shared[2:] == fresh[2:], "a new env with the same seed renders a different image"


def _pick_and_place(env, seed: int, reset) -> np.ndarray:
    """Episode ``seed``: pick B at its middle, place it at the stove's; every role's pose after."""
    reset(env, seed)
    frame = env.observe()
    execute(env, frame, "pick", _middle(frame.masks["B"]))
    frame = env.observe()
    execute(env, frame, "place", _middle(frame.masks["stove"]))
    return np.concatenate([np.asarray(p) for p in actor_poses(env).values()])


def test_an_episode_plays_out_the_same_whatever_ran_before_it(envs):
    from gentp_cli.sim.episode import reset_episode
    env = envs.get("rearrangement", objects="unseen1")
    first = _pick_and_place(env, 3, reset_episode)
    _pick_and_place(env, 2, reset_episode)
    np.testing.assert_array_equal(_pick_and_place(env, 3, reset_episode), first)
    plain = lambda e, seed: e.reset(seed=seed)                      # noqa: E731 -- keeps the last scene
    _pick_and_place(env, 2, plain)
    assert np.abs(_pick_and_place(env, 3, plain) - first).max() > 1e-5


# ------------------------------------------------------------------------------------- camera
@pytest.mark.parametrize("task", ["rearrangement", "cleaning", "cooking"])
def test_mask_pixels_backproject_into_their_bodies(envs, task):
    env = envs.get(task)
    env.reset(seed=3)
    frame = env.observe()
    assert frame.rgb.shape == (128, 128, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == frame.seg.shape == (128, 128)
    bodies = env.symbolic_state().bodies
    assert set(env.actors) | set(env.fixtures) <= set(frame.masks)
    for name, body in bodies.items():
        mask = frame.masks[name]
        pix, pts = camera.depth_points(frame, mask)
        if name in env.actors:
            assert len(pix) >= 10, f"role {name} is (nearly) invisible: {len(pix)} pixels"
        if not len(pix):
            continue
        lo, hi = np.asarray(body.box.lo) - BOX_TOL, np.asarray(body.box.hi) + BOX_TOL
        outside = ~np.all((pts >= lo) & (pts <= hi), axis=1)
        worst = np.max(np.maximum(lo - pts, pts - hi), axis=1)
        assert not outside.any(), (f"{task}: {outside.sum()}/{len(pts)} pixels of {name} back-project "
                                   f"outside its box by up to {worst.max() * 1000:.1f} mm")
        r, c = pix[len(pix) // 2]
        assert frame.name_at((r, c)) == name


def _bilinear(depth: np.ndarray, rc: np.ndarray) -> float | None:
    """Depth at continuous (row, col) (pixel centres at integer + 0.5 in camera terms)."""
    r0, c0 = int(np.floor(rc[0])), int(np.floor(rc[1]))
    if not (0 <= r0 < depth.shape[0] - 1 and 0 <= c0 < depth.shape[1] - 1):
        return None
    patch = depth[r0:r0 + 2, c0:c0 + 2].astype(float)
    if not (patch > 0).all():
        return None
    fr, fc = rc[0] - r0, rc[1] - c0
    return float((1 - fr) * ((1 - fc) * patch[0, 0] + fc * patch[0, 1])
                 + fr * ((1 - fc) * patch[1, 0] + fc * patch[1, 1]))


FLAT_TOPS = {"counter": "box", "stove": "support", "table": "box", "microwave": "box"}


@pytest.mark.parametrize("task", ["cooking", "cleaning"])
def test_project_then_backproject_hits_known_surface_points(envs, task):
    env = envs.get(task)
    env.reset(seed=0)
    frame = env.observe()
    bodies = env.symbolic_state().bodies
    checked: dict[str, int] = {}
    for name, which in FLAT_TOPS.items():
        if name not in env.fixtures:
            continue
        top = bodies[name].support if which == "support" else bodies[name].box
        lo, hi = np.asarray(top.lo), np.asarray(top.hi)
        inset = np.minimum(0.02, (hi[:2] - lo[:2]) / 4)
        xs, ys = (np.linspace(lo[i] + inset[i], hi[i] - inset[i], 7) for i in range(2))
        for x in xs:
            for y in ys:
                p = np.array([x, y, hi[2]])
                rc = camera.project(p[None], frame.K, frame.extrinsic)[0]
                cam_z = float((frame.extrinsic[:, :3] @ p + frame.extrinsic[:, 3])[2])
                # pure geometry: the exact depth takes the pixel back to the point (within a micrometre:
                # the camera's matrices come from the simulator in float32; 9e-8 m seen on one machine)
                np.testing.assert_allclose(camera.backproject(rc[None], [cam_z], frame.K, frame.extrinsic)[0], p,
                                           rtol=0, atol=1e-6)
                r0, c0 = int(np.floor(rc[0])), int(np.floor(rc[1]))
                if not (0 <= r0 < 127 and 0 <= c0 < 127) or not frame.masks[name][r0:r0 + 2, c0:c0 + 2].all():
                    continue                     # occluded or off-image
                d = _bilinear(frame.depth, rc)
                if d is None:
                    continue
                assert abs(d - cam_z) < DEPTH_TOL, f"{name} top at {p}: depth {d:.4f} vs true {cam_z:.4f}"
                back = camera.backproject(rc[None], [d], frame.K, frame.extrinsic)[0]
                err = float(np.linalg.norm(back - p))
                assert err < DEPTH_TOL, f"{name} top at {p}: back-projected to {back}, {err * 1000:.1f} mm off"
                checked[name] = checked.get(name, 0) + 1
    assert checked.get("stove", 0) >= 3, f"too few visible stove-burner points: {checked}"
    assert sum(checked.values()) >= 30, checked


def test_pixel_to_world_rejects_bad_pixels(envs):
    from gentp_cli.errors import UserError
    env = envs.get("cooking")
    env.reset(seed=0)
    frame = env.observe()
    for bad in [(-1, 0), (0, 128), (500, 3)]:
        with pytest.raises(UserError, match="outside"):
            frame.pixel_to_world(bad)
    empty = np.argwhere(frame.depth == 0)
    if len(empty):
        with pytest.raises(UserError, match="no surface"):
            frame.pixel_to_world(tuple(empty[0]))


# ------------------------------------------------------------------------------------- skills
def test_pick_holds_and_lifts_the_object(envs):
    from gentp_cli.plan.hand import grasp_state
    env = envs.get("rearrangement")
    env.reset(seed=0)
    before = env.symbolic_state().bodies["B"].box.lo[2]
    assert grasp_state(env) is False                            # the grasp state the planner may read
    r = _pick(env, "B")
    _check_result(r)
    assert r.target == "B" and r.steps > 0 and r.point is not None
    assert env.held == "B" and grasp_state(env) is True
    truth = _truth(env)
    assert truth["InHand(B)"] and not truth["InHand(A)"] and not truth["OnTop(B,stove)"]
    assert env.symbolic_state().bodies["B"].box.lo[2] > before + 0.05, "picked object was not lifted"


def test_a_pick_that_closes_on_two_objects_holds_the_clicked_one(envs, monkeypatch):
    """When the fingers touch another object too (food on a pan's floor, a towel on a box), the
    pick holds the object at its pixel, not the first one in actor order."""
    env = envs.get("rearrangement")
    env.reset(seed=0)
    assert list(env.actors).index("A") < list(env.actors).index("B")
    real, other = env.agent.is_grasping, env.actors["A"]
    monkeypatch.setattr(env.agent, "is_grasping", lambda a, *x, **k: [True] if a is other else real(a, *x, **k))
    r = _pick(env, "B")
    assert r.success and r.target == "B" and env.held == "B", r


@pytest.mark.parametrize("task", ["rearrangement", "cooking"])
def test_every_pickable_role_can_be_picked_where_it_starts(envs, task):
    """Exploration data can only teach what a skill can do: a role no pick reaches at its start
    pose (the Rearrangement towel once lay too close to the robot base) is never seen picked."""
    env = envs.get(task, layout="l1" if task == "cooking" else None)
    rng = np.random.default_rng(0)
    for role in env.task.roles:
        env.reset(seed=1)
        frame = env.observe()
        rows, cols = np.nonzero(frame.masks[role])
        pixels = [oracle_pixel(env, frame, "pick", role)] + [(int(rows[j]), int(cols[j]))
                                                           for j in rng.integers(len(rows), size=4)]
        reasons = []
        for pixel in pixels:
            env.reset(seed=1)
            r = execute(env, env.observe(), "pick", pixel)
            reasons.append(r.reason)
            if r.success:
                break
        assert env.held == role, f"no pick of {role} at {pixels} succeeded: {reasons}"


@pytest.mark.parametrize("layout", ["l1", "l2", "l3"])
def test_the_oracle_picks_a_bowl_by_its_rim(envs, layout):
    """Pretraining holds a container only when the oracle's pick pixel takes it: a grasp at the
    bowl's centre closes on its floor (blocked); the rim pixel holds it."""
    env = envs.get("cooking", layout=layout)
    env.reset(seed=0)
    frame = env.observe()
    pixel = oracle_pixel(env, frame, "pick", "bowl")
    top = env.symbolic_state().bodies["bowl"].box.hi[2]
    assert frame.pixel_to_world(pixel)[2] > top - 0.02, "the pick pixel is not on the bowl's rim"
    _check_result(execute(env, frame, "pick", pixel))
    assert env.held == "bowl"


def test_pick_while_holding_is_already_holding(envs):
    env = envs.get("rearrangement")
    env.reset(seed=0)
    _pick(env, "B")
    a_before = actor_poses(env)["A"]
    frame = env.observe()
    r = execute(env, frame, "pick", oracle_pixel(env, frame, "pick", "A"))
    _check_result(r)
    assert (r.success, r.reason, r.steps) == (False, "already holding", 0)
    assert env.held == "B"
    np.testing.assert_allclose(actor_poses(env)["A"], a_before, atol=1e-3)


def test_pour_with_a_non_container_is_not_a_container(envs):
    env = envs.get("rearrangement")
    env.reset(seed=0)
    _pick(env, "B")
    assert env.assignment["B"].category == "household"
    frame = env.observe()
    r = execute(env, frame, "pour", pour_pixel(env, frame, "sink"))
    _check_result(r)
    assert (r.success, r.reason) == (False, "not a container")
    assert env.held == "B"


def test_place_releases_the_object_on_the_target(envs):
    env = envs.get("rearrangement")
    env.reset(seed=0)
    _pick(env, "B")
    frame = env.observe()
    pixel = drop_pixel(env, frame, "sink")
    assert frame.name_at(pixel) == "sink"
    r = execute(env, frame, "place", pixel)
    _check_result(r)
    assert r.success and r.target == "sink", r
    assert env.held is None
    truth = _truth(env)
    assert truth["OnTop(B,sink)"] and not truth["InHand(B)"], symbols.format_state(truth)


def test_a_place_stopped_by_the_bowl_wall_just_above_its_floor_lets_go_there(envs, monkeypatch):
    """A steak lowered into a sloping bowl meets its wall ~2 cm above the release pose: the guarded
    place lets go there and the steak ends in the bowl; without the guard the place gives up."""
    from gentp_cli.sim import skills
    env = envs.get("cooking", objects="unseen1")

    def pick_then_place() -> tuple[object, dict]:
        env.reset(seed=3)
        f = env.observe()
        assert env.assignment["food"].category == "food" and env.assignment["bowl"].category == "bowl"
        assert execute(env, f, "pick", _middle(f.masks["food"] & (f.depth > 0))).success
        f = env.observe()
        return execute(env, f, "place", _middle(f.masks["bowl"] & (f.depth > 0))), _truth(env)

    r, truth = pick_then_place()
    assert r.success and r.reason == "ok" and truth["OnTop(food,bowl)"] and not truth["InHand(food)"], r
    monkeypatch.setattr(skills, "GUARD_Z", -1.0)                     # the guard off
    r, truth = pick_then_place()
    assert not r.success and r.reason == "blocked" and not truth["OnTop(food,bowl)"], r


def test_a_pick_of_food_by_the_pans_rim_closes_where_the_rim_stops_the_fingers(envs, monkeypatch):
    """The food placed by the pan's rim (the pixel of an eval trial): every grasp candidate's full
    descent is blocked by the rim; the guarded last try closes ~2 cm higher and holds the food."""
    from gentp_cli.sim import skills
    env = envs.get("cooking", objects="unseen3")

    def food_in_pan_then_pick():
        env.reset(seed=2)
        f = env.observe()
        assert execute(env, f, "pick", _middle(f.masks["food"] & (f.depth > 0))).success
        f = env.observe()
        r = execute(env, f, "place", (54, 60))
        assert r.success and r.target == "pan" and _truth(env)["OnTop(food,pan)"], r
        f = env.observe()
        return execute(env, f, "pick", _middle(f.masks["food"] & (f.depth > 0)))

    r = food_in_pan_then_pick()
    assert r.success and env.held == "food", r
    monkeypatch.setattr(skills, "GUARD_Z", -1.0)                     # the guard off
    r = food_in_pan_then_pick()
    assert not r.success and r.reason == "blocked" and env.held is None, r


def test_stopped_above_is_near_across_and_a_little_above_the_release():
    from gentp_cli.sim.skills import GUARD_XY, GUARD_Z, stopped_above
    rel = np.array([0.1, -0.2, 0.05])
    assert stopped_above(rel + [0.014, -0.013, 0.023], rel)
    assert stopped_above(rel, rel) and stopped_above(rel + [0, 0, GUARD_Z - 1e-3], rel)
    assert not stopped_above(rel + [0, 0, GUARD_Z + 0.01], rel)     # stopped higher: blocked on the way
    assert not stopped_above(rel + [GUARD_XY + 0.01, 0, 0.01], rel)  # pushed aside
    assert not stopped_above(rel + [0, 0, -0.05], rel)               # far below: not this descent


FAR_SINK_XY = (-0.07, -0.36)   # m: the sink's far half, where the straight route's height is out of reach


def test_a_place_in_the_sinks_far_half_goes_around_the_microwave(envs):
    """The straight route from the home pose to the sink's far half passes near the tall
    microwave, so its travel height lifts the held object over it -- a height the arm cannot
    reach out there; the place takes the lower L-shaped route instead of failing unreachable
    (Unseen 1 episode 6: an evaluation episode whose place there used to fail)."""
    env = envs.get("rearrangement", objects="unseen1")
    env.reset(seed=6)
    _pick(env, "B")
    frame = env.observe()
    pix, pts = camera.depth_points(frame, frame.masks["sink"])
    floor = (pts[:, 2] > 0.015) & (pts[:, 2] < 0.03)            # the basin's bottom
    i = int(np.argmin(np.linalg.norm(pts[floor, :2] - np.array(FAR_SINK_XY), axis=1)))
    pixel, point = tuple(int(v) for v in pix[floor][i]), pts[floor][i]
    p0, R = tcp(env)
    release = point + np.array([0.0, 0.0, RELEASE_GAP]) - R @ held_offset(env)
    straight = np.array([release[0], release[1], travel_height(env, p0[:2], release[:2])])
    assert not reachable(env, straight, R), "the straight route is reachable here: the test checks nothing"
    r = execute(env, frame, "place", pixel)
    _check_result(r)
    assert r.success and r.target == "sink", r
    truth = _truth(env)
    assert truth["OnTop(B,sink)"] and not truth["InHand(B)"], symbols.format_state(truth)


def test_a_place_at_the_back_of_the_microwave_lets_go_where_the_side_entry_stops(envs, monkeypatch):
    """The back half of the microwave's floor is beyond the arm's side entry: it stops with the towel
    already inside, lets go there, and the towel stays in (the fingers across the way out, not
    dragging it); without the guard the place gives up, with the fingers along the way out the hand
    drags the towel off the floor (benchmarks/cavity_place_bench.py)."""
    from gentp_cli.data.explore import floor_pixels
    from gentp_cli.sim import clearance, skills
    env = envs.get("cleaning")

    def place_at_the_back() -> tuple[SkillResult, dict]:
        env.reset(seed=0)
        f = env.observe()
        assert execute(env, f, "pick", _middle(f.masks["towel"] & (f.depth > 0))).success
        f = env.observe()
        rc = floor_pixels(f, f.masks["microwave"])
        pts = np.array([f.pixel_to_world(tuple(p)) for p in rc])
        pixel = tuple(int(v) for v in rc[np.argmin(np.hypot(pts[:, 0] - 0.10, pts[:, 1] - 0.04))])
        return execute(env, f, "place", pixel), _truth(env)

    r, truth = place_at_the_back()
    _check_result(r)
    assert r.success and r.target == "microwave" and truth["Inside(towel,microwave)"], (r, symbols.format_state(truth))
    monkeypatch.setattr(clearance, "SIDE_YAW", 0.0)                  # fingers along the way out
    r, truth = place_at_the_back()
    assert r.success and not truth["Inside(towel,microwave)"] and not truth["InHand(towel)"], r
    monkeypatch.setattr(clearance, "SIDE_YAW", np.pi / 2)
    monkeypatch.setattr(skills, "stopped_inside", lambda env, target: False)   # the guard off
    r, truth = place_at_the_back()
    assert not r.success and r.reason == "blocked" and truth["InHand(towel)"], r


def test_place_and_pour_with_an_empty_hand_are_not_holding(envs):
    env = envs.get("cooking", "l2")
    env.reset(seed=0)
    before = actor_poses(env)
    frame = env.observe()
    for skill, target in [("place", "pan"), ("pour", "bowl"), ("place", "counter")]:
        pixel = oracle_pixel(env, frame, skill, target)
        r = execute(env, frame, skill, pixel)
        _check_result(r)
        assert (r.success, r.reason, r.steps) == (False, "not holding", 0), (skill, target, r)
    for role, pose in actor_poses(env).items():
        np.testing.assert_allclose(pose, before[role], atol=1e-3, err_msg=role)


def test_pick_in_an_empty_pan_grasps_nothing(envs):
    """The fingers close over the middle of the pan's floor: nothing between them."""
    env = envs.get("cooking", "l2")
    env.reset(seed=0)
    frame = env.observe()
    pixel = pour_pixel(env, frame, "pan")
    assert frame.name_at(pixel) == "pan"
    r = execute(env, frame, "pick", pixel)
    _check_result(r)
    assert (r.success, r.reason) == (False, "nothing grasped"), r
    assert env.held is None


def test_pick_on_a_bare_counter_grasps_nothing(envs):
    """Picking where nothing lies (counter within reach, clear of every body) closes the gripper
    on nothing: the outcome a planner should learn from is "nothing grasped"."""
    env = envs.get("cooking", "l2")
    env.reset(seed=0)
    frame = env.observe()
    pixels = _counter_pixels(env, frame, 0.35, 0.6, clearance=0.12)
    if not len(pixels):
        pytest.skip("no bare counter pixel within reach in this scene")
    pixel = tuple(int(v) for v in pixels[len(pixels) // 2])
    r = execute(env, frame, "pick", pixel)
    _check_result(r)
    assert env.held is None
    assert (r.success, r.reason) == (False, "nothing grasped"), r


def test_pixels_outside_the_image_and_without_surface(envs):
    env = envs.get("cooking", "l2")
    env.reset(seed=0)
    frame = env.observe()
    h, w = frame.shape
    for skill in ("pick", "place", "pour"):
        for pixel in [(-1, 5), (5, -1), (h, 0), (0, w), (10_000, 10_000)]:
            r = execute(env, frame, skill, pixel)
            _check_result(r)
            assert (r.success, r.reason, r.steps, r.point) == (False, "pixel outside image", 0, None), (skill, r)
    empty = np.argwhere(frame.depth == 0)
    if not len(empty):
        pytest.skip("every pixel of this view sees a surface, so 'no surface' cannot happen here")
    for skill in ("pick", "place", "pour"):
        r = execute(env, frame, skill, tuple(int(v) for v in empty[0]))
        _check_result(r)
        assert (r.success, r.reason, r.steps) == (False, "no surface", 0), (skill, r)


def test_out_of_reach_pixels_are_unreachable(envs):
    env = envs.get("rearrangement")
    env.reset(seed=0)
    frame = env.observe()
    far = _counter_pixels(env, frame, REACH_LIMIT, 10.0)
    if not len(far):
        pytest.skip(f"no counter pixel farther than {REACH_LIMIT} m from the robot base")
    far_pixel = tuple(int(v) for v in far[0])
    r = execute(env, frame, "pick", far_pixel)
    _check_result(r)
    assert (r.success, r.reason) == (False, "unreachable"), r
    assert env.held is None
    _pick(env, "B")
    frame = env.observe()
    r = execute(env, frame, "place", far_pixel)
    _check_result(r)
    assert (r.success, r.reason) == (False, "unreachable"), r
    assert env.held == "B", "an unreachable place must not drop the object"


def test_skills_never_raise_on_random_pixels(envs):
    env = envs.get("cooking", "l3")
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    for k in range(8):
        frame = env.observe()
        skill = ("pick", "place", "pour")[k % 3]
        pixel = tuple(int(v) for v in rng.integers(-20, 148, size=2))
        r = execute(env, frame, skill, pixel)
        _check_result(r)
    r = execute(env, env.observe(), "wave", (64, 64))
    assert not r.success and "unknown skill" in r.reason


def test_skills_return_a_failure_for_malformed_pixels(envs):
    """Skills "never raise on a bad parameter": a NaN or missing coordinate is a failed skill."""
    env = envs.get("cooking", "l3")
    env.reset(seed=1)
    frame = env.observe()
    for pixel in [(float("nan"), 3.0), (None, None), (64.9, 64.2)]:
        r = execute(env, frame, "pick", pixel)
        _check_result(r)


# ------------------------------------------------------------------------------------ effects
def _mean_linear_rgb(frame, role: str) -> np.ndarray:
    """Mean colour of ``role``'s pixels in linear RGB (0..1): the camera writes sRGB, and only
    in linear light do shading and the effects' tint act as plain multiplications and blends."""
    mask = frame.masks[role]
    assert mask.sum() >= 10, f"{role} shows only {mask.sum()} pixels"
    c = frame.rgb[mask].astype(float) / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return lin.mean(0)


def _chroma(rgb: np.ndarray) -> np.ndarray:
    """Colour with brightness divided out (sums to 1), so lighting differences cancel."""
    return np.asarray(rgb, float) / max(float(np.sum(rgb)), 1e-9)


def test_food_on_the_pan_on_the_stove_is_cooked_and_turns_brown(oracle_episodes):
    ep = oracle_episodes("cooking", "l2")
    assert [(s.result.skill, s.result.target) for s in ep.steps[:2]] == [("pick", "food"), ("place", "pan")]
    assert not ep.truth_before["Cooked(food)"]
    assert ep.steps[1].result.success, describe_episode(ep)
    assert ep.steps[1].truth_after["Cooked(food)"], describe_episode(ep)
    assert ("food", "cooked") in ep.steps[1].result.effects
    before, after = _mean_linear_rgb(ep.steps[0].frame, "food"), _mean_linear_rgb(ep.steps[2].frame, "food")
    brown = _chroma(COOKED_RGB)
    d0, d1 = np.linalg.norm(_chroma(before) - brown), np.linalg.norm(_chroma(after) - brown)
    assert d1 < 0.6 * d0, f"food colour {before} -> {after} (linear) did not move toward brown " \
                          f"(chroma distance {d0:.3f} -> {d1:.3f})"


def test_towel_in_the_sink_is_soaked_and_turns_darker_and_bluer(oracle_episodes):
    ep = oracle_episodes("cleaning")
    assert [(s.result.skill, s.result.target) for s in ep.steps[:2]] == [("pick", "towel"), ("place", "sink")]
    assert not ep.truth_before["Soaked(towel)"]
    assert not ep.steps[0].truth_after["Soaked(towel)"], "the towel got soaked by being picked"
    assert ep.steps[1].truth_after["Soaked(towel)"], describe_episode(ep)
    before, after = _mean_linear_rgb(ep.steps[0].frame, "towel"), _mean_linear_rgb(ep.steps[2].frame, "towel")
    assert after.sum() < 0.8 * before.sum(), f"towel not darker: {before} -> {after} (linear)"
    assert _chroma(after)[2] > _chroma(before)[2] + 0.1, f"towel not bluer: {before} -> {after} (linear)"


def test_held_tilt_shows_the_held_food_but_never_turns_a_pan_that_carries_it(envs, oracle_episodes):
    """--held-tilt: pointing down (the default) the hand hides the held food from the camera; turned
    1.2 rad at the home pose it shows it. The pan the food was cooked in is held level (turning it
    would spill the food), and the oracle plan still serves the food."""
    down = oracle_episodes("cooking", "l2")
    assert down.steps[1].frame.masks["food"].sum() == 0, "the food showed under a hand pointing down"
    env = envs.get("cooking", layout="l2", held_tilt=1.2)
    env.reset(seed=0)
    shown = {}
    for step in env.task.oracle:
        frame = env.observe()
        r = execute(env, frame, step.skill, oracle_pixel(env, frame, step.skill, step.target))
        assert r.success, f"{step.skill} {step.target}: {r.reason}"
        shown[(step.skill, step.target)] = (env.showing, int(env.observe().masks["food"].sum()))
    assert shown[("pick", "food")][0] and shown[("pick", "food")][1] >= 20, shown
    assert not shown[("pick", "pan")][0], "the hand turned the pan holding the food"
    assert env.evaluate()["success"], symbols.format_state(symbols.evaluate(env.symbolic_state(), env.task.names))


# ------------------------------------------------------------------------------------- oracle
@pytest.mark.parametrize("task, layout", ORACLE_CASES, ids=[f"{t}-{l or 'default'}" for t, l in ORACLE_CASES])
def test_oracle_episode_succeeds(oracle_episodes, task, layout):
    """The ground-truth plan reaches the goal. Pouring is physics: about 1 pour in 20 bounces
    the food off the bowl's rim (benchmarks/RESULTS.md), so a failed seed 0 must be followed by
    two successes (seeds 1 and 2) — a real regression still fails."""
    eps = [oracle_episodes(task, layout, 0)]
    if not eps[0].success:
        eps += [oracle_episodes(task, layout, 1), oracle_episodes(task, layout, 2)]
    for ep in eps:
        if layout is not None:
            assert ep.layout == layout
        assert len(ep.steps) == len(load_spec(task).oracle)
    wins = [ep for ep in eps if ep.success]
    assert len(wins) >= (1 if len(eps) == 1 else 2), "; ".join(describe_episode(ep) for ep in eps)
    assert all(s.result.success for s in wins[0].steps), describe_episode(wins[0])


# ---------------------------------------------------------------------------------- imports
def test_an_imported_mesh_can_be_picked(assets_copy, tmp_path, monkeypatch, capsys):
    from gentp_cli.objects.library import load_library, run_assets_import
    from gentp_cli.sim.oracle_bench import make_env
    monkeypatch.setenv("GENTP_ASSETS", str(assets_copy))
    mesh = tmp_path / "brick.obj"
    trimesh.creation.box(extents=[0.06, 0.04, 0.035]).export(mesh)
    run_assets_import(mesh, "food", "test_brick", "unseen3", assets_copy)
    assert "imported test_brick" in capsys.readouterr().out
    lib = load_library()                          # reads $GENTP_ASSETS, no cache in between
    assert lib.root == assets_copy.resolve() and "test_brick" in lib.instances
    bowl = lib.of_set("seen", "bowl")[0].name
    env = make_env("cooking", ["test_brick", bowl, "pan_0"], layout="l2")
    try:
        env.reset(seed=0)
        assert env.assignment["food"].name == "test_brick"
        assert env.assignment["food"].visual.is_relative_to(assets_copy.resolve())
        r = _pick(env, "food")
        assert r.target == "food" and env.held == "food"
        assert _truth(env)["InHand(food)"]
    finally:
        env.close()


def test_roles_get_distinct_instances_until_a_set_runs_out(built_assets):
    """Seen has many household objects: A and B differ. Unseen 3 has one: both roles reuse it
    rather than the episode failing (Rearrangement x Unseen 3 is part of Table I)."""
    import numpy as np
    from gentp_cli.objects import load_library
    from gentp_cli.sim.instances import choose_instances
    lib = load_library(built_assets)
    roles = {"A": "household", "B": "household", "towel": "towel"}
    seen = choose_instances(roles, lib, "seen", np.random.default_rng(0))
    assert seen["A"].name != seen["B"].name
    few = lib.of_set("unseen3", "household")
    u3 = choose_instances(roles, lib, "unseen3", np.random.default_rng(0))
    assert {u3["A"].name, u3["B"].name} <= {i.name for i in few}
    if len(few) == 1:
        assert u3["A"].name == u3["B"].name
