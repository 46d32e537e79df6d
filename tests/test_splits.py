import pytest

from motionrnn.errors import ConfigError
from motionrnn.motion import Motion
from tests.fixtures import split as split_motions


def motions(chain_motion, n, subjects=None):
    return [Motion(f"m{i:02d}", chain_motion.skeleton, chain_motion.rotations[:2], chain_motion.root_positions[:2],
                   25.0, subject=(subjects[i] if subjects else "")) for i in range(n)]


FRACTIONS = {"by": "fraction", "train": 0.7, "validation": 0.1, "test": 0.2}


def test_fraction_split_is_deterministic_disjoint_and_complete(chain_motion):
    ms = motions(chain_motion, 48)
    split = split_motions(ms, FRACTIONS, seed=0)
    assert [len(split[s]) for s in ("train", "validation", "test")] == [33, 5, 10]
    names = sum(split.values(), [])
    assert sorted(names) == sorted(m.name for m in ms) and len(set(names)) == 48
    assert split_motions(list(reversed(ms)), FRACTIONS, seed=0) == split  # input order does not matter
    assert split_motions(ms, FRACTIONS, seed=1) != split


def test_subject_split(chain_motion):
    ms = motions(chain_motion, 6, subjects=["S1", "S5", "S5", "S11", "S6", "S1"])
    split = split_motions(ms, {"by": "subject", "test": ["S5"], "validation": ["S11"]}, seed=0)
    assert split == {"test": ["m01", "m02"], "validation": ["m03"], "train": ["m00", "m04", "m05"]}


@pytest.mark.parametrize(
    "cfg, n, message",
    [({"by": "fraction", "train": 0.9, "validation": 0.05, "test": 0.05}, 5, "validation split empty"),
     ({"by": "fraction", "train": 0.9, "validation": 0.2, "test": 0.2}, 20, "add up to 1"),
     ({"by": "fraction", "train": 1.2, "validation": 0.1, "test": -0.3}, 20, "fraction"),
     ({"by": "subject", "test": ["S9"], "validation": []}, 3, "empty"),
     ({"by": "random"}, 3, "fraction' or 'subject")],
)
def test_bad_splits_name_the_key(chain_motion, cfg, n, message):
    with pytest.raises(ConfigError, match=message) as info:
        split_motions(motions(chain_motion, n, ["S1"] * n), cfg, seed=0)
    assert info.value.key.startswith("dataset.split")


def test_a_split_seed_fixes_the_split_whatever_the_pipeline_seed(chain_motion):
    ms = motions(chain_motion, 48)
    pinned = dict(FRACTIONS, seed=3)
    assert split_motions(ms, pinned, seed=0) == split_motions(ms, pinned, seed=1) == split_motions(ms, FRACTIONS, seed=3)
    with pytest.raises(ConfigError, match="dataset.split.seed"):
        split_motions(ms, dict(FRACTIONS, seed="x"), seed=0)
