#!/usr/bin/env python3
"""Loads mesh files with trimesh, an independent reader, and checks they hold real geometry.

Usage: python3 .ci/trimesh_check.py FILE...   (.glb, .gltf, .obj)
Needs: pip install trimesh numpy scipy pillow   (scipy avoids a logged traceback, pillow is needed for OBJ
files with texture coordinates).

For each file: at least one vertex and one face, every position finite, every face index in range; the
vertex normals trimesh read (when present) finite. Prints one line per file and exits 1 if any check
fails, 2 on bad usage.
"""

import sys


def check(path):
    """Returns (ok, details) for one file."""
    import numpy as np
    import trimesh

    # process=False keeps the file's vertices as they are (no merging), so the counts are the file's.
    loaded = trimesh.load(path, process=False, force="mesh")
    if not isinstance(loaded, trimesh.Trimesh):
        return False, f"loaded as {type(loaded).__name__}, not a mesh"
    v = np.asarray(loaded.vertices)
    f = np.asarray(loaded.faces)
    details = f"{len(v)} vertices, {len(f)} faces"
    if len(v) == 0 or len(f) == 0:
        return False, details
    if not np.isfinite(v).all():
        return False, details + ", non-finite positions"
    if f.min() < 0 or f.max() >= len(v):
        return False, details + f", face index out of range ({f.min()}..{f.max()})"
    if not np.isfinite(np.asarray(loaded.vertex_normals)).all():
        return False, details + ", non-finite vertex normals"
    uv = getattr(loaded.visual, "uv", None)
    if uv is not None:
        if not np.isfinite(np.asarray(uv)).all():
            return False, details + ", non-finite texture coordinates"
        details += f", {len(uv)} uvs"
    return True, details


def main(argv):
    if not argv:
        print("usage: python3 .ci/trimesh_check.py FILE.glb|FILE.gltf|FILE.obj...", file=sys.stderr)
        return 2
    try:
        import trimesh
    except ImportError as e:
        print(f"trimesh_check: {e} (pip install trimesh numpy scipy pillow)", file=sys.stderr)
        return 1
    print(f"trimesh {trimesh.__version__}")
    failed = 0
    for path in argv:
        try:
            ok, details = check(path)
        except Exception as e:  # any reader failure is a failed check
            ok, details = False, f"{type(e).__name__}: {e}"
        print(f"{'ok  ' if ok else 'FAIL'} {path}: {details}")
        failed += 0 if ok else 1
    print(f"trimesh: {len(argv) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
