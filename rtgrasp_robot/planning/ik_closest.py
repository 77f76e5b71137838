"""The closest closed-form IK solution to a seed, searched over joint 7 by branch and bound, compiled.

With joint 7 fixed, the Franka closed form (:mod:`~rtgrasp_robot.planning.analytic_ik`) gives up
to eight solutions, one per branch (two elbow roots of q4, two swivel roots, two shoulders). As
joint 7 sweeps its range each branch traces a curve in joint space, and the closest solution to
the seed is the closest point of these curves that lies inside the limits. Its distance from the
seed changes slowly along most of a curve, but where a branch passes near a shoulder or wrist
singularity (q2 or q5 near 0) joints 1 and 3 (or 5 and 7) swing by up to pi within a few
milliradians of joint 7, and the closest point may lie inside that window; a fixed grid of
joint-7 angles, however fine, steps over it (issue 30).

The search therefore bounds, for every interval between two evaluated joint-7 angles and every
branch, how close any point of the curve between them can be: a point ``p`` on a curve of length
``s`` from ``a`` to ``b`` has ``|p - seed| >= (|a - seed| + |b - seed| - s) / 2``, and the
length is taken as :data:`CHORD_FACTOR` times the chord ``|a - b|`` (the joint-space distance,
each joint's difference wrapped). A point inside the limits is also at least as far from ``a`` as
``a`` is outside them. The interval whose bound is lowest is halved first, and the search stops
when no interval can hold a solution more than ``tolerance_rad`` closer than the best found.
Where a branch ends inside an interval (its two swivel roots, or its two elbow roots, meet
there) the curve continues as the paired branch, and the bound is taken along that pair.

This module imports numba (heavy, about a second) and compiles on first use (cached on disk
beside it afterwards), so :mod:`~rtgrasp_robot.planning.ik` imports it only when it solves.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rtgrasp_robot.planning.analytic_ik import _K, _PHI, _R, A3_M, A6_M, D1_M, D3_M, D5_M, FLANGE_M

BRANCHES = 8
"""Closed-form solutions per joint-7 angle: two elbow roots x two swivel roots x two shoulders [-]."""
CHORD_FACTOR = 1.1
"""A curve between two evaluated angles is taken to be at most this many times its chord long [-]."""
FAR_Q4_RAD = 0.6
"""An elbow root this far outside joint 4's limits is not solved further: q4 moves at most
about 1 rad per rad of joint 7 there, and the first grid's step is under 0.4 rad [rad]."""
END_DRIFT = 2.0
"""Where a branch ends between two angles, its path is allowed this many times their distance more length [-]."""
_TWO_PI = 2.0 * math.pi
_SIN_PHI, _COS_PHI = math.sin(_PHI), math.cos(_PHI)


@njit(cache=True, nogil=True, error_model="numpy")
def _wrap(angle: float) -> float:
    """``angle`` moved by whole turns into [-pi, pi) [rad]."""
    while angle >= math.pi:
        angle -= _TWO_PI
    while angle < -math.pi:
        angle += _TWO_PI
    return angle


@njit(cache=True, nogil=True, error_model="numpy")
def _half_turn(angle: float) -> float:
    """``angle`` + pi, in (-pi, pi] for ``angle`` in [-pi, pi] [rad]."""
    return angle - math.pi if angle > 0.0 else angle + math.pi


