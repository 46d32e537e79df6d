"""The time offset between two recordings of one performance: two devices rarely start on the same
frame, and views a few frames apart disagree by the motion itself, which the smoother would take
for noise (and the fused motion would be the blur of the two)."""

from __future__ import annotations

import numpy as np

MAX_OFFSET_SECONDS = 10.0  # searched either way (at most half the shorter recording)
CLEAR_GAIN = 0.9           # a lag is taken where the views disagree at most this fraction of their unshifted disagreement
DEPTH = 0.6                #   and of their median disagreement over the lags searched (a lag that fits stands out)
SAMPLED_FRAMES = 400       # frames compared at each lag (evenly spread over the overlap)
SAMPLED_JOINTS = 24        # the joints that move most
COARSE_HZ = 15.0           # lags tried at this rate first, then every frame beside the best
KEPT = 0.9                 # of the frames compared, those that agree best


def _disagreement(a: np.ndarray, b: np.ndarray, lag: int) -> float:
    """1 - |<a[t], b[t + lag]>| (0 for the same rotation, whatever the sign): per frame the median
    over joints (a joint's lost tracking left out), then the mean over the KEPT fraction of frames
    that agree best (a frame where every joint is lost left out; a median over frames would let a
    wrong lag win where the performer stands still for half the overlap)."""
    x, y = (a, b[lag:]) if lag >= 0 else (a[-lag:], b)
    n = min(len(x), len(y))
    stride = max(1, n // SAMPLED_FRAMES)
    distance = 1.0 - np.minimum(np.abs(np.sum(x[:n:stride] * y[:n:stride], axis=-1)), 1.0)
    per_frame = np.median(distance, axis=1)
    kept = max(1, int(KEPT * len(per_frame)))
    return float(np.partition(per_frame, kept - 1)[:kept].mean())


def time_offset(a: np.ndarray, b: np.ndarray, fps: float, max_seconds: float = MAX_OFFSET_SECONDS) -> int:
    """The frames k by which recording ``b`` runs behind ``a`` (``b[t + k]`` shows what ``a[t]``
    does; negative: ahead), from their joints' unit quaternions (T, J, 4) on one skeleton: the lag
    within ``max_seconds`` either way (and half the shorter recording) at which they disagree least,
    where that is clearly less than without a lag (CLEAR_GAIN) and than at most lags (DEPTH), and
    not at the end of the search (the lag may lie beyond); else 0: a still motion, or recordings
    of different performances, give no clear lag."""
    frames = min(len(a), len(b))
    limit = int(min(max_seconds * fps, frames // 2))
    if limit < 1:
        return 0
    movement = np.mean(1.0 - np.abs(np.sum(a[1:] * a[:-1], axis=-1)), axis=0)  # per joint, whatever the signs
    moving = np.argsort(-movement)[:SAMPLED_JOINTS]
    a, b = a[:, moving], b[:, moving]
    step = max(1, round(fps / COARSE_HZ))
    coarse = {lag: _disagreement(a, b, lag) for lag in range(-limit, limit + 1) if lag % step == 0}
    centre = min(coarse, key=coarse.get)
    near = range(max(-limit, centre - step + 1), min(limit, centre + step - 1) + 1)
    fine = {lag: coarse[lag] if lag in coarse else _disagreement(a, b, lag) for lag in near}
    best = min(fine, key=fine.get)
    clear = fine[best] < CLEAR_GAIN * coarse[0] and fine[best] < DEPTH * np.median(list(coarse.values()))
    return best if best != 0 and abs(best) < limit and clear else 0
