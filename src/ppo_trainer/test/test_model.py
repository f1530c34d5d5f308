"""The model family: full-sequence vs streaming parity, context chunks, distribution, init, sizes."""

import math

import pytest
import torch

from ppo_trainer.export import randomise_for_parity
from ppo_trainer.model import (FUSIONS, PolicyConfig, PolicyNet, all_configs, config_label, entropy,
                               log_prob, param_count)

torch.set_num_threads(1)
TOL = 1e-5
CONFIGS = all_configs()


def make_model(config: PolicyConfig, seed: int = 0) -> PolicyNet:
    torch.manual_seed(seed)
    model = PolicyNet(config)
    randomise_for_parity(model, seed)
    return model.eval()


def episode_steps(starts: torch.Tensor, first_step: int = 0) -> torch.Tensor:
    """(B, T) episode step indices from start flags; a row not starting at 0 begins at first_step."""
    steps = torch.zeros(starts.shape, dtype=torch.long)
    for b in range(starts.shape[0]):
        p = first_step
        for t in range(starts.shape[1]):
            if starts[b, t]:
                p = 0
            steps[b, t] = p
            p += 1
    return steps


def observations(bsz: int, seq: int, seed: int) -> torch.Tensor:
    gen = torch.Generator().manual_seed(seed)
    obs = torch.rand(bsz, seq, 371, generator=gen)
    obs[..., 360:] = obs[..., 360:] * 2.0 - 1.0
    return obs


def stream(model: PolicyNet, obs: torch.Tensor, starts: torch.Tensor, state=None):
    """Runs one row through `step`; returns stacked outputs and the final state."""
    st = model.initial_state() if state is None else state
    means, values, gates = [], [], []
    with torch.no_grad():
        for t in range(obs.shape[0]):
            r = model.step(obs[t], bool(starts[t]), st)
            means.append(r.mean)
            values.append(r.value)
            gates.append(r.gate_mean if r.gate_mean is not None else torch.tensor(float("nan")))
    return torch.stack(means), torch.stack(values), torch.stack(gates), st


@pytest.mark.parametrize("config", CONFIGS, ids=config_label)
def test_full_forward_matches_streaming_across_reset_and_past_2w(config):
    model = make_model(config)
    w = config.window
    seq = 2 * w + 40
    obs = observations(2, seq, seed=1)
    starts = torch.zeros(2, seq, dtype=torch.bool)
    starts[0, 0] = starts[0, 2 * w + 8] = True
    starts[1, 0] = starts[1, 17] = starts[1, 18] = True  # a one-step episode too
    steps = episode_steps(starts)
    with torch.no_grad():
        out = model(obs, starts, steps)
    for b in range(2):
        mean, value, gate, st = stream(model, obs[b], starts[b])
        assert torch.allclose(out.mean[b], mean, atol=TOL, rtol=0)
        assert torch.allclose(out.value[b], value, atol=TOL, rtol=0)
        if config.has_gate:
            assert torch.allclose(out.gate_mean[b], gate, atol=TOL, rtol=0)
            assert 0.0 < float(gate.min()) and float(gate.max()) < 1.0
        else:
            assert out.gate_mean is None
        if config.has_lstm:
            assert torch.allclose(out.lstm_state[0][0, b], st.h, atol=TOL, rtol=0)
            assert torch.allclose(out.lstm_state[1][0, b], st.c, atol=TOL, rtol=0)
    assert torch.equal(out.log_std, torch.clamp(model.actor_logstd, config.log_std_min, config.log_std_max))


@pytest.mark.parametrize("config", CONFIGS, ids=config_label)
def test_outputs_depend_on_history_beyond_one_step(config):
    """The same last observation after different histories: memory variants must differ, mlp not."""
    model = make_model(config)
    obs = observations(2, 30, seed=2)
    obs[1, -1] = obs[0, -1]
    starts = torch.zeros(2, 30, dtype=torch.bool)
    starts[:, 0] = True
    with torch.no_grad():
        out = model(obs, starts, episode_steps(starts))
    diff = float((out.mean[0, -1] - out.mean[1, -1]).abs().max())
    if config.variant == "mlp":
        # Not bit-exact: OpenBLAS may pick different kernels for different batch rows.
        assert diff < 1e-6
    else:
        assert diff > 1e-4


