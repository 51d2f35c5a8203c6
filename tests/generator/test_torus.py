"""Horn-torus longitudes, their B-spline interpolation and the random-walk mode."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from generator.decode import check_valence
from generator.interpolate import bspline_path, n_frames_for, steps_for_radius
from generator.random_walk import random_points, random_trajectory
from generator.torus import AXES, SamplingError, check_radius, longitude_points, torus_grid


@pytest.mark.parametrize("axis", AXES)
@pytest.mark.parametrize("radius", [3.0, 4.0, 5.0, 0.7])
def test_longitudes_lie_on_the_horn_torus(radius, axis):
    """Every point lies on the horn torus with R = r = radius / 2 around the named axis."""
    a = AXES.index(axis)
    others = [d for d in range(3) if d != a]
    grid = torus_grid(radius, axis)
    assert grid.shape == (8, 20, 3)
    rho = np.linalg.norm(grid[..., others], axis=-1)  # distance from the axis
    np.testing.assert_allclose((rho - radius / 2) ** 2 + grid[..., a] ** 2, (radius / 2) ** 2, atol=1e-12)


def test_each_longitude_starts_and_ends_at_the_origin_and_reaches_the_radius():
    """A longitude is 20 points, the first and last exactly the origin, the farthest near `radius`."""
    for k in range(8):
        points = longitude_points(4.0, "LD2", k)
        assert points.shape == (20, 3)
        assert np.array_equal(points[0], np.zeros(3)) and np.array_equal(points[-1], np.zeros(3))
        distance = np.linalg.norm(points, axis=1)
        assert 0.99 * 4.0 < distance.max() <= 4.0


def test_the_eight_longitudes_are_meridians_at_equal_angles_around_the_axis():
    """Longitude k lies in the plane of the axis and the direction at angle 2 pi k / 8 (LD3 axis: LD1, LD2)."""
    for k in range(8):
        points = longitude_points(3.0, "LD3", k)
        phi = np.arctan2(points[1:-1, 1], points[1:-1, 0])
        np.testing.assert_allclose(np.mod(phi - 2 * np.pi * k / 8 + np.pi, 2 * np.pi) - np.pi, 0, atol=1e-9)
        assert np.ptp(points[:, 2]) > 2.9  # the circle spans the tube diameter along the axis


def test_frame_counts_are_the_papers_and_match_its_generated_animations(rebl_dir):
    """15/20/25 steps per segment for radius 3/4/5 give 285/380/475 frames, the lengths of the paper's files."""
    expected = {"low": 285, "medium": 380, "high": 475}
    for a_cond, radius in (("low", 3), ("medium", 4), ("high", 5)):
        path = bspline_path(longitude_points(radius, "LD1", 0), steps_for_radius(radius))
        assert len(path) == n_frames_for(20, steps_for_radius(radius)) == expected[a_cond]
        for f in (rebl_dir / "generated_animations").glob(f"*_{a_cond}_LD*.csv"):
            assert len(pd.read_csv(f)) == len(path), f.name


def test_interpolation_keeps_the_ends_and_passes_through_every_point():
    """The interpolated path starts and ends exactly at the origin and passes within one step of every point."""
    points = longitude_points(5.0, "LD1", 3)
    path = bspline_path(points, 25)
    assert np.array_equal(path[0], points[0]) and np.array_equal(path[-1], points[-1])
    step = np.linalg.norm(np.diff(path, axis=0), axis=1).max()
    nearest = np.linalg.norm(path[None, :, :] - points[:, None, :], axis=2).min(axis=1)
    assert nearest.max() < step
    # Similar latent distance per frame at every radius, as the paper intends.
    speeds = [np.linalg.norm(np.diff(bspline_path(longitude_points(r, "LD1", 0), steps_for_radius(r)), axis=0),
                             axis=1).mean() for r in (3, 4, 5)]
    assert np.ptp(speeds) < 0.01 * np.mean(speeds)


def test_closed_paths_are_smooth_through_the_origin():
    """Periodic ends: the velocity leaving the origin equals the velocity arriving at it."""
    path = bspline_path(longitude_points(3.0, "LD2", 1), 15)
    np.testing.assert_allclose(path[1] - path[0], path[-1] - path[-2], atol=1e-3)


def test_random_walk_is_seeded_and_starts_and_ends_at_the_origin():
    """The same seed gives the same path, another seed another; both ends are the origin."""
    a, b, c = random_trajectory(12, 3.0, seed=7), random_trajectory(12, 3.0, seed=7), random_trajectory(12, 3.0, seed=8)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert len(a) == 11 * 15
    assert np.array_equal(a[0], np.zeros(3)) and np.array_equal(a[-1], np.zeros(3))


def test_random_points_have_the_radius_as_standard_deviation():
    """Random-mode samples are N(0, sigma^2 I) with sigma = the radius."""
    points = random_points(4000, 2.0, seed=1, through_origin=False)
    np.testing.assert_allclose(points.std(axis=0), 2.0, rtol=0.05)
    np.testing.assert_allclose(points.mean(axis=0), 0.0, atol=0.1)


@pytest.mark.parametrize("call, message", [
    (lambda: longitude_points(0, "LD1", 0), "radius must be a finite number > 0, got 0"),
    (lambda: longitude_points(-2, "LD1", 0), "radius must be a finite number > 0"),
    (lambda: check_radius(float("nan")), "radius must be a finite number > 0"),
    (lambda: check_radius("big"), "radius must be a number > 0, got 'big'"),
    (lambda: longitude_points(3, "LD4", 0), "axis must be one of LD1, LD2, LD3, got 'LD4'"),
    (lambda: longitude_points(3, "LD1", 9), "longitude must be an integer 0-7, got 9"),
    (lambda: longitude_points(3, "LD1", -1), "longitude must be an integer 0-7, got -1"),
    (lambda: longitude_points(3, "LD1", 1.5), "longitude must be an integer 0-7, got 1.5"),
    (lambda: check_valence(1.5), "valence must be in [0, 1]"),
    (lambda: check_valence(-0.1), "valence must be in [0, 1]"),
    (lambda: random_trajectory(1, 3.0, seed=0), "needs an integer number of points >= 2"),
    (lambda: bspline_path(np.zeros((5, 3)), 0), "steps per segment must be an integer >= 1"),
])
def test_bad_sampling_arguments_give_clear_errors(call, message):
    """Each bad argument raises a SamplingError that names the argument and what was expected."""
    with pytest.raises(SamplingError) as info:
        call()
    assert message in str(info.value)
