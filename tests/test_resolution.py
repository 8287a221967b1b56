"""The one resolution rule reproduces the paper's equations (1)-(3), (5), (7) and (10)-(11)."""

import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from granpack.reference import resolve

angle = st.floats(min_value=20.0, max_value=70.0)
friction = st.floats(min_value=0.0, max_value=25.0)
force = st.floats(min_value=0.0, max_value=1e3)
rad = math.radians


def close(a: float, b: float, scale: float) -> bool:
    return abs(a - b) <= 1e-12 * max(scale, 1.0)


def internal(g1, g2, g3, g4, eps, f1, f2, weight):
    """Resolve an internal particle's load onto its lower-left (F3) and lower-right (F4) supports.

    F1 comes from the upper-left neighbour and pushes down-right at gamma1 + eps below the
    horizontal, F2 from the upper-right pushing down-left (eq. 6).
    """
    t1, t2, t3, t4 = (rad(g) + eps for g in (g1, g2, g3, g4))
    load = (f1 * math.cos(t1) - f2 * math.cos(t2), -f1 * math.sin(t1) - f2 * math.sin(t2) - weight)
    return resolve(load, (math.cos(t3), math.sin(t3)), (-math.cos(t4), math.sin(t4)))


@settings(max_examples=200, deadline=None)
@given(angle, angle, angle, angle, friction, force, force, force)
def test_internal_particle_is_eq7(g1, g2, g3, g4, eps_deg, f1, f2, weight):
    eps = rad(eps_deg)
    assume(math.sin(rad(g3) + rad(g4) + 2 * eps) > 1e-3)
    f3, f4 = internal(g1, g2, g3, g4, eps, f1, f2, weight)
    d = math.sin(rad(g3) + rad(g4) + 2 * eps)
    eq7_f3 = (math.sin(rad(g2) + rad(g4) + 2 * eps) * f2 + math.sin(rad(g1) - rad(g4)) * f1
              + weight * math.cos(rad(g4) + eps)) / d
    eq7_f4 = (math.sin(rad(g1) + rad(g3) + 2 * eps) * f1 + math.sin(rad(g2) - rad(g3)) * f2
              + weight * math.cos(rad(g3) + eps)) / d
    scale = (f1 + f2 + weight) / d
    assert close(f3, eq7_f3, scale)
    assert close(f4, eq7_f4, scale)


@settings(max_examples=200, deadline=None)
@given(angle, angle, angle, angle, force, force)
def test_weightless_frictionless_particle_is_eq2_eq3(g1, g2, g3, g4, f1, f2):
    f3, f4 = internal(g1, g2, g3, g4, 0.0, f1, f2, 0.0)
    d = math.sin(rad(g3 + g4))
    alpha, beta = math.sin(rad(g2 + g4)) / d, math.sin(rad(g1 - g4)) / d
    alpha_, beta_ = math.sin(rad(g1 + g3)) / d, math.sin(rad(g2 - g3)) / d
    assert close(f3, alpha * f2 + beta * f1, (f1 + f2) / d)
    assert close(f4, alpha_ * f1 + beta_ * f2, (f1 + f2) / d)


def border(theta_i, theta_j, eps, phi, f_i, weight):
    """Left border particle: F_i from the upper-right; supports: wall and lower-right contact."""
    ti, tj = rad(theta_i) + eps, rad(theta_j) + eps
    load = (-f_i * math.cos(ti), -f_i * math.sin(ti) - weight)
    wall, below = resolve(load, (math.cos(phi), math.sin(phi)), (-math.cos(tj), math.sin(tj)))
    return below, wall


@settings(max_examples=200, deadline=None)
@given(angle, angle, friction, friction, force, force)
def test_border_particle_is_eq5(theta_i, theta_j, eps_deg, phi_deg, f_i, weight):
    eps, phi = rad(eps_deg), rad(phi_deg)
    ti, tj = rad(theta_i) + eps, rad(theta_j) + eps
    f_next, fb = border(theta_i, theta_j, eps, phi, f_i, weight)
    d = math.sin(tj + phi)
    scale = (f_i + weight) / d
    assert close(f_next, (f_i * math.sin(ti - phi) + weight * math.cos(phi)) / d, scale)
    assert close(fb, (f_i * math.sin(ti + tj) + weight * math.cos(tj)) / d, scale)
    # Eq. (4): the two balances the rule must satisfy.
    assert close(fb * math.cos(phi), f_i * math.cos(ti) + f_next * math.cos(tj), scale)
    assert close(fb * math.sin(phi) + f_next * math.sin(tj), f_i * math.sin(ti) + weight, scale)


@settings(max_examples=200, deadline=None)
@given(angle, angle, force)
def test_weightless_frictionless_border_particle_is_eq1(theta_i, theta_j, f_i):
    f_next, fb = border(theta_i, theta_j, 0.0, 0.0, f_i, 0.0)
    d = math.sin(rad(theta_j))
    assert close(f_next, f_i * math.sin(rad(theta_i)) / d, f_i / d)
    assert close(fb, f_i * math.sin(rad(theta_i + theta_j)) / d, f_i / d)


@settings(max_examples=200, deadline=None)
@given(angle, angle, friction, friction, force, force)
def test_vertical_components_follow_eq10_eq11(theta_i, theta_j, eps_deg, phi_deg, f_i, weight):
    eps, phi = rad(eps_deg), rad(phi_deg)
    ti, tj = rad(theta_i) + eps, rad(theta_j) + eps
    f_next, _ = border(theta_i, theta_j, eps, phi, f_i, weight)
    fy_i, fy_next = f_i * math.sin(ti), f_next * math.sin(tj)
    p = 1 - math.tan(phi) / math.tan(ti)
    q = 1 - math.tan(phi) / (math.tan(tj) + math.tan(phi))
    assert close(fy_next, p * q * fy_i + q * weight, (f_i + weight) / math.sin(tj + phi))