@njit(cache=True, nogil=True, error_model="numpy")
def _solve_at(T, q7, low4, high4, out, exists, far):
    """Every branch at joint-7 angle ``q7`` into ``out`` (8, 7), ``exists`` (8,); returns whether the wrist is in reach.

    A branch whose q4 lies more than :data:`FAR_Q4_RAD` outside ``[low4, high4]`` is only marked
    ``far`` (its other joints are not solved): it cannot come inside the limits before the next angle.
    """
    for k in range(BRANCHES):
        exists[k] = False
        far[k] = False
    c7, s7 = math.cos(q7), math.sin(q7)
    # joint 6's frame, known once q7 is (y6 = -z7), and the wrist point from the shoulder
    x6_0, x6_1, x6_2 = c7 * T[0, 0] - s7 * T[0, 1], c7 * T[1, 0] - s7 * T[1, 1], c7 * T[2, 0] - s7 * T[2, 1]
    z6_0, z6_1, z6_2 = s7 * T[0, 0] + c7 * T[0, 1], s7 * T[1, 0] + c7 * T[1, 1], s7 * T[2, 0] + c7 * T[2, 1]
    v0 = T[0, 3] - FLANGE_M * T[0, 2] - A6_M * x6_0
    v1 = T[1, 3] - FLANGE_M * T[1, 2] - A6_M * x6_1
    v2 = T[2, 3] - FLANGE_M * T[2, 2] - A6_M * x6_2 - D1_M
    d2 = v0 * v0 + v1 * v1 + v2 * v2
    cos_q4_phi = (d2 - _K) / _R
    if abs(cos_q4_phi) > 1.0:
        return False
    d = math.sqrt(d2)
    u0, u1, u2 = v0 / d, v1 / d, v2 / d
    if abs(u2) < 0.9:
        n0, n1, n2 = u1, -u0, 0.0
    else:
        n0, n1, n2 = 0.0, u2, -u1
    norm = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    n0, n1, n2 = n0 / norm, n1 / norm, n2 / norm
    m0, m1, m2 = u1 * n2 - u2 * n1, u2 * n0 - u0 * n2, u0 * n1 - u1 * n0
    m_z6 = m0 * z6_0 + m1 * z6_1 + m2 * z6_2
    n_z6 = n0 * z6_0 + n1 * z6_1 + n2 * z6_2
    u_z6 = u0 * z6_0 + u1 * z6_1 + u2 * z6_2
    # the sines and cosines of q4, the swivel angle, q5, q1 and q2 follow from the arguments of
    # the acos and atan2 that give the angles, by the angle-sum rules: half the trigonometry
    elbow = math.acos(cos_q4_phi)
    sin_elbow = math.sqrt(max(1.0 - cos_q4_phi * cos_q4_phi, 0.0))
    q7_wrapped = _wrap(q7)
    for i4 in range(2):
        turn = 1.0 if i4 == 0 else -1.0
        q4 = _wrap(-_PHI + turn * elbow)
        if q4 < low4 - FAR_Q4_RAD or q4 > high4 + FAR_Q4_RAD:
            for k in range(4 * i4, 4 * i4 + 4):
                exists[k] = True
                far[k] = True
            continue
        s4 = -_SIN_PHI * cos_q4_phi + turn * _COS_PHI * sin_elbow
        c4 = _COS_PHI * cos_q4_phi + turn * _SIN_PHI * sin_elbow
        big_x = D3_M * s4 + A3_M * c4 - A3_M
        big_y = D3_M * c4 - A3_M * s4 + D5_M
        a, b, c = -big_x * m_z6, big_x * n_z6, big_y * u_z6
        r = math.sqrt(a * a + b * b)
        if r <= 1e-12 or abs(c) > r:
            continue
        cos_mid, sin_mid = a / r, b / r  # of atan2(b, a)
        cos_half = -c / r  # of acos(-c / r)
        sin_half = math.sqrt(max(1.0 - cos_half * cos_half, 0.0))
        bx, by = big_x / d, big_y / d
        for i_sw in range(2):
            side = 1.0 if i_sw == 0 else -1.0
            cp = cos_mid * cos_half - side * sin_mid * sin_half
            sp = sin_mid * cos_half + side * cos_mid * sin_half
            z4_0, z4_1, z4_2 = cp * n0 + sp * m0, cp * n1 + sp * m1, cp * n2 + sp * m2
            e0, e1, e2 = sp * n0 - cp * m0, sp * n1 - cp * m1, sp * n2 - cp * m2
            x4_0, x4_1, x4_2 = bx * u0 - by * e0, bx * u1 - by * e1, bx * u2 - by * e2
            y4_0, y4_1, y4_2 = bx * e0 + by * u0, bx * e1 + by * u1, bx * e2 + by * u2
            sin5 = z6_0 * x4_0 + z6_1 * x4_1 + z6_2 * x4_2
            cos5 = z6_0 * z4_0 + z6_1 * z4_1 + z6_2 * z4_2
            q5 = math.atan2(sin5, cos5)
            norm5 = math.sqrt(sin5 * sin5 + cos5 * cos5)
            s5, c5 = (sin5 / norm5, cos5 / norm5) if norm5 > 0.0 else (0.0, 1.0)
            x6_x4 = x6_0 * x4_0 + x6_1 * x4_1 + x6_2 * x4_2
            x6_z4 = x6_0 * z4_0 + x6_1 * z4_1 + x6_2 * z4_2
            q6 = math.atan2(x6_0 * y4_0 + x6_1 * y4_1 + x6_2 * y4_2, c5 * x6_x4 - s5 * x6_z4)
            x3_0, x3_1, x3_2 = c4 * x4_0 - s4 * y4_0, c4 * x4_1 - s4 * y4_1, c4 * x4_2 - s4 * y4_2
            z3_0, z3_1, z3_2 = s4 * x4_0 + c4 * y4_0, s4 * x4_1 + c4 * y4_1, s4 * x4_2 + c4 * y4_2
            h = math.sqrt(z3_0 * z3_0 + z3_1 * z3_1)
            norm2 = math.sqrt(h * h + z3_2 * z3_2)
            # the first shoulder; the second is (q1 + pi, -q2, q3 + pi)
            q2 = math.atan2(h, z3_2)
            q1 = math.atan2(z3_1, z3_0)
            if h > 0.0:
                s1, c1 = z3_1 / h, z3_0 / h
            else:
                s1, c1 = math.sin(q1), math.cos(q1)
            s2, c2 = h / norm2, z3_2 / norm2
            q3 = math.atan2(-x3_0 * s1 + x3_1 * c1, (x3_0 * c1 + x3_1 * s1) * c2 - x3_2 * s2)
            k = 4 * i4 + 2 * i_sw
            out[k, 0], out[k, 1], out[k, 2], out[k, 3] = q1, q2, q3, q4
            out[k, 4], out[k, 5], out[k, 6] = q5, q6, q7_wrapped
            out[k + 1, 0], out[k + 1, 1], out[k + 1, 2], out[k + 1, 3] = _half_turn(q1), -q2, _half_turn(q3), q4
            out[k + 1, 4], out[k + 1, 5], out[k + 1, 6] = q5, q6, q7_wrapped
            exists[k] = True
            exists[k + 1] = True
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def _place(q, seed, low, high):
    """Move each joint of ``q`` in place by 2 pi to its representative nearest the range; returns
    (how far outside the limits it is [rad], its distance from the seed [rad])."""
    outside = 0.0
    dist2 = 0.0
    for j in range(7):
        angle = q[j]  # to [low, low + 2 pi)
        while angle < low[j]:
            angle += _TWO_PI
        while angle >= low[j] + _TWO_PI:
            angle -= _TWO_PI
        over = angle - high[j]
        if over > 0.0:
            under = low[j] + _TWO_PI - angle
            if under < over:
                angle -= _TWO_PI
                over = under
            outside = max(outside, over)
        q[j] = angle
        dist2 += (angle - seed[j]) ** 2
    return outside, math.sqrt(dist2)


