"""The motion smoother: two noisy views of one motion in, one clean quaternion stream out."""

from __future__ import annotations

import copy

import numpy as np
import torch
from torch import nn

from motionrnn.baselines.kalman import KalmanStream, kalman_rts
from motionrnn.baselines.self_tuning import self_tuning_smooth
from motionrnn.geometry.torch_quaternion import qnormalize, sign_aligned_mean, sign_free_l1
from motionrnn.models.network import RecurrentEncoderDecoder

FUSIONS = ("none", "mean", "gate")
# A classical estimate the model starts from: an input, and a candidate of the gate. A Kalman base
# gives one per parameter set (e.g. one tuned for rotations and one for positions: the gate picks
# per joint): kalman_rts (offline) smooths whole sequences, kalman_forward is causal and streams.
# self_tuning (offline) gives one, its parameters estimated from the sequence itself.
BASES = ("none", "kalman_rts", "kalman_forward", "self_tuning")
KALMAN_BASES = ("kalman_rts", "kalman_forward")
WHOLE_SEQUENCE_BASES = ("kalman_rts", "self_tuning")  # offline (bidirectional) models only
# The causal default: view A and view B at this frame and at the previous one. The previous frames
# let a causal model bridge a frame that is lost in both views without feeding back its output.
CAUSAL_TAPS = (0, -1)


def _shifted(x: torch.Tensor, before: torch.Tensor | None) -> torch.Tensor:
    """x one frame later along time (dim 1): frame t holds frame t - 1. The first frame takes
    ``before`` (the last frame of the previous chunk when streaming), or repeats itself."""
    return torch.cat([x[:, :1] if before is None else before, x[:, :-1]], dim=1)


def reliability_features(view_a, view_b, valid_a, valid_b, previous) -> torch.Tensor:
    """Per frame and joint, 5 cues of which view to trust: each view's distance of its norm from 1
    (lost tracking leaves arbitrary values), each view's jump from its previous frame (a spike
    jumps, motion at 25 fps hardly does), and the disagreement between the two views.
    ``previous`` holds the four inputs one frame earlier. Cues from frames a view does not hold
    read as unreliable (1)."""
    prev_a, prev_b, prev_valid_a, prev_valid_b = previous
    unit_a, unit_b = qnormalize(view_a), qnormalize(view_b)
    features = [
        (view_a.norm(dim=-1) - 1).abs(), (view_b.norm(dim=-1) - 1).abs(),
        sign_free_l1(unit_a, qnormalize(prev_a)), sign_free_l1(unit_b, qnormalize(prev_b)),
        sign_free_l1(unit_a, unit_b),
    ]
    held = [valid_a, valid_b, valid_a & prev_valid_a, valid_b & prev_valid_b, valid_a & valid_b]
    return torch.stack([torch.where(h[..., None], f, torch.ones_like(f)) for f, h in zip(features, held)], dim=-1)


BASE_KEYS = ("q", "r", "gate", "norm_tolerance")  # a parameter set of baselines.kalman


def stacked_base_params(sets: list[dict], columns: int) -> dict:
    """Several Kalman parameter sets as one, of per-column arrays: ``columns`` columns per set, set
    after set (a missing or null norm_tolerance checks no norm: an infinite tolerance)."""
    def values(key, default=None):
        return np.repeat([np.inf if p.get(key, default) is None else float(p[key]) for p in sets], columns)

    return {"q": values("q"), "r": values("r"), "gate": values("gate"), "norm_tolerance": values("norm_tolerance")}