@pytest.mark.parametrize("config", [c for c in CONFIGS if c.has_transformer], ids=config_label)
def test_chunk_with_context_reproduces_streaming_outputs(config):
    model = make_model(config)
    w = config.window
    seq = 4 * w
    obs = observations(3, seq, seed=3)
    starts = torch.zeros(3, seq, dtype=torch.bool)
    starts[:, 0] = True
    t0 = 2 * w + 5
    starts[1, t0 + 20] = True  # row 1: a reset inside the chunk
    starts[2, t0] = True  # row 2: the chunk itself starts an episode (context ignored)
    n_ctx = config.n_layers * (w - 1)
    steps = episode_steps(starts)
    expected = []
    states = []
    for b in range(3):
        st = model.initial_state()
        stream(model, obs[b, :t0], starts[b, :t0], st)
        states.append((st.h.clone(), st.c.clone()) if config.has_lstm else None)
        expected.append(stream(model, obs[b, t0:], starts[b, t0:], st))
    ctx = model.encode_context(obs[:, t0 - n_ctx:t0], starts[:, t0 - n_ctx:t0], steps[:, t0 - n_ctx:t0])
    assert ctx.layer_inputs.shape == (config.n_layers, 3, w - 1, config.d_model)
    lstm_state = None
    if config.has_lstm:
        lstm_state = (torch.stack([s[0] for s in states])[None], torch.stack([s[1] for s in states])[None])
    with torch.no_grad():
        out = model(obs[:, t0:], starts[:, t0:], steps[:, t0:], lstm_state=lstm_state, context=ctx)
        no_ctx = model(obs[:, t0:], starts[:, t0:], steps[:, t0:], lstm_state=lstm_state)
    for b in range(3):
        mean, value, _, _ = expected[b]
        assert torch.allclose(out.mean[b], mean, atol=TOL, rtol=0)
        assert torch.allclose(out.value[b], value, atol=TOL, rtol=0)
    # Without the context the rows that continue an episode come out wrong: the context matters.
    assert float((no_ctx.value[0] - expected[0][1]).abs().max()) > 1e-4


@pytest.mark.parametrize("config", [c for c in CONFIGS if c.has_transformer], ids=config_label)
def test_context_equals_torchs_layers_over_every_position_across_a_memory_start(config):
    """encode_context runs each layer only where the next one needs it: the numbers of
    nn.TransformerEncoderLayer run over every position."""
    model = make_model(config, seed=3)
    w, heads = config.window, config.n_heads
    n = config.n_layers * (w - 1)
    obs = observations(3, n, seed=0)
    starts = torch.zeros(3, n, dtype=torch.bool)
    steps = torch.arange(300 - n, 300).repeat(3, 1)
    starts[1, 40] = True  # the memory began inside the context (zero-padded before it)
    steps[1] = torch.clamp(torch.arange(n) - 40, min=0)
    episode = torch.cumsum(starts.long(), dim=1)
    t, s = torch.arange(n)[:, None], torch.arange(n)[None, :]
    allowed = (s <= t) & (s > t - w) & (episode[:, :, None] == episode[:, None, :])
    mask = (~allowed).repeat_interleave(heads, dim=0)
    inputs = []
    with torch.no_grad():
        x = model.encoder(model.normalise(obs)) + model.pe[steps]
        for layer in model.transformer.layers:
            inputs.append(x[:, -(w - 1):])
            x = layer(x, src_mask=mask)
    ctx = model.encode_context(obs, starts, steps)
    assert torch.equal(ctx.starts, starts[:, -(w - 1):])
    assert torch.allclose(ctx.layer_inputs, torch.stack(inputs), atol=1e-5, rtol=0)


def test_context_shorter_than_window_when_episode_began_inside_it():
    config = PolicyConfig(variant="dual", window=16)
    model = make_model(config)
    obs = observations(1, 40, seed=4)
    starts = torch.zeros(1, 40, dtype=torch.bool)
    starts[0, 0] = True
    t0 = 10  # only 10 real steps before the chunk; the context needs 2 * 15
    mean, value, _, st_ref = stream(model, obs[0], starts[0])
    st = model.initial_state()
    stream(model, obs[0, :t0], starts[0, :t0], st)
    n_ctx = 30
    ctx_obs = torch.zeros(1, n_ctx, 371)
    ctx_obs[0, -t0:] = obs[0, :t0]
    ctx_starts = torch.zeros(1, n_ctx, dtype=torch.bool)
    ctx_starts[0, n_ctx - t0] = True  # the episode's first step; the zeros before it are padding
    ctx_steps = torch.zeros(1, n_ctx, dtype=torch.long)
    ctx_steps[0, -t0:] = torch.arange(t0)
    ctx = model.encode_context(ctx_obs, ctx_starts, ctx_steps)
    chunk_steps = torch.arange(t0, 40)[None]
    with torch.no_grad():
        out = model(obs[:, t0:], starts[:, t0:], chunk_steps, lstm_state=(st.h[None, None], st.c[None, None]),
                    context=ctx)
    assert torch.allclose(out.mean[0], mean[t0:], atol=TOL, rtol=0)
    assert torch.allclose(out.value[0], value[t0:], atol=TOL, rtol=0)


