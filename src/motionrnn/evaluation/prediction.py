"""Prediction results by the Martinez et al. protocol: errors per method, action and horizon
(the tables and figure of these: prediction_report.py)."""

from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

from motionrnn.evaluation.h36m_protocol import HORIZONS_MS, OBSERVED, WINDOW, euler_error, horizon_frame, window_starts
from motionrnn.motion import Motion

Predict = Callable[[np.ndarray, int], np.ndarray]


def zero_velocity(observed: np.ndarray, steps: int) -> np.ndarray:
    """Repeat the last observed frame: (B, T, J, 4) -> (B, steps, J, 4)."""
    return np.repeat(observed[:, -1:], steps, axis=1)


def test_windows(motions: list[Motion], subject: str, action: str) -> np.ndarray | None:
    """The protocol's 8 windows (8, 150, J, 4) of an action, or None when a sub-sequence is missing."""
    by_name = {m.name: m.rotations for m in motions if m.subject == subject}
    first, second = by_name.get(f"{subject}/{action}_1"), by_name.get(f"{subject}/{action}_2")
    if first is None or second is None:
        return None
    return np.stack([(first if sub == 1 else second)[s : s + WINDOW] for sub, s in window_starts(len(first), len(second))])


def evaluate_action(windows: np.ndarray, predict: Predict, horizons_ms=HORIZONS_MS) -> dict[str, float]:
    """Mean Euler error over the windows at each horizon (ms -> error)."""
    frames = [horizon_frame(ms) for ms in horizons_ms]
    predicted = predict(windows[:, :OBSERVED], max(frames) + 1)
    errors = np.mean([euler_error(p, w[OBSERVED : OBSERVED + len(p)]) for p, w in zip(predicted, windows)], axis=0)
    return {str(ms): round(float(errors[f]), 4) for ms, f in zip(horizons_ms, frames)}


def evaluate(motions: list[Motion], methods: Mapping[str, Predict], actions: list[str], subject: str = "S5"):
    """{method: {action: {ms: error}}} for every action whose two sub-sequences exist, and the
    list of actions left out."""
    results = {name: {} for name in methods}
    missing = []
    for action in actions:
        windows = test_windows(motions, subject, action)
        if windows is None:
            missing.append(action)
            continue
        for name, predict in methods.items():
            results[name][action] = evaluate_action(windows, predict)
    return results, missing
