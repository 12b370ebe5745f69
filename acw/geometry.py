"""Local ENU geometry and the geodetic conversion shared by every process.

Positions are local East-North-Up metres from the world origin (thesis world, Code 5.1).
The conversion to latitude/longitude uses pymap3d so that the stub's GLOBAL_POSITION_INT
and the companion's goto_location agree exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import pymap3d

Vec3 = tuple[float, float, float]


def distance(a: Vec3, b: Vec3) -> float:
    return math.dist(a, b)


def squared_distance(a: Vec3, b: Vec3) -> float:
    """|a - b|², for comparing distances without the square root."""
    return (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2


def horizontal_distance(a: Sequence[float], b: Sequence[float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def path_length(points: list[Vec3] | tuple[Vec3, ...], start: Vec3 | None = None) -> float:
    """Length of the polyline start → points[0] → … → points[-1]."""
    total = 0.0
    prev = start
    for p in points:
        if prev is not None:
            total += distance(prev, p)
        prev = p
    return total


def is_finite_vec(v: object) -> bool:
    return (
        isinstance(v, (tuple, list))
        and len(v) == 3
        and all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in v)
    )


@dataclass(frozen=True)
class GeoOrigin:
    """The geodetic point that local (0, 0, 0) stands for."""

    lat: float
    lon: float
    alt: float

    def to_geodetic(self, enu: Vec3) -> tuple[float, float, float]:
        """Local ENU metres → (lat deg, lon deg, alt m AMSL)."""
        lat, lon, alt = pymap3d.enu2geodetic(enu[0], enu[1], enu[2], self.lat, self.lon, self.alt)
        return float(lat), float(lon), float(alt)

    def to_enu(self, lat: float, lon: float, alt: float) -> Vec3:
        """(lat deg, lon deg, alt m AMSL) → local ENU metres."""
        e, n, u = pymap3d.geodetic2enu(lat, lon, alt, self.lat, self.lon, self.alt)
        return float(e), float(n), float(u)