@njit(cache=True, nogil=True, error_model="numpy")
def _turn(diff: float) -> float:
    """An angle difference of two placed joints (within 3 pi) wrapped to [-pi, pi] [rad]."""
    if diff > math.pi:
        return diff - _TWO_PI
    if diff < -math.pi:
        return diff + _TWO_PI
    return diff


@njit(cache=True, nogil=True, error_model="numpy")
def _segment_bound(qa, qb, seed, da, db, outside_a, outside_b, chord_factor, extra_rad):
    """The least distance from the seed [rad] of a point inside the limits on a curve from ``qa`` to ``qb``.

    The curve is taken to be at most ``chord_factor`` times its chord plus ``extra_rad`` long, so
    it lies inside the ellipsoid with foci ``qa`` and ``qb`` whose points' distances from them add
    up to that length; the bound is the larger of the triangle bound and the distance from the
    seed to the chord less that ellipsoid's half-width.
    """
    if outside_a == np.inf or outside_b == np.inf:
        return np.inf
    chord2, along, seed_a2 = 0.0, 0.0, 0.0
    for j in range(7):
        step = _turn(qb[j] - qa[j])
        off = seed[j] - qa[j]
        chord2 += step * step
        along += step * off
        seed_a2 += off * off
    chord = math.sqrt(chord2)
    length = chord_factor * chord + extra_rad
    if outside_a + outside_b > length:
        return np.inf
    triangle = max(0.5 * (da + db - length), da - length + outside_b, db - length + outside_a)
    t = min(max(along / chord2, 0.0), 1.0) if chord2 > 0.0 else 0.0
    to_chord = math.sqrt(max(seed_a2 - 2.0 * t * along + t * t * chord2, 0.0))
    half_width = 0.5 * math.sqrt(max(length * length - chord2, 0.0))
    return max(triangle, to_chord - half_width)


