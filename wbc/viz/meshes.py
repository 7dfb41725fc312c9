"""The robot's visual shapes as meshcat geometry: the triangles pinocchio loaded for each mesh, thinned
to a bounded size, and the primitive shapes (docs/visualisation.md).

Meshes are sent as triangle lists (meshcat's ``TriangularMeshGeometry``) taken from the
triangles pinocchio loaded (the coal BVH of each GeometryObject, its meshScale already applied),
not as the mesh files: one path for every format (STL, DAE, OBJ), mirrored scales drawn right side
out, and a bounded size (Baxter's DAE files are 26 MB of XML). A mesh of more than MESH_TRIANGLES
triangles is decimated by vertex clustering to at most that many; if all meshes of a scene together
still have more than SCENE_TRIANGLES, the largest ones are decimated further to one common cap that
keeps the sum within it (:func:`mesh_budget`). A triangle costs about 24 bytes of HTML (float32
vertices, uint32 indices, base64), so the meshes of one scene take at most about 6 MB: a snapshot of
Baxter (409 k triangles loaded, 250 k drawn) is 6.9 MB, one of Talos (159 k loaded, 155 k drawn)
4.8 MB; a replay adds its frames (a 5 s replay at 30 fps: 7.7 MB and 5.8 MB).
meshcat's viewer computes smooth per-vertex normals.
"""

from __future__ import annotations

import coal
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

MESH_TRIANGLES = 20_000  #: most triangles drawn for one mesh (larger ones are decimated)
SCENE_TRIANGLES = 250_000  #: most triangles drawn for all meshes of a scene together


def decimate_mesh(vertices: np.ndarray, faces: np.ndarray, max_triangles: int) -> tuple[np.ndarray, np.ndarray]:
    """A mesh of at most max_triangles triangles like vertices (n, 3) and faces (m, 3): unchanged if
    it is small enough, else vertex clustering on the finest cubic grid (found by bisection on the
    number of cells along the longest side) that leaves at most max_triangles; every cell's vertices
    become their mean, collapsed and repeated triangles are dropped, and the winding is kept."""
    V = np.asarray(vertices, dtype=float).reshape(-1, 3)
    F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    max_triangles = int(max_triangles)
    if len(F) <= max_triangles:
        return V, F
    lo, extent = V.min(axis=0), float(np.ptp(V, axis=0).max())
    if not extent > 0.0 or max_triangles < 1:
        return V[:0], F[:0]
    best, low, high = None, 2, 4096
    while low <= high:
        cells = (low + high) // 2
        mesh = _cluster(V, F, lo, extent / cells)
        if len(mesh[1]) <= max_triangles:
            best, low = mesh, cells + 1
        else:
            high = cells - 1
    return best if best is not None else (V[:0], F[:0])


