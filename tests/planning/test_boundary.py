"""The objects' boundaries γ(s): closed, convex, unit inward normals, the dumbbell's hull."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wambat.config import load_object
from wambat.errors import InputError
from wambat.model.objects import dumbbell_ball_offset
from wambat.planning.boundary import boundary_of, contact_samples


@pytest.mark.parametrize("name", ["pingpong", "dumbbell", "square"])
def test_boundary_is_a_closed_counterclockwise_arc_length_curve(name):
    obj = load_object(name)
    b = boundary_of(obj.shape, obj.geometry)
    s = np.linspace(0.0, b.length, 4001)
    gamma, n_in = b.evaluate(s)
    steps = np.linalg.norm(np.diff(gamma, axis=0), axis=1)
    # arc length: the chord of each step is its length (to the curvature's second order)
    assert np.allclose(steps, b.length / 4000, rtol=1e-3)
    assert np.allclose(gamma[0], gamma[-1], atol=1e-12)           # closed
    assert np.allclose(np.linalg.norm(n_in, axis=1), 1.0)
    # counterclockwise: positive signed area (shoelace)
    area = 0.5 * np.sum(gamma[:-1, 0] * gamma[1:, 1] - gamma[1:, 0] * gamma[:-1, 1])
    assert area > 0
    # the normal points into the object and the curve is convex: every boundary point lies
    # on the inner side of every tangent line, n̂(s)ᵀ(γ(s') − γ(s)) ≥ 0
    sub = slice(None, None, 40)
    support = np.einsum("ik,ijk->ij", n_in[sub], gamma[None, :, :] - gamma[sub, None, :])
    assert support.min() > -1e-9


def test_dumbbell_boundary_is_the_convex_hull_of_its_balls_and_bar():
    obj = load_object("dumbbell")
    g = obj.geometry
    b = boundary_of("dumbbell", g)
    gamma, n_in = b.evaluate(np.linspace(0.0, b.length, 2000, endpoint=False))
    r, d = g["ball_diameter"] / 2, dumbbell_ball_offset(g)
    a = np.linspace(0, 2 * math.pi, 721)
    balls = np.concatenate([np.stack([c + r * np.cos(a), r * np.sin(a)], -1) for c in (-d, d)])
    # every point of both balls lies inside (or on) the hull ...
    inside = np.einsum("ik,ijk->ij", n_in, balls[None] - gamma[:, None])
    assert inside.min() > -1e-12
    # ... and every hull point lies on a ball or on the common tangents y = ±r
    dist = np.min(np.linalg.norm(gamma[:, None] - balls[None], axis=-1), axis=1)
    on_tangent = (np.abs(np.abs(gamma[:, 1]) - r) < 1e-12) & (np.abs(gamma[:, 0]) <= d)
    assert np.all(on_tangent | (dist < 2 * math.pi * r / 720))
    assert b.length == pytest.approx(4 * d + 2 * math.pi * r)


@pytest.mark.parametrize("name", ["pingpong", "dumbbell", "square"])
def test_contact_for_a_normal_is_the_support_point_of_the_posed_boundary(name):
    """c lies on γ and the bat's line through c with normal n̂ leaves the whole object on
    the side n̂ points to (a supporting line), for every sampled normal; c = o_o + r_o."""
    obj = load_object(name)
    b = boundary_of(obj.shape, obj.geometry)
    centre, theta = np.array([1.0, 2.0]), 0.3
    cs = contact_samples(b, obj.geometry, 90, centre, theta)
    gamma, _ = b.evaluate(np.linspace(0.0, b.length, 4000, endpoint=False))
    R = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    world = centre + gamma @ R.T
    assert np.allclose(cs.c - cs.r_o, centre)
    assert np.min(np.linalg.norm(cs.c[:, None] - world[None], axis=-1), axis=1).max() < 1e-4
    side = np.einsum("ik,ijk->ij", cs.n, world[None] - cs.c[:, None])
    assert side.min() > -1e-12
    assert np.allclose(np.linalg.norm(cs.n, axis=1), 1.0)


def test_square_corner_takes_every_normal_of_its_cone():
    obj = load_object("square")
    b = boundary_of("square", obj.geometry)
    cs = contact_samples(b, obj.geometry, 8, np.zeros(2), 0.0)
    h = obj.geometry["edge"] / 2
    assert np.allclose(np.abs(cs.r_o), h)                    # every sample is a corner
    assert len({tuple(np.sign(r)) for r in cs.r_o}) == 4


def test_unknown_shape_is_named():
    with pytest.raises(InputError, match="shape = 'cube'"):
        boundary_of("cube", {})
