import numpy as np
import pytest
import torch

from motionrnn.geometry import quaternion as Q
from motionrnn.geometry import torch_quaternion as TQ
from motionrnn.models.losses import quaternion_l1
from motionrnn.models.network import RecurrentEncoderDecoder
from motionrnn.models.predictor import Predictor
from motionrnn.models.smoother import Smoother
from tests.conftest import random_quaternions


def tensor(x):
    return torch.as_tensor(np.asarray(x), dtype=torch.float64)


def test_torch_quaternions_match_numpy(rng):
    a, b = random_quaternions(rng, (20, 3)), random_quaternions(rng, (20, 3))
    assert np.allclose(TQ.qmul(tensor(a), tensor(b)).numpy(), Q.qmul(a, b))
    assert np.allclose(TQ.qnormalize(tensor(a * 3)).numpy(), a)


def test_sign_aligned_mean_ignores_signs_and_masked_views(rng):
    a = random_quaternions(rng, (5, 2))
    b = Q.qnormalize(a + 0.01 * rng.normal(size=a.shape))
    mean = TQ.sign_aligned_mean(tensor(a), tensor(-b), torch.ones(5), torch.ones(5))
    assert np.allclose(mean.numpy(), Q.qnormalize(a + b))
    only_a = TQ.sign_aligned_mean(tensor(a), tensor(b), torch.ones(5), torch.zeros(5))
    assert np.allclose(only_a.numpy(), a)
    neither = TQ.sign_aligned_mean(tensor(a), tensor(b), torch.zeros(5), torch.zeros(5))
    assert np.allclose(neither.numpy(), [1, 0, 0, 0])
    spike = -3 * a  # an excluded view must not flip the other into its hemisphere
    only_b = TQ.sign_aligned_mean(tensor(spike), tensor(b), torch.zeros(5), torch.ones(5))
    assert np.allclose(only_b.numpy(), b)


def test_loss_is_eq1_on_a_hand_computed_example():
    prediction = torch.zeros(1, 2, 2, 4)
    target = torch.zeros(1, 2, 2, 4)
    prediction[0, 0, 0] = torch.tensor([0.5, 0.0, 0.0, 0.0])   # frame 0: |0.5| + |0.2| = 0.7
    prediction[0, 0, 1] = torch.tensor([0.0, 0.2, 0.0, 0.0])
    prediction[0, 1, 1] = torch.tensor([0.0, 0.0, -0.3, 0.1])  # frame 1: 0.3 + 0.1 = 0.4
    assert quaternion_l1(prediction, target).item() == pytest.approx((0.7 + 0.4) / 2)


@pytest.mark.parametrize("cell", ["lstm", "gru"])
def test_network_shapes_and_carried_state(cell):
    net = RecurrentEncoderDecoder(12, 8, hidden_size=16, cell=cell)
    x = torch.randn(3, 10, 12)
    whole, _ = net(x)
    assert whole.shape == (3, 10, 8)
    first, state = net(x[:, :6])
    rest, _ = net(x[:, 6:], state)
    assert torch.allclose(torch.cat([first, rest], 1), whole, atol=1e-6)  # frame-by-frame equals whole
    with pytest.raises(ValueError):
        RecurrentEncoderDecoder(12, 8, 16, cell="rnn")


def test_predictor_rollout_feeds_its_own_outputs(rng):
    torch.manual_seed(0)
    model = Predictor(joints=3, hidden_size=16, velocity=True).double()
    observed = tensor(random_quaternions(rng, (2, 50, 3)))
    future = tensor(random_quaternions(rng, (2, 10, 3)))
    out = model(observed, 10)
    assert out.shape == (2, 59, 3, 4)
    # Without teacher forcing the ground-truth future cannot leak into the rollout...
    assert torch.equal(model(observed, 10, future, teacher_forcing=0.0), out)
    # ...and with full teacher forcing it does (so the check above could fail).
    assert not torch.allclose(model(observed, 10, future, teacher_forcing=1.0)[:, 50:], out[:, 50:])
    # Each rollout input is the previous prediction, normalised.
    inputs = []
    original = model.step
    model.step = lambda frames, state=None: (inputs.append(frames), original(frames, state))[1]
    model(observed, 10)
    assert torch.allclose(inputs[1][:, 0], TQ.qnormalize(out[:, 49]))
    assert torch.allclose(inputs[5][:, 0], TQ.qnormalize(out[:, 53]))
    assert model.predict(observed, 10).shape == (2, 10, 3, 4)


def test_untrained_velocity_predictor_starts_near_zero_velocity(rng):
    torch.manual_seed(0)
    model = Predictor(joints=4, hidden_size=32, velocity=True).double()
    observed = tensor(random_quaternions(rng, (2, 50, 4)))
    future = model.predict(observed, 3)
    assert (future - observed[:, -1:]).abs().max() < 0.3


