"""The on-disk layout of gentp datasets, in one place (no simulator imports).

A dataset is a folder::

    manifest.json              kind, schema version, config, seed, revision, counts, shards + sha256
    <split>/shard_00000.h5     HDF5 shards (pretrain: splits train and val; explore: train)
    preview.rrd                a rerun recording of a few samples

Every time point (a pretraining frame, or one state of a trajectory) stores the same arrays,
named by :data:`POINT_KEYS`; ``N`` is the number of name slots (objects, then fixtures, padded
with empty names):

==================  ===================  ====================================================
key                 shape, dtype         meaning
==================  ===================  ====================================================
obs/rgb             (H, W, 3) uint8      camera image
obs/depth           (H, W) uint16        depth in millimetres (0 = no surface)
obs/seg             (H, W) int32         segmentation ids
obs/masks           (N, H, W) bool       true mask of every name
camera/K            (3, 3) float64       intrinsics (OpenCV)
camera/extrinsic    (3, 4) float64       world -> camera
state/poses         (N, 7) float32       position and wxyz quaternion of every body
state/boxes         (N, 2, 3) float64    world AABB (lo, hi) of every body
state/flags         (N, 2) bool          Cooked, Soaked
state/contacts      (N, N) bool          touching pairs (symmetric)
state/held          () int8              slot of the held object, -1 for none
labels/unary        (N, U) int8          1 / 0 per unary predicate, -1 for an empty slot
labels/binary       (N, N, B) int8       1 / 0 per binary predicate of (x, y), -1 on the diagonal
==================  ===================  ====================================================

Pretraining shards stack these over frames at the file root (leading axis F) and add
``objects/{names,categories,instances}`` (F, N) and ``frames/{seed,scene,arrangement}`` (F,).
Exploration shards hold one ``traj_<i>`` group per trajectory, as ManiSkill's trajectory files
do: the arrays above stacked over T + 1 states, ``objects/*`` (N,), ``actions/{skill,target,
pixel,point}`` (T, ...), ``success`` (T,) (the skill's outcome), ``reason`` (T,),
``terminated`` / ``truncated`` (T,), ``predicates`` (T + 1, P) with the atom keys in
``predicates.attrs["atoms"]``, and the trajectory's ``seed``, ``layout`` and ``episode_id`` as
attributes.
"""

from __future__ import annotations

from ..symbols import BINARY, UNARY

SCHEMA_VERSION = 1
KINDS = ("pretrain", "explore")
MANIFEST = "manifest.json"
PREVIEW = "preview.rrd"
PARTIAL = ".partial"
DEPTH_SCALE = 1000.0          # stored depth units per metre (millimetres)
#: Skills in the order of their ids (the same as :data:`gentp_cli.sim.skills.SKILLS`).
SKILLS = ("pick", "place", "pour")
#: Fixtures in slot order (the same as :data:`gentp_cli.sim.spec.FIXTURE_TYPES`).
FIXTURES = ("counter", "sink", "stove", "microwave", "table")
#: Reason recorded when the target has no visible pixel (the skill is not run).
NOT_VISIBLE = "target not visible"
FLAGS = ("cooked", "soaked")
SPLIT_IDS = {"train": 0, "val": 1}

POINT_KEYS = ("obs/rgb", "obs/depth", "obs/seg", "obs/masks", "camera/K", "camera/extrinsic",
              "state/poses", "state/boxes", "state/flags", "state/contacts", "state/held",
              "labels/unary", "labels/binary")
OBJECT_KEYS = ("objects/names", "objects/categories", "objects/instances")
#: Keys compressed with gzip (images and masks); the rest are small.
IMAGE_KEYS = ("obs/rgb", "obs/depth", "obs/seg", "obs/masks")

__all__ = ["SCHEMA_VERSION", "KINDS", "MANIFEST", "PREVIEW", "PARTIAL", "DEPTH_SCALE", "SKILLS", "FIXTURES",
           "NOT_VISIBLE", "FLAGS", "SPLIT_IDS", "POINT_KEYS", "OBJECT_KEYS", "IMAGE_KEYS", "UNARY", "BINARY",
           "shard_file"]


def shard_file(split: str, index: int) -> str:
    """Path of a shard relative to the dataset folder: ``train/shard_00003.h5``."""
    return f"{split}/shard_{index:05d}.h5"
