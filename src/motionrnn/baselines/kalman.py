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
"""

from __future__ import annotations

import numpy as np

from motionrnn.geometry.quaternion import qnormalize, sign_aligned_mean

# Prior of a filter started without a measurement: quaternion variance 1 accepts any first
# measurement; velocity variance (components per second, squared) of a start or restart.
_START_VARIANCE = (1.0, 4.0)
_PATIENCE = 2
_MAX_SPEED = 10.0  # quaternion components per second: about 1100 deg/s


class _Track:
    """Per frame and joint: quaternion components q and velocities v (T, J, 4) and their shared
    covariance [[p00, p01], [p01, p11]] (T, J) each."""

    def __init__(self, frames: int, joints: int):
        self.q, self.v = np.empty((frames, joints, 4)), np.empty((frames, joints, 4))
        self.p00, self.p01, self.p11 = np.empty((frames, joints)), np.empty((frames, joints)), np.empty((frames, joints))

    def put(self, t: int, state) -> None:
        self.q[t], self.v[t], self.p00[t], self.p01[t], self.p11[t] = state

    def get(self, t: int, reverse: bool = False):
        """Frame t's state; ``reverse``: in reversed time (velocities change sign)."""
        sign = -1.0 if reverse else 1.0
        return self.q[t].copy(), sign * self.v[t], self.p00[t].copy(), sign * self.p01[t], self.p11[t].copy()


def _usable(view: np.ndarray, valid: np.ndarray, norm_tolerance: float | None) -> np.ndarray:
    """(..., J): the cells a view may measure: frames it holds (``valid``: one flag per frame, or
    per frame and joint) and, with a tolerance, quaternions whose norm is within it of 1 (lost
    tracking leaves non-unit values). Works on whole sequences (T, J, 4) and on frames (J, 4)."""
    valid = np.asarray(valid, bool)
    shape = view.shape[:-1]
    ok = np.broadcast_to(valid if valid.ndim == len(shape) else valid[..., None], shape).copy()
    if norm_tolerance is not None:
        ok &= np.abs(np.linalg.norm(view, axis=-1) - 1.0) <= norm_tolerance
    return ok


def _start(first: np.ndarray, usable: np.ndarray, r: float, gate: float):
    """The prior of the first frame (views (V, J, 4), usable (V, J)), at rest: the mean of the
    views where they agree there (or the one view usable there), as certain as one measurement;
    where they disagree, view A (a dead view A is left within frames: the gate then rejects both
    views, and the filter restarts at the continuous one); where neither is usable, the identity,
    vague."""
    joints = first.shape[1]
    (view_a, view_b), (ok_a, ok_b) = first, usable
    dot = np.sum(view_a * view_b, -1)
    agree = np.sum(view_a**2, -1) + np.sum(view_b**2, -1) - 2 * np.abs(dot) <= 2 * (gate * r) ** 2
    xq = sign_aligned_mean(view_a, view_b, ok_a, ok_b & (agree | ~ok_a))
    p00 = np.where(ok_a | ok_b, r * r, _START_VARIANCE[0])
    return xq, np.zeros((joints, 4)), p00, np.zeros(joints), np.full(joints, _START_VARIANCE[1])


