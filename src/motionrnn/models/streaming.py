"""A trained causal Smoother as a stepper that smooths one frame per call, for live capture.

Calling the torch module on one frame costs about a hundred small torch operations (the
reliability cues, the candidate stacks of the gate, nn.LSTM's per-call checks), each microseconds
of dispatch for a few dozen numbers. The stepper reads the module's weights once into numpy arrays
laid out for one frame, keeps every intermediate in a preallocated buffer and computes the cells,
the cues and the gate with in-place numpy calls (a numpy call costs a fraction of a torch one):
what remains is mostly the matrix-vector products. It computes what ``Smoother.forward`` computes,
frame by frame.
"""

from __future__ import annotations

import numpy as np
import torch

from motionrnn.models.smoother import Smoother

EPS = 1e-8      # the clamp of qnormalize
MASKED = -1e4   # the logit of a candidate frame that a view does not hold (Smoother._gate)


def _normalize(q: np.ndarray, out: np.ndarray, sq: np.ndarray, norm: np.ndarray) -> None:
    """out = q / max(|q|, EPS) per quaternion (last axis); sq (like q) and norm are scratch."""
    np.multiply(q, q, out=sq)
    np.sum(sq, axis=-1, out=norm)
    np.sqrt(norm, out=norm)
    np.maximum(norm, EPS, out=norm)
    np.divide(q, norm[..., None], out=out)


def _sign_free_l1(a: np.ndarray, b: np.ndarray, out: np.ndarray, scratch: np.ndarray, other: np.ndarray) -> None:
    """out = min(sum|a - b|, sum|a + b|) over the last axis (torch_quaternion.sign_free_l1)."""
    np.subtract(a, b, out=scratch)
    np.abs(scratch, out=scratch)
    np.sum(scratch, axis=-1, out=out)
    np.add(a, b, out=scratch)
    np.abs(scratch, out=scratch)
    np.sum(scratch, axis=-1, out=other)
    np.minimum(out, other, out=out)