@torch.no_grad()
def base_estimate(view_a, view_b, valid_a, valid_b, fps: float, method: str, sets: list[dict],
                  stream: KalmanStream | None = None) -> tuple[list[torch.Tensor], KalmanStream | None]:
    """Classical estimates of every sequence of a batch (B, T, J, 4), run once over all of them:
    the batch's sequences become joints of one (T, B * J) problem. ``method`` kalman_rts or
    kalman_forward (baselines.kalman): the robust two-view filter once per parameter set of
    ``sets`` (the sets, too, become joints: (T, S * B * J)); kalman_forward continues ``stream``
    (the previous chunk's, or a new one) and returns it, for the next chunk. self_tuning
    (baselines.self_tuning, ``sets`` unused): one estimate, its parameters fitted per joint of
    each sequence; only a joint with too few frames for any fit borrows from other columns (the
    median r of the problem's joints)."""
    batch, time, joints = view_a.shape[:3]
    repeats = 1 if method == "self_tuning" else len(sets)

    def as_columns(x):  # (B, T, J, ...) -> (T, S * B * J, ...)
        x = x.detach().double().cpu().numpy().swapaxes(0, 1).reshape((time, batch * joints) + x.shape[3:])
        return np.concatenate([x] * repeats, axis=1)

    a, b = as_columns(view_a), as_columns(view_b)
    masks = [np.tile(np.repeat(v.detach().cpu().numpy().T, joints, axis=1), (1, repeats)) for v in (valid_a, valid_b)]
    if method == "self_tuning":
        out, _ = self_tuning_smooth(a, b, masks[0], masks[1], fps)
    elif method == "kalman_rts":
        out = kalman_rts(a, b, masks[0], masks[1], fps, **stacked_base_params(sets, batch * joints))
    else:
        # a copy: a state passed twice must give the same result twice
        if stream is None:
            stream = KalmanStream(fps, **stacked_base_params(sets, batch * joints))
        stream = copy.deepcopy(stream)
        out = stream.run(a, b, *masks)
    out = np.ascontiguousarray(out.reshape(time, repeats, batch, joints, 4).transpose(1, 2, 0, 3, 4))
    return [torch.as_tensor(x, dtype=view_a.dtype, device=view_a.device) for x in out], stream


def _tapped(x: torch.Tensor, history: torch.Tensor, taps: tuple[int, ...], pad_value) -> torch.Tensor:
    """x (B, T, ...) read at t + d for every tap d: (B, T, len(taps), ...). Frames before the
    sequence come from ``history`` (the last frames of the previous chunk, or padding), frames
    after it are padding; padding carries ``pad_value`` (zeros, or invalid for masks)."""
    before, after = max(0, -min(taps)), max(0, max(taps))
    tail = torch.full((x.shape[0], after) + x.shape[2:], pad_value, dtype=x.dtype, device=x.device)
    padded = torch.cat([history[:, history.shape[1] - before:], x, tail], dim=1)
    time = x.shape[1]
    return torch.stack([padded[:, before + d : before + d + time] for d in taps], dim=2)


