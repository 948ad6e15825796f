"""The procedural object library: counts and splits, shape variety, graspability, closed meshes,
convex parts that keep cavities open, cached rebuilds, the loader API and mesh import.

The library is built once per session into a temporary folder. When ``assets/`` (or
``$GENTP_ASSETS``) already has a CoACD cache it is copied in first, so the session build is a
cache hit and takes seconds; otherwise it is a cold build (about 1.5 minutes on 2 cores).
"""

from __future__ import annotations

import json
import shutil
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import trimesh

from gentp_cli.errors import UserError
from gentp_cli.objects import CATEGORIES, Instance, body_centre, load_library
from gentp_cli.objects.catalog import catalog
from gentp_cli.objects.colors import MIN_DISTANCE_FROM_COOKED, distance_to_cooked
from gentp_cli.objects.decompose import CoacdParams, run_coacd
from gentp_cli.objects.generators import GENERATORS, generate
from gentp_cli.objects.importer import run_assets_import
from gentp_cli.objects.library import build_library
from gentp_cli.objects.meshes import obj_text, points_in_convex, read_obj, revolve_profile
from gentp_cli.objects.vessels import bowl_profile
from gentp_cli.paths import assets_dir

GRIPPER_WIDTH = 0.065
VESSELS = ("bowl", "pan", "cup", "mug")


@pytest.fixture(scope="session")
def builds(tmp_path_factory):
    """(root, first report, second report, first manifest, second manifest) of two builds."""
    root = tmp_path_factory.mktemp("library")
    real_cache = assets_dir() / "cache" / "coacd"
    if real_cache.is_dir():
        shutil.copytree(real_cache, root / "cache" / "coacd")
    first = build_library(root, progress=False)
    m1 = json.loads((root / "manifest.json").read_text())
    second = build_library(root, progress=False)
    m2 = json.loads((root / "manifest.json").read_text())
    return root, first, second, m1, m2


@pytest.fixture(scope="session")
def lib(builds):
    return load_library(builds[0])


@pytest.fixture()
def lib_copy(builds, tmp_path) -> Path:
    """A private copy of the built library, for tests that import meshes into it."""
    dst = tmp_path / "library"
    shutil.copytree(builds[0], dst)
    return dst


def _mesh(path: Path) -> trimesh.Trimesh:
    return read_obj(path.read_text())


def _by_category(lib, category: str) -> list[Instance]:
    return [i for i in lib.instances.values() if i.category == category]


# ------------------------------------------------------------------------------- counts and splits
def test_counts_per_category_and_split_match_the_paper(lib):
    counts = Counter(i.category for i in lib.instances.values())
    assert counts == {"food": 27, "household": 18, "bowl": 20, "towel": 2, "pan": 1}
    seen = Counter(lib.instances[n].category for n in lib.sets["seen"])
    assert seen == {"food": 20, "household": 13, "bowl": 15, "towel": 2, "pan": 1}
    unseen = Counter(i.category for i in lib.instances.values() if i.split.startswith("unseen"))
    assert unseen == {"food": 7, "household": 5, "bowl": 5}


def test_every_unseen_set_has_each_category_and_the_shared_objects(lib):
    shared = {n for n, i in lib.instances.items() if i.split == "shared"}
    assert shared == {"towel_0", "towel_1", "pan_0"}
    seen_kinds = {lib.instances[n].kind for n in lib.sets["seen"]}
    for set_name in ("seen", "unseen1", "unseen2", "unseen3"):
        members = set(lib.sets[set_name])
        assert shared <= members, set_name
        for category in ("food", "household", "bowl"):
            got = lib.of_set(set_name, category)
            assert got, (set_name, category)
            assert all(i.kind in seen_kinds for i in got), "unseen kinds must also be seen kinds"
    for a in ("unseen1", "unseen2", "unseen3"):
        assert set(lib.sets[a]) & set(lib.sets["seen"]) == shared
        for b in ("unseen1", "unseen2", "unseen3"):
            if a < b:
                assert set(lib.sets[a]) & set(lib.sets[b]) == shared