class _LSTMLayer:
    """Gate rows reordered (i, f, o, g) and the sigmoid rows halved: one tanh over all gates gives
    each sigmoid as 0.5 * tanh(z / 2) + 0.5. The layer's input and hidden state are adjacent in the
    stepper's buffer (``view``), so one product [W_ih W_hh] @ [x; h] gives every gate; the bias is
    a column of that product when a constant 1 ends the view."""

    def __init__(self, w_ih, w_hh, b_ih, b_hh, view, h, fold_bias: bool, dtype):
        hidden = len(h)
        order = np.r_[0 : 2 * hidden, 3 * hidden : 4 * hidden, 2 * hidden : 3 * hidden]
        scale = np.r_[np.full(3 * hidden, 0.5), np.ones(hidden)]
        weight = np.concatenate([w_ih, w_hh], axis=1)[order] * scale[:, None]
        bias = (b_ih + b_hh)[order] * scale
        if fold_bias:
            weight = np.concatenate([weight, bias[:, None]], axis=1)
        self.weight = np.ascontiguousarray(weight, dtype=dtype)
        self.bias = None if fold_bias else bias.astype(dtype)
        self.view, self.h = view, h
        self.c, self.tmp = np.zeros(hidden, dtype), np.zeros(hidden, dtype)
        self.gates = np.zeros(4 * hidden, dtype)
        g = self.gates
        self.sigmoids, self.i, self.f, self.o, self.g = (g[: 3 * hidden], g[:hidden], g[hidden : 2 * hidden],
                                                         g[2 * hidden : 3 * hidden], g[3 * hidden :])

    def reset(self, h0, c0):
        self.h[:], self.c[:] = h0, c0

    def step(self):
        np.dot(self.weight, self.view, out=self.gates)
        if self.bias is not None:
            np.add(self.gates, self.bias, out=self.gates)
        np.tanh(self.gates, out=self.gates)
        np.multiply(self.sigmoids, 0.5, out=self.sigmoids)
        np.add(self.sigmoids, 0.5, out=self.sigmoids)
        np.multiply(self.f, self.c, out=self.c)
        np.multiply(self.i, self.g, out=self.tmp)
        np.add(self.c, self.tmp, out=self.c)
        np.tanh(self.c, out=self.tmp)
        np.multiply(self.o, self.tmp, out=self.h)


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
    construction: later changes to the module are not seen."""

    def __init__(self, model: Smoother):
        if model.bidirectional or max(model.taps) > 0:
            raise ValueError("a bidirectional smoother or one with future taps cannot run frame by frame")
        rnn = model.net.rnn
        self.dtype = np.float64 if next(model.parameters()).dtype == torch.float64 else np.float32
        joints, hidden, layers = model.joints, rnn.hidden_size, rnn.num_layers
        self.joints, self.fusion, self.features, self.use_masks = joints, model.fusion, model.features, model.use_masks
        self.taps = model.taps
        with torch.no_grad():
            params = {k: v.detach().cpu().double().numpy() for k, v in model.net.state_dict().items()}
        inputs = rnn.input_size
        # One buffer [x, h_1, ..., h_L, 1]: each layer reads [its input, its state] as one view.
        self.buffer = np.zeros(inputs + layers * hidden + 1, self.dtype)
        self.buffer[-1] = 1.0
        b = self.buffer
        self.views = b[: 8 * joints].reshape(2, joints, 4)
        cue = 8 * joints + (2 if self.use_masks else 0)
        self.masks = b[8 * joints : cue]
        # The cues are fed cue-major ([norm error A, B, jump A, B, disagreement] x J), the module's
        # input joint-major (J x 5 cues): the first layer's columns are permuted to match.
        columns = np.arange(inputs)
        if self.features:
            self.norm_error = b[cue : cue + 2 * joints].reshape(2, joints)
            self.jump = b[cue + 2 * joints : cue + 4 * joints].reshape(2, joints)
            self.disagreement = b[cue + 4 * joints : cue + 5 * joints]
            columns[cue:] = cue + (5 * np.arange(joints)[None, :] + np.arange(5)[:, None]).ravel()
        self.layers = []
        for layer in range(layers):
            start = 0 if layer == 0 else inputs + (layer - 1) * hidden
            state = b[inputs + layer * hidden : inputs + (layer + 1) * hidden]
            w_ih, w_hh = params[f"rnn.weight_ih_l{layer}"], params[f"rnn.weight_hh_l{layer}"]
            if layer == 0:
                w_ih = w_ih[:, columns]
            b_ih, b_hh = params[f"rnn.bias_ih_l{layer}"], params[f"rnn.bias_hh_l{layer}"]
            if rnn.mode == "LSTM":
                last = layer == layers - 1  # its view may end with the constant 1: the bias folds in
                end = inputs + (layer + 1) * hidden + (1 if last else 0)
                self.layers.append(_LSTMLayer(w_ih, w_hh, b_ih, b_hh, b[start:end], state, last, self.dtype))
            else:
                self.layers.append(_GRULayer(w_ih, w_hh, b_ih, b_hh, b[start : inputs + layer * hidden], state,
                                             self.dtype))
        self.h0 = params["h0"][:, 0].astype(self.dtype)
        self.c0 = params["c0"][:, 0].astype(self.dtype) if "c0" in params else [None] * layers
        # The decoder reads [h_L, 1]; its gate logits are reordered candidate-major (C x J).
        candidates = 2 * len(self.taps)
        rows = np.arange(params["decoder.weight"].shape[0])
        if self.fusion == "gate":
            rows[4 * joints :] = 4 * joints + (candidates * np.arange(joints)[None, :]
                                               + np.arange(candidates)[:, None]).ravel()
        decoder = np.concatenate([params["decoder.weight"], params["decoder.bias"][:, None]], axis=1)[rows]
        self.decoder = np.ascontiguousarray(decoder, dtype=self.dtype)
        self.decoder_input = b[inputs + (layers - 1) * hidden :]
        self.decoded = np.zeros(len(rows), self.dtype)
        self.correction = self.decoded[: 4 * joints].reshape(joints, 4)
        self.logits = self.decoded[4 * joints :].reshape(-1, joints)  # empty unless the gate
        # The unit views of the last frames, frame t in slot t % slots, and their masks.
        self.slots = model.history + 1
        self.units = np.zeros((self.slots, 2, joints, 4), self.dtype)
        self.candidate_slots = [np.array([(phase + d) % self.slots for d in self.taps]) for phase in range(self.slots)]
        self.candidates = np.zeros((candidates, joints, 4), self.dtype)
        self.tapped_units = self.candidates.reshape(len(self.taps), 2, joints, 4)
        self.arange = np.arange(joints)
        self._scratch(joints, candidates)
        self.reset()

    def _scratch(self, joints: int, candidates: int):
        d = self.dtype
        self.sq2, self.norm2, self.other2 = np.zeros((2, joints, 4), d), np.zeros((2, joints), d), np.zeros((2, joints), d)
        self.sq, self.norm, self.other = np.zeros((joints, 4), d), np.zeros(joints, d), np.zeros(joints, d)
        self.estimate, self.aside = np.zeros((joints, 4), d), np.zeros((joints, 4), d)
        self.by_candidate = np.zeros((candidates, joints, 4), d)
        self.weights, self.signed = np.zeros((candidates, joints), d), np.zeros((candidates, joints), d)
        self.dots = np.zeros((candidates, joints), d)
        self.peak, self.total = np.zeros(joints, d), np.zeros(joints, d)

    def reset(self):
        """Start a new motion: the learned initial state, and nothing before the first frame."""
        for layer, h0, c0 in zip(self.layers, self.h0, self.c0):
            layer.reset(h0, c0)
        self.units[:] = 0.0
        self.valid = [(False, False)] * self.slots
        self.frame = 0

    def step(self, view_a: np.ndarray, view_b: np.ndarray, valid_a: bool, valid_b: bool,
             out: np.ndarray | None = None) -> np.ndarray:
        valid_a, valid_b = bool(valid_a), bool(valid_b)
        slot = self.frame % self.slots
        views, unit = self.views, self.units[slot]
        np.copyto(views[0], view_a)  # the raw views are inputs, whether held or not
        np.copyto(views[1], view_b)
        np.multiply(views, views, out=self.sq2)
        np.sum(self.sq2, axis=-1, out=self.norm2)
        np.sqrt(self.norm2, out=self.norm2)
        if self.features:
            np.subtract(self.norm2, 1.0, out=self.norm_error)
            np.abs(self.norm_error, out=self.norm_error)
        np.maximum(self.norm2, EPS, out=self.norm2)
        np.divide(views, self.norm2[..., None], out=unit)
        if self.use_masks:
            self.masks[0], self.masks[1] = valid_a, valid_b
        if self.features:
            self._cues(unit, slot, valid_a, valid_b)
        self.valid[slot] = (valid_a, valid_b)
        for layer in self.layers:
            layer.step()
        np.dot(self.decoder, self.decoder_input, out=self.decoded)
        out = np.empty((self.joints, 4), self.dtype) if out is None else out
        if self.fusion == "none":
            np.copyto(out, self.correction)
        elif self.fusion == "mean":
            self._mean(valid_a, valid_b, out)
        else:
            self._gate(slot, out)
        self.frame += 1
        return out

    def _cues(self, unit, slot, valid_a, valid_b):
        """reliability_features of this frame, written into the input buffer."""
        if self.frame == 0:  # no frame before: each view is its own previous frame
            previous, (held_a, held_b) = unit, (valid_a, valid_b)
        else:
            previous, (held_a, held_b) = self.units[(slot - 1) % self.slots], self.valid[(slot - 1) % self.slots]
        _sign_free_l1(unit, previous, self.jump, self.sq2, self.other2)
        _sign_free_l1(unit[0], unit[1], self.disagreement, self.sq, self.other)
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

    def _mean(self, valid_a, valid_b, out):
        """qnormalize(correction + sign_aligned_mean(views)) of this frame."""
        a, b, mean = self.views[0], self.views[1], self.estimate
        if not (valid_a or valid_b):
            mean[:] = 0.0
            mean[:, 0] = 1.0
        else:
            np.multiply(a, b, out=self.sq)
            np.sum(self.sq, axis=-1, out=self.norm)
            np.copyto(self.aside, b)
            if valid_a:
                np.negative(b, out=self.aside, where=(self.norm < 0)[:, None])
            np.multiply(a, float(valid_a), out=mean)
            np.multiply(self.aside, float(valid_b), out=self.aside)
            np.add(mean, self.aside, out=mean)
            np.divide(mean, float(valid_a) + float(valid_b), out=mean)
        _normalize(mean, mean, self.sq, self.norm)
        np.add(self.correction, mean, out=out)
        _normalize(out, out, self.sq, self.norm)

    def _gate(self, slot, out):
        """Smoother._gate of this frame: softmax weights over the unit candidates, signs taken
        from the most trusted one."""
        candidates, logits, weights = self.candidates, self.logits, self.weights
        np.take(self.units, self.candidate_slots[slot], axis=0, out=self.tapped_units, mode="clip")
        for k, frame_slot in enumerate(self.candidate_slots[slot]):
            held_a, held_b = self.valid[frame_slot]
            if not held_a:
                logits[2 * k] = MASKED
            if not held_b:
                logits[2 * k + 1] = MASKED
        np.max(logits, axis=0, out=self.peak)
        np.subtract(logits, self.peak, out=weights)
        np.exp(weights, out=weights)
        np.sum(weights, axis=0, out=self.total)
        np.divide(weights, self.total, out=weights)
        trusted = candidates[weights.argmax(axis=0), self.arange]
        np.multiply(candidates, trusted, out=self.by_candidate)
        np.sum(self.by_candidate, axis=-1, out=self.dots)
        np.copyto(self.signed, weights)
        np.negative(weights, out=self.signed, where=self.dots < 0)
        np.multiply(candidates, self.signed[..., None], out=self.by_candidate)
        fused = self.estimate
        np.sum(self.by_candidate, axis=0, out=fused)
        _normalize(fused, fused, self.sq, self.norm)
        np.add(fused, self.correction, out=out)
        _normalize(out, out, self.sq, self.norm)
        np.multiply(out, trusted, out=self.sq)
        np.sum(self.sq, axis=-1, out=self.norm)
        np.negative(out, out=out, where=(self.norm < 0)[:, None])
