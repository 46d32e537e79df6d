"""Per-dataset facts a reader checks first: how many motions, frames and seconds survived."""

from __future__ import annotations

from motionrnn.motion import Motion


def dataset_summary(motions: list[Motion], info: dict, dropped_short: list[Motion], min_frames: int) -> dict:
    """``dropped_short``: the motions (resampled) shorter than ``min_frames``, each listed with
    its length so that a user sees which recordings were left out."""
    fps = sorted({m.fps for m in motions})
    return {
        "motions": len(motions),
        "frames": int(sum(m.num_frames for m in motions)),
        "duration_s": round(float(sum(m.duration_s for m in motions)), 3),
        "fps": fps[0] if len(fps) == 1 else fps,
        "joints": motions[0].skeleton.num_joints if motions else 0,
        "source_motions": info.get("source_motions", len(motions) + len(dropped_short)),
        "dropped_short": len(dropped_short),
        "min_frames": min_frames,
        "dropped_short_names": [m.name for m in dropped_short],
        "dropped_short_frames": {m.name: m.num_frames for m in dropped_short},
        "missing_files": info.get("missing_files", []),
        "skipped_files": info.get("skipped_files", {}),
        # the motions of dataset.test_root that survived: the whole test split
        **({"test_root": info["test_root"], "test_motions": [m.name for m in motions if m.name in set(info["test_motions"])]}
           if "test_root" in info else {}),
    }
