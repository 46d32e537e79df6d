"""A robust Kalman filter of two quaternion views (T, J, 4), per joint and vectorised over joints:
the forward filter alone (causal, online) and the Rauch-Tung-Striebel smoother (offline).

Model per joint: the state is the four quaternion components and their velocities (constant
velocity, white-noise acceleration of spectral density ``q`` per second); each view measures the
components with independent noise of standard deviation ``r``. Noise is isotropic over the
components, so the four components share one 2x2 covariance per joint. Each measurement is first
flipped into the hemisphere of the prediction (q and -q are one rotation; an outlier never flips
anything but itself), then dropped when its normalised innovation (Mahalanobis distance, 4
degrees of freedom) exceeds ``gate``: lost-tracking spikes and dead views are ignored, and a
frame with no measurement is bridged by the prediction, whose growing covariance reopens the
gate after a long gap. A joint whose measurements are all rejected for ``_PATIENCE`` frames in a
row while a view moves continuously (less than ``_MAX_SPEED`` from its previous frame: lost
tracking and dead views jump at random) has lost track, e.g. after a motion faster than the
model: it restarts at the continuous measurement nearest to its prediction.

``q``, ``r``, ``gate`` and ``norm_tolerance`` are numbers, or arrays of one value per joint: one
run then filters several parameter sets at once (the joints repeated once per set).

The filter runs one frame after another, and per frame it is a few dozen operations on a few
numbers per joint: as numpy calls, their dispatch cost hundreds of microseconds a frame, far more
than the arithmetic. So the frame loops are compiled (numba, scalar code per joint); the numpy
wrappers only check and lay out the inputs.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Prior of a filter started without a measurement: quaternion variance 1 accepts any first
# measurement; velocity variance (components per second, squared) of a start or restart.
_START_VARIANCE = (1.0, 4.0)
_PATIENCE = 2
_MAX_SPEED = 10.0  # quaternion components per second: about 1100 deg/s
_EPS = 1e-12       # the clamp of geometry.quaternion.qnormalize


@njit(cache=True)
def _dot(x, y):
    """The 4-component dot product, summed in numpy's order (so that results match np.sum)."""
    return ((x[0] * y[0] + x[1] * y[1]) + x[2] * y[2]) + x[3] * y[3]


@njit(cache=True)
def _start(z, ok, j, r, gate, xq, xv, p):
    """Column j's prior of the first frame (views z (V, N, 4), usable ok (V, N)), at rest: the
    mean of the views where they agree (or the one view usable), as certain as one measurement;
    where they disagree, view A (a dead view A is left within frames: the gate then rejects both
    views, and the filter restarts at the continuous one); where neither is usable, the identity,
    vague. (geometry.quaternion.sign_aligned_mean, written out for one joint.)"""
    a, b, ok_a, ok_b = z[0, j], z[1, j], ok[0, j], ok[1, j]
    dot = _dot(a, b)
    agree = _dot(a, a) + _dot(b, b) - 2 * abs(dot) <= 2 * ((gate * r) * (gate * r))
    wa = 1.0 if ok_a else 0.0
    wb = 1.0 if ok_b and (agree or not ok_a) else 0.0
    flip = -1.0 if dot < 0 and wa > 0 else 1.0
    total = wa + wb
    for c in range(4):
        xq[j, c] = (wa * a[c] + wb * (flip * b[c])) / max(total, 1e-12) if total > 0 else (1.0 if c == 0 else 0.0)
    norm = max(math.sqrt(_dot(xq[j], xq[j])), _EPS)
    for c in range(4):
        xq[j, c] /= norm
        xv[j, c] = 0.0
    p[j, 0] = r * r if ok_a or ok_b else _START_VARIANCE[0]
    p[j, 1], p[j, 2] = 0.0, _START_VARIANCE[1]


