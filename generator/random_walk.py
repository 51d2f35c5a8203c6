"""Random-trajectory mode: Gaussian latent samples, interpolated (the paper's "simplest way").

"Randomly sample the prior distribution (centered isotropic 3D Gaussian) as a proxy for the
learned latent space, interpolate the samples, concatenate the target valence label at each
datapoint, and finally decode them"; the sampling radius is used as the standard deviation. By
default the walk starts and ends at the origin, like the torus longitudes, for a clear onset and
offset. Seeded: the same seed gives the same trajectory.
"""
from __future__ import annotations

import numpy as np

from generator.interpolate import bspline_path, steps_for_radius
from generator.torus import LATENT_DIM, SamplingError, check_radius

DEFAULT_POINTS = 20


def check_points(n_points: int, *, through_origin: bool = True) -> int:
    """``n_points`` as an int, or a SamplingError unless it is an integer >= 2 (>= 3 through the origin)."""
    if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) or n_points < 2:
        raise SamplingError(f"a random trajectory needs an integer number of points >= 2, got {n_points!r}")
    if through_origin and n_points < 3:
        raise SamplingError("a random trajectory through the origin needs at least 3 points")
    return int(n_points)


def random_points(n_points: int, sigma: float, seed: int, *, through_origin: bool = True) -> np.ndarray:
    """``n_points`` samples of N(0, sigma^2 I) in the 3-d latent space, shape ``(n_points, 3)``;
    with ``through_origin`` the first and last are replaced by the origin."""
    n_points = check_points(n_points, through_origin=through_origin)
    sigma = check_radius(sigma)
    rng = np.random.default_rng(seed)
    points = rng.normal(0.0, sigma, size=(int(n_points), LATENT_DIM))
    if through_origin:
        points[0] = points[-1] = 0.0
    return points


def random_trajectory(n_points: int, sigma: float, seed: int, *, through_origin: bool = True) -> np.ndarray:
    """A seeded random latent path, one point per frame, shape ``(frames, 3)``, interpolated with the
    torus rule's steps per segment for ``sigma`` as the radius (15 for 3, 20 for 4, 25 for 5)."""
    points = random_points(n_points, sigma, seed, through_origin=through_origin)
    return bspline_path(points, steps_for_radius(sigma))
