"""Tests of filsim.shape: curvature, its inverse, Theta and geometric checks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from scipy.spatial.distance import pdist, squareform

from filsim import shape

# --------------------------------------------------------------------------
# shape builders (plain numpy, independent of the code under test)
# --------------------------------------------------------------------------


def build_2d(angles, lengths, origin, orientation):
    """Positions (N, 2) from turning angles (N-2,), bond lengths (N-1,), bead 0 and bond 0 angle."""
    psi = orientation + np.concatenate([[0.0], np.cumsum(angles)])
    bonds = lengths[:, None] * np.stack([np.cos(psi), np.sin(psi)], axis=1)
    return np.vstack([origin, origin + np.cumsum(bonds, axis=0)])


def random_bent_2d(rng, n_beads, rest_length=0.7, sharp=True):
    """Random 2-D shape with turning angles up to +-0.9 pi and 10 % bond strain."""
    angles = rng.uniform(-0.9 * np.pi, 0.9 * np.pi, n_beads - 2)
    if sharp:
        # force a few bends right at the sharp limit, both senses
        idx = rng.choice(n_beads - 2, size=6, replace=False)
        angles[idx] = 0.9 * np.pi * np.array([1, -1, 1, -1, 1, -1])
    lengths = rest_length * (1.0 + rng.uniform(-0.1, 0.1, n_beads - 1))
    origin = rng.normal(scale=3.0, size=2)
    orientation = rng.uniform(-np.pi, np.pi)
    return build_2d(angles, lengths, origin, orientation), angles, lengths, origin, orientation


def random_walk_3d(rng, n_beads, rest_length=1.0):
    """Random 3-D chain of bonds of length ``rest_length`` with moderately correlated bonds."""
    bonds = np.empty((n_beads - 1, 3))
    u = rng.normal(size=3)
    for i in range(n_beads - 1):
        u = u / np.linalg.norm(u)
        bonds[i] = rest_length * u
        u = u + 0.8 * rng.normal(size=3)
    return np.vstack([np.zeros(3), np.cumsum(bonds, axis=0)]) + rng.normal(size=3)


def rotation_2d(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def random_rotation_3d(rng, proper=True):
    """Uniformly random orthogonal 3x3 matrix with determinant +1 (or -1 if not proper)."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if (np.linalg.det(q) > 0) != proper:
        q[:, 0] = -q[:, 0]
    return q


def arc(radius, rest_length, n_beads, clockwise=False):
    """Beads on a circle of ``radius`` spaced by chords of length ``rest_length``."""
    step = 2.0 * np.arcsin(rest_length / (2.0 * radius))
    phi = step * np.arange(n_beads) * (-1.0 if clockwise else 1.0)
    return radius * np.stack([np.cos(phi), np.sin(phi)], axis=1)


def wrapped(angle):
    """Angle difference folded into (-pi, pi], for comparisons across the +-pi cut."""
    return np.angle(np.exp(1j * np.asarray(angle)))


# --------------------------------------------------------------------------
# curvature and its inverse
# --------------------------------------------------------------------------


@pytest.mark.parametrize("n_beads", [50, 257])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_round_trip_positions_curvature_positions(n_beads, seed):
    rng = np.random.default_rng(seed)
    a = 0.7
    pos, angles, lengths, origin, orientation = random_bent_2d(rng, n_beads, a)

    coords = shape.shape_coordinates(pos)
    np.testing.assert_array_equal(coords.origin, pos[0])
    assert abs(wrapped(coords.orientation - orientation)) < 1e-13
    np.testing.assert_allclose(coords.bond_lengths, lengths, rtol=1e-13)
    np.testing.assert_allclose(coords.turning_angles, angles, rtol=0, atol=1e-12)

    kappa = shape.curvature(pos, a)
    np.testing.assert_allclose(kappa * a, coords.turning_angles, rtol=1e-15, atol=0)

    rebuilt = shape.positions_from_curvature(
        kappa, a, coords.origin, coords.orientation, coords.bond_lengths
    )
    assert rebuilt.shape == pos.shape
    scale = max(shape.contour_length(pos), np.abs(pos).max())
    assert np.abs(rebuilt - pos).max() / scale < 1e-12