def test_context_carries_no_gradient_but_chunk_does():
    model = make_model(PolicyConfig(variant="transformer", window=8))
    obs = observations(1, 30, seed=5)
    starts = torch.zeros(1, 30, dtype=torch.bool)
    starts[0, 0] = True
    steps = episode_steps(starts)
    ctx_obs = obs[:, :14].clone().requires_grad_(True)
    ctx = model.encode_context(ctx_obs, starts[:, :14], steps[:, :14])
    assert not ctx.layer_inputs.requires_grad
    chunk = obs[:, 14:].clone().requires_grad_(True)
    out = model(chunk, starts[:, 14:], steps[:, 14:], context=ctx)
    out.value.sum().backward()
    assert ctx_obs.grad is None
    assert float(chunk.grad.abs().sum()) > 0.0
    assert float(model.transformer.layers[0].self_attn.in_proj_weight.grad.abs().sum()) > 0.0


def test_lstm_state_carries_over_between_chunks():
    model = make_model(PolicyConfig(variant="lstm"))
    obs = observations(2, 50, seed=6)
    starts = torch.zeros(2, 50, dtype=torch.bool)
    starts[:, 0] = True
    starts[1, 20] = True
    steps = episode_steps(starts)
    with torch.no_grad():
        whole = model(obs, starts, steps)
        first = model(obs[:, :30], starts[:, :30], steps[:, :30])
        second = model(obs[:, 30:], starts[:, 30:], steps[:, 30:], lstm_state=first.lstm_state)
    assert torch.allclose(whole.mean[:, 30:], second.mean, atol=TOL, rtol=0)
    assert torch.allclose(whole.lstm_state[0], second.lstm_state[0], atol=TOL, rtol=0)


def test_stream_resets_memory_at_t_max():
    config = PolicyConfig(variant="dual", window=4, t_max=10)
    model = make_model(config)
    obs = observations(1, 15, seed=7)[0]
    no_flag = torch.zeros(15, dtype=torch.bool)
    no_flag[0] = True
    flagged = no_flag.clone()
    flagged[10] = True
    m1, v1, _, _ = stream(model, obs, no_flag)
    m2, v2, _, _ = stream(model, obs, flagged)
    assert torch.equal(m1, m2) and torch.equal(v1, v2)


def test_log_prob_and_entropy_equal_torch_normal():
    gen = torch.Generator().manual_seed(8)
    mean = torch.randn(5, 7, 4, generator=gen)
    log_std = torch.tensor([-0.5, 0.3, -2.0, 1.0])
    u = mean + torch.randn(5, 7, 4, generator=gen) * 1.5
    ref = torch.distributions.Normal(mean, log_std.exp())
    assert torch.allclose(log_prob(mean, log_std, u), ref.log_prob(u).sum(-1), atol=1e-5, rtol=1e-6)
    m64, s64, u64 = mean.double(), log_std.double(), u.double()
    ref64 = torch.distributions.Normal(m64, s64.exp()).log_prob(u64).sum(-1)
    assert torch.allclose(log_prob(m64, s64, u64), ref64, atol=1e-10, rtol=0)
    assert torch.allclose(entropy(log_std, (5, 7)), ref.entropy().sum(-1), atol=1e-6, rtol=0)


def test_log_std_is_clamped_to_bounds():
    model = PolicyNet(PolicyConfig(variant="mlp"))
    with torch.no_grad():
        model.actor_logstd.copy_(torch.tensor([-9.0, 3.0, -0.25, -5.0]))
    assert model.clamped_log_std().tolist() == [-5.0, 0.0, -0.25, -5.0]  # clamp [-5, 0]


def test_fresh_init_follows_cleanrl():
    torch.manual_seed(0)
    model = PolicyNet(PolicyConfig(variant="dual", fusion="gate"))
    enc = model.encoder[0].weight  # (256, 371): orthonormal rows scaled by sqrt(2)
    assert torch.allclose(enc @ enc.T, 2.0 * torch.eye(256), atol=1e-4)
    gate = model.gate.weight  # (128, 256)
    assert torch.allclose(gate @ gate.T, 2.0 * torch.eye(128), atol=1e-4)
    actor = model.actor_mean.weight  # (4, 128)
    assert torch.allclose(actor @ actor.T, 1e-4 * torch.eye(4), atol=1e-8)
    assert math.isclose(float(model.critic.weight.norm()), 1.0, rel_tol=1e-5)
    for lin in (model.encoder[0], model.encoder[2], model.proj_lstm, model.proj_trans, model.gate,
                model.actor_mean, model.critic):
        assert float(lin.bias.abs().max()) == 0.0
    assert model.actor_logstd.tolist() == [-1.0] * 4  # log_std_init: sigma ~0.37 (docs/model.md)
    assert torch.equal(model.obs_mean, torch.zeros(371)) and torch.equal(model.obs_std, torch.ones(371))
    a, b = (layer.self_attn.in_proj_weight for layer in model.transformer.layers)
    assert not torch.equal(a, b)