def test_smoother_shapes_masks_and_causality(rng):
    torch.manual_seed(0)
    a = tensor(random_quaternions(rng, (2, 30, 3)))
    b = tensor(random_quaternions(rng, (2, 30, 3)))
    valid = torch.ones(2, 30, dtype=torch.bool)
    causal = Smoother(joints=3, hidden_size=16, use_masks=True, features=False).double()
    out, _ = causal(a, b, valid, valid)
    assert out.shape == (2, 30, 3, 4)
    assert causal.net.rnn.input_size == 8 * 3 + 2
    changed = a.clone()
    changed[:, 20:] = 0.0
    out2, _ = causal(changed, b, valid, valid)
    assert torch.allclose(out[:, :20], out2[:, :20]) and not torch.allclose(out[:, 20:], out2[:, 20:])
    both_ways = Smoother(joints=3, hidden_size=16, bidirectional=True).double()
    assert both_ways.net.rnn.input_size == 8 * 3 + 5 * 3
    out3, _ = both_ways(a, b, valid, valid)
    out4, _ = both_ways(changed, b, valid, valid)
    assert not torch.allclose(out3[:, :20], out4[:, :20])  # reads the future: offline only


@pytest.mark.parametrize("fusion", ["mean", "gate"])
def test_fusing_smoother_starts_at_the_mean_of_the_views(rng, fusion):
    torch.manual_seed(0)
    a = tensor(random_quaternions(rng, (1, 20, 3)))
    b = TQ.qnormalize(a + 0.05)
    valid = torch.ones(1, 20, dtype=torch.bool)
    out, _ = Smoother(joints=3, hidden_size=16, fusion=fusion).double()(a, b, valid, valid)
    assert (out - TQ.sign_aligned_mean(a, b, valid, valid)).abs().max() < 0.2
    assert torch.allclose(out.norm(dim=-1), torch.ones(1, 20, 3, dtype=torch.float64))


def test_gate_follows_the_only_view_and_takes_its_sign(rng):
    torch.manual_seed(0)
    a = tensor(random_quaternions(rng, (1, 1, 3))).expand(1, 20, 3, 4)  # a still pose: previous = current
    b = torch.zeros_like(a)
    valid_a, valid_b = torch.ones(1, 20, dtype=torch.bool), torch.zeros(1, 20, dtype=torch.bool)
    model = Smoother(joints=3, hidden_size=16, fusion="gate", use_masks=True).double()
    with torch.no_grad():
        model.net.decoder.weight.zero_()  # no correction: the estimate is the gated candidates
    out, _ = model(-a, b, valid_a, valid_b)
    assert torch.allclose(out, -a, atol=1e-6)  # view A's own sign, untouched by the missing view


def test_gate_chunks_with_carried_state_equal_the_whole_motion(rng):
    torch.manual_seed(0)
    a, b = tensor(random_quaternions(rng, (1, 30, 3))), tensor(random_quaternions(rng, (1, 30, 3)))
    valid = torch.ones(1, 30, dtype=torch.bool)
    model = Smoother(joints=3, hidden_size=16, fusion="gate", features=True).double()
    whole, _ = model(a, b, valid, valid)
    state, chunks = None, []
    for t in range(30):  # online: one frame at a time
        out, state = model(a[:, t : t + 1], b[:, t : t + 1], valid[:, t : t + 1], valid[:, t : t + 1], state)
        chunks.append(out)
    assert torch.allclose(torch.cat(chunks, dim=1), whole, atol=1e-9)


def test_reliability_features_flag_a_spike_in_one_view(rng):
    from motionrnn.models.smoother import reliability_features

    a = tensor(random_quaternions(rng, (1, 10, 2)))
    b = a.clone()
    a_spiked = a.clone()
    a_spiked[0, 5, 1] = torch.tensor([0.9, -1.2, 0.4, 2.0], dtype=torch.float64)
    valid = torch.ones(1, 10, dtype=torch.bool)
    previous = tuple(torch.cat([x[:, :1], x[:, :-1]], 1) for x in (a_spiked, b, valid, valid))
    f = reliability_features(a_spiked, b, valid, valid, previous)
    assert f.shape == (1, 10, 2, 5)
    assert f[0, 5, 1, 0] > 1.0 and f[0, 5, 1, 1] < 1e-9        # norm error of A, not of B
    assert f[0, 5, 1, 2] > 0.5 and f[0, 5, 1, 4] > 0.5           # A jumps and disagrees with B
    assert f[0, 4][:, [0, 1, 4]].abs().max() < 1e-9            # agreeing unit views elsewhere


