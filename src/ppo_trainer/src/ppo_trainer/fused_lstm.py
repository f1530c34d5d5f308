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
        c_out = xg.new_empty(steps, bsz, hid)
        tanh_c = xg.new_empty(steps, bsz, hid)
        h_out = xg.new_empty(steps, bsz, hid)
        resets = (keep[:, :, 0] == 0).any(dim=1).tolist()
        # Per-step views made once: indexing inside the loop costs more than the maths.
        views = zip(xg.unbind(0), keep.unbind(0), act.unbind(0), act[:, :, :2 * hid].unbind(0),
                    act[:, :, :hid].unbind(0), act[:, :, hid:2 * hid].unbind(0),
                    act[:, :, 2 * hid:3 * hid].unbind(0), act[:, :, 3 * hid:].unbind(0),
                    c_out.unbind(0), tanh_c.unbind(0), h_out.unbind(0), resets)
        # OpenBLAS multiplies a few rows by a transposed view ~3x slower than by a copy.
        w_t = w_hh.t().contiguous()
        h, c = h0, c0
        for x_t, keep_t, a, a_if, a_i, a_f, a_g, a_o, c_t, tc_t, h_t, reset in views:
            if reset:
                h, c = h * keep_t, c * keep_t
            torch.addmm(x_t, h, w_t, out=a)
            a_if.sigmoid_()
            a_g.tanh_()
            a_o.sigmoid_()
            c = torch.addcmul(a_f * c, a_i, a_g, out=c_t)
            h = torch.mul(a_o, torch.tanh(c, out=tc_t), out=h_t)
        ctx.save_for_backward(act, c_out, tanh_c, h_out, keep, h0, c0, w_hh)
        ctx.resets = resets
        return h_out, c_out[-1].clone()

    @staticmethod
    def backward(ctx: Any, d_h_out: Tensor, d_c_last: Tensor):
        act, c_out, tanh_c, h_out, keep, h0, c0, w_hh = ctx.saved_tensors
        steps, bsz, four_h = act.shape
        hid = four_h // 4
        # The state entering each step, after its reset.
        h_in = torch.cat([h0[None], h_out[:-1]]) * keep
        c_in = torch.cat([c0[None], c_out[:-1]]) * keep
        i, f, g, o = act.split(hid, dim=2)
        # Per step, d(pre-activation) = [dc, dc, dc, dh] * m with everything that does not
        # depend on the recurrence folded into m once: the factors of c' = f c + i g and
        # h = o tanh(c') times each gate's activation derivative.
        m = torch.cat([g * i * (1 - i), c_in * f * (1 - f), i * (1 - g * g), tanh_c * o * (1 - o)], dim=2)
        k = o * (1 - tanh_c * tanh_c)  # dh -> dc through h = o tanh(c)
        f_keep = f * keep  # dc -> dc of the previous step, through the reset
        d_pre = torch.empty_like(act)
        views = zip(reversed(d_h_out.unbind(0)), reversed(k.unbind(0)), reversed(d_pre.unbind(0)),
                    reversed(m[:, :, :3 * hid].reshape(steps, bsz, 3, hid).unbind(0)),
                    reversed(d_pre[:, :, :3 * hid].view(steps, bsz, 3, hid).unbind(0)),
                    reversed(m[:, :, 3 * hid:].unbind(0)), reversed(d_pre[:, :, 3 * hid:].unbind(0)),
                    reversed(keep.unbind(0)), reversed(f_keep.unbind(0)), reversed(ctx.resets))
        dh = torch.zeros_like(h0)
        dc = d_c_last
        for dh_out_t, k_t, d_t, m_ifg, d_ifg, m_o, d_o, keep_t, fk_t, reset in views:
            dh = dh + dh_out_t
            dc = torch.addcmul(dc, dh, k_t)
            torch.mul(dc[:, None], m_ifg, out=d_ifg)
            torch.mul(dh, m_o, out=d_o)
            dh = torch.mm(d_t, w_hh)
            if reset:
                dh.mul_(keep_t)
            dc = dc * fk_t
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
