"""B-spline interpolation of latent points into one latent point per animation frame.

The paper interpolates the 20 points of a longitude "using B-spline interpolation of 15, 20, 25
steps per segment for radius 3, 4, and 5", increasing the steps with the radius "to keep similar
distances between the points of each interpolant": 19 segments x 15 / 20 / 25 = 285 / 380 / 475
frames, exactly the lengths of the paper's own generated animations. The spline is the C2 cubic
interpolating spline (the paper used Splipy's B-splines; the interpolant is the same curve in
another basis). A closed path (first point = last point, as every longitude) gets periodic end
conditions, so the motion is smooth through the origin too; an open one not-a-knot ends.
SciPy's ``CubicSpline`` computes it: equal to ``make_interp_spline(k=3)`` to 1e-15, and 30x
faster for periodic ends in SciPy 1.17.
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from generator.torus import SamplingError, check_radius

STEPS_PER_RADIUS = 5  # 15, 20, 25 steps per segment for radius 3, 4, 5


def steps_for_radius(radius: float) -> int:
    """Interpolation steps per segment for a sampling radius: 5 x radius, rounded, at least 1."""
    return max(1, int(round(STEPS_PER_RADIUS * check_radius(radius))))


def n_frames_for(n_points: int, steps_per_segment: int) -> int:
    """Frames of a path of ``n_points`` points: one per step of each of its ``n_points - 1`` segments."""
    return (n_points - 1) * steps_per_segment


def bspline_path(points: np.ndarray, steps_per_segment: int) -> np.ndarray:
    """Interpolate ``points`` (n, d) with a cubic B-spline through every point.

    Returns ``(n - 1) * steps_per_segment`` samples, shape ``(frames, d)``, at equal steps of the
    spline's parameter (point i at parameter i); the first sample is ``points[0]`` and the last is
    ``points[-1]`` exactly. With 2 points the path is a straight line, with 3 a parabola.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[0] < 2:
        raise SamplingError(f"interpolation needs at least 2 points of shape (n, d), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise SamplingError("interpolation points must be finite numbers")
    if isinstance(steps_per_segment, bool) or int(steps_per_segment) != steps_per_segment or steps_per_segment < 1:
        raise SamplingError(f"steps per segment must be an integer >= 1, got {steps_per_segment!r}")
    n = points.shape[0]
    frames = n_frames_for(n, int(steps_per_segment))
    if frames < 2:
        return points[[0]].repeat(max(frames, 1), axis=0)
    knots = np.arange(n, dtype=np.float64)
    closed = n > 3 and np.array_equal(points[0], points[-1])
    spline = CubicSpline(knots, points, bc_type="periodic" if closed else "not-a-knot")
    samples = spline(np.linspace(0.0, n - 1.0, frames))
    samples[0], samples[-1] = points[0], points[-1]  # exact ends (rounding of the spline basis)
    return samples