def test_round_trip_stacked_matches_single():
    rng = np.random.default_rng(11)
    a = 0.5
    stack = np.stack([random_bent_2d(rng, 40, a)[0] for _ in range(4)]).reshape(2, 2, 40, 2)
    coords = shape.shape_coordinates(stack)
    assert coords.origin.shape == (2, 2, 2)
    assert coords.orientation.shape == (2, 2)
    assert coords.bond_lengths.shape == (2, 2, 39)
    kappa = shape.curvature(stack, a)
    assert kappa.shape == (2, 2, 38)
    rebuilt = shape.positions_from_curvature(
        kappa, a, coords.origin, coords.orientation, coords.bond_lengths
    )
    for idx in np.ndindex(2, 2):
        single = shape.shape_coordinates(stack[idx])
        np.testing.assert_array_equal(single.turning_angles, coords.turning_angles[idx])
        np.testing.assert_array_equal(kappa[idx], shape.curvature(stack[idx], a))
        assert np.abs(rebuilt[idx] - stack[idx]).max() < 1e-12 * shape.contour_length(stack[idx])


@pytest.mark.parametrize("seed", [3, 4])
def test_curvature_positions_curvature_with_rest_length_bonds(seed):
    rng = np.random.default_rng(seed)
    a = 0.25
    kappa = rng.uniform(-0.9 * np.pi, 0.9 * np.pi, 100) / a
    pos = shape.positions_from_curvature(kappa, a, [1.0, -2.0], 0.3)
    np.testing.assert_array_equal(pos[0], [1.0, -2.0])
    bonds = np.diff(pos, axis=0)
    np.testing.assert_allclose(np.linalg.norm(bonds, axis=1), a, rtol=1e-14)
    assert abs(np.arctan2(bonds[0, 1], bonds[0, 0]) - 0.3) < 1e-14
    np.testing.assert_allclose(shape.curvature(pos, a), kappa, rtol=0, atol=1e-11)
    # broadcasting: one profile, several origins and orientations
    many = shape.positions_from_curvature(kappa, a, [[0.0, 0.0], [1.0, -2.0]], [0.0, 0.3])
    assert many.shape == (2, 102, 2)
    np.testing.assert_allclose(many[1], pos, rtol=0, atol=1e-13)


# --------------------------------------------------------------------------
# invariance
# --------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [5, 6, 7])
def test_kappa_theta_invariant_2d_and_reflection_flips_sign(seed):
    rng = np.random.default_rng(seed)
    a = 1.3
    pos = random_bent_2d(rng, 60, a, sharp=False)[0]
    kappa = shape.curvature(pos, a)
    th = shape.theta(pos)
    assert isinstance(th, float)

    moved = pos @ rotation_2d(rng.uniform(-np.pi, np.pi)).T + rng.normal(scale=10.0, size=2)
    np.testing.assert_allclose(shape.curvature(moved, a), kappa, rtol=0, atol=1e-11)
    assert abs(wrapped(shape.theta(moved) - th)) < 1e-11

    mirrored = moved * np.array([-1.0, 1.0])
    np.testing.assert_allclose(shape.curvature(mirrored, a), -kappa, rtol=0, atol=1e-11)
    assert abs(wrapped(shape.theta(mirrored) + th)) < 1e-11
    assert abs(th) > 1e-3  # the sign flip is not trivially satisfied by theta = 0


@pytest.mark.parametrize("seed", [8, 9])
def test_kappa_theta_invariant_3d(seed):
    rng = np.random.default_rng(seed)
    a = 1.0
    pos = random_walk_3d(rng, 80, a)
    kappa = shape.curvature(pos, a)
    th = shape.theta(pos)
    assert np.all(kappa >= 0.0) and 0.0 <= th <= np.pi
    for proper in (True, False):  # a 3-D reflection leaves the unsigned values alone
        moved = pos @ random_rotation_3d(rng, proper).T + rng.normal(scale=10.0, size=3)
        np.testing.assert_allclose(shape.curvature(moved, a), kappa, rtol=0, atol=1e-11)
        assert abs(shape.theta(moved) - th) < 1e-11


def test_3d_planar_shape_matches_unsigned_2d():
    rng = np.random.default_rng(10)
    a = 0.8
    pos2 = random_bent_2d(rng, 30, a)[0]
    pos3 = np.column_stack([pos2, np.zeros(len(pos2))]) @ random_rotation_3d(rng).T
    np.testing.assert_allclose(
        shape.curvature(pos3, a), np.abs(shape.curvature(pos2, a)), rtol=0, atol=1e-11
    )
    assert abs(shape.theta(pos3) - abs(shape.theta(pos2))) < 1e-11