# ------------------------------------------------------------------------------------- geometry
def test_shapes_really_differ_within_each_category(lib):
    for category in ("food", "household", "bowl"):
        insts = _by_category(lib, category)
        extents = {tuple(round(v, 3) for v in i.extents) for i in insts}
        assert len(extents) == len(insts), f"{category}: some instances have identical extents"
    assert len({i.kind for i in _by_category(lib, "food")}) >= 10
    assert len({i.kind for i in _by_category(lib, "household")}) >= 5
    bowls = _by_category(lib, "bowl")
    rims = [i.extents[0] for i in bowls]
    heights = [i.extents[2] for i in bowls]
    assert max(rims) - min(rims) > 0.02 and max(heights) - min(heights) > 0.01
    shas = {json.loads((lib.root / "manifest.json").read_text())["instances"][i.name]["sha256"] for i in bowls}
    assert len(shas) == len(bowls)


def test_food_and_household_fit_a_top_down_panda_grasp(lib):
    for inst in lib.instances.values():
        x, y, z = inst.extents
        if inst.category == "food":
            assert min(x, y) <= GRIPPER_WIDTH and max(x, y) <= 0.10 and 0.025 <= z <= 0.07, inst.name
        elif inst.category == "household":
            assert min(x, y) <= GRIPPER_WIDTH and 0.04 <= z <= 0.12, inst.name
        elif inst.category == "towel":
            assert 0.14 <= x <= 0.18 and y <= GRIPPER_WIDTH and 0.025 <= z <= 0.035, inst.name
        elif inst.category == "bowl":
            assert 0.12 <= x <= 0.17 + 1e-6 and abs(x - y) < 1e-3, inst.name


def test_meshes_are_closed_in_the_bottom_centre_frame(lib):
    for inst in lib.instances.values():
        mesh = _mesh(inst.visual)
        assert mesh.is_watertight and mesh.volume > 0, inst.name
        lo, hi = mesh.bounds
        assert abs(lo[2]) < 1e-6 and np.allclose((lo[:2] + hi[:2]) / 2, 0, atol=1e-6), inst.name
        assert np.allclose(mesh.extents, inst.extents, atol=1e-5), inst.name


def test_masses_and_colours_are_plausible(lib):
    ranges = {"food": (0.03, 0.3), "household": (0.05, 0.4), "bowl": (0.1, 0.4), "towel": (0.05, 0.15),
              "pan": (0.45, 0.55)}
    for inst in lib.instances.values():
        lo, hi = ranges[inst.category]
        assert lo <= inst.mass <= hi, inst.name
        assert len(inst.color) == 4 and all(0 <= c <= 1 for c in inst.color)
        if inst.category == "food":
            assert distance_to_cooked(inst.color) >= MIN_DISTANCE_FROM_COOKED, inst.name
        if inst.category == "towel":
            assert min(inst.color[:3]) > 0.7, inst.name
    for category in ("food", "household", "bowl"):
        assert len({i.color for i in _by_category(lib, category)}) == len(_by_category(lib, category))


def test_generators_are_deterministic():
    for kind in GENERATORS:
        a, b = generate(kind, 1234), generate(kind, 1234)
        assert obj_text(a.visual) == obj_text(b.visual), kind
    assert obj_text(generate("bowl", 1).visual) != obj_text(generate("bowl", 2).visual)


# -------------------------------------------------------------------------------- convex parts
def test_collision_parts_are_convex_and_small(lib):
    for inst in lib.instances.values():
        assert inst.collision and all(p.is_file() for p in inst.collision), inst.name
        for path in inst.collision:
            part = _mesh(path)
            assert part.is_watertight and len(part.vertices) <= 255, path
            assert part.is_convex or abs(part.convex_hull.volume - part.volume) < 1e-9, path
        assert inst.concave == (inst.kind in VESSELS), inst.name


def _axis_points(inst: Instance) -> np.ndarray:
    """Points on the vessel's axis from 3 mm above its inner floor up to just below the rim."""
    mesh = _mesh(inst.visual)
    v = mesh.vertices
    cx = body_centre(inst)[0]
    assert abs(cx - (v[:, 0].min() + mesh.extents[1] / 2.0)) < 1e-6  # round body; handles only at +X
    on_axis = np.linalg.norm(v[:, :2] - [cx, 0.0], axis=1) < 1e-5
    floor = v[on_axis, 2].max()
    zs = np.linspace(floor + 0.003, mesh.extents[2] - 0.003, 8)
    return np.column_stack([np.full(8, cx), np.zeros(8), zs])


