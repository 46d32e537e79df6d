"""A trained causal Smoother as a stepper that smooths one frame per call, for live capture.

Calling the torch module on one frame costs about a hundred small torch operations (the
reliability cues, the candidate stacks of the gate, nn.LSTM's per-call checks), each microseconds
of dispatch for a few dozen numbers. The stepper reads the module's weights once into numpy arrays
laid out for one frame, keeps every intermediate in a preallocated buffer and computes the cells,
the cues and the gate in a few compiled loops (numba: a numpy call's dispatch costs more than its
arithmetic on a few dozen numbers). What remains is mostly the matrix-vector products. Those read
every weight once a frame (6.3 MB at hidden 256, 2 layers; 2.4 MB at 128, the `cpu` profile's
causal size: about a core's L2 cache), so memory traffic, not arithmetic, sets the floor. It
computes what ``Smoother.forward`` computes, frame by frame.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from numba import njit

from motionrnn.baselines.kalman import KalmanStream
from motionrnn.models.smoother import WHOLE_SEQUENCE_BASES, Smoother, stacked_base_params

EPS = 1e-8      # the clamp of qnormalize
MASKED = -1e4   # the logit of a candidate frame that a view does not hold (Smoother._gate)


@njit(cache=True)
def _read_views(view_a, view_b, views, units, norm_error):
    """Both views (J, 4) into the input buffer views (4, 2, J), their unit quaternions into units
    (4, 2, J) and, where norm_error (2, J) is not empty, |norm - 1| there."""
    for v in range(2):
        view = view_a if v == 0 else view_b
        for j in range(view.shape[0]):
            squares = 0.0
            for c in range(4):
                views[c, v, j] = view[j, c]
                squares += views[c, v, j] * views[c, v, j]
            norm = math.sqrt(squares)
            if norm_error.size:
                norm_error[v, j] = abs(norm - 1.0)
            norm = max(norm, EPS)
            for c in range(4):
                units[c, v, j] = views[c, v, j] / norm


@njit(cache=True)
def _sign_free_l1(x, y, j):
    """min(|x - y|_1, |x + y|_1) of column j of two (4, J) arrays: q and -q are one rotation."""
    minus, plus = 0.0, 0.0
    for c in range(4):
        minus += abs(x[c, j] - y[c, j])
        plus += abs(x[c, j] + y[c, j])
    return min(minus, plus)


@njit(cache=True)
def _pair_cues(units, before, jump, disagreement):
    """reliability_features' jumps (2, J: each unit view (4, 2, J) from its previous frame) and
    disagreement (J: view A from view B)."""
    for j in range(units.shape[2]):
        jump[0, j] = _sign_free_l1(units[:, 0], before[:, 0], j)
        jump[1, j] = _sign_free_l1(units[:, 1], before[:, 1], j)
        disagreement[j] = _sign_free_l1(units[:, 0], units[:, 1], j)


@njit(cache=True)
def _base_cues(estimates, units, base_inputs, bases, distances):
    """The bases' estimates (S, J, 4) as inputs (S, J, 4) and gate candidates (4, S, J), and their
    distances (S, 2, J) from the unit views (4, 2, J)."""
    for k in range(estimates.shape[0]):
        for j in range(estimates.shape[1]):
            for c in range(4):
                base_inputs[k, j, c] = bases[c, k, j] = estimates[k, j, c]
            for v in range(2):
                distances[k, v, j] = _sign_free_l1(units[:, v], bases[:, k], j)


@njit(cache=True)
def _lstm_cell(gates, c, h):
    """The new cell state c and output h from the gates' pre-activations (4 H: i, f, o with halved
    rows, then g): each sigmoid as 0.5 * tanh(z / 2) + 0.5."""
    hidden = len(h)
    for k in range(hidden):
        i = 0.5 * math.tanh(gates[k]) + 0.5
        f = 0.5 * math.tanh(gates[hidden + k]) + 0.5
        o = 0.5 * math.tanh(gates[2 * hidden + k]) + 0.5
        c[k] = i * math.tanh(gates[3 * hidden + k]) + f * c[k]
        h[k] = o * math.tanh(c[k])


@njit(cache=True)
def _fuse(candidates, logits, held, correction, out):
    """Smoother._gate of one frame: softmax weights over the unit candidates (4, C, J) from the
    logits (C, J), those of candidates not held (C,) masked, each signed by its candidate's dot
    with the most trusted one; their normalised sum plus the correction (4, J), normalised, in the
    sign of the most trusted candidate: out (J, 4)."""
    count, joints = logits.shape
    weights, estimate = np.empty(count), np.empty(4)
    for j in range(joints):
        peak = -np.inf
        for k in range(count):
            if not held[k]:
                logits[k, j] = MASKED
            peak = max(peak, logits[k, j])
        trusted, largest = 0, -1.0
        for k in range(count):  # the softmax up to its sum, which normalising the mean removes
            weights[k] = math.exp(logits[k, j] - peak)
            if weights[k] > largest:
                trusted, largest = k, weights[k]
        estimate[:] = 0.0
        for k in range(count):
            dot = 0.0
            for c in range(4):
                dot += candidates[c, k, j] * candidates[c, trusted, j]
            weight = -weights[k] if dot < 0 else weights[k]
            for c in range(4):
                estimate[c] += weight * candidates[c, k, j]
        for step in range(2):  # normalise; add the correction and normalise again
            norm = max(math.sqrt(estimate[0] ** 2 + estimate[1] ** 2 + estimate[2] ** 2 + estimate[3] ** 2), EPS)
            for c in range(4):
                estimate[c] = estimate[c] / norm + (correction[c, j] if step == 0 else 0.0)
        dot = 0.0
        for c in range(4):
            dot += estimate[c] * candidates[c, trusted, j]
        for c in range(4):
            out[j, c] = -estimate[c] if dot < 0 else estimate[c]


def _normalize(q: np.ndarray, sq: np.ndarray, norm: np.ndarray) -> None:
    """q /= max(|q|, EPS) in place, per quaternion along axis 0; sq (like q), norm scratch."""
    np.multiply(q, q, out=sq)
    np.add.reduce(sq, axis=0, out=norm)
    np.sqrt(norm, out=norm)
    np.maximum(norm, EPS, out=norm)
    np.divide(q, norm, out=q)


class _LSTMLayer:
    """Gate rows reordered (i, f, o, g) and the sigmoid rows halved (see _lstm_cell). The layer's
    input and hidden state are adjacent in the stepper's buffer (``view``), so one product
    [W_ih W_hh] @ [x; h] gives every gate; the bias is a column of it where the view holds a
    constant 1 (``bias_at``)."""

    def __init__(self, w_ih, w_hh, b_ih, b_hh, view, h, bias_at: int | None, dtype):
        hidden = len(h)
        order = np.r_[0 : 2 * hidden, 3 * hidden : 4 * hidden, 2 * hidden : 3 * hidden]
        scale = np.r_[np.full(3 * hidden, 0.5), np.ones(hidden)]
        weight = np.concatenate([w_ih, w_hh], axis=1)[order] * scale[:, None]
        bias = (b_ih + b_hh)[order] * scale
        if bias_at is not None:
            weight = np.insert(weight, bias_at, bias, axis=1)
        self.weight = np.ascontiguousarray(weight, dtype=dtype)
        self.bias = None if bias_at is not None else bias.astype(dtype)
        self.view, self.h = view, h
        self.gates, self.c = np.zeros(4 * hidden, dtype), np.zeros(hidden, dtype)

    def reset(self, h0, c0):
        self.h[:], self.c[:] = h0, c0

    def step(self):
        np.dot(self.weight, self.view, out=self.gates)
        if self.bias is not None:
            np.add(self.gates, self.bias, out=self.gates)
        _lstm_cell(self.gates, self.c, self.h)


class _GRULayer:
    """The candidate state multiplies the reset gate into W_hn h + b_hn only, so the input and the
    hidden products stay apart; the r and z rows are halved for the tanh form of the sigmoid."""

    def __init__(self, w_ih, w_hh, b_ih, b_hh, x, h, dtype):
        hidden = len(h)
        scale = np.r_[np.full(2 * hidden, 0.5), np.ones(hidden)]
        self.w_ih = np.ascontiguousarray(w_ih * scale[:, None], dtype=dtype)
        self.w_hh = np.ascontiguousarray(w_hh * scale[:, None], dtype=dtype)
        self.b_ih, self.b_hh = (b_ih * scale).astype(dtype), (b_hh * scale).astype(dtype)
        self.x, self.h = x, h
        self.gi, self.gh, self.n = np.zeros(3 * hidden, dtype), np.zeros(3 * hidden, dtype), np.zeros(hidden, dtype)
        self.rz, self.r, self.z = self.gi[: 2 * hidden], self.gi[:hidden], self.gi[hidden : 2 * hidden]
        self.gh_rz, self.gh_n, self.gi_n = self.gh[: 2 * hidden], self.gh[2 * hidden :], self.gi[2 * hidden :]

    def reset(self, h0, c0=None):
        self.h[:] = h0

    def step(self):
        np.dot(self.w_ih, self.x, out=self.gi)
        np.add(self.gi, self.b_ih, out=self.gi)
        np.dot(self.w_hh, self.h, out=self.gh)
        np.add(self.gh, self.b_hh, out=self.gh)
        np.add(self.rz, self.gh_rz, out=self.rz)
        np.tanh(self.rz, out=self.rz)
        np.multiply(self.rz, 0.5, out=self.rz)
        np.add(self.rz, 0.5, out=self.rz)
        np.multiply(self.r, self.gh_n, out=self.n)
        np.add(self.n, self.gi_n, out=self.n)
        np.tanh(self.n, out=self.n)
        np.subtract(self.h, self.n, out=self.h)  # h' = n + z (h - n)
        np.multiply(self.h, self.z, out=self.h)
        np.add(self.h, self.n, out=self.h)


class StreamingSmoother:
    """``step(view_a, view_b, valid_a, valid_b)`` smooths frame t from the two views (J, 4) and
    their masks at t, and returns the estimate (J, 4): ``Smoother.forward`` on the whole motion,
    frame t, from frames up to t only. ``reset()`` starts a new motion. The weights are copied at
    construction: later changes to the module are not seen.

    Inside, quaternions are component-major ((4, ..., J): a sum over components adds four
    contiguous rows), and the first layer's columns and the decoder's rows are permuted to match."""

    def __init__(self, model: Smoother):
        if model.bidirectional or max(model.taps) > 0 or model.base in WHOLE_SEQUENCE_BASES:
            raise ValueError("a bidirectional smoother, or one with future taps or a whole-sequence base, "
                             "cannot run frame by frame")
        rnn = model.net.rnn
        self.dtype = np.float64 if next(model.parameters()).dtype == torch.float64 else np.float32
        joints, hidden, layers, inputs = model.joints, rnn.hidden_size, rnn.num_layers, rnn.input_size
        self.joints, self.fusion, self.features, self.use_masks = joints, model.fusion, model.features, model.use_masks
        self.taps = model.taps
        with torch.no_grad():
            params = {k: v.detach().cpu().double().numpy() for k, v in model.net.state_dict().items()}
        # One buffer [x, 1, h_1, ..., h_L, 1]: each layer reads [its input, its state] as one view,
        # the first and the last with a constant 1 for their bias.
        self.buffer = np.zeros(inputs + layers * hidden + 2, self.dtype)
        self.buffer[inputs] = self.buffer[-1] = 1.0
        b = self.buffer
        component, view, joint = np.meshgrid(np.arange(4), np.arange(2), np.arange(joints), indexing="ij")
        columns = np.arange(inputs)  # the module's input column fed by each buffer entry
        columns[: 8 * joints] = (view * 4 * joints + joint * 4 + component).ravel()
        self.views = b[: 8 * joints].reshape(4, 2, joints)
        cue = 8 * joints + (2 if self.use_masks else 0)
        self.masks = b[8 * joints : cue]
        if self.features:  # cue-major: [norm error A, B, jump A, B, disagreement] x J
            columns[cue : cue + 5 * joints] = cue + (5 * np.arange(joints)[None, :] + np.arange(5)[:, None]).ravel()
            self.norm_error = b[cue : cue + 2 * joints].reshape(2, joints)
            self.pair_cues = b[cue + 2 * joints : cue + 5 * joints].reshape(3, joints)  # jumps A, B; disagreement
            self.jump, self.disagreement = self.pair_cues[:2], self.pair_cues[2]
        else:
            self.norm_error = np.zeros((0, joints), self.dtype)  # none: _read_views skips it
        # Each causal base as the module reads it: the estimate (J, 4), then its sign-free L1
        # distance from each unit view (2, J); the filters run in float64, as the module's.
        self.fps, self.base_params = model.fps, model.base_params
        start, sets = cue + (5 * joints if self.features else 0), len(self.base_params)
        per_base = b[start : start + 6 * joints * sets].reshape(sets, 6 * joints)
        self.base_inputs = per_base[:, : 4 * joints].reshape(sets, joints, 4)
        self.base_distances = per_base[:, 4 * joints :].reshape(sets, 2, joints)
        self.layers = []
        for layer in range(layers):
            first, last = layer == 0, layer == layers - 1
            state = b[inputs + 1 + layer * hidden : inputs + 1 + (layer + 1) * hidden]
            x = b[:inputs] if first else b[inputs + 1 + (layer - 1) * hidden : inputs + 1 + layer * hidden]
            w_ih, w_hh = params[f"rnn.weight_ih_l{layer}"], params[f"rnn.weight_hh_l{layer}"]
            if first:
                w_ih = w_ih[:, columns]
            b_ih, b_hh = params[f"rnn.bias_ih_l{layer}"], params[f"rnn.bias_hh_l{layer}"]
            if rnn.mode == "LSTM":
                start = 0 if first else inputs + 1 + (layer - 1) * hidden
                end = inputs + 1 + (layer + 1) * hidden + (1 if last and not first else 0)
                bias_at = inputs if first else (2 * hidden if last else None)
                self.layers.append(_LSTMLayer(w_ih, w_hh, b_ih, b_hh, b[start:end], state, bias_at, self.dtype))
            else:
                self.layers.append(_GRULayer(w_ih, w_hh, b_ih, b_hh, x, state, self.dtype))
        self.h0 = params["h0"][:, 0].astype(self.dtype)
        self.c0 = params["c0"][:, 0].astype(self.dtype) if "c0" in params else [None] * layers
        # The decoder reads [h_L, 1]; the correction comes out (4, J), the gate logits (C, J).
        candidates = 2 * len(self.taps) + len(self.base_params)
        rows = np.arange(params["decoder.weight"].shape[0])
        rows[: 4 * joints] = (4 * np.arange(joints)[None, :] + np.arange(4)[:, None]).ravel()
        if self.fusion == "gate":
            rows[4 * joints :] = 4 * joints + (candidates * np.arange(joints)[None, :]
                                               + np.arange(candidates)[:, None]).ravel()
        decoder = np.concatenate([params["decoder.weight"], params["decoder.bias"][:, None]], axis=1)[rows]
        self.decoder = np.ascontiguousarray(decoder, dtype=self.dtype)
        self.decoder_input = b[inputs + 1 + (layers - 1) * hidden :]
        self.decoded = np.zeros(len(rows), self.dtype)
        self.correction = self.decoded[: 4 * joints].reshape(4, joints)
        self.logits = self.decoded[4 * joints :].reshape(-1, joints)  # empty unless the gate
        # The unit views of the last frames (frame t in slot t % slots) and their masks.
        self.slots = model.history + 1
        self.units = np.zeros((4, self.slots, 2, joints), self.dtype)
        self.candidate_slots = [np.array([(phase + d) % self.slots for d in self.taps]) for phase in range(self.slots)]
        self.candidates = np.zeros((4, candidates, joints), self.dtype)  # the tapped views, then the bases
        self.tapped = self.candidates[:, : 2 * len(self.taps)].reshape(4, len(self.taps), 2, joints)
        self.bases = self.candidates[:, 2 * len(self.taps) :]
        # the candidates each frame may hold (those of the bases always)
        self.held = np.ones(candidates, bool)
        # the filter's frame: both views once per parameter set (2, 1 frame, sets * J, 4), their flags, its output
        columns = len(self.base_params) * joints
        self.stream_views, self.stream_valid = np.zeros((2, 1, columns, 4)), np.zeros((2, 1, columns), bool)
        self.stream_out = np.zeros((1, columns, 4))
        d = self.dtype  # scratch of the mean fusion
        self.other, self.sq, self.norm, self.estimate = (np.zeros((4, joints), d), np.zeros((4, joints), d),
                                                         np.zeros(joints, d), np.zeros((4, joints), d))
        self.reset()

    def reset(self):
        """Start a new motion: the learned initial state, and nothing before the first frame."""
        for layer, h0, c0 in zip(self.layers, self.h0, self.c0):
            layer.reset(h0, c0)
        self.units[:] = 0.0
        self.valid = [(False, False)] * self.slots
        # one filter for every base: the joints repeated once per parameter set
        self.stream = KalmanStream(self.fps, **stacked_base_params(self.base_params, self.joints)) if self.base_params else None
        self.frame = 0

    def step(self, view_a: np.ndarray, view_b: np.ndarray, valid_a: bool, valid_b: bool,
             out: np.ndarray | None = None) -> np.ndarray:
        valid_a, valid_b = bool(valid_a), bool(valid_b)
        slot = self.frame % self.slots
        # the raw views are inputs, whether held or not
        _read_views(view_a, view_b, self.views, self.units[:, slot], self.norm_error)
        if self.features:
            self._cues(slot, valid_a, valid_b)
        if self.use_masks:
            self.masks[0], self.masks[1] = valid_a, valid_b
        self.valid[slot] = (valid_a, valid_b)
        if self.stream is not None:
            self._bases(view_a, view_b, valid_a, valid_b, slot)
        for layer in self.layers:
            layer.step()
        np.dot(self.decoder, self.decoder_input, out=self.decoded)
        out = np.empty((self.joints, 4), self.dtype) if out is None else out
        if self.fusion == "none":
            np.copyto(out, self.correction.T)
        elif self.fusion == "mean":
            self._mean(valid_a, valid_b, out)
        else:
            self._gate(slot, out)
        self.frame += 1
        return out

    def _cues(self, slot, valid_a, valid_b):
        """reliability_features of this frame, written into the input buffer."""
        if self.frame == 0:  # no frame before: each view is its own previous frame
            before, held_a, held_b = slot, valid_a, valid_b
        else:
            before = (slot - 1) % self.slots
            held_a, held_b = self.valid[before]
        _pair_cues(self.units[:, slot], self.units[:, before], self.jump, self.disagreement)
        if not valid_a:
            self.norm_error[0] = 1.0
        if not valid_b:
            self.norm_error[1] = 1.0
        if not (valid_a and held_a):
            self.jump[0] = 1.0
        if not (valid_b and held_b):
            self.jump[1] = 1.0
        if not (valid_a and valid_b):
            self.disagreement[:] = 1.0

    def _bases(self, view_a, view_b, valid_a, valid_b, slot):
        """The bases' estimates of this frame (one filter over the joints repeated per parameter
        set): inputs, their distances from the unit views, and gate candidates."""
        by_set = self.stream_views.reshape(2, -1, self.joints, 4)  # (2, sets, J, 4): frame 0 of each view
        np.copyto(by_set[0], view_a)
        np.copyto(by_set[1], view_b)
        self.stream_valid[0], self.stream_valid[1] = valid_a, valid_b
        self.stream.advance(self.stream_views, self.stream_valid, out=self.stream_out)
        _base_cues(self.stream_out.reshape(-1, self.joints, 4), self.units[:, slot], self.base_inputs, self.bases,
                   self.base_distances)

    def _mean(self, valid_a, valid_b, out):
        """qnormalize(correction + sign_aligned_mean(views)) of this frame."""
        a, b, mean, other = self.views[:, 0], self.views[:, 1], self.estimate, self.other
        if not (valid_a or valid_b):
            mean[:] = 0.0
            mean[0] = 1.0
        else:
            np.copyto(other, b)
            if valid_a:
                np.multiply(a, b, out=self.sq)
                np.add.reduce(self.sq, axis=0, out=self.norm)
                np.negative(b, out=other, where=self.norm < 0)
            np.multiply(a, float(valid_a), out=mean)
            np.multiply(other, float(valid_b), out=other)
            np.add(mean, other, out=mean)
            np.divide(mean, float(valid_a) + float(valid_b), out=mean)
        _normalize(mean, self.sq, self.norm)
        np.add(self.correction, mean, out=mean)
        _normalize(mean, self.sq, self.norm)
        np.copyto(out, mean.T)

    def _gate(self, slot, out):
        """Smoother._gate of this frame (_fuse), its candidates the unit views at the taps (those
        of frames a view did not hold masked), then the bases."""
        np.take(self.units, self.candidate_slots[slot], axis=1, out=self.tapped, mode="clip")
        for k, frame_slot in enumerate(self.candidate_slots[slot]):
            self.held[2 * k : 2 * k + 2] = self.valid[frame_slot]
        _fuse(self.candidates, self.logits, self.held, self.correction, out)