@njit(cache=True)
def _step(z, ok, first, start, dt, noise, r, gate, xq, xv, p, misses, before, ok_before, norms2_before,
          prior_q, prior_v, prior_p):
    """One frame of the forward filter over every column: views z (V, N, 4) and the cells they may
    measure ok (V, N). The state (xq, xv (N, 4), covariance p (N, 3) as [p00, p01, p11], misses
    (N,)) becomes the frame's posterior; its prior (prediction) is written to prior_*. The views'
    previous frame (before, ok_before, norms2_before) is read and replaced. ``first``: the first
    frame (no prediction; ``start``: begin from _start, else the state given is its prior).
    ``noise`` (3, N): the process noise covariance of one frame, [q00, q01, q11]."""
    views, columns = ok.shape
    max_step2 = (_MAX_SPEED * dt) * (_MAX_SPEED * dt)
    dots, distance2 = np.empty(views), np.empty(views)
    accept, continuous = np.empty(views, np.bool_), np.empty(views, np.bool_)
    for j in range(columns):
        r2, gate2 = r[j] * r[j], gate[j] * gate[j]
        if first:
            if start:
                _start(z, ok, j, r[j], gate[j], xq, xv, p)
            misses[j] = 0
        else:  # constant velocity, white-noise acceleration
            for c in range(4):
                xq[j, c] = xq[j, c] + dt * xv[j, c]
            p00, p01, p11 = p[j, 0], p[j, 1], p[j, 2]
            p[j, 0] = p00 + 2 * dt * p01 + dt * dt * p11 + noise[0, j]
            p[j, 1] = p01 + dt * p11 + noise[1, j]
            p[j, 2] = p11 + noise[2, j]
        prior_q[j], prior_v[j], prior_p[j] = xq[j], xv[j], p[j]
        # Gate every view against the prediction, before any of them moves it; note whether each
        # moved less than the speed limit since its previous frame (up to sign).
        count, any_usable, any_continuous = 0, False, False
        squared = _dot(xq[j], xq[j])
        for v in range(views):
            zv = z[v, j]
            norms2 = _dot(zv, zv)
            continuous[v] = (not first and ok[v, j] and ok_before[v, j]
                             and norms2 + norms2_before[v, j] - 2 * abs(_dot(zv, before[v, j])) <= max_step2)
            dots[v] = _dot(zv, xq[j])
            distance2[v] = norms2 + squared - 2 * abs(dots[v])  # to the nearer of z, -z
            accept[v] = ok[v, j] and distance2[v] <= gate2 * (p[j, 0] + r2)
            count += accept[v]
            any_usable |= ok[v, j]
            any_continuous |= continuous[v]
            before[v, j], ok_before[v, j], norms2_before[v, j] = zv, ok[v, j], norms2
        misses[j] = 0 if count > 0 else misses[j] + any_usable
        if misses[j] >= _PATIENCE and any_continuous:  # lost track: restart at the nearest continuous view
            nearest, best = 0, np.inf
            for v in range(views):
                if continuous[v] and distance2[v] < best:
                    nearest, best = v, distance2[v]
            flip = -1.0 if dots[nearest] < 0 else 1.0
            for c in range(4):
                xq[j, c], xv[j, c] = z[nearest, j, c] * flip, 0.0
            p[j, 0], p[j, 1], p[j, 2] = r2, 0.0, _START_VARIANCE[1]
            misses[j] = 0
            continue
        if count == 0:  # nothing accepted: the prediction bridges the frame
            continue
        # Accepted views of equal noise: one measurement, their mean (each flipped into the
        # prediction's hemisphere), of variance r^2 / count.
        p00, p01, p11 = p[j, 0], p[j, 1], p[j, 2]
        s = p00 + r2 / count
        k0, k1 = p00 / s, p01 / s
        for c in range(4):
            measured = 0.0
            for v in range(views):
                weight = (-1.0 if dots[v] < 0 else 1.0) / count if accept[v] else 0.0
                measured = measured + weight * z[v, j, c] if v else weight * z[v, j, c]
            innovation = measured - xq[j, c]
            xq[j, c] = xq[j, c] + k0 * innovation
            xv[j, c] = xv[j, c] + k1 * innovation
        p[j, 0], p[j, 1], p[j, 2] = p00 - k0 * p00, p01 - k0 * p01, p11 - k1 * p01