def test_vessel_parts_keep_the_cavity_open(lib):
    for inst in lib.instances.values():
        if inst.kind not in VESSELS:
            continue
        parts = [_mesh(p) for p in inst.collision]
        assert len(parts) > 1, inst.name
        pts = _axis_points(inst)
        blocked = np.zeros(len(pts), bool)
        for part in parts:
            blocked |= points_in_convex(pts, part)
        assert not blocked.any(), f"{inst.name}: cavity filled at heights {pts[blocked, 2]}"


def test_pan_handle_is_graspable_and_recorded(lib):
    pan = lib.instance("pan_0")
    assert pan.grasp_point is not None
    gx, gy, gz = pan.grasp_point
    mesh = _mesh(pan.visual)
    handle = mesh.vertices[mesh.vertices[:, 0] > gx - 0.05]
    assert handle[:, 2].min() >= 0.02 and handle[:, 1].max() - handle[:, 1].min() <= 0.03
    assert abs(gy) < 1e-6 and handle[:, 2].min() < gz < handle[:, 2].max()
    inner = mesh.extents[1] - 2 * 0.004
    assert 0.16 <= inner <= 0.18 and 0.28 <= pan.extents[0] <= 0.32
    assert all(i.grasp_point is None for i in lib.instances.values() if i.category != "pan")


def test_coacd_is_deterministic():
    small = revolve_profile(bowl_profile(0.06, 0.035, 0.006, 0.006, 0.6, 1.0), 16)
    params = CoacdParams(threshold=0.1, max_convex_hull=8, mcts_iterations=30, resolution=500)
    a, b = run_coacd(small, params), run_coacd(small, params)
    assert len(a) > 1 and [obj_text(p) for p in a] == [obj_text(p) for p in b]


# ------------------------------------------------------------------------------------ rebuilds
def test_second_build_is_a_fast_cache_hit_with_identical_instances(builds):
    _root, first, second, m1, m2 = builds
    assert second.coacd_computed == 0 and second.coacd_cached == first.coacd_cached + first.coacd_computed
    assert second.coacd_cached >= 27
    assert second.seconds < 20
    if first.coacd_computed:
        assert second.seconds < first.seconds / 3
    canon = lambda m: json.dumps(m["instances"], sort_keys=True)  # noqa: E731
    assert canon(m1) == canon(m2) and m1["instances_sha256"] == m2["instances_sha256"]
    for key in ("schema_version", "revision", "built_at", "generator_version", "sets"):
        assert key in m2


# ---------------------------------------------------------------------------------- loader API
def test_loader_api(lib, tmp_path):
    inst = lib.instance("bowl_00")
    assert inst.visual.is_absolute() and inst.visual.is_file() and all(p.is_absolute() for p in inst.collision)
    assert set(CATEGORIES) == {i.category for i in lib.instances.values()}
    assert [i.name for i in lib.resolve("unseen2")] == list(lib.sets["unseen2"])
    assert [i.name for i in lib.resolve(["food_apple_00", "bowl_03"])] == ["food_apple_00", "bowl_03"]
    assert [i.name for i in lib.resolve("food_apple_00, bowl_03")] == ["food_apple_00", "bowl_03"]
    with pytest.raises(UserError, match="food_apple_00"):
        lib.instance("food_kiwi_00")
    with pytest.raises(UserError, match="unseen1"):
        lib.of_set("unseen9", "food")
    with pytest.raises(UserError, match="household"):
        lib.of_set("seen", "furniture")
    with pytest.raises(UserError, match="seen"):
        lib.resolve(["food_apple_00", "nope"])
    with pytest.raises(UserError, match="gentp assets build"):
        load_library(tmp_path / "empty")