# --------------------------------------------------------------------------
# analytic cases
# --------------------------------------------------------------------------


@pytest.mark.parametrize("radius", [0.6, 3.0, 40.0])
def test_circular_arc_curvature(radius):
    # A regular polygon inscribed in a circle: every bond subtends the central
    # angle 2 asin(a / 2R), and the turning angle equals that angle exactly,
    # so kappa = 2 asin(a / 2R) / a (-> 1/R for a << R).
    a = 0.5
    expected = 2.0 * np.arcsin(a / (2.0 * radius)) / a
    ccw = arc(radius, a, 20)
    # (absolute tolerance: for large R the bead coordinates, of size R, carry
    # rounding errors R * eps that perturb the bond directions by about R eps / a)
    np.testing.assert_allclose(shape.curvature(ccw, a) * a, expected * a, rtol=1e-12, atol=1e-13)
    cw = arc(radius, a, 20, clockwise=True)
    np.testing.assert_allclose(shape.curvature(cw, a) * a, -expected * a, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(shape.contour_length(ccw), 19 * a, rtol=1e-12)
    # the same arc in a tilted plane in 3-D: unsigned, same magnitude
    rng = np.random.default_rng(12)
    tilted = np.column_stack([ccw, np.zeros(20)]) @ random_rotation_3d(rng).T
    np.testing.assert_allclose(shape.curvature(tilted, a) * a, expected * a, rtol=1e-11, atol=1e-12)
    if radius == 40.0:
        np.testing.assert_allclose(shape.curvature(ccw, a), 1.0 / radius, rtol=1e-4)


def test_straight_filament():
    a = 0.3
    line = np.column_stack([a * np.arange(33), np.zeros(33)])
    np.testing.assert_array_equal(shape.curvature(line, a), 0.0)
    assert shape.theta(line) == 0.0
    assert shape.self_crossing(line) is False
    rng = np.random.default_rng(13)
    direction3 = rng.normal(size=3)
    line3 = np.outer(a * np.arange(33), direction3 / np.linalg.norm(direction3)) + 2.0
    assert np.abs(shape.curvature(line3, a)).max() < 1e-7
    assert shape.theta(line3) < 1e-7
    tilted = line @ rotation_2d(0.77).T + [3.0, -1.0]
    np.testing.assert_allclose(shape.curvature(tilted, a), 0.0, atol=1e-13)
    assert abs(shape.theta(tilted)) < 1e-13


@pytest.mark.parametrize("n_beads", [3, 9, 101])
def test_semicircle_theta(n_beads):
    # Beads on a semicircle of radius R at alpha_i = -pi/2 + i*delta, delta = pi/(N-1),
    # traversed counter-clockwise from (0, -R) to (0, R). The end-to-end vector is
    # (0, 2R). The top bond is the chord from alpha = pi/2 - delta to pi/2, whose
    # direction is the tangent at the mid angle pi/2 - delta/2:
    #   u = (-sin(pi/2 - delta/2), cos(pi/2 - delta/2)) = (-cos(delta/2), sin(delta/2)).
    # cross_z(e, u) = 0 * sin(delta/2) - 2R * (-cos(delta/2)) = 2R cos(delta/2),
    # dot(e, u) = 2R sin(delta/2), so Theta = atan2(cos(d/2), sin(d/2)) = pi/2 - delta/2,
    # which tends to the continuum value pi/2 (tangent perpendicular to the diameter).
    radius = 2.5
    delta = np.pi / (n_beads - 1)
    alpha = -np.pi / 2 + delta * np.arange(n_beads)
    semi = radius * np.stack([np.cos(alpha), np.sin(alpha)], axis=1)
    expected = np.pi / 2 - delta / 2
    assert shape.theta(semi) == pytest.approx(expected, abs=1e-13)
    # the mirror image (clockwise) has the opposite sign; in 3-D it is unsigned
    assert shape.theta(semi * [-1.0, 1.0]) == pytest.approx(-expected, abs=1e-13)
    semi3 = np.column_stack([semi, np.zeros(n_beads)])
    assert shape.theta(semi3) == pytest.approx(expected, abs=1e-13)


def test_theta_simple_cases_and_range():
    # L shape turning clockwise: e = (1, 1), u = (1, 0): cross = -1, dot = 1
    ell = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    assert shape.theta(ell) == pytest.approx(-np.pi / 4, abs=1e-15)
    assert shape.curvature(ell, 1.0)[0] == pytest.approx(-np.pi / 2, abs=1e-15)
    # top bond pointing back along e with a negative zero: atan2 would give -pi
    hairpin = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, -0.0]])
    assert shape.theta(hairpin) == np.pi
    assert shape.turning_angles(hairpin)[0] == np.pi
    # stacks give arrays
    out = shape.theta(np.stack([ell, hairpin]))
    assert out.shape == (2,)
    np.testing.assert_allclose(out, [-np.pi / 4, np.pi])