@njit(cache=True)
def _signed(x, z, ok, previous, has_previous, out):
    """One frame's estimate out (N, 4): the state x (N, 4) as unit quaternions in the sign of the
    views (that of the data they measure, which need not be continuous): per joint that of the
    usable view (z (V, N, 4), ok (V, N)) nearest to it; where no view is usable, that of the
    previous frame's output."""
    views, columns = ok.shape
    for j in range(columns):
        norm = max(math.sqrt(_dot(x[j], x[j])), _EPS)
        for c in range(4):
            out[j, c] = x[j, c] / norm
        nearest, largest, any_usable = 0.0, -1.0, False
        for v in range(views):
            dot = _dot(z[v, j], out[j]) if ok[v, j] else 0.0
            any_usable |= ok[v, j]
            if abs(dot) > largest:
                nearest, largest = dot, abs(dot)
        flip = -1.0 if nearest < 0 or (has_previous and not any_usable and _dot(out[j], previous[j]) < 0) else 1.0
        for c in range(4):
            out[j, c] *= flip


class _State:
    """A forward filter's state over N columns, between frames and between calls."""

    def __init__(self, fps: float, q, r, gate, columns: int):
        self.dt = 1.0 / fps
        q, self.r, self.gate = (np.ascontiguousarray(np.broadcast_to(np.asarray(x, float), (columns,)))
                                for x in (q, r, gate))
        dt = self.dt
        self.noise = np.stack([q * dt**3 / 3, q * dt**2 / 2, q * dt])  # white-noise acceleration
        self.xq, self.xv, self.p = np.zeros((columns, 4)), np.zeros((columns, 4)), np.zeros((columns, 3))
        self.misses = np.zeros(columns, np.int64)
        self.before, self.ok_before = np.zeros((2, columns, 4)), np.zeros((2, columns), bool)
        self.norms2_before = np.zeros((2, columns))
        self.output = np.zeros((columns, 4))  # the last frame's signed estimate
        self.frame, self.start = 0, True

    def set_prior(self, xq, xv, p) -> None:
        """Begin from this prior of the first frame instead of _start."""
        self.xq[:], self.xv[:], self.p[:] = xq, xv, p
        self.start = False


@njit(cache=True)
def _forward_frames(views, ok, frame, start, dt, noise, r, gate, xq, xv, p, misses, before, ok_before,
                    norms2_before, output, out):
    """The forward filter over frames (views (V, T, N, 4), ok (V, T, N)); out (T, N, 4): each
    frame's signed posterior estimate; output: the last one, carried between calls."""
    columns = ok.shape[2]
    prior_q, prior_v, prior_p = np.empty((columns, 4)), np.empty((columns, 4)), np.empty((columns, 3))
    for t in range(ok.shape[1]):
        _step(views[:, t], ok[:, t], frame + t == 0, start, dt, noise, r, gate, xq, xv, p, misses, before, ok_before,
              norms2_before, prior_q, prior_v, prior_p)
        _signed(xq, views[:, t], ok[:, t], output, frame + t > 0, out[t])
        output[:] = out[t]


@njit(cache=True)
def _tracked_frames(views, ok, start, dt, noise, r, gate, xq, xv, p, misses, before, ok_before, norms2_before,
                    prior_q, prior_v, prior_p, post_q, post_v, post_p):
    """The forward filter over a whole motion, keeping every frame's prior and posterior (T, N, ...)."""
    for t in range(ok.shape[1]):
        _step(views[:, t], ok[:, t], t == 0, start, dt, noise, r, gate, xq, xv, p, misses, before, ok_before,
              norms2_before, prior_q[t], prior_v[t], prior_p[t])
        post_q[t], post_v[t], post_p[t] = xq, xv, p


