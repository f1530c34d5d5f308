"""fused_lstm.lstm_sequence against torch's own nn.LSTM run episode by episode: outputs, final
state and every gradient (inputs, initial state, weights)."""

from typing import List, Tuple

import torch

from ppo_trainer.fused_lstm import lstm_sequence

torch.set_num_threads(1)


def reference(lstm: torch.nn.LSTM, e, starts, h0, c0) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """nn.LSTM on each row's episode pieces separately: zero state at a start, else carried."""
    rows: List[torch.Tensor] = []
    hs, cs = [], []
    for b in range(e.shape[0]):
        cuts = [0] + [t for t in range(1, e.shape[1]) if starts[b, t]] + [e.shape[1]]
        state = (h0[b][None, None], c0[b][None, None])
        if starts[b, 0]:
            state = (torch.zeros_like(state[0]), torch.zeros_like(state[1]))
        pieces = []
        for lo, hi in zip(cuts[:-1], cuts[1:]):
            if lo > 0:
                state = (torch.zeros_like(state[0]), torch.zeros_like(state[1]))
            out, state = lstm(e[b:b + 1, lo:hi], state)
            pieces.append(out)
        rows.append(torch.cat(pieces, dim=1))
        hs.append(state[0][0, 0])
        cs.append(state[1][0, 0])
    return torch.cat(rows), torch.stack(hs), torch.stack(cs)


def grads(fn, lstm, e, h0, c0, weights):
    lstm.zero_grad()
    leaves = [t.clone().requires_grad_() for t in (e, h0, c0)]
    out, h, c = fn(*leaves)
    ((out * weights[0]).sum() + (h * weights[1]).sum() + (c * weights[2]).sum()).backward()
    return [out.detach(), h.detach(), c.detach()] + [t.grad for t in leaves] + \
        [p.grad.clone() for p in lstm.parameters()]


def test_fused_lstm_equals_nn_lstm_with_resets_inside_rows_and_carried_state():
    torch.manual_seed(0)
    lstm = torch.nn.LSTM(24, 16, batch_first=True)
    B, T = 4, 37
    e = torch.randn(B, T, 24)
    h0, c0 = torch.randn(B, 16), torch.randn(B, 16)
    starts = torch.zeros(B, T, dtype=torch.bool)
    starts[0, 0] = True  # the row starts an episode: h0, c0 ignored
    starts[1, 11] = True  # carried state, then a new episode
    starts[2, 0] = starts[2, 5] = starts[2, 30] = True
    weights = [torch.randn(B, T, 16), torch.randn(B, 16), torch.randn(B, 16)]

    def fused(e, h0, c0):
        out, (h, c) = lstm_sequence(lstm, e, starts, h0, c0)
        return out, h[0], c[0]

    want = grads(lambda *a: reference(lstm, a[0], starts, a[1], a[2]), lstm, e, h0, c0, weights)
    got = grads(fused, lstm, e, h0, c0, weights)
    names = ["out", "h_last", "c_last", "d_e", "d_h0", "d_c0"] + [n for n, _ in lstm.named_parameters()]
    for name, a, b in zip(names, want, got):
        assert a.shape == b.shape, name
        assert torch.allclose(a, b, atol=1e-5, rtol=1e-5), (name, float((a - b).abs().max()))
    assert float(got[4][0].abs().max()) == 0.0  # no gradient into an ignored state
    assert float(got[4][1].abs().max()) > 0.0
