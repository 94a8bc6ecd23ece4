"""Planar geometry of the support polygon, for observations and baselines.

The support polygon is the convex hull of the ground projections of the foot
contact vertices; balance features are signed distances to it (positive inside),
and the capture point of the linear inverted pendulum,
``xi = c + c_dot / omega`` with ``omega = sqrt(g / z_c)``.
"""

from __future__ import annotations

import numpy as np

GRAVITY = 9.81
#: Hand pad orientations (columns: the pad's x, y, z in world axes; the pad's z points
#: out of the pad, into the surface). On a wall facing -x: pad x up; rotate by the
#: wall's yaw for another wall.
PAD_ON_WALL = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
#: On a horizontal top: pad z down, pad x forward.
PAD_ON_TOP = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (Andrew's monotone chain).

    Returns the hull vertices, ``(k, 2)``; fewer than 3 distinct points come back
    as they are (a point or a segment).
    """
    pts = np.unique(np.asarray(points, dtype=float).reshape(-1, 2), axis=0)
    if len(pts) < 3:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = 0.0 if not ab.any() else float(np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def signed_distance(point, hull: np.ndarray) -> float:
    """Distance from the 2-D ``point`` to the boundary of the convex polygon
    ``hull`` (counter-clockwise), positive inside, negative outside. An empty hull
    gives ``-inf``; a point or segment hull gives minus the distance to it."""
    p = np.asarray(point, dtype=float)[:2]
    n = len(hull)
    if n == 0:
        return -np.inf
    if n == 1:
        return -float(np.linalg.norm(p - hull[0]))
    if n == 2:
        return -_segment_distance(p, hull[0], hull[1])
    d = min(_segment_distance(p, hull[i], hull[(i + 1) % n]) for i in range(n))
    inside = all(
        (hull[(i + 1) % n][0] - hull[i][0]) * (p[1] - hull[i][1]) - (hull[(i + 1) % n][1] - hull[i][1]) * (p[0] - hull[i][0]) >= 0
        for i in range(n)
    )
    return d if inside else -d


def rot_z(deg: float) -> np.ndarray:
    """Rotation by ``deg`` degrees about the world z axis."""
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def capture_point(com: np.ndarray, com_velocity: np.ndarray, floor_height: float = 0.0) -> np.ndarray:
    """Instantaneous capture point ``c_xy + c_dot_xy / omega`` on the floor."""
    z = max(float(com[2]) - floor_height, 1e-3)
    omega = np.sqrt(GRAVITY / z)
    return np.asarray(com[:2], dtype=float) + np.asarray(com_velocity[:2], dtype=float) / omega
