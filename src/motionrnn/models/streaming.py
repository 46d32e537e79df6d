"""A trained causal Smoother as a stepper that smooths one frame per call, for live capture.

Calling the torch module on one frame costs about a hundred small torch operations (the
reliability cues, the candidate stacks of the gate, nn.LSTM's per-call checks), each microseconds
of dispatch for a few dozen numbers. The stepper reads the module's weights once into numpy arrays
laid out for one frame, keeps every intermediate in a preallocated buffer and computes the cells,
the cues and the gate with in-place numpy calls (a numpy call costs a fraction of a torch one):
what remains is mostly the matrix-vector products. Those read every weight once a frame (4.6 MB
for hidden 256, 2 layers: more than a core's L2 cache), so memory traffic, not arithmetic, sets
the floor. It computes what ``Smoother.forward`` computes, frame by frame.
"""

from __future__ import annotations

import numpy as np
import torch

from motionrnn.baselines.kalman import KalmanStream
from motionrnn.models.smoother import Smoother, stacked_base_params

EPS = 1e-8      # the clamp of qnormalize
MASKED = -1e4   # the logit of a candidate frame that a view does not hold (Smoother._gate)


def _normalize(q: np.ndarray, sq: np.ndarray, norm: np.ndarray) -> None:
    """q /= max(|q|, EPS) in place, per quaternion along axis 0; sq (like q), norm scratch."""
    np.multiply(q, q, out=sq)
    np.add.reduce(sq, axis=0, out=norm)
    np.sqrt(norm, out=norm)
    np.maximum(norm, EPS, out=norm)
    np.divide(q, norm, out=q)