def test_sign_invariant_loss_ignores_the_sign_per_joint():
    from motionrnn.models.losses import sign_invariant_l1

    target = torch.tensor([[[[1.0, 0, 0, 0], [0, 1.0, 0, 0]]]])
    prediction = torch.tensor([[[[-1.0, 0, 0, 0], [0, 0.8, 0, 0]]]])
    assert sign_invariant_l1(prediction, target).item() == pytest.approx(0.2)
    assert quaternion_l1(prediction, target).item() == pytest.approx(2.2)


def test_torch_forward_kinematics_equals_numpy(rng):
    from motionrnn.geometry.kinematics import forward_kinematics as fk_numpy
    from motionrnn.geometry.torch_quaternion import forward_kinematics as fk_torch

    parents = [-1, 0, 1, 0, 3]
    offsets = rng.normal(size=(5, 3))
    q = random_quaternions(rng, (6, 5))
    expected = fk_numpy(q, np.zeros((6, 3)), offsets, np.array(parents))
    assert np.allclose(fk_torch(tensor(q), tensor(offsets), parents).numpy(), expected, atol=1e-12)


def test_offline_taps_read_the_future_and_online_taps_stream(rng):
    torch.manual_seed(0)
    a, b = tensor(random_quaternions(rng, (1, 30, 3))), tensor(random_quaternions(rng, (1, 30, 3)))
    valid = torch.ones(1, 30, dtype=torch.bool)
    with pytest.raises(ValueError, match="future"):
        Smoother(joints=3, hidden_size=8, taps=(-1, 0, 1))
    offline = Smoother(joints=3, hidden_size=8, taps=(-2, -1, 0, 1, 2), bidirectional=True).double()
    assert offline.gate_size == 3 * 10
    out, _ = offline(a, b, valid, valid)
    assert out.shape == (1, 30, 3, 4) and torch.allclose(out.norm(dim=-1), torch.ones(1, 30, 3, dtype=torch.float64))
    causal = Smoother(joints=3, hidden_size=8, taps=(0, -1, -2)).double()
    whole, _ = causal(a, b, valid, valid)
    state, parts = None, []
    for t in range(30):
        out, state = causal(a[:, t : t + 1], b[:, t : t + 1], valid[:, t : t + 1], valid[:, t : t + 1], state)
        parts.append(out)
    assert torch.allclose(torch.cat(parts, dim=1), whole, atol=1e-10)


def test_offline_gate_can_average_over_time(rng):
    """With all tap logits equal the gate's estimate is the mean over the window of both views,
    so a model starts able to express a moving average (what Savitzky-Golay does)."""
    torch.manual_seed(0)
    model = Smoother(joints=1, hidden_size=8, taps=(-1, 0, 1), bidirectional=True, features=False).double()
    with torch.no_grad():
        model.net.decoder.weight.zero_()
        model.net.decoder.bias.zero_()
    base = tensor(random_quaternions(rng, (1, 1, 1))).expand(1, 9, 1, 4).clone()
    noisy = TQ.qnormalize(base + 0.01 * torch.randn(1, 9, 1, 4, dtype=torch.float64))
    valid = torch.ones(1, 9, dtype=torch.bool)
    out, _ = model(noisy, noisy, valid, valid)
    window_mean = TQ.qnormalize(noisy[:, 3:6].sum(1))
    assert torch.allclose(out[:, 4], window_mean, atol=1e-9)


def test_base_model_starts_at_the_rts_estimate_and_the_base_is_batched(rng):
    from motionrnn.baselines.kalman import kalman_rts
    from motionrnn.models.smoother import base_estimate

    torch.manual_seed(0)
    clean = tensor(random_quaternions(rng, (1, 1, 3))).expand(2, 40, 3, 4)
    a = TQ.qnormalize(clean + 0.01 * torch.randn(2, 40, 3, 4, dtype=torch.float64))
    b = TQ.qnormalize(clean + 0.01 * torch.randn(2, 40, 3, 4, dtype=torch.float64))
    valid = torch.ones(2, 40, dtype=torch.bool)
    valid[1, 10:15] = False
    params = {"q": 10.0, "r": 0.01, "gate": 3.0}
    (batched,), _ = base_estimate(a, b, valid, valid, 25.0, "kalman_rts", [params])
    single = kalman_rts(a[1].numpy(), b[1].numpy(), valid[1].numpy(), valid[1].numpy(), 25.0, **params)
    assert np.allclose(batched[1].numpy(), single, atol=1e-9)
    with pytest.raises(ValueError, match="bidirectional"):
        Smoother(joints=3, hidden_size=8, base="kalman_rts", fps=25.0)
    other = {"q": 1000.0, "r": 0.05, "gate": 5.0}
    with pytest.raises(ValueError, match="base_params"):
        Smoother(joints=3, hidden_size=8, taps=(-1, 0, 1), bidirectional=True, base="kalman_rts", fps=25.0)
    (first, second), _ = base_estimate(a, b, valid, valid, 25.0, "kalman_rts", [params, other])
    assert torch.equal(first, batched)  # stacked sets filter as they do alone
    for sets, start in (([params], batched), ([params, other], TQ.qnormalize(batched + second))):
        model = Smoother(joints=3, hidden_size=8, taps=(-1, 0, 1), bidirectional=True, base="kalman_rts",
                         base_params=sets, fps=25.0).double()
        out, _ = model(a, b, valid, valid)
        assert (out - start).abs().max() < 1e-2  # it starts at the classical estimate, the sets' mean
    # the second set is a candidate too: a gate that trusts it alone returns its estimate
    with torch.no_grad():
        logits = model.net.decoder.bias.view(-1)[4 * 3 :].view(3, -1)
        logits[:, -2], logits[:, -1] = -1e3, 1e3
    out, _ = model(a, b, valid, valid)
    assert (out - second).abs().max() < 1e-6