def test_param_counts_match_hand_formula():
    enc = (371 * 256 + 256) + (256 * 128 + 128)
    lstm = 4 * 128 * (128 + 128) + 2 * 4 * 128
    layer = (128 * 384 + 384) + (128 * 128 + 128) + (128 * 256 + 256) + (256 * 128 + 128) + 4 * 128
    heads = (128 * 4 + 4) + 4 + (128 + 1)
    proj = 2 * (128 * 128 + 128)
    mix = 256 * 128 + 128
    expected = {
        "mlp": enc + heads,
        "lstm": enc + lstm + heads,
        "transformer": enc + 2 * layer + heads,
        "dual-gate": enc + lstm + 2 * layer + proj + mix + heads,
        "dual-sum": enc + lstm + 2 * layer + proj + heads,
        "dual-concat": enc + lstm + 2 * layer + proj + mix + heads,
    }
    got = {config_label(c): param_count(PolicyNet(c)) for c in CONFIGS}
    assert got == expected
    assert got["dual-gate"] == 591753


def test_state_dict_names_follow_docs():
    names = set(PolicyNet(PolicyConfig(variant="dual", fusion="gate")).state_dict())
    for name in ("obs_mean", "obs_std", "pe", "encoder.0.weight", "encoder.2.bias", "lstm.weight_ih_l0",
                 "lstm.bias_hh_l0", "transformer.layers.1.self_attn.in_proj_weight",
                 "transformer.layers.0.norm2.bias", "proj_lstm.weight", "proj_trans.bias", "gate.weight",
                 "actor_mean.weight", "actor_logstd", "critic.bias"):
        assert name in names
    assert not any(n.startswith(("fuse.", "transformer.norm")) for n in names)
    mlp = set(PolicyNet(PolicyConfig(variant="mlp")).state_dict())
    assert not any(n.startswith(("lstm", "transformer", "pe", "proj", "gate")) for n in mlp)


def test_pe_table_matches_formula():
    pe = PolicyNet(PolicyConfig(variant="transformer")).pe
    p, i = 437, 5
    angle = p / 10000 ** (2 * i / 128)
    assert pe.shape == (600, 128)
    assert math.isclose(float(pe[p, 2 * i]), math.sin(angle), abs_tol=1e-7)
    assert math.isclose(float(pe[p, 2 * i + 1]), math.cos(angle), abs_tol=1e-7)


@pytest.mark.parametrize("variant", ["mlp", "lstm", "transformer"])
def test_config_rejects_fusion_for_single_branch(variant):
    with pytest.raises(ValueError, match="dual variant only"):
        PolicyConfig(variant=variant, fusion="gate")


def test_config_defaults_dual_to_gate():
    assert PolicyConfig().fusion == "gate"
    assert set(FUSIONS) == {"gate", "sum", "concat"}


@pytest.mark.parametrize("variant", ["mlp", "lstm"])
def test_context_is_none_and_ignored_without_transformer(variant):
    model = make_model(PolicyConfig(variant=variant))
    obs = observations(1, 12, seed=9)
    starts = torch.zeros(1, 12, dtype=torch.bool)
    steps = torch.arange(12)[None]
    assert model.encode_context(obs, starts, steps) is None
    with torch.no_grad():
        a = model(obs, starts, steps, context=None)
    assert a.mean.shape == (1, 12, 4) and a.value.shape == (1, 12)


def test_log_std_init_is_one_number_or_one_per_dimension_and_survives_a_checkpoint_round_trip():
    per_dim = PolicyConfig(variant="mlp", log_std_init=[-1.0, -1.0, -1.0, -3.0])
    assert PolicyNet(per_dim).actor_logstd.tolist() == [-1.0, -1.0, -1.0, -3.0]
    assert PolicyConfig.from_dict(per_dim.to_dict()) == per_dim
    assert PolicyConfig(variant="mlp", log_std_init=-2).log_std_inits == (-2.0,) * 4
    with pytest.raises(ValueError, match="one number or 4"):
        PolicyConfig(variant="mlp", log_std_init=[-1.0, -1.0])
    with pytest.raises(ValueError, match="must lie in"):
        PolicyConfig(variant="mlp", log_std_init=[-1.0, -1.0, -1.0, -6.0])