@njit(cache=True, nogil=True, error_model="numpy")
def _interval_bound(a, b, q7s, q, exists, reach, outside, dist, seed, chord_factor, drift):
    """The least distance [rad] any branch may reach between samples ``a`` and ``b``.

    Where a branch ends between them, the path runs from it to where it meets its pair and back
    along the pair; near that end the joints move as the square root of the joint-7 distance,
    and the path is allowed ``drift`` times the interval's width more length both ways.
    """
    bound = np.inf
    for k in range(BRANCHES):
        if exists[a, k] and exists[b, k]:
            bound = min(
                bound, _segment_bound(q[a, k], q[b, k], seed, dist[a, k], dist[b, k], outside[a, k], outside[b, k], chord_factor, 0.0)
            )
        elif exists[a, k] or exists[b, k]:
            s = a if exists[a, k] else b
            gone = b if s == a else a
            elbows_met = not reach[gone]  # out of reach: the elbow roots met; else the swivel roots
            pair = k ^ 4 if elbows_met else k ^ 2
            if not exists[s, pair]:
                bound = min(bound, 0.0)
            elif outside[s, k] == np.inf or outside[s, pair] == np.inf:
                # an elbow root far outside joint 4's limits: its swivel roots stay far from them, but
                # where the elbow roots meet q4 is -PHI, inside them
                bound = min(bound, 0.0 if elbows_met else np.inf)
            else:
                extra = 2.0 * drift * (q7s[b] - q7s[a])
                bound = min(
                    bound,
                    _segment_bound(
                        q[s, k], q[s, pair], seed, dist[s, k], dist[s, pair], outside[s, k], outside[s, pair], chord_factor, extra
                    ),
                )
    return bound


@njit(cache=True, nogil=True, error_model="numpy")
def _evaluate(T, q7, m, seed, low, high, q7s, q, exists, far, reach, outside, dist):
    """Evaluate sample ``m`` at joint-7 angle ``q7``; returns ``(best distance, branch)`` among its valid solutions."""
    q7s[m] = q7
    reach[m] = _solve_at(T, q7, low[3], high[3], q[m], exists[m], far[m])
    best, best_k = np.inf, -1
    for k in range(BRANCHES):
        if not exists[m, k] or far[m, k]:
            outside[m, k], dist[m, k] = np.inf, np.inf
            continue
        outside[m, k], dist[m, k] = _place(q[m, k], seed, low, high)
        if outside[m, k] == 0.0 and dist[m, k] < best:
            best, best_k = dist[m, k], k
    return best, best_k


@njit(cache=True, nogil=True, error_model="numpy")
def _nearest_wrist_q7(T):
    """The joint-7 angle [rad] that brings the wrist point nearest the shoulder's far reach.

    The wrist point lies ``A6_M`` from the flange axis along joint 6's x axis, which turns with
    joint 7, so its squared distance from the shoulder is ``C - 2 A6 (w.x7 cos q7 - w.y7 sin q7)``
    with ``w`` the flange axis point's offset from the shoulder; it is least at ``-atan2(w.y7, w.x7)``.
    A target near the arm's reach is reachable only in a narrow window around that angle.
    """
    alpha, beta = 0.0, 0.0
    for i in range(3):
        w = T[i, 3] - FLANGE_M * T[i, 2] - (D1_M if i == 2 else 0.0)
        alpha += w * T[i, 0]
        beta += w * T[i, 1]
    return _wrap(-math.atan2(beta, alpha))