class _ForwardFilter:
    """The forward filter, one frame per ``step(z, usable)`` (views (V, J, 4) of the frame and
    the cells they may measure (V, J)); returns the frame's prior (prediction) and posterior
    states. ``state``: the prior of the first frame (None: _start from the first frame)."""

    def __init__(self, fps: float, q: float, r: float, gate: float, state=None):
        self.dt = 1.0 / fps
        self.noise = q * self.dt**3 / 3, q * self.dt**2 / 2, q * self.dt  # white-noise acceleration
        self.r, self.gate = r, gate
        self.r2, self.gate2, self.max_step2 = r * r, gate * gate, (_MAX_SPEED * self.dt) ** 2
        self.state, self.previous, self.misses = state, None, None

    def step(self, z: np.ndarray, usable: np.ndarray):
        dt, r2 = self.dt, self.r2
        if self.state is None:
            self.state = _start(z, usable, self.r, self.gate)
        xq, xv, p00, p01, p11 = self.state
        if self.previous is not None:
            q00, q01, q11 = self.noise
            xq = xq + dt * xv
            p00, p01, p11 = p00 + 2 * dt * p01 + dt * dt * p11 + q00, p01 + dt * p11 + q01, p11 + q11
        prior = (xq, xv, p00, p01, p11)
        norms2 = np.sum(z * z, -1)
        # Whether each view moved less than the speed limit since its previous frame (up to sign).
        if self.previous is None:
            continuous = np.zeros_like(usable)
            self.misses = np.zeros(z.shape[1], int)
        else:
            before, usable_before, norms2_before = self.previous
            step2 = norms2 + norms2_before - 2 * np.abs(np.sum(z * before, -1))
            continuous = usable & usable_before & (step2 <= self.max_step2)
        self.previous = z, usable, norms2
        dot = np.sum(z * xq, -1)
        distance2 = norms2 + np.sum(xq * xq, -1) - 2 * np.abs(dot)  # to the nearer of z, -z
        # Gate every view against the prediction, before any of them moves it.
        accept = usable & (distance2 <= self.gate2 * (p00 + r2))
        count = accept.sum(0)
        self.misses = np.where(count > 0, 0, self.misses + usable.any(0))
        lost = (self.misses >= _PATIENCE) & continuous.any(0)
        if lost.any():
            nearest = np.argmin(np.where(continuous, distance2, np.inf), axis=0)[lost]
            xq, xv, p00, p01, p11 = xq.copy(), xv.copy(), p00.copy(), p01.copy(), p11.copy()
            xq[lost] = z[nearest, lost] * np.where(dot[nearest, lost] < 0, -1.0, 1.0)[:, None]
            xv[lost], p00[lost], p01[lost], p11[lost] = 0.0, np.broadcast_to(r2, lost.shape)[lost], 0.0, _START_VARIANCE[1]
            count[lost], self.misses[lost] = 0, 0
            accept[:, lost] = False
        # Accepted views of equal noise: one measurement, their mean (each flipped into the
        # prediction's hemisphere), of variance r^2 / count.
        weight = accept * np.where(dot < 0, -1.0, 1.0) / np.maximum(count, 1)
        innovation = np.sum(weight[..., None] * z, 0) - xq
        s = p00 + r2 / np.maximum(count, 1)
        k0, k1 = (count > 0) * p00 / s, (count > 0) * p01 / s  # the gain, zero where nothing is accepted
        xq, xv = xq + k0[:, None] * innovation, xv + k1[:, None] * innovation
        p00, p01, p11 = p00 - k0 * p00, p01 - k0 * p01, p11 - k1 * p01
        self.state = xq, xv, p00, p01, p11
        return prior, self.state


def _filter(views: np.ndarray, usable: np.ndarray, fps: float, q: float, r: float, gate: float, state=None):
    """The forward pass over views (V, T, J, 4) with usable (V, T, J), from ``state``, the prior
    of the first frame (None: _start). Returns the priors and posteriors of every frame."""
    frames, joints = views.shape[1:3]
    prior, posterior = _Track(frames, joints), _Track(frames, joints)
    step = _ForwardFilter(fps, q, r, gate, state).step
    for t in range(frames):
        before, after = step(views[:, t], usable[:, t])
        prior.put(t, before)
        posterior.put(t, after)
    return prior, posterior