# --------------------------------------------------------------------------
# self-crossing
# --------------------------------------------------------------------------


def figure_eight(n_beads):
    # x = sin 2t, y = sin t passes the origin at t = 0 and t = pi with
    # velocities (2, 1) and (2, -1): a transversal crossing.
    t = np.linspace(-0.5, np.pi + 0.5, n_beads)
    return np.column_stack([np.sin(2 * t), np.sin(t)])


def spiral(n_beads, turns=4.0):
    phi = np.linspace(np.pi, np.pi + 2 * np.pi * turns, n_beads)
    return 0.1 * np.column_stack([phi * np.cos(phi), phi * np.sin(phi)])


@pytest.mark.parametrize("n_beads", [20, 201])
def test_self_crossing_figure_eight_spiral_line(n_beads):
    assert shape.self_crossing(figure_eight(n_beads)) is True
    assert shape.self_crossing(spiral(n_beads)) is False
    line = np.column_stack([np.arange(n_beads), np.zeros(n_beads)])
    assert shape.self_crossing(line) is False
    stacked = shape.self_crossing(np.stack([figure_eight(n_beads), spiral(n_beads), line]))
    np.testing.assert_array_equal(stacked, [True, False, False])


def test_self_crossing_touching_and_collinear_2d():
    # the last bead lands on the interior of bond 0: touching counts as crossing
    touch = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 0.0]])
    assert shape.self_crossing(touch) is True
    # bond 4 collinear with bond 0 but disjoint from it
    apart = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [3.0, 1.0], [3.0, 0.0], [4.0, 0.0]])
    assert shape.self_crossing(apart) is False
    # an end (3, 3) of bond 5 lies on the line of bond 0, beyond it; their bounding
    # boxes overlap, so only the on-segment check keeps this from being flagged
    # (both bead orders, so that either bond plays either role)
    beyond = np.array([[0.0, 0.0], [2, 2], [2, 5], [5, 5], [5, -1], [1, -1], [3, 3]])
    assert shape.self_crossing(beyond) is False
    assert shape.self_crossing(beyond[::-1]) is False
    beyond_start = np.array([[0.0, 0.0], [2, 2], [2, 5], [5, 5], [5, 3], [3, 3], [1, -1]])
    assert shape.self_crossing(beyond_start) is False
    assert shape.self_crossing(beyond_start[::-1]) is False
    # bond 4 overlaps bond 0 collinearly
    overlap = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [3.0, 1.0], [3.0, 0.0], [1.0, 0.0]])
    assert shape.self_crossing(overlap) is True
    # a folded-back joint only involves adjacent bonds, which share a bead
    fold = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]])
    assert shape.self_crossing(fold) is False
    # a U with gap 0.5 is not crossing, but is within tol = 0.6
    u_shape = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 0.5], [0.0, 0.5]])
    assert shape.self_crossing(u_shape) is False
    assert shape.self_crossing(u_shape, tol=0.4) is False
    assert shape.self_crossing(u_shape, tol=0.6) is True


def reference_crossing_2d(pos):
    """Brute-force crossing test for generic shapes (no touching) by solving for s, t."""
    n_bonds = len(pos) - 1
    for i in range(n_bonds):
        for k in range(i + 2, n_bonds):
            d1 = pos[i + 1] - pos[i]
            d2 = pos[k + 1] - pos[k]
            mat = np.column_stack([d1, -d2])
            if abs(np.linalg.det(mat)) < 1e-14:
                continue
            s, t = np.linalg.solve(mat, pos[k] - pos[i])
            if 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0:
                return True
    return False