def test_a_model_on_the_self_tuning_base_starts_at_that_estimate_of_each_sequence(rng):
    from motionrnn.baselines.self_tuning import self_tuning_smooth
    from motionrnn.models.smoother import base_estimate

    torch.manual_seed(0)
    clean = tensor(random_quaternions(rng, (1, 1, 3))).expand(2, 40, 3, 4)
    # two sequences of unlike noise: each one's estimate is fitted to its own
    a = TQ.qnormalize(clean + torch.tensor([0.005, 0.05])[:, None, None, None] * torch.randn(2, 40, 3, 4))
    b = TQ.qnormalize(clean + torch.tensor([0.005, 0.05])[:, None, None, None] * torch.randn(2, 40, 3, 4))
    valid = torch.ones(2, 40, dtype=torch.bool)
    valid[1, 10:15] = False
    (batched,), _ = base_estimate(a, b, valid, valid, 25.0, "self_tuning", [])
    for k in range(2):
        alone, _ = self_tuning_smooth(a[k].numpy(), b[k].numpy(), valid[k].numpy(), valid[k].numpy(), 25.0)
        assert np.allclose(batched[k].numpy(), alone, atol=1e-9)
    with pytest.raises(ValueError, match="bidirectional"):
        Smoother(joints=3, hidden_size=8, base="self_tuning", fps=25.0)
    model = Smoother(joints=3, hidden_size=8, taps=(-1, 0, 1), bidirectional=True, base="self_tuning",
                     base_params=[{"q": 10.0, "r": 0.01, "gate": 3.0}], fps=25.0).double()
    assert model.bases == 1 and model.base_params == []  # the Kalman sets are not its
    out, _ = model(a.double(), b.double(), valid, valid)
    assert (out - batched.double()).abs().max() < 1e-2  # it starts at the self-tuning estimate
    assert (out - TQ.qnormalize(a + b).double()).abs().max() > 1e-2  # which is not the views' mean


def test_a_causal_model_on_the_forward_kalman_base_streams_in_chunks(rng):
    from motionrnn.baselines.kalman import kalman_forward

    torch.manual_seed(0)
    clean = tensor(random_quaternions(rng, (1, 1, 3))).expand(1, 40, 3, 4)
    a = TQ.qnormalize(clean + 0.02 * torch.randn(1, 40, 3, 4, dtype=torch.float64))
    b = TQ.qnormalize(clean + 0.02 * torch.randn(1, 40, 3, 4, dtype=torch.float64))
    valid_a, valid_b = torch.ones(1, 40, dtype=torch.bool), torch.ones(1, 40, dtype=torch.bool)
    valid_b[0, 12:20] = False
    sets = [{"q": 10.0, "r": 0.02, "gate": 5.0}, {"q": 100.0, "r": 0.02, "gate": 5.0}]
    model = Smoother(joints=3, hidden_size=8, base="kalman_forward", base_params=sets, fps=25.0).double()
    with torch.no_grad():
        whole, _ = model(a, b, valid_a, valid_b)
        filtered = kalman_forward(a[0].numpy(), b[0].numpy(), valid_a[0].numpy(), valid_b[0].numpy(), 25.0, **sets[0])
        assert np.abs(whole[0].numpy() - filtered).max() < 1e-2  # it starts at the causal filter
        state, parts = None, []
        for start in range(0, 40, 7):
            span = slice(start, start + 7)
            out, next_state = model(a[:, span], b[:, span], valid_a[:, span], valid_b[:, span], state)
            again, _ = model(a[:, span], b[:, span], valid_a[:, span], valid_b[:, span], state)
            assert torch.equal(out, again)  # a state used twice gives the same result twice
            parts.append(out)
            state = next_state
    assert torch.allclose(torch.cat(parts, dim=1), whole, atol=1e-10)
