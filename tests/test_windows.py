import numpy as np
import torch

from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.noise import synthesize_set
from motionrnn.data.windows import PredictionWindows, SmoothingWindows, window_index
from tests.conftest import random_quaternions


def test_window_index_covers_every_offset():
    index = window_index([60, 65, 30], 60)
    assert index.tolist() == [[0, 0]] + [[1, s] for s in range(6)]


def test_prediction_windows_split_observed_and_future(rng):
    motion = random_quaternions(rng, (70, 3))
    ds = PredictionWindows([motion], observed=50, predicted=10)
    assert len(ds) == 11
    item = ds[4]
    assert item["observed"].shape == (50, 3, 4) and item["future"].shape == (10, 3, 4)
    assert torch.allclose(item["future"][0], torch.as_tensor(motion[54], dtype=torch.float32))


def test_prediction_windows_mirror_drawn_training_windows_only(rng):
    from motionrnn.data.augment import Symmetry, mirror

    motion = random_quaternions(rng, (70, 3))
    symmetry = Symmetry(swap=np.array([0, 2, 1]), lateral=0, up=1)
    always = PredictionWindows([motion], 50, 10, mirror_p=1.0, symmetry=symmetry, seed=0)
    flipped = torch.as_tensor(mirror(motion[4:64], symmetry), dtype=torch.float32)
    assert torch.allclose(always[(7, 4)]["observed"], flipped[:50]) and torch.allclose(always[(7, 4)]["future"], flipped[50:])
    assert torch.equal(always[4]["observed"], PredictionWindows([motion])[4]["observed"])  # validation: as it is
    half = PredictionWindows([motion], 50, 10, mirror_p=0.5, symmetry=symmetry, seed=0)
    mirrored = [not torch.equal(half[(d, 4)]["observed"], always[4]["observed"]) for d in range(40)]
    assert 5 < sum(mirrored) < 35  # about half the draws
    assert mirrored == [not torch.equal(half[(d, 4)]["observed"], always[4]["observed"]) for d in range(40)]  # repeats


def test_smoothing_windows_serve_views_masks_and_truth(rng):
    clean = [random_quaternions(rng, (80, 3)), random_quaternions(rng, (61, 3))]
    data = synthesize_set(["a", "b"], clean, NoiseConfig(dropped_frame_p=0.1), seed=0)
    ds = SmoothingWindows(data, length=60, seed=0)
    assert len(ds) == 21 + 2
    item = ds[0]
    assert item["view_a"].shape == item["target"].shape == (60, 3, 4) and item["valid_b"].shape == (60,)
    assert torch.allclose(item["target"], torch.as_tensor(clean[0][:60], dtype=torch.float32))
    assert torch.allclose(item["view_a"], torch.as_tensor(data.views[0][0].rotations[:60], dtype=torch.float32))
    assert torch.equal(ds[(3, 0)]["view_a"], item["view_a"])  # without a mix: the stored views, every draw


def test_fresh_windows_draw_new_noise_per_draw_from_the_mix_and_repeat_per_draw(rng):
    clean = [random_quaternions(rng, (80, 3))]
    data = synthesize_set(["a"], clean, NoiseConfig(), seed=0)
    mix = [(1.0, NoiseConfig()), (1.0, NoiseConfig(dead_view_fraction=1.0, dead_view_mode="missing"))]
    ds = SmoothingWindows(data, length=60, mix=mix, seed=0)
    first = [ds[(draw, 0)] for draw in range(40)]
    assert not torch.equal(first[0]["view_a"] + first[0]["view_b"], first[1]["view_a"] + first[1]["view_b"])
    missing = [not (w["valid_a"].all() and w["valid_b"].all()) for w in first]
    assert 5 < sum(missing) < 35  # both noise models of the mix are drawn
    for w in first:  # and each view is a noisy copy of the truth where it holds frames
        for view, valid in (("view_a", "valid_a"), ("view_b", "valid_b")):
            if w[valid].any():
                assert (w[view] - w["target"])[w[valid]].abs().median() < 0.1
    again = [ds[(draw, 0)] for draw in range(40)]
    assert all(torch.equal(x["view_b"], y["view_b"]) for x, y in zip(first, again))
    later = [ds[(draw, 0)] for draw in range(40, 43)]
    assert not any(torch.equal(x["view_a"] + x["view_b"], y["view_a"] + y["view_b"]) for x, y in zip(first, later))