@njit(cache=True)
def _rts_pass(dt, prior_q, prior_v, prior_p, post_q, post_v, post_p, sq, sv):
    """The Rauch-Tung-Striebel backward pass: smoothed (sq, sv) from the last frame back."""
    frames, columns = sq.shape[:2]
    sq[-1], sv[-1] = post_q[-1], post_v[-1]
    for t in range(frames - 2, -1, -1):
        for j in range(columns):
            # Smoother gain C = P_post(t) F^T P_prior(t+1)^-1, the 2x2 products written out.
            a00, a01, a11 = post_p[t, j, 0], post_p[t, j, 1], post_p[t, j, 2]
            b00, b01, b11 = prior_p[t + 1, j, 0], prior_p[t + 1, j, 1], prior_p[t + 1, j, 2]
            m00, m01, m10, m11 = a00 + dt * a01, a01, a01 + dt * a11, a11  # P_post F^T
            det = b00 * b11 - b01 * b01
            c00, c01 = (m00 * b11 - m01 * b01) / det, (m01 * b00 - m00 * b01) / det
            c10, c11 = (m10 * b11 - m11 * b01) / det, (m11 * b00 - m10 * b01) / det
            for c in range(4):
                dq, dv = sq[t + 1, j, c] - prior_q[t + 1, j, c], sv[t + 1, j, c] - prior_v[t + 1, j, c]
                sq[t, j, c] = post_q[t, j, c] + c00 * dq + c01 * dv
                sv[t, j, c] = post_v[t, j, c] + c10 * dq + c11 * dv


@njit(cache=True)
def _signed_frames(x, views, ok, out):
    """_signed of every frame of x (T, N, 4)."""
    for t in range(len(x)):
        _signed(x[t], views[:, t], ok[:, t], out[t - 1], t > 0, out[t])


@njit(cache=True)
def _restrict_to_unit(views, ok, tolerance):
    """ok (V, T, N) &= |norm - 1| <= tolerance (N,) for views (V, T, N, 4): lost tracking leaves
    non-unit values."""
    for v in range(ok.shape[0]):
        for t in range(ok.shape[1]):
            for j in range(ok.shape[2]):
                ok[v, t, j] &= abs(math.sqrt(_dot(views[v, t, j], views[v, t, j])) - 1.0) <= tolerance[j]


def _prepare(a, b, valid_a, valid_b, norm_tolerance):
    """Views (2, T, N, 4) and the cells they may measure (2, T, N): frames each view holds (its
    ``valid``: one flag per frame, or per frame and joint) and, with a tolerance (a number or one
    per joint; None: none), quaternions whose norm is within it of 1."""
    views = np.stack([np.asarray(a, float), np.asarray(b, float)])
    shape = views.shape[1:-1]
    usable = np.empty((2,) + shape, bool)
    for ok, valid in zip(usable, (valid_a, valid_b)):
        valid = np.asarray(valid, bool)
        ok[:] = valid if valid.ndim == len(shape) else valid[..., None]
    if norm_tolerance is not None:
        _restrict_to_unit(views, usable, np.broadcast_to(np.asarray(norm_tolerance, float), shape[-1:]))
    return views, usable


