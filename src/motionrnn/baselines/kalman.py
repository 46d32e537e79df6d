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
    """(T, J): the cells a view may measure: frames it holds (``valid`` per frame (T,), or per
    frame and joint (T, J)) and, with a tolerance, quaternions whose norm is within it of 1 (lost
    tracking leaves non-unit values)."""
    valid = np.asarray(valid, bool)
    ok = np.broadcast_to(valid[:, None] if valid.ndim == 1 else valid, view.shape[:2]).copy()
    if norm_tolerance is not None:
        ok &= np.abs(np.linalg.norm(view, axis=-1) - 1.0) <= norm_tolerance
    return ok


def _filter(views: np.ndarray, usable: np.ndarray, fps: float, q: float, r: float, gate: float, state):
    """The forward pass over views (V, T, J, 4) with usable (V, T, J), from ``state``, the prior
    of the first frame. Returns the priors (predictions) and posteriors of every frame."""
    frames, joints = views.shape[1:3]
    dt = 1.0 / fps
    q00, q01, q11 = q * dt**3 / 3, q * dt**2 / 2, q * dt  # white-noise acceleration
    r2, gate2 = r * r, gate * gate
    # Whether each view moved less than the speed limit since its previous frame (up to sign).
    dots = np.abs(np.sum(views[:, 1:] * views[:, :-1], -1))
    norms2 = np.sum(views * views, -1)
    step2 = norms2[:, 1:] + norms2[:, :-1] - 2 * dots
    continuous = np.zeros_like(usable)
    continuous[:, 1:] = usable[:, 1:] & usable[:, :-1] & (step2 <= (_MAX_SPEED * dt) ** 2)
    measured, may_restart = usable.any(0), continuous.any(0)
    prior, posterior = _Track(frames, joints), _Track(frames, joints)
    xq, xv, p00, p01, p11 = state
    misses = np.zeros(joints, int)
    for t in range(frames):
        if t:
            xq = xq + dt * xv
            p00, p01, p11 = p00 + 2 * dt * p01 + dt * dt * p11 + q00, p01 + dt * p11 + q01, p11 + q11
        prior.put(t, (xq, xv, p00, p01, p11))
        z = views[:, t]  # (V, J, 4)
        dot = np.einsum("vjc,jc->vj", z, xq)
        distance2 = norms2[:, t] + np.einsum("jc,jc->j", xq, xq) - 2 * np.abs(dot)  # to the nearer of z, -z
        # Gate every view against the prediction, before any of them moves it.
        accept = usable[:, t] & (distance2 <= gate2 * (p00 + r2))
        count = accept.sum(0)
        misses = np.where(count > 0, 0, misses + measured[t])
        lost = (misses >= _PATIENCE) & may_restart[t]
        if lost.any():
            nearest = np.argmin(np.where(continuous[:, t], distance2, np.inf), axis=0)[lost]
            xq, xv, p00, p01, p11 = xq.copy(), xv.copy(), p00.copy(), p01.copy(), p11.copy()
            xq[lost] = z[nearest, lost] * np.where(dot[nearest, lost] < 0, -1.0, 1.0)[:, None]
            xv[lost], p00[lost], p01[lost], p11[lost] = 0.0, r2, 0.0, _START_VARIANCE[1]
            count[lost], misses[lost] = 0, 0
            accept[:, lost] = False
        # Accepted views of equal noise: one measurement, their mean (each flipped into the
        # prediction's hemisphere), of variance r^2 / count.
        weight = accept * np.where(dot < 0, -1.0, 1.0) / np.maximum(count, 1)
        innovation = np.einsum("vj,vjc->jc", weight, z) - xq
        s = p00 + r2 / np.maximum(count, 1)
        k0, k1 = (count > 0) * p00 / s, (count > 0) * p01 / s  # the gain, zero where nothing is accepted
        xq, xv = xq + k0[:, None] * innovation, xv + k1[:, None] * innovation
        p00, p01, p11 = p00 - k0 * p00, p01 - k0 * p01, p11 - k1 * p01
        posterior.put(t, (xq, xv, p00, p01, p11))
    return prior, posterior


def _start(views: np.ndarray, usable: np.ndarray, r: float, gate: float):
    """The prior of the first frame, at rest: the mean of the views where they agree there (or
    the one view usable there), as certain as one measurement; where they disagree, view A (a
    dead view A is left within frames: the gate then rejects both views, and the filter restarts
    at the continuous one); where neither is usable, the identity, vague."""
    joints = views.shape[2]
    first, second = views[:, 0]
    ok_a, ok_b = usable[:, 0]
    dot = np.sum(first * second, -1)
    agree = np.sum(first**2, -1) + np.sum(second**2, -1) - 2 * np.abs(dot) <= 2 * (gate * r) ** 2
    xq = sign_aligned_mean(first, second, ok_a, ok_b & (agree | ~ok_a))
    p00 = np.where(ok_a | ok_b, r * r, _START_VARIANCE[0])
    return xq, np.zeros((joints, 4)), p00, np.zeros(joints), np.full(joints, _START_VARIANCE[1])


def _prepare(a, b, valid_a, valid_b, norm_tolerance):
    views = np.stack([np.asarray(a, float), np.asarray(b, float)])
    usable = np.stack([_usable(a, valid_a, norm_tolerance), _usable(b, valid_b, norm_tolerance)])
    return views, usable


def _output(q: np.ndarray, views: np.ndarray, usable: np.ndarray) -> np.ndarray:
    """Unit quaternions in the sign of the views (that of the data they measure, which need not
    be continuous): per frame and joint that of the usable view nearest to the estimate; where
    no view is usable, that of the previous frame."""
    q = qnormalize(q)
    dots = np.einsum("vtjc,tjc->vtj", views, q)
    nearest = np.take_along_axis(np.where(usable, dots, 0.0), np.abs(np.where(usable, dots, 0.0)).argmax(0)[None], 0)[0]
    q = np.where(nearest[..., None] < 0, -q, q)
    for t in np.flatnonzero(~usable.any(0).all(1)):  # frames where some joint has no view
        if t:
            none = ~usable[:, t].any(0)
            q[t, none] = np.where(np.sum(q[t, none] * q[t - 1, none], -1, keepdims=True) < 0, -q[t, none], q[t, none])
    return q


def kalman_forward(a: np.ndarray, b: np.ndarray, valid_a: np.ndarray, valid_b: np.ndarray, fps: float,
                   q: float, r: float, gate: float, norm_tolerance: float | None = None) -> np.ndarray:
    """Causal: each frame's estimate uses that frame and earlier ones only."""
    views, usable = _prepare(a, b, valid_a, valid_b, norm_tolerance)
    _, posterior = _filter(views, usable, fps, q, r, gate, _start(views, usable, r, gate))
    return _output(posterior.q, views, usable)


def kalman_rts(a: np.ndarray, b: np.ndarray, valid_a: np.ndarray, valid_b: np.ndarray, fps: float,
               q: float, r: float, gate: float, norm_tolerance: float | None = None) -> np.ndarray:
    """Offline: the forward filter and the Rauch-Tung-Striebel backward pass. The forward filter
    starts from the prior that a filter run backwards in time (from the last frame) predicts for
    the first frame, so that the gate is settled from the first frame on."""
    views, usable = _prepare(a, b, valid_a, valid_b, norm_tolerance)
    backward = views[:, ::-1], usable[:, ::-1]
    prior, _ = _filter(*backward, fps, q, r, gate, _start(*backward, r, gate))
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