def test_self_crossing_matches_brute_force_2d():
    rng = np.random.default_rng(14)
    outcomes = []
    for _ in range(60):
        angles = rng.normal(scale=0.9, size=13)
        pos = build_2d(angles, rng.uniform(0.5, 1.5, 14), np.zeros(2), 0.0)
        expected = reference_crossing_2d(pos)
        assert shape.self_crossing(pos) is expected
        outcomes.append(expected)
    assert 10 < sum(outcomes) < 50  # both outcomes are exercised


def test_self_crossing_3d_tolerance():
    h = 0.3
    # bond 3 passes over the middle of bond 0 at height h, perpendicular to it:
    # the closest points are interior to both bonds (line-line distance h)
    over = np.array([[0.0, 0, 0], [2.0, 0, 0], [2.0, 2, 0], [1.0, 2, h], [1.0, -1, h]])
    assert shape.self_crossing(over) is False
    assert shape.self_crossing(over, tol=0.99 * h) is False
    assert shape.self_crossing(over, tol=1.01 * h) is True
    # parallel bonds 0 and 2 at distance h
    parallel = np.array([[0.0, 0, 0], [2.0, 0, 0], [2.0, 0, h], [0.5, 0, h]])
    assert shape.self_crossing(parallel, tol=0.99 * h) is False
    assert shape.self_crossing(parallel, tol=1.01 * h) is True
    # an exactly touching planar shape is flagged with the default tol = 0
    touch = np.array([[0.0, 0, 0], [2.0, 0, 0], [2.0, 1, 0], [1.0, 1, 0], [1.0, 0, 0]])
    assert shape.self_crossing(touch) is True
    # a figure eight lifted by a ramp z = 0.01 t passes over itself with a gap of
    # about 0.01 * pi: no crossing at tol = 0, crossing with a tolerance above the gap.
    # (tol must stay below the bond length, about 0.05 here: bonds i and i+2 are
    # never further apart than bond i+1 is long.)
    t = np.linspace(-0.5, np.pi + 0.5, 60)
    lifted = np.column_stack([figure_eight(60), 0.01 * t])
    assert shape.self_crossing(lifted) is False
    assert shape.self_crossing(lifted, tol=0.025) is False
    assert shape.self_crossing(lifted, tol=0.04) is True


def reference_segment_distance(p0, p1, q0, q1):
    """Distance of two segments: minimise the (convex) point-to-segment distance along one."""

    def point_to_q(s):
        x = p0 + s * (p1 - p0)
        d = q1 - q0
        t = np.clip(np.dot(x - q0, d) / np.dot(d, d), 0.0, 1.0)
        return np.linalg.norm(x - (q0 + t * d))

    res = minimize_scalar(point_to_q, bounds=(0.0, 1.0), method="bounded", options={"xatol": 1e-12})
    return min(res.fun, point_to_q(0.0), point_to_q(1.0))


def test_self_crossing_3d_segment_distance_random():
    rng = np.random.default_rng(15)
    for _ in range(40):
        # with 4 beads, bonds 0 and 2 are the only non-adjacent pair
        pos = rng.normal(size=(4, 3))
        dist = reference_segment_distance(pos[0], pos[1], pos[2], pos[3])
        assert shape.self_crossing(pos, tol=dist * (1 - 1e-6)) is False
        assert shape.self_crossing(pos, tol=dist * (1 + 1e-6)) is True


# --------------------------------------------------------------------------
# distances and lengths
# --------------------------------------------------------------------------


def u_shape(a, gap, arm_beads):
    """Left arm down x = 0, one bottom bond of length ``gap``, right arm up x = gap."""
    y = a * np.arange(arm_beads)
    left = np.column_stack([np.zeros(arm_beads), y[::-1]])
    right = np.column_stack([np.full(arm_beads, gap), y])
    return np.vstack([left, right])


def test_min_separation_u_shape():
    rng = np.random.default_rng(16)
    a, gap = 1.0, 1.5
    pos = u_shape(a, gap, 10)
    # beads facing each other across the gap at height k*a are 2k+1 apart in index;
    # within an arm, beads more than 2 apart are at least 3a > gap away
    assert shape.min_separation(pos) == pytest.approx(gap, rel=1e-14)
    assert shape.min_separation(pos, exclude=1) == pytest.approx(gap, rel=1e-14)
    assert shape.min_separation(pos, exclude=0) == pytest.approx(a, rel=1e-14)
    moved = pos @ rotation_2d(rng.uniform(-np.pi, np.pi)).T + rng.normal(size=2)
    assert shape.min_separation(moved) == pytest.approx(gap, rel=1e-12)
    # narrow gap, in 3-D
    narrow = np.column_stack([u_shape(a, 0.2, 8), np.zeros(16)])
    assert shape.min_separation(narrow) == pytest.approx(0.2, rel=1e-14)
    assert shape.min_separation(pos[:3]) == np.inf


