"""Train / validation / test splits of a dataset's motions: disjoint and deterministic."""

from __future__ import annotations

import numpy as np

from motionrnn.data.dataset_config import Split
from motionrnn.errors import ConfigError
from motionrnn.motion import Motion

SPLITS = ("train", "validation", "test")


def split_motions(motions: list[Motion], split: Split, seed: int, key: str = "dataset.split",
                  test: list[str] | None = None) -> dict[str, list[str]]:
    """Motion names per split.

    ``by: fraction`` shuffles the names (sorted first, so input order does not matter) with
    ``seed`` and cuts them by the ``train``/``validation``/``test`` fractions; ``by: subject``
    puts the ``test`` and ``validation`` subjects' motions there and the rest in train.
    ``test``, when given (the motions of a dataset's ``test_root``), is the test split as it is;
    the other motions are split into train and validation alone: by the ``train`` and
    ``validation`` fractions scaled to add up to 1, or by the ``validation`` subjects (the
    config's ``test`` fraction or subjects are then unused).
    Every split must be non-empty. A ``seed`` of the split replaces the pipeline's seed for the
    shuffle, so that the split can stay fixed while the noise and training seed change.
    """
    by = split.by
    seed = seed if split.seed is None else split.seed
    held_out = set(test or ())
    names = sorted(m.name for m in motions if m.name not in held_out)
    if by == "fraction":
        used = SPLITS if test is None else ("train", "validation")
        fractions = {s: getattr(split, s) for s in used}
        for name, value in fractions.items():
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not 0 < value < 1:
                raise ConfigError(f"{key}.{name}", f"a split fraction must lie in (0, 1), got {value!r}")
        total = sum(fractions.values())
        if test is None and abs(total - 1.0) > 1e-6:
            raise ConfigError(key, f"the fractions must add up to 1, got {total:g}")
        order = np.random.default_rng(seed).permutation(len(names))
        n_val = int(round(fractions["validation"] / total * len(names)))
        n_test = 0 if test is not None else int(round(fractions["test"] * len(names)))
        cut = {"validation": order[:n_val], "test": order[n_val : n_val + n_test], "train": order[n_val + n_test :]}
        result = {s: sorted(names[i] for i in cut[s]) for s in SPLITS}
    else:  # by subject
        subject_of = {m.name: m.subject for m in motions}
        test_subjects = [] if test is not None else [str(s) for s in _subjects(split.test, f"{key}.test")]
        val = [str(s) for s in _subjects(split.validation, f"{key}.validation")]
        if set(test_subjects) & set(val):
            raise ConfigError(key, f"subjects {sorted(set(test_subjects) & set(val))} are in both test and validation")
        result = {
            "test": [n for n in names if subject_of[n] in test_subjects],
            "validation": [n for n in names if subject_of[n] in val],
            "train": [n for n in names if subject_of[n] not in test_subjects and subject_of[n] not in val],
        }
    if test is not None:
        result["test"] = sorted(m.name for m in motions if m.name in held_out)
    for name in SPLITS:
        if not result[name]:
            raise ConfigError(key, f"leaves the {name} split empty ({len(names)} motions"
                              + (f" besides {len(held_out)} of test_root)" if test is not None else ")"))
    return result


def _subjects(value, key: str) -> list:
    """A by-subject split's list of subjects (none: an empty split of that name is refused below)."""
    if value is None:
        return []
    if not isinstance(value, list):
        raise ConfigError(key, f"a split by subject lists subjects, got {value!r}")
    return value