class KalmanStream:
    """``kalman_forward`` a chunk of frames at a time, for live capture and for long motions fed in
    parts: ``run(a, b, valid_a, valid_b)`` takes the views (T, J, 4) of the next frames and their
    flags (per frame, or per frame and joint) and returns those frames' estimates (T, J, 4), the
    same as ``kalman_forward`` of the whole motion gives; ``step`` does one frame (J, 4)."""

    def __init__(self, fps: float, q, r, gate, norm_tolerance=None):
        self.fps, self.params, self.norm_tolerance = fps, (q, r, gate), norm_tolerance
        self.state: _State | None = None   # and the tolerance per column: both sized by the first frames
        self.tolerance: np.ndarray | None = None

    def run(self, a: np.ndarray, b: np.ndarray, valid_a, valid_b) -> np.ndarray:
        return self.advance(*_prepare(a, b, valid_a, valid_b, None))

    def step(self, a: np.ndarray, b: np.ndarray, valid_a, valid_b) -> np.ndarray:
        return self.run(a[None], b[None], np.asarray(valid_a)[None], np.asarray(valid_b)[None])[0]

    def advance(self, views: np.ndarray, valid: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``run`` from views (2, T, N, 4) and flags (2, T, N) already laid out (a live caller's
        buffers: no copies); ``valid`` is narrowed to the usable cells in place."""
        if self.state is None:
            self.state = _State(self.fps, *self.params, views.shape[2])
            self.tolerance = None if self.norm_tolerance is None else \
                np.ascontiguousarray(np.broadcast_to(np.asarray(self.norm_tolerance, float), views.shape[2:3]))
        if self.tolerance is not None:
            _restrict_to_unit(views, valid, self.tolerance)
        s, out = self.state, np.empty(views.shape[1:]) if out is None else out
        _forward_frames(views, valid, s.frame, s.start, s.dt, s.noise, s.r, s.gate, s.xq, s.xv, s.p, s.misses,
                        s.before, s.ok_before, s.norms2_before, s.output, out)
        s.frame += views.shape[1]
        return out


def kalman_forward(a: np.ndarray, b: np.ndarray, valid_a: np.ndarray, valid_b: np.ndarray, fps: float,
                   q, r, gate, norm_tolerance=None) -> np.ndarray:
    """Causal: each frame's estimate uses that frame and earlier ones only."""
    return KalmanStream(fps, q, r, gate, norm_tolerance).run(a, b, valid_a, valid_b)


def _track(views: np.ndarray, usable: np.ndarray, state: _State):
    """Every frame's prior and posterior (q, v, p) of a forward pass from ``state``."""
    frames, columns = views.shape[1:3]
    prior = np.empty((frames, columns, 4)), np.empty((frames, columns, 4)), np.empty((frames, columns, 3))
    post = np.empty((frames, columns, 4)), np.empty((frames, columns, 4)), np.empty((frames, columns, 3))
    _tracked_frames(views, usable, state.start, state.dt, state.noise, state.r, state.gate, state.xq, state.xv,
                    state.p, state.misses, state.before, state.ok_before, state.norms2_before, *prior, *post)
    return prior, post


def kalman_rts(a: np.ndarray, b: np.ndarray, valid_a: np.ndarray, valid_b: np.ndarray, fps: float,
               q, r, gate, norm_tolerance=None) -> np.ndarray:
    """Offline: the forward filter and the Rauch-Tung-Striebel backward pass. The forward filter
    starts from the prior that a filter run backwards in time (from the last frame) predicts for
    the first frame, so that the gate is settled from the first frame on."""
    views, usable = _prepare(a, b, valid_a, valid_b, norm_tolerance)
    columns = views.shape[2]
    (q_back, v_back, p_back), _ = _track(np.ascontiguousarray(views[:, ::-1]), np.ascontiguousarray(usable[:, ::-1]),
                                         _State(fps, q, r, gate, columns))
    forward = _State(fps, q, r, gate, columns)  # in forward time: velocities and p01 change sign
    forward.set_prior(q_back[-1], -v_back[-1], p_back[-1] * np.array([1.0, -1.0, 1.0]))
    prior, post = _track(views, usable, forward)
    sq, sv = np.empty_like(post[0]), np.empty_like(post[1])
    _rts_pass(forward.dt, *prior, *post, sq, sv)
    out = np.empty_like(sq)
    _signed_frames(sq, views, usable, out)
    return out