@njit(cache=True, nogil=True, error_model="numpy")
def closest_solutions(T, seed, low, high, grid, tolerance_rad, min_width_rad, max_samples, chord_factor, drift):
    """Branch and bound over joint 7 for the valid closed-form solution closest to ``seed``.

    Args:
        T: Flange pose in the base frame (4, 4) [m].
        seed: Configuration to be close to (7,) [rad].
        low: Lower limits, margin included (7,) [rad].
        high: Upper limits, margin included (7,) [rad].
        grid: Joint-7 angles evaluated first, with the seed's and the one nearest the reach
            (:func:`_nearest_wrist_q7`), inside ``[low[6], high[6]]`` (N,) [rad].
        tolerance_rad: Stop when no interval can hold a solution this much closer than the best [rad].
        min_width_rad: Intervals narrower than this in joint 7 are not halved [rad].
        max_samples: Most joint-7 angles evaluated in all [-].
        chord_factor: A curve between two evaluated angles is taken to be at most this many
            times its chord long (:data:`CHORD_FACTOR`) [-].
        drift: Where a branch ends inside an interval, the path to its end is allowed this many
            times the interval's joint-7 width more length (:data:`END_DRIFT`) [-].

    Returns:
        ``(q, valid, dist, samples, best_sample, best_branch)``: every solution found (S, 8, 7)
        [rad] with joint 6 placed by 2 pi where that brings it inside, which are inside the
        limits (S, 8), their distances from the seed (S, 8) [rad], how many angles were
        evaluated, and the closest valid one's indices (-1 when none).
    """
    coarse = np.empty(len(grid) + 2)
    coarse[: len(grid)] = grid
    coarse[len(grid)] = seed[6]
    coarse[len(grid) + 1] = _nearest_wrist_q7(T)
    coarse = np.sort(np.minimum(np.maximum(coarse, low[6]), high[6]))
    size = max(max_samples, len(coarse))
    q7s = np.empty(size)
    q = np.empty((size, BRANCHES, 7))
    exists = np.empty((size, BRANCHES), dtype=np.bool_)
    far = np.empty((size, BRANCHES), dtype=np.bool_)
    reach = np.empty(size, dtype=np.bool_)
    outside = np.empty((size, BRANCHES))
    dist = np.empty((size, BRANCHES))
    best, best_m, best_k = np.inf, -1, -1
    for m in range(len(coarse)):
        d, k = _evaluate(T, coarse[m], m, seed, low, high, q7s, q, exists, far, reach, outside, dist)
        if d < best:
            best, best_m, best_k = d, m, k
    samples = len(coarse)
    capacity = 2 * size
    left = np.empty(capacity, dtype=np.int64)
    right = np.empty(capacity, dtype=np.int64)
    bounds = np.empty(capacity)
    intervals = 0
    for m in range(len(coarse) - 1):
        left[intervals], right[intervals] = m, m + 1
        bounds[intervals] = _interval_bound(m, m + 1, q7s, q, exists, reach, outside, dist, seed, chord_factor, drift)
        intervals += 1
    while samples < size:
        pick, lowest = -1, best - tolerance_rad
        for i in range(intervals):
            if bounds[i] < lowest:
                pick, lowest = i, bounds[i]
        if pick < 0:
            break
        a, b = left[pick], right[pick]
        bounds[pick] = np.inf
        if q7s[b] - q7s[a] < min_width_rad:
            continue
        m = samples
        samples += 1
        d, k = _evaluate(T, 0.5 * (q7s[a] + q7s[b]), m, seed, low, high, q7s, q, exists, far, reach, outside, dist)
        if d < best:
            best, best_m, best_k = d, m, k
        left[pick], right[pick] = a, m
        bounds[pick] = _interval_bound(a, m, q7s, q, exists, reach, outside, dist, seed, chord_factor, drift)
        left[intervals], right[intervals] = m, b
        bounds[intervals] = _interval_bound(m, b, q7s, q, exists, reach, outside, dist, seed, chord_factor, drift)
        intervals += 1
    valid = outside[:samples] == 0.0
    return q[:samples], valid, dist[:samples], samples, best_m, best_k
