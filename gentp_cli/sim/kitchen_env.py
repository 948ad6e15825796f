"""The kitchen as a ManiSkill3 task, built from a task spec (one env id per spec file).

Shape follows ManiSkill's own tasks: ``_load_scene`` builds fixtures and the role objects once
per instance assignment, ``_initialize_episode`` places them by the spec's layout, ``evaluate``
returns named booleans (every predicate over the task's names, and ``success``). Skills, the
observation and the state effects live in their own modules and take this env.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import sapien
import torch
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils
from mani_skill.utils.structs.pose import Pose
from mani_skill.utils.structs.types import SimConfig

from .. import symbols
from ..errors import UserError
from ..objects.library import load_library
from . import fixtures as fx
from .effects import refresh_colors
from .grasp import detach
from .motion import down, hold_action, ik
from .observation import render_frame
from .placement import sample_layout
from .instances import choose_instances
from .scene_objects import build_actor, hull_vertices
from .state import gather_state
from .spec import Layout, TaskSpec, load_spec

ROBOT_BASE = (-0.62, 0.0, 0.0)
CAMERA_EYE = (-0.47, 0.0, 1.05)
CAMERA_TARGET = (-0.04, 0.0, 0.0)
CAMERA_FOV = 0.92
HOME_TCP = (-0.42, 0.0, 0.30)     # near the bottom edge of the view, clear of every fixture
IMAGE_SIZE = 128
SETTLE_STEPS = 60          # physics steps (100 Hz) after placing objects
SETTLE_MORE = 6            # extra rounds of SETTLE_STEPS / 2 while something still moves
STILL_SPEED = 0.01         # m/s (and rad/s): slower than this counts as at rest


class KitchenEnv(BaseEnv):
    """A Panda on a fixed base in front of a counter with the spec's fixtures and role objects.

    Args:
        spec: task name or path of its TOML file.
        objects: object set (``seen``, ``unseen1``...) or a list of instance names.
        layout: layout name or 1-based number (None: drawn per episode from all layouts).
        image_size: camera resolution (square).
    """

    SUPPORTED_ROBOTS = ["panda"]

    def __init__(self, *args, spec: str | Path | TaskSpec = "cooking", objects: str | list[str] = "seen",
                 layout: str | int | None = None, image_size: int = IMAGE_SIZE, held_tilt: float = 0.0,
                 robot_uids="panda", **kw):
        self.task: TaskSpec = spec if isinstance(spec, TaskSpec) else load_spec(spec)
        self.library = load_library()
        self.objects = objects
        self.fixed_layout = None if layout is None else self.task.layout(layout)
        self.image_size = image_size
        self.held_tilt = float(held_tilt)
        """Radians the hand turns about the world x axis at the home pose while it holds an object
        that would hide under it (skills.show_held; 0: the hand always points down)."""
        self.showing = False
        """Whether the hand is turned to show the held object now."""
        self.assignment: dict = {}
        self.flags: dict[str, dict[str, bool]] = {}
        self.held: str | None = None
        self.attachment = None
        self.layout = self.task.layouts[0]
        kw.setdefault("sim_backend", "cpu")
        kw.setdefault("render_backend", "cpu")
        kw.setdefault("control_mode", "pd_ee_pose")
        kw.setdefault("obs_mode", "none")
        super().__init__(*args, robot_uids=robot_uids, **kw)

    # ------------------------------------------------------------------ ManiSkill hooks
    @property
    def _default_sim_config(self):
        return SimConfig(sim_freq=100, control_freq=20)

    @property
    def _default_sensor_configs(self):
        pose = sapien_utils.look_at(eye=list(CAMERA_EYE), target=list(CAMERA_TARGET))
        return [CameraConfig("base_camera", pose, self.image_size, self.image_size, CAMERA_FOV, 0.05, 3.0)]

    @property
    def _default_human_render_camera_configs(self):
        pose = sapien_utils.look_at([0.55, -0.75, 0.85], [-0.1, 0.0, 0.05])
        return CameraConfig("render_camera", pose, 384, 384, 1.0, 0.01, 10)

    def _load_agent(self, options):
        super()._load_agent(options, sapien.Pose(p=list(ROBOT_BASE)))

    def _load_scene(self, options: dict):
        self.fixtures = {}
        self.fixture_geoms = {}
        for name in self.task.fixture_names:
            geom = fx.fixture_geometry(name)
            b = self.scene.create_actor_builder()
            for part in geom.parts:
                b.add_box_collision(sapien.Pose(p=list(part.center)), list(part.half))
                b.add_box_visual(sapien.Pose(p=list(part.center)), list(part.half),
                                 material=sapien.render.RenderMaterial(base_color=list(part.color)))
            b.initial_pose = sapien.Pose(p=[0, 0, -2.0 - len(self.fixtures)])
            self.fixtures[name] = b.build_kinematic(name=name)
            self.fixture_geoms[name] = geom
        self.actors = {role: build_actor(self.scene, inst, role) for role, inst in self.assignment.items()}
        self.local_hulls = {role: hull_vertices(inst) for role, inst in self.assignment.items()}

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        rng = np.random.default_rng(int(self._episode_seed[0]) + 7919)
        self.layout = self.fixed_layout or self.task.layouts[int(rng.integers(len(self.task.layouts)))]
        if "layout" in options:
            lay = options["layout"]
            self.layout = lay if isinstance(lay, Layout) else self.task.layout(lay)
        self.agent.robot.set_pose(sapien.Pose(p=list(ROBOT_BASE)))
        self.agent.reset(self._home_qpos())
        self._detach()
        self.showing = False
        for name, actor in self.fixtures.items():
            xy = (0.0, 0.0) if name == "counter" else self.layout.fixtures.get(name, (0.0, 3.0))
            actor.set_pose(Pose.create_from_pq(torch.tensor([[xy[0], xy[1], 0.0]])))
        poses = sample_layout(self.task, self.layout, self.assignment, self.fixture_geoms, rng)
        for role, (pos, quat) in poses.items():
            self.actors[role].set_pose(Pose.create_from_pq(torch.tensor(np.array([pos]), dtype=torch.float32),
                                                           torch.tensor(np.array([quat]), dtype=torch.float32)))
            self.actors[role].set_linear_velocity(torch.zeros(1, 3))
            self.actors[role].set_angular_velocity(torch.zeros(1, 3))
        self.flags = {role: {"cooked": False, "soaked": False} for role in self.actors}
        refresh_colors(self)

    def _home_qpos(self) -> torch.Tensor:
        """Joint angles with the TCP at HOME_TCP pointing down (IK from the rest keyframe, cached)."""
        if getattr(self, "_home_q", None) is None:
            rest = torch.tensor(self.agent.keyframes["rest"].qpos, dtype=torch.float32)[None]
            self.agent.reset(rest)
            q = ik(self, np.array(HOME_TCP), down(0.0))
            self._home_q = rest.clone()
            if q is not None:
                self._home_q[0, : q.shape[1]] = q[0]
            self.home_tcp = np.array(HOME_TCP)
        return self._home_q

    def reset(self, seed=None, options=None):
        """Reset; draws the episode's instances from ``objects`` by ``seed`` (rebuilding the
        scene only when they change) and lets physics settle before returning.

        ``options`` may hold ``instances`` (role -> Instance, overriding the draw) and
        ``layout`` (a layout name/number, or a :class:`~gentp_cli.sim.spec.Layout`).
        """
        options = dict(options or {})
        if seed is not None and int(np.atleast_1d(seed)[0]) < 0:
            raise UserError(f"seed must be a non-negative integer (got {seed})")
        rng = np.random.default_rng(None if seed is None else int(np.atleast_1d(seed)[0]))
        assignment = options.pop("instances", None) or choose_instances(self.task.roles, self.library, self.objects, rng)
        if {r: i.name for r, i in assignment.items()} != {r: i.name for r, i in self.assignment.items()}:
            self.assignment = assignment
            options["reconfigure"] = True
        out = super().reset(seed=seed, options=options)
        self.agent.set_action(hold_action(self)[None])     # drive targets = the home pose
        self.settle(SETTLE_STEPS)
        for _ in range(SETTLE_MORE):                        # e.g. an imported mesh tipping over
            if self.max_speed() < STILL_SPEED:
                break
            self.settle(SETTLE_STEPS // 2)
        return out

    def max_speed(self) -> float:
        """Largest linear or angular speed of any role object."""
        speeds = [0.0]
        for a in self.actors.values():
            speeds.append(float(a.linear_velocity[0].norm()))
            speeds.append(float(a.angular_velocity[0].norm()))
        return max(speeds)

    def settle(self, steps: int) -> None:
        """Step physics with the arm holding its current joint targets (no rendering)."""
        for _ in range(steps):
            self.agent.controller.before_simulation_step()
            self.scene.step()

    def evaluate(self) -> dict:
        truth = symbols.evaluate(self.symbolic_state(), self.task.names)
        goal = symbols.parse_goal(self.task.goal, self.task.names)
        out = {k: torch.tensor([v]) for k, v in truth.items()}
        out["success"] = torch.tensor([goal.satisfied(truth)])
        return out

    def compute_dense_reward(self, obs, action, info):
        return torch.zeros(self.num_envs, device=self.device)

    def compute_normalized_dense_reward(self, obs, action, info):
        return self.compute_dense_reward(obs, action, info)

    # ------------------------------------------------------------------ gentp API
    def symbolic_state(self) -> symbols.SceneState:
        """The current symbolic scene: boxes, contacts, flags and the held object."""
        return gather_state(self)

    def observe(self):
        """Render the fixed camera now: a :class:`~gentp_cli.sim.camera.Frame`."""
        return render_frame(self)

    def _detach(self) -> None:
        detach(self)