class Smoother(nn.Module):
    """Per frame the two views (J x 4 each) are concatenated, with the two frame masks when
    ``use_masks`` and with ``reliability_features`` when ``features``, and fed to the recurrent
    encoder-decoder. How its output becomes the estimate is the ``fusion``:

    - ``none``: the decoder outputs the frame itself (the paper's form);
    - ``mean``: a correction added to the sign-aligned mean of the views, then normalised;
    - ``gate``: per joint, softmax weights over candidates, views A and B at frame t + d for every
      tap d in ``taps`` (frames a view lacks excluded), average the unit candidates; a correction
      is added and the result normalised. With taps around t (an offline model) the weights can
      express a smoothing kernel that adapts per joint and frame, and drop lost frames; the
      correction can then remove what no average removes. The estimate takes the sign of the
      candidate it trusts most: a view's own sign, never one borrowed from a lost-tracking spike.

    ``base``: classical estimates at ``fps`` are fed as inputs and are more candidates of the
    gate, which starts out trusting them alike: the model starts at their mean (the estimate
    itself, for one) and learns where one (less or more smoothing) does better than another, and
    what to correct. The robust Kalman filter of both views, once per parameter set of
    ``base_params``: its RTS smoother of the whole sequence for an offline model
    (``kalman_rts``), the causal filter for a causal one (``kalman_forward``). Or the self-tuning
    smoother of the whole sequence (``self_tuning``, offline; ``base_params`` unused): one
    estimate whose noise levels and bandwidth fit the sequence, at its own rate, where the Kalman
    sets are those tuned on the training data. A training window is fitted alone, a motion at
    inference as a whole.

    ``bidirectional`` reads whole windows both ways and may use future taps (offline only). The
    causal model (taps <= 0) runs online, one frame or chunk at a time: the returned state carries
    the recurrent state, the last input frames and the causal base's filters, so that chunked and
    whole-motion results agree.
    """

    def __init__(self, joints: int, hidden_size: int, num_layers: int = 2, cell: str = "lstm",
                 fusion: str = "gate", features: bool = True, bidirectional: bool = False, use_masks: bool = False,
                 taps: tuple[int, ...] = CAUSAL_TAPS, base: str = "none", base_params: list[dict] | None = None,
                 fps: float | None = None):
        super().__init__()
        if fusion not in FUSIONS:
            raise ValueError(f"fusion must be one of {FUSIONS}, got {fusion!r}")
        if base not in BASES:
            raise ValueError(f"base must be one of {BASES}, got {base!r}")
        if base in WHOLE_SEQUENCE_BASES and not bidirectional:
            raise ValueError(f"base {base!r} smooths whole sequences: only a bidirectional (offline) model may use it")
        if base != "none" and not (fps and fusion == "gate"):
            raise ValueError(f"base {base!r} needs a gate model (fusion: gate) and fps")
        if not isinstance(base_params, (list, tuple, type(None))) or not all(isinstance(p, dict) for p in base_params or []):
            raise ValueError(f"base_params must be a list of parameter sets (mappings), got {base_params!r}")
        self.base_params = [dict(p) for p in base_params or []] if base in KALMAN_BASES else []
        if base in KALMAN_BASES and not self.base_params:
            raise ValueError(f"base {base!r} needs base_params: a list of its parameter sets")
        for params in self.base_params:
            if not {"q", "r", "gate"} <= set(params) <= set(BASE_KEYS):
                raise ValueError(f"a base parameter set has the keys {sorted(BASE_KEYS)} (norm_tolerance optional), "
                                 f"got {params}")
        self.base, self.fps = base, fps
        taps = tuple(int(d) for d in taps)
        if not taps or 0 not in taps or len(set(taps)) != len(taps):
            raise ValueError(f"taps must be distinct frame offsets including 0, got {list(taps)}")
        if max(taps) > 0 and not bidirectional:
            raise ValueError(f"taps {list(taps)} read future frames: only a bidirectional (offline) smoother may")
        self.joints, self.fusion, self.features, self.taps = joints, fusion, features, taps
        self.use_masks, self.bidirectional = use_masks, bidirectional
        self.history = max(1, -min(taps))  # input frames a stream carries into its next chunk
        inputs = 8 * joints + (2 if use_masks else 0) + (5 * joints if features else 0)
        self.bases = 1 if base == "self_tuning" else len(self.base_params)
        inputs += 6 * joints * self.bases  # each base, and each view's distance from it
        candidates = 2 * len(taps) + self.bases
        self.gate_size = candidates * joints if fusion == "gate" else 0
        self.net = RecurrentEncoderDecoder(inputs, 4 * joints + self.gate_size, hidden_size, num_layers, cell,
                                           bidirectional)
        if fusion != "none":
            with torch.no_grad():  # start close to the plain mean of the views at this frame (or the base)
                self.net.decoder.weight.mul_(0.1)
                self.net.decoder.bias.zero_()
                if fusion == "gate":
                    logits = self.net.decoder.bias.view(-1)[4 * joints :].view(joints, candidates)
                    view_logits = logits[:, : 2 * len(taps)].view(joints, len(taps), 2)
                    view_logits[:, [k for k, d in enumerate(taps) if d != 0]] = -3.0
                    # The bases share all but 0.1% of the weight (Adam still moves the rest) equally:
                    # the gate's gradient between them is largest there, so it can learn to choose.
                    logits[:, 2 * len(taps) :] = 8.0
                if base != "none":  # no correction yet: the model starts at the classical estimate
                    self.net.decoder.weight[: 4 * joints].zero_()

    def forward(self, view_a: torch.Tensor, view_b: torch.Tensor, valid_a: torch.Tensor, valid_b: torch.Tensor,
                state=None):
        batch, time = view_a.shape[:2]
        inputs = (view_a, view_b, valid_a, valid_b)
        if state is None:  # nothing before the first frame: invalid padding, and no jump at frame 0
            rnn_state, stream = None, None
            history = tuple(torch.zeros((batch, self.history) + x.shape[2:], dtype=x.dtype, device=x.device)
                            for x in inputs)
            previous = tuple(_shifted(x, None) for x in inputs)
        else:
            rnn_state, history, stream = state
            previous = tuple(_shifted(x, h[:, -1:]) for x, h in zip(inputs, history))
        parts = [view_a.reshape(batch, time, -1), view_b.reshape(batch, time, -1)]
        if self.use_masks:
            parts += [valid_a[..., None].to(view_a.dtype), valid_b[..., None].to(view_a.dtype)]
        if self.features:
            parts.append(reliability_features(*inputs, previous).reshape(batch, time, -1))
        bases = []
        if self.bases:
            bases, stream = base_estimate(*inputs, self.fps, self.base, self.base_params, stream)
        for base in bases:
            parts += [base.reshape(batch, time, -1), sign_free_l1(qnormalize(view_a), base),
                      sign_free_l1(qnormalize(view_b), base)]
        out, rnn_state = self.net(torch.cat(parts, dim=-1), rnn_state)
        state = (rnn_state, tuple(torch.cat([h, x], dim=1)[:, -self.history:] for x, h in zip(inputs, history)),
                 stream)
        correction = out[..., : 4 * self.joints].reshape(batch, time, self.joints, 4)
        if self.fusion == "none":
            return correction, state
        if self.fusion == "mean":
            return qnormalize(correction + sign_aligned_mean(view_a, view_b, valid_a, valid_b)), state
        logits = out[..., 4 * self.joints :].reshape(batch, time, self.joints, -1)
        return self._gate(inputs, history, logits, correction, bases), state

    def _gate(self, inputs, history, logits, correction, bases=()):
        view_a, view_b, valid_a, valid_b = inputs
        hist_a, hist_b, hist_va, hist_vb = history
        hist_a, hist_b = qnormalize(hist_a), qnormalize(hist_b)
        # (B, T, taps, J, 4) -> candidates (B, T, J, 2 * taps, 4), ordered tap by tap, A before B
        cand_a = _tapped(qnormalize(view_a), hist_a, self.taps, 0.0)
        cand_b = _tapped(qnormalize(view_b), hist_b, self.taps, 0.0)
        candidates = torch.stack([cand_a, cand_b], dim=3).flatten(2, 3).transpose(2, 3)
        held_a, held_b = _tapped(valid_a, hist_va, self.taps, False), _tapped(valid_b, hist_vb, self.taps, False)
        held = torch.stack([held_a, held_b], dim=3).flatten(2, 3)                     # (B, T, 2 * taps)
        if bases:
            candidates = torch.cat([candidates] + [base[..., None, :] for base in bases], dim=-2)
            held = torch.cat([held, torch.ones_like(held[..., :1]).expand(-1, -1, len(bases))], dim=-1)
        logits = logits.masked_fill(~held[:, :, None, :], -1e4)
        weights = torch.softmax(logits, dim=-1)                                      # (B, T, J, C)
        trusted = torch.gather(candidates, -2, weights.argmax(-1)[..., None, None].expand(-1, -1, -1, 1, 4))
        signs = torch.where((candidates * trusted).sum(-1, keepdim=True) < 0, -1.0, 1.0)
        fused = qnormalize((weights[..., None] * signs * candidates).sum(-2))
        estimate = qnormalize(fused + correction)
        return torch.where((estimate * trusted[..., 0, :]).sum(-1, keepdim=True) < 0, -estimate, estimate)