def _signed(q: np.ndarray, z: np.ndarray, usable: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
    """One frame's estimate (J, 4) as unit quaternions in the sign of the views (that of the data
    they measure, which need not be continuous): per joint that of the usable view (z (V, J, 4),
    usable (V, J)) nearest to it; where no view is usable, that of the previous frame's output."""
    q = qnormalize(q)
    dots = np.where(usable, np.sum(z * q, -1), 0.0)
    nearest = np.take_along_axis(dots, np.abs(dots).argmax(0)[None], 0)[0]
    q *= np.where(nearest < 0, -1.0, 1.0)[:, None]
    none = ~usable.any(0)
    if previous is not None and none.any():
        q[none] *= np.where(np.sum(q[none] * previous[none], -1) < 0, -1.0, 1.0)[:, None]
    return q


def _output(q: np.ndarray, views: np.ndarray, usable: np.ndarray) -> np.ndarray:
    """_signed of every frame of q (T, J, 4)."""
    out = np.empty_like(q)
    for t in range(len(q)):
        out[t] = _signed(q[t], views[:, t], usable[:, t], out[t - 1] if t else None)
    return out


def _prepare(a, b, valid_a, valid_b, norm_tolerance):
    views = np.stack([np.asarray(a, float), np.asarray(b, float)])
    usable = np.stack([_usable(a, valid_a, norm_tolerance), _usable(b, valid_b, norm_tolerance)])
    return views, usable


class KalmanStream:
    """``kalman_forward`` one frame at a time, for live capture: ``step(a, b, valid_a, valid_b)``
    takes the views (J, 4) of the next frame and their flags (one per view, or per joint) and
    returns that frame's estimate (J, 4), the same as ``kalman_forward`` of the whole motion gives."""

    def __init__(self, fps: float, q: float, r: float, gate: float, norm_tolerance: float | None = None):
        self.filter = _ForwardFilter(fps, q, r, gate)
        self.norm_tolerance, self.previous = norm_tolerance, None

    def step(self, a: np.ndarray, b: np.ndarray, valid_a, valid_b) -> np.ndarray:
        return self.step_usable(*_prepare(a, b, valid_a, valid_b, self.norm_tolerance))

    def step_usable(self, views: np.ndarray, usable: np.ndarray) -> np.ndarray:
        """``step`` from the frame's views (V, J, 4) and the cells they may measure (V, J)."""
        _, posterior = self.filter.step(views, usable)
        self.previous = _signed(posterior[0], views, usable, self.previous)
        return self.previous


def kalman_forward(a: np.ndarray, b: np.ndarray, valid_a: np.ndarray, valid_b: np.ndarray, fps: float,
                   q: float, r: float, gate: float, norm_tolerance: float | None = None) -> np.ndarray:
    """Causal: each frame's estimate uses that frame and earlier ones only."""
    views, usable = _prepare(a, b, valid_a, valid_b, norm_tolerance)
    stream, out = KalmanStream(fps, q, r, gate), np.empty(views.shape[1:])
    for t in range(len(out)):
        out[t] = stream.step_usable(views[:, t], usable[:, t])
    return out


def kalman_rts(a: np.ndarray, b: np.ndarray, valid_a: np.ndarray, valid_b: np.ndarray, fps: float,
               q: float, r: float, gate: float, norm_tolerance: float | None = None) -> np.ndarray:
    """Offline: the forward filter and the Rauch-Tung-Striebel backward pass. The forward filter
    starts from the prior that a filter run backwards in time (from the last frame) predicts for
    the first frame, so that the gate is settled from the first frame on."""
    views, usable = _prepare(a, b, valid_a, valid_b, norm_tolerance)
    backward = views[:, ::-1], usable[:, ::-1]
    prior, _ = _filter(*backward, fps, q, r, gate)
    prior, post = _filter(views, usable, fps, q, r, gate, prior.get(-1, reverse=True))
    dt = 1.0 / fps
    sq, sv = post.q.copy(), post.v.copy()
    for t in range(len(sq) - 2, -1, -1):
        # Smoother gain C = P_post(t) F^T P_prior(t+1)^-1, the 2x2 products written out.
        a00, a01, a11 = post.p00[t], post.p01[t], post.p11[t]
        b00, b01, b11 = prior.p00[t + 1], prior.p01[t + 1], prior.p11[t + 1]
        m00, m01, m10, m11 = a00 + dt * a01, a01, a01 + dt * a11, a11  # P_post F^T
        det = b00 * b11 - b01 * b01
        c00, c01 = (m00 * b11 - m01 * b01) / det, (m01 * b00 - m00 * b01) / det
        c10, c11 = (m10 * b11 - m11 * b01) / det, (m11 * b00 - m10 * b01) / det
        dq, dv = sq[t + 1] - prior.q[t + 1], sv[t + 1] - prior.v[t + 1]
        sq[t] = post.q[t] + c00[:, None] * dq + c01[:, None] * dv
        sv[t] = post.v[t] + c10[:, None] * dq + c11[:, None] * dv
    return _output(sq, views, usable)