def test_min_separation_matches_brute_force():
    rng = np.random.default_rng(17)
    pos = random_walk_3d(rng, 70)
    dist = squareform(pdist(pos))
    idx = np.arange(70)
    for exclude in (0, 2, 5):
        mask = np.abs(idx[:, None] - idx[None, :]) > exclude
        assert shape.min_separation(pos, exclude) == pytest.approx(dist[mask].min(), rel=1e-14)
    stack = np.stack([pos, pos * 2.0])
    np.testing.assert_allclose(
        shape.min_separation(stack),
        [dist[np.abs(idx[:, None] - idx) > 2].min() * k for k in (1, 2)],
    )


def test_lengths_and_strain():
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.1], [1.0 + 0.8, 1.1]])
    assert shape.contour_length(pos) == pytest.approx(2.9, rel=1e-15)
    assert shape.end_to_end(pos) == pytest.approx(np.hypot(1.8, 1.1), rel=1e-15)
    assert shape.max_bond_strain(pos, 1.0) == pytest.approx(0.2, rel=1e-12)
    assert shape.max_bond_strain(pos, 0.9) == pytest.approx(0.2 / 0.9, rel=1e-12)
    triangle = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [3.0, 4.0, 0.0]])
    assert shape.end_to_end(triangle) == pytest.approx(5.0, rel=1e-15)
    assert shape.contour_length(triangle) == pytest.approx(7.0, rel=1e-15)
    assert shape.max_bond_strain(triangle, 3.5) == pytest.approx(0.5 / 3.5, rel=1e-14)
    line = np.column_stack([0.4 * np.arange(11), np.zeros(11)])
    assert shape.max_bond_strain(line, 0.4) < 1e-14
    assert shape.contour_length(line) == pytest.approx(shape.end_to_end(line), rel=1e-15)
    stacked = np.stack([line, 2.0 * line])
    np.testing.assert_allclose(shape.end_to_end(stacked), [4.0, 8.0])
    np.testing.assert_allclose(shape.contour_length(stacked), [4.0, 8.0])
    np.testing.assert_allclose(shape.max_bond_strain(stacked, 0.4), [0.0, 1.0], atol=1e-14)


def test_shape_distance():
    ka = np.array([1.0, 2.0, 3.0])
    kb = np.array([1.0, 0.0, 3.0])
    assert shape.shape_distance(ka, kb, 0.5) == pytest.approx(np.sqrt(2.0), rel=1e-15)
    assert shape.shape_distance(ka, ka, 0.5) == 0.0
    assert shape.shape_distance(kb, ka, 0.5) == shape.shape_distance(ka, kb, 0.5)
    many = np.stack([ka, kb, ka + 1.0])
    np.testing.assert_allclose(
        shape.shape_distance(many, kb, 2.0), [np.sqrt(8.0), 0.0, np.sqrt(22.0)]
    )
    # a discretised arc against the straight filament: sqrt(a (N-2)) kappa
    a = 0.5
    kappa_arc = shape.curvature(arc(4.0, a, 30), a)
    assert shape.shape_distance(kappa_arc, np.zeros(28), a) == pytest.approx(
        np.sqrt(a * 28) * kappa_arc[0], rel=1e-12
    )


# --------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------


def test_bad_input():
    with pytest.raises(ValueError):
        shape.turning_angles(np.zeros((5, 4)))
    with pytest.raises(ValueError):
        shape.turning_angles(np.zeros(5))
    with pytest.raises(ValueError):
        shape.shape_coordinates(np.zeros((5, 3)))
    with pytest.raises(ValueError):
        shape.curvature(np.zeros((5, 2)), 0.0)
    with pytest.raises(ValueError):
        shape.positions_from_curvature(np.zeros(3), 1.0, [0.0, 0.0], 0.0, np.ones(3))
    with pytest.raises(ValueError):
        shape.self_crossing(np.zeros((5, 2)), tol=-1.0)
