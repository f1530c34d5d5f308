"""nn.LSTM's maths over (B, T) rows with memory resets inside them, as one autograd node.

Why: on the CPU torch 1.13 has no fused LSTM backward, so autograd replays nn.LSTM's cell op
by op, about 40 small nodes per time step; over 128 steps they dominated the PPO update
(docs/training.md, "Speed"). Here the forward loop runs without autograd and keeps what the
backward needs, and the backward loop does about 8 tensor ops per step; the input projection
and the W_hh gradient are one GEMM each over all steps. The numbers are nn.LSTM's (gate order
i, f, g, o; test_model.py compares outputs and gradients).

A reset is a step whose incoming state is zeroed (`keep` = 0): an episode that starts inside a
row, or a row whose first step starts an episode.
"""

from __future__ import annotations

from typing import Any, Tuple

import torch
from torch import Tensor


class _LSTMRecurrence(torch.autograd.Function):
    """xg (T, B, 4H): x W_ih^T + b_ih + b_hh per step; keep (T, B, 1) in {0, 1}: the state
    entering step t is multiplied by keep[t]; h0, c0 (B, H); w_hh (4H, H).
    Returns h (T, B, H) and the cell state after the last step (B, H)."""

    @staticmethod
    def forward(ctx: Any, xg: Tensor, keep: Tensor, h0: Tensor, c0: Tensor, w_hh: Tensor
                ) -> Tuple[Tensor, Tensor]:
        steps, bsz, four_h = xg.shape
        hid = four_h // 4
        act = torch.empty_like(xg)  # activated gates i, f, g, o
        h_in = xg.new_empty(steps, bsz, hid)  # state entering step t, after the reset
        c_in = xg.new_empty(steps, bsz, hid)
        tanh_c = xg.new_empty(steps, bsz, hid)
        h_out = xg.new_empty(steps, bsz, hid)
        c = c0
        w_t = w_hh.t()
        h = h0
        for t in range(steps):
            torch.mul(h, keep[t], out=h_in[t])
            torch.mul(c, keep[t], out=c_in[t])
            a = torch.addmm(xg[t], h_in[t], w_t, out=act[t])
            a[:, :2 * hid].sigmoid_()
            a[:, 2 * hid:3 * hid].tanh_()
            a[:, 3 * hid:].sigmoid_()
            c = torch.addcmul(a[:, hid:2 * hid] * c_in[t], a[:, :hid], a[:, 2 * hid:3 * hid])
            torch.tanh(c, out=tanh_c[t])
            h = torch.mul(a[:, 3 * hid:], tanh_c[t], out=h_out[t])
        ctx.save_for_backward(act, h_in, c_in, tanh_c, keep, w_hh)
        return h_out, c

    @staticmethod
    def backward(ctx: Any, d_h_out: Tensor, d_c_last: Tensor):
        act, h_in, c_in, tanh_c, keep, w_hh = ctx.saved_tensors
        steps, bsz, four_h = act.shape
        hid = four_h // 4
        i, f, g, o = act.split(hid, dim=2)
        # Per step, d(pre-activation) = [dc, dc, dc, dh] * m with everything that does not
        # depend on the recurrence folded into m once: the factors of c' = f c + i g and
        # h = o tanh(c') times each gate's activation derivative.
        m = torch.cat([g * i * (1 - i), c_in * f * (1 - f), i * (1 - g * g), tanh_c * o * (1 - o)], dim=2)
        k = o * (1 - tanh_c * tanh_c)  # dh -> dc through h = o tanh(c)
        f_keep = f * keep  # dc -> dc of the previous step, through the reset
        d_pre = torch.empty_like(act)
        lanes = act.new_empty(bsz, 4, hid)  # [dc, dc, dc, dh]
        dh = torch.zeros_like(h_in[0])
        dc = d_c_last
        for t in range(steps - 1, -1, -1):
            dh = dh + d_h_out[t]
            dc = torch.addcmul(dc, dh, k[t])
            lanes[:, :3] = dc[:, None]
            lanes[:, 3] = dh
            torch.mul(lanes.view(bsz, four_h), m[t], out=d_pre[t])
            dh = torch.mm(d_pre[t], w_hh).mul_(keep[t])
            dc = dc * f_keep[t]
        d_w_hh = torch.mm(d_pre.view(-1, four_h).t(), h_in.view(-1, hid))
        return d_pre, None, dh, dc, d_w_hh


def lstm_sequence(lstm: torch.nn.LSTM, e: Tensor, starts: Tensor, h0: Tensor, c0: Tensor
                  ) -> Tuple[Tensor, Tuple[Tensor, Tensor]]:
    """The one-layer batch-first `lstm` over e (B, T, in) from (h0, c0) (B, H) each, with the
    state zeroed before every step where `starts` (B, T) is set. Returns the outputs
    (B, T, H) and (h, c) after the last step, each (1, B, H) as nn.LSTM returns them."""
    xg = torch.nn.functional.linear(e.transpose(0, 1), lstm.weight_ih_l0, lstm.bias_ih_l0 + lstm.bias_hh_l0)
    keep = (~starts.to(torch.bool)).t().to(e.dtype)[:, :, None].contiguous()
    h, c_last = _LSTMRecurrence.apply(xg.contiguous(), keep, h0, c0, lstm.weight_hh_l0)
    return h.transpose(0, 1), (h[-1][None], c_last[None])
