"""Horn-torus latent trajectories (the paper's Section "Conditional sampling of the latent space").

A horn torus centred at the latent origin, its central axis parallel to LD1, LD2 or LD3, with
tube radius r equal to the major radius R = radius / 2: every tube circle touches the origin and
its outer point lies at distance ``radius`` from it, "as if the whole torus is enclosed in a
sphere" of that radius. A longitude is one tube circle (a meridian): 20 latent points that start
and end at the origin, where the decoder gives the neutral StandInit-like posture, so that every
animation has a clear onset and offset. 8 longitudes sit at equal angles around the axis.
"""
from __future__ import annotations

import numpy as np

AXES: tuple[str, ...] = ("LD1", "LD2", "LD3")
N_LONGITUDES = 8       # circles per torus (the paper's Fig. "torus grid")
POINTS_PER_CIRCLE = 20  # latent points per circle, first and last at the origin
LATENT_DIM = 3


class SamplingError(ValueError):
    """A sampling argument (radius, axis, longitude, valence, points) outside what is allowed."""


def check_radius(radius: float) -> float:
    """``radius`` as a float, or a :class:`SamplingError` unless it is a finite number > 0."""
    try:
        value = float(radius)
    except (TypeError, ValueError):
        raise SamplingError(f"radius must be a number > 0, got {radius!r}") from None
    if not (np.isfinite(value) and value > 0):
        raise SamplingError(f"radius must be a finite number > 0, got {radius!r}")
    return value


def check_axis(axis: str) -> int:
    """Index (0, 1, 2) of the latent dimension named ``axis`` ("LD1", "LD2" or "LD3")."""
    if axis not in AXES:
        raise SamplingError(f"axis must be one of {', '.join(AXES)}, got {axis!r}")
    return AXES.index(axis)


def check_longitude(longitude: int, n_longitudes: int = N_LONGITUDES) -> int:
    """``longitude`` as an int in ``0 .. n_longitudes - 1``, or a :class:`SamplingError`."""
    if isinstance(longitude, bool) or not isinstance(longitude, (int, np.integer)):
        raise SamplingError(f"longitude must be an integer 0-{n_longitudes - 1}, got {longitude!r}")
    if not 0 <= int(longitude) < n_longitudes:
        raise SamplingError(f"longitude must be an integer 0-{n_longitudes - 1}, got {longitude}")
    return int(longitude)


def longitude_points(radius: float, axis: str, longitude: int, *, n_points: int = POINTS_PER_CIRCLE,
                     n_longitudes: int = N_LONGITUDES) -> np.ndarray:
    """The ``n_points`` latent points of one longitude, shape ``(n_points, 3)``.

    Point j is at tube angle theta_j = pi + 2 pi j / (n_points - 1), so points 0 and
    ``n_points - 1`` are exactly the origin and the circle is traversed once. The circle lies in
    the plane spanned by the axis and the direction at toroidal angle phi = 2 pi k / n_longitudes.
    """
    radius = check_radius(radius)
    a = check_axis(axis)
    k = check_longitude(longitude, n_longitudes)
    if n_points < 3:
        raise SamplingError(f"a longitude needs at least 3 points, got {n_points}")
    big_r = tube_r = radius / 2.0  # horn torus: R = r, outer surface at R + r = radius
    # The two latent dimensions orthogonal to the axis, in cyclic order (LD3 axis -> LD1, LD2).
    u, v = (a + 1) % LATENT_DIM, (a + 2) % LATENT_DIM
    phi = 2.0 * np.pi * k / n_longitudes
    theta = np.pi + 2.0 * np.pi * np.arange(n_points) / (n_points - 1)
    rho = big_r + tube_r * np.cos(theta)  # distance from the axis; 0 at theta = pi, 3 pi
    points = np.zeros((n_points, LATENT_DIM))
    points[:, u] = rho * np.cos(phi)
    points[:, v] = rho * np.sin(phi)
    points[:, a] = tube_r * np.sin(theta)
    points[0] = points[-1] = 0.0  # exactly the origin, not 1e-16 off it
    return points


def torus_grid(radius: float, axis: str, *, n_points: int = POINTS_PER_CIRCLE,
               n_longitudes: int = N_LONGITUDES) -> np.ndarray:
    """All longitudes of one torus, shape ``(n_longitudes, n_points, 3)``."""
    return np.stack([longitude_points(radius, axis, k, n_points=n_points, n_longitudes=n_longitudes)
                     for k in range(n_longitudes)])