class _LSTMLayer:
    """Gate rows reordered (i, f, o, g) and the sigmoid rows halved: one tanh over all gates gives
    each sigmoid as 0.5 * tanh(z / 2) + 0.5. The layer's input and hidden state are adjacent in the
    stepper's buffer (``view``), so one product [W_ih W_hh] @ [x; h] gives every gate; the bias is
    a column of it where the view holds a constant 1 (``bias_at``). The cell state follows g, so
    that one product [i, f] * [g, c] gives both terms of the new cell state."""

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
        self.cells = np.zeros(5 * hidden, dtype)  # i f o g c
        self.gates, self.sigmoids = self.cells[: 4 * hidden], self.cells[: 3 * hidden]
        self.input_forget, self.g_c = self.cells[: 2 * hidden], self.cells[3 * hidden :]
        self.o, self.c = self.cells[2 * hidden : 3 * hidden], self.cells[4 * hidden :]
        self.terms, self.tmp = np.zeros(2 * hidden, dtype), np.zeros(hidden, dtype)
        self.input_term, self.forget_term = self.terms[:hidden], self.terms[hidden:]

    def reset(self, h0, c0):
        self.h[:], self.c[:] = h0, c0

    def step(self):
        np.dot(self.weight, self.view, out=self.gates)
        if self.bias is not None:
            np.add(self.gates, self.bias, out=self.gates)
        np.tanh(self.gates, out=self.gates)
        np.multiply(self.sigmoids, 0.5, out=self.sigmoids)
        np.add(self.sigmoids, 0.5, out=self.sigmoids)
        np.multiply(self.input_forget, self.g_c, out=self.terms)  # i * g, f * c
        np.add(self.input_term, self.forget_term, out=self.c)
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
    construction: later changes to the module are not seen.

    Inside, quaternions are component-major ((4, ..., J): a sum over components adds four
    contiguous rows), and the first layer's columns and the decoder's rows are permuted to match."""

    def __init__(self, model: Smoother):
        if model.bidirectional or max(model.taps) > 0 or model.base == "kalman_rts":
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
        self.arange = np.arange(joints)
        d = self.dtype
        self.sq2, self.norm2 = np.zeros((4, 2, joints), d), np.zeros((2, joints), d)
        self.pairs = np.zeros((2, 4, 3, joints), d)  # [unit A, B, A] against [previous A, B, unit B]
        self.pair_diff, self.pair_other = np.zeros((4, 3, joints), d), np.zeros((3, joints), d)
        self.base_diff = np.zeros((4, len(self.base_params), 2, joints), d)
        self.base_other = np.zeros((len(self.base_params), 2, joints), d)
        self.sq, self.norm, self.estimate = np.zeros((4, joints), d), np.zeros(joints, d), np.zeros((4, joints), d)
        self.by_candidate = np.zeros((4, candidates, joints), d)
        self.weights, self.dots = np.zeros((candidates, joints), d), np.zeros((candidates, joints), d)
        self.peak, self.total = np.zeros(joints, d), np.zeros(joints, d)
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
        views = self.views
        np.copyto(views[:, 0], view_a.T)  # the raw views are inputs, whether held or not
        np.copyto(views[:, 1], view_b.T)
        np.multiply(views, views, out=self.sq2)
        np.add.reduce(self.sq2, axis=0, out=self.norm2)
        np.sqrt(self.norm2, out=self.norm2)
        if self.features:
            np.subtract(self.norm2, 1.0, out=self.norm_error)
            np.abs(self.norm_error, out=self.norm_error)
        np.maximum(self.norm2, EPS, out=self.norm2)
        if self.features:
            self._cues(slot, valid_a, valid_b)
        else:
            np.divide(views, self.norm2, out=self.units[:, slot])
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
        """The unit views of this frame, and reliability_features written into the input buffer:
        the jumps and the disagreement are one sign-free L1 distance of three pairs."""
        units, previous = self.pairs[0], self.pairs[1]
        np.divide(self.views, self.norm2, out=units[:, :2])
        np.copyto(self.units[:, slot], units[:, :2])
        np.copyto(units[:, 2], units[:, 0])
        if self.frame == 0:  # no frame before: each view is its own previous frame
            np.copyto(previous[:, :2], units[:, :2])
            held_a, held_b = valid_a, valid_b
        else:
            np.copyto(previous[:, :2], self.units[:, (slot - 1) % self.slots])
            held_a, held_b = self.valid[(slot - 1) % self.slots]
        np.copyto(previous[:, 2], units[:, 1])
        diff, cues = self.pair_diff, self.pair_cues
        np.subtract(units, previous, out=diff)
        np.abs(diff, out=diff)
        np.add.reduce(diff, axis=0, out=cues)
        np.add(units, previous, out=diff)
        np.abs(diff, out=diff)
        np.add.reduce(diff, axis=0, out=self.pair_other)
        np.minimum(cues, self.pair_other, out=cues)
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
        sets = len(self.base_params)
        estimates = self.stream.step(np.tile(view_a, (sets, 1)), np.tile(view_b, (sets, 1)), valid_a, valid_b)
        estimates = estimates.reshape(sets, self.joints, 4)
        np.copyto(self.base_inputs, estimates)
        np.copyto(self.bases, estimates.transpose(2, 0, 1))
        units, bases, diff, other = self.units[:, slot, None], self.bases[:, :, None], self.base_diff, self.base_other
        np.subtract(units, bases, out=diff)
        np.abs(diff, out=diff)
        np.add.reduce(diff, axis=0, out=self.base_distances)
        np.add(units, bases, out=diff)
        np.abs(diff, out=diff)
        np.add.reduce(diff, axis=0, out=other)
        np.minimum(self.base_distances, other, out=self.base_distances)

    def _mean(self, valid_a, valid_b, out):
        """qnormalize(correction + sign_aligned_mean(views)) of this frame."""
        a, b, mean, other = self.views[:, 0], self.views[:, 1], self.estimate, self.sq2[:, 0]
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
        """Smoother._gate of this frame: softmax weights over the unit candidates, signs taken
        from the most trusted one."""
        candidates, logits, weights, by_candidate = self.candidates, self.logits, self.weights, self.by_candidate
        np.take(self.units, self.candidate_slots[slot], axis=1, out=self.tapped, mode="clip")
        for k, frame_slot in enumerate(self.candidate_slots[slot]):
            held_a, held_b = self.valid[frame_slot]
            if not held_a:
                logits[2 * k] = MASKED
            if not held_b:
                logits[2 * k + 1] = MASKED
        np.maximum.reduce(logits, axis=0, out=self.peak)
        np.subtract(logits, self.peak, out=weights)
        np.exp(weights, out=weights)  # the softmax up to its sum per joint, which normalising the mean removes
        trusted = candidates[:, weights.argmax(axis=0), self.arange]
        np.multiply(candidates, trusted[:, None], out=by_candidate)
        # Each weight takes the sign of its dot product (copysign): a sum started at +0.0 never
        # ends at -0.0, so that a zero dot keeps the weight positive, as where(dot < 0, -w, w).
        np.add.reduce(by_candidate, axis=0, out=self.dots, initial=0.0)
        np.copysign(weights, self.dots, out=weights)
        np.multiply(candidates, weights, out=by_candidate)
        estimate = self.estimate
        np.add.reduce(by_candidate, axis=1, out=estimate)
        _normalize(estimate, self.sq, self.norm)
        np.add(estimate, self.correction, out=estimate)
        _normalize(estimate, self.sq, self.norm)
        np.multiply(estimate, trusted, out=self.sq)
        np.add.reduce(self.sq, axis=0, out=self.norm, initial=0.0)
        np.copysign(1.0, self.norm, out=self.norm)
        np.multiply(estimate.T, self.norm[:, None], out=out)