def _cluster(V: np.ndarray, F: np.ndarray, origin: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    key = np.floor((V - origin) / cell).astype(np.int64)
    side = int(key.max()) + 1
    _, inverse = np.unique((key[:, 0] * side + key[:, 1]) * side + key[:, 2], return_inverse=True)
    inverse = inverse.reshape(-1)
    counts = np.bincount(inverse)
    centre = np.zeros((len(counts), 3))
    np.add.at(centre, inverse, V)
    centre /= counts[:, None]
    G = inverse[F]
    G = G[(G[:, 0] != G[:, 1]) & (G[:, 1] != G[:, 2]) & (G[:, 0] != G[:, 2])]
    G = np.take_along_axis(G, (np.argmin(G, axis=1)[:, None] + np.arange(3)) % 3, axis=1)  # same winding
    n = len(counts)
    if n < 2_000_000:  # one int64 per triangle
        _, first = np.unique((G[:, 0] * n + G[:, 1]) * n + G[:, 2], return_index=True)
    else:
        _, first = np.unique(G, axis=0, return_index=True)
    G = G[np.sort(first)]
    used, G = np.unique(G, return_inverse=True)
    return centre[used], G.reshape(-1, 3)


def capsule_mesh(radius: float, half_length: float, n: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A capsule along z (coal's): n segments around, n // 4 rings per hemisphere; outward winding."""
    m = max(2, n // 4)
    rings = [(half_length + radius * np.cos(t), radius * np.sin(t)) for t in np.linspace(0, np.pi / 2, m + 1)[1:]]
    rings += [(-z, r) for z, r in reversed(rings)]
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    V = [[0.0, 0.0, half_length + radius]]
    for z, r in rings:
        V += [[r * np.cos(a), r * np.sin(a), z] for a in phi]
    V.append([0.0, 0.0, -half_length - radius])
    F, k = [], np.arange(n)
    F += [[0, 1 + i, 1 + j] for i, j in zip(k, np.roll(k, -1), strict=True)]
    for ring in range(len(rings) - 1):
        a, b = 1 + ring * n, 1 + (ring + 1) * n
        for i, j in zip(k, np.roll(k, -1), strict=True):
            F += [[a + i, b + i, b + j], [a + i, b + j, a + j]]
    last, bottom = 1 + (len(rings) - 1) * n, len(V) - 1
    F += [[last + i, bottom, last + j] for i, j in zip(k, np.roll(k, -1), strict=True)]
    return np.array(V), np.array(F)


_TRIANGLES: dict = {}  # (mesh path, scale, vertices, triangles) -> (V, F) as loaded
_DRAWN: dict = {}  # (that key, max triangles) -> (V float32, F uint32) as drawn


def _mesh_key(go) -> tuple:
    geom = go.geometry
    return (str(go.meshPath), tuple(np.asarray(go.meshScale, dtype=float)), int(geom.num_vertices),
            int(geom.num_tris))


def loaded_triangles(go) -> tuple[np.ndarray, np.ndarray]:
    """The triangles pinocchio loaded for a mesh GeometryObject (its coal BVH): vertices (n, 3) in
    the object's frame (m) with its meshScale applied, and faces (m, 3) of vertex indices, wound
    outwards again if the scale mirrors. Kept per mesh file and scale for the next scene."""
    key = _mesh_key(go)
    if key not in _TRIANGLES:
        geom = go.geometry
        V = np.array(geom.vertices(), dtype=float).reshape(-1, 3)
        F = np.array([[t[0], t[1], t[2]] for t in map(geom.tri_indices, range(geom.num_tris))],
                     dtype=np.int64).reshape(-1, 3)
        if len(V) == 0 or len(F) == 0:
            raise ValueError("the mesh has no triangles")
        if F.min() < 0 or F.max() >= len(V):
            raise ValueError("the mesh's triangles index missing vertices")
        if not np.isfinite(V).all():
            raise ValueError("the mesh has vertices that are not finite")
        if np.prod(np.asarray(go.meshScale, dtype=float)) < 0:
            F = F[:, ::-1].copy()
        if len(_TRIANGLES) > 256:
            _TRIANGLES.clear()
        _TRIANGLES[key] = V, F
    return _TRIANGLES[key]


def drawn_mesh(go, max_triangles: int) -> tuple[np.ndarray, np.ndarray]:
    """The mesh of GeometryObject go as drawn: its loaded triangles decimated to at most max_triangles,
    vertices float32 (n, 3) and faces uint32 (m, 3). Kept per mesh and cap for the next scene."""
    key = (_mesh_key(go), int(max_triangles))
    if key not in _DRAWN:
        V, F = decimate_mesh(*loaded_triangles(go), max_triangles)
        if len(F) == 0:
            raise ValueError("the mesh has no triangles left after decimation")
        if len(_DRAWN) > 256:
            _DRAWN.clear()
        _DRAWN[key] = V.astype(np.float32), F.astype(np.uint32)
    return _DRAWN[key]


def is_mesh(go) -> bool:
    """Whether GeometryObject go is a mesh (a coal BVH), not a primitive shape."""
    return isinstance(go.geometry, coal.BVHModelBase)


def local_box(go, mesh_vertices: np.ndarray | None) -> np.ndarray:
    """The 8 corners (8, 3) of the box around GeometryObject go in its own frame (m): the box of
    mesh_vertices (n, 3) if given, else of its primitive shape; (0, 3) for a shape of unknown extent."""
    geom, kind = go.geometry, type(go.geometry).__name__
    if mesh_vertices is not None:
        lo, hi = mesh_vertices.min(axis=0), mesh_vertices.max(axis=0)
    elif kind == "Box":
        hi = np.asarray(geom.halfSide, dtype=float)
        lo = -hi
    elif kind == "Sphere":
        lo, hi = -np.full(3, geom.radius), np.full(3, geom.radius)
    elif kind in ("Cylinder", "Cone", "Capsule"):
        h = geom.halfLength + (geom.radius if kind == "Capsule" else 0.0)
        hi = np.array([geom.radius, geom.radius, h])
        lo = -hi
    elif kind == "Ellipsoid":
        hi = np.asarray(geom.radii, dtype=float)
        lo = -hi
    else:
        return np.zeros((0, 3))
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def primitive_geometry(geom) -> tuple[object, np.ndarray]:
    """(meshcat geometry, rotation (3, 3) from it to the coal shape's frame) of a primitive shape
    (coal's round shapes run along z, meshcat's along y)."""
    kind = type(geom).__name__
    to_z = pin.utils.rotate("x", np.pi / 2)
    if kind == "Box":
        return mg.Box(list(2 * np.asarray(geom.halfSide, dtype=float))), np.eye(3)
    if kind == "Sphere":
        return mg.Sphere(geom.radius), np.eye(3)
    if kind == "Cylinder":
        return mg.Cylinder(2 * geom.halfLength, geom.radius), to_z
    if kind == "Cone":
        return mg.Cylinder(2 * geom.halfLength, radiusTop=0.0, radiusBottom=geom.radius), to_z
    if kind == "Ellipsoid":
        return mg.Ellipsoid(list(np.asarray(geom.radii, dtype=float))), np.eye(3)
    if kind == "Capsule":
        return mg.TriangularMeshGeometry(*capsule_mesh(geom.radius, geom.halfLength)), np.eye(3)
    raise ValueError(f"meshcat cannot draw a {kind}")


def mesh_budget(sizes: dict[int, int]) -> dict[int, int]:
    """The most triangles to draw per mesh, for sizes {index: triangles loaded}: at most
    MESH_TRIANGLES each, and the largest cap common to all meshes that keeps their sum within
    SCENE_TRIANGLES (the small meshes stay whole, the large ones give up triangles)."""
    cap = MESH_TRIANGLES
    if sum(min(n, cap) for n in sizes.values()) > SCENE_TRIANGLES:
        low, high = 12, cap
        while low < high:
            mid = (low + high + 1) // 2
            low, high = (mid, high) if sum(min(n, mid) for n in sizes.values()) <= SCENE_TRIANGLES else (low, mid - 1)
        cap = low
    return {i: min(n, cap) for i, n in sizes.items()}
