"""The procedural object library: generators, convex decomposition, manifest and loader.

The simulator only needs the loader API, which imports neither trimesh nor CoACD::

    from gentp_cli.objects import load_library
    lib = load_library()                       # <repo>/assets, or $GENTP_ASSETS
    bowls = lib.of_set("unseen1", "bowl")       # list[Instance]
    objs = lib.resolve("seen")                 # a set name, or instance names
    body_centre(lib.instance("pan_0"))         # pan axis in its object frame (handle at +X)

Building is :func:`gentp_cli.objects.library.run_assets_build` (``gentp assets build``).
"""

from .catalog import CATEGORIES, SET_NAMES, SPLITS
from .manifest import Instance, Library, body_centre, load_library

__all__ = ["CATEGORIES", "SET_NAMES", "SPLITS", "Instance", "Library", "body_centre", "load_library"]