# -------------------------------------------------------------------------------------- import
def test_import_scales_decomposes_and_registers(lib_copy, tmp_path, capsys):
    box_path, torus_path, glb_path = tmp_path / "box.obj", tmp_path / "ring.stl", tmp_path / "tower.glb"
    trimesh.creation.box(extents=[2.0, 1.0, 1.5]).export(box_path)
    trimesh.creation.torus(major_radius=1.0, minor_radius=0.35).export(torus_path)
    tower = trimesh.Scene([trimesh.creation.box(extents=[0.1, 0.3, 0.05]),
                           trimesh.creation.box(extents=[0.05, 0.4, 0.02])])  # glTF: Y is up
    tower.export(glb_path)
    run_assets_import(box_path, "household", "my_box", "unseen2", lib_copy)
    run_assets_import(torus_path, "food", "my-donut", "seen", lib_copy)
    run_assets_import(glb_path, "bowl", "my_tower", "unseen3", lib_copy)
    assert "imported my_box" in capsys.readouterr().out
    lib2 = load_library(lib_copy)
    box, donut, tower_i = lib2.instance("my_box"), lib2.instance("my-donut"), lib2.instance("my_tower")
    assert np.allclose(box.extents, [0.09, 0.045, 0.0675], atol=1e-4) and len(box.collision) == 1
    assert not box.concave and box.source == f"import:{box_path.resolve()}"
    assert donut.concave and len(donut.collision) > 1
    assert max(donut.extents) <= 0.07 + 1e-6 and min(donut.extents[:2]) <= GRIPPER_WIDTH
    assert tower_i.extents[2] == pytest.approx(0.15, abs=1e-4)  # glTF Y-up became Z-up
    assert "my_box" in [i.name for i in lib2.resolve("unseen2")]
    assert "my-donut" in lib2.sets["seen"] and "my_tower" in lib2.sets["unseen3"]
    assert [i.name for i in lib2.resolve(["my_box"])] == ["my_box"]
    assert len(lib2.instances) == len(catalog()) + 3
    before = json.loads((lib_copy / "manifest.json").read_text())["instances"]
    report = build_library(lib_copy, progress=False)
    after = json.loads((lib_copy / "manifest.json").read_text())["instances"]
    assert report.imported == 3 and report.coacd_computed == 0 and after == before


@pytest.fixture()
def bad_files(tmp_path) -> dict[str, Path]:
    (tmp_path / "notes.obj").write_text("this is not a mesh\n")
    (tmp_path / "noise.glb").write_bytes(b"glTF\x02\x00\x00\x00garbage" * 3)
    (tmp_path / "mesh.txt").write_text("v 0 0 0\n")
    (tmp_path / "a_dir.obj").mkdir()
    good = tmp_path / "good.obj"
    trimesh.creation.box().export(good)
    return {"notes": tmp_path / "notes.obj", "noise": tmp_path / "noise.glb", "txt": tmp_path / "mesh.txt",
            "dir": tmp_path / "a_dir.obj", "good": good, "missing": tmp_path / "missing.obj"}


@pytest.mark.parametrize("case, category, name, split, message", [
    ("missing", "food", "x1", "seen", "does not exist"),
    ("dir", "food", "x1", "seen", "not a file"),
    ("txt", "food", "x1", "seen", "supported are"),
    ("notes", "food", "x1", "seen", "no faces"),
    ("noise", "food", "x1", "seen", "cannot read"),
    ("good", "furniture", "x1", "seen", "valid categories are food, household, bowl, towel, pan"),
    ("good", "food", "x1", "shared", "valid splits are seen, unseen1, unseen2, unseen3"),
    ("good", "food", "bad name!", "seen", "letters, digits"),
    ("good", "bowl", "bowl_00", "seen", "procedural instance"),
])
def test_bad_import_input_is_a_user_error(lib_copy, bad_files, case, category, name, split, message):
    with pytest.raises(UserError, match=message):
        run_assets_import(bad_files[case], category, name, split, lib_copy)
    assert "x1" not in load_library(lib_copy).instances


def test_import_needs_a_built_library(bad_files, tmp_path):
    with pytest.raises(UserError, match="gentp assets build"):
        run_assets_import(bad_files["good"], "food", "x1", "seen", tmp_path / "nowhere")
