"""The policy model family of docs/model.md (DESIGN 4.5): one definition, two forms.

`PolicyNet.forward` is the full-sequence form used for training (nn.LSTM's and
nn.TransformerEncoderLayer's maths, banded causal mask with episode boundaries, optional context
for a chunk that starts mid-episode). `PolicyNet.step` is the streaming form, one observation
at a time with the LSTM state and per-layer key/value ring buffers: the algorithm the C++ core
mirrors. Both share the encoder, the layers' post-norm maths and the fusion, and give the same
numbers (tests/test_model.py).

Run `python -m ppo_trainer.model --params` for the parameter count of every variant.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import asdict, dataclass, field
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn

from ppo_trainer.fused_lstm import lstm_sequence
from ppo_trainer.observation import LIDAR_BINS, OBS_DIM, OBS_VERSION, OLDEST_OBS_VERSION

VARIANTS = ("mlp", "lstm", "transformer", "dual")
FUSIONS = ("gate", "sum", "concat")
# Columns of a replay output row (docs/weight_format.md: reference.outputs, OUT.npy).
OUTPUT_COLUMNS = 10


@dataclass
class PolicyConfig:
    variant: str = "dual"
    # None means "gate" for dual; must stay None for the single-branch variants.
    fusion: Optional[str] = None
    # The observation encoding the model reads (docs/design.md, observation); its weight file
    # names it and the producers build it.
    obs_version: int = OBS_VERSION
    obs_dim: int = OBS_DIM
    act_dim: int = 4
    encoder_sizes: Tuple[int, ...] = (256, 128)
    lstm_hidden: int = 128
    d_model: int = 128
    n_heads: int = 4
    ff_dim: int = 256
    n_layers: int = 2
    window: int = 64
    t_max: int = 600
    layer_norm_eps: float = 1e-5
    obs_clip: float = 10.0
    # State-independent log-std of the action Gaussian (docs/design.md, action): initialised to
    # -1 (sigma ~0.37 in a space clipped at +-1) and clamped to [-5, 0]. One number for every
    # dimension or one per dimension (vx, vy, vz, yaw rate).
    log_std_init: Union[float, Tuple[float, ...]] = -1.0
    log_std_min: float = -5.0
    log_std_max: float = 0.0
    action_limits: Tuple[float, ...] = (3.0, 1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        self.encoder_sizes = tuple(int(s) for s in self.encoder_sizes)
        self.action_limits = tuple(float(a) for a in self.action_limits)
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {self.variant!r}")
        if self.variant == "dual":
            if self.fusion is None:
                self.fusion = "gate"
            if self.fusion not in FUSIONS:
                raise ValueError(f"fusion must be one of {FUSIONS}, got {self.fusion!r}")
        elif self.fusion is not None:
            raise ValueError(f"fusion applies to the dual variant only, got {self.fusion!r} "
                             f"for {self.variant!r}")
        if not OLDEST_OBS_VERSION <= self.obs_version <= OBS_VERSION:
            raise ValueError(f"obs_version must be {OLDEST_OBS_VERSION} to {OBS_VERSION}, got {self.obs_version}")
        if len(self.encoder_sizes) < 1 or min(self.encoder_sizes) < 1:
            raise ValueError(f"encoder_sizes must be positive, got {self.encoder_sizes}")
        if self.has_transformer and self.encoder_sizes[-1] != self.d_model:
            raise ValueError(f"the Transformer reads e_t: encoder_sizes[-1] ({self.encoder_sizes[-1]}) "
                             f"must equal d_model ({self.d_model})")
        if self.d_model % self.n_heads != 0:
            raise ValueError(f"d_model {self.d_model} is not divisible by n_heads {self.n_heads}")
        if self.d_model % 2 != 0:
            raise ValueError(f"the sinusoidal table needs an even d_model, got {self.d_model}")
        if self.window < 2:
            raise ValueError(f"window must be >= 2, got {self.window}")
        if self.t_max < 1:
            raise ValueError(f"t_max must be >= 1, got {self.t_max}")
        if not self.log_std_min < self.log_std_max:
            raise ValueError("log_std_min must be below log_std_max")
        init = self.log_std_init
        self.log_std_init = float(init) if isinstance(init, (int, float)) else tuple(float(x) for x in init)
        if len(self.log_std_inits) != self.act_dim:
            raise ValueError(f"log_std_init must be one number or {self.act_dim}, got {init}")
        if not all(self.log_std_min <= x <= self.log_std_max for x in self.log_std_inits):
            raise ValueError(f"log_std_init {init} must lie in [log_std_min, log_std_max]")
        if len(self.action_limits) != self.act_dim or min(self.action_limits) <= 0:
            raise ValueError(f"action_limits must be {self.act_dim} positive numbers")

    @property
    def log_std_inits(self) -> Tuple[float, ...]:
        """log_std_init per action dimension."""
        init = self.log_std_init
        return (init,) * self.act_dim if isinstance(init, float) else init

    @property
    def has_lstm(self) -> bool:
        return self.variant in ("lstm", "dual")

    @property
    def has_transformer(self) -> bool:
        return self.variant in ("transformer", "dual")

    @property
    def has_gate(self) -> bool:
        return self.variant == "dual" and self.fusion == "gate"

    @property
    def head_dim(self) -> int:
        return self.d_model // self.n_heads

    def to_dict(self) -> Dict[str, Any]:
        d = asdict(self)
        d["encoder_sizes"] = list(self.encoder_sizes)
        d["action_limits"] = list(self.action_limits)
        if isinstance(self.log_std_init, tuple):
            d["log_std_init"] = list(self.log_std_init)
        return d

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "PolicyConfig":
        names = {f for f in cls.__dataclass_fields__}
        return cls(**{k: v for k, v in d.items() if k in names})


def sinusoidal_table(t_max: int, d_model: int) -> Tensor:
    """pe[p, 2i] = sin(p / 10000^(2i/d)), pe[p, 2i+1] = cos(same); float64 maths, float32 out."""
    pos = torch.arange(t_max, dtype=torch.float64)[:, None]
    two_i = torch.arange(0, d_model, 2, dtype=torch.float64)[None, :]
    angle = pos / torch.pow(torch.tensor(10000.0, dtype=torch.float64), two_i / d_model)
    pe = torch.zeros(t_max, d_model, dtype=torch.float64)
    pe[:, 0::2] = torch.sin(angle)
    pe[:, 1::2] = torch.cos(angle)
    return pe.to(torch.float32)


@dataclass
class TransformerContext:
    """Per-layer inputs at the last (<= W-1) steps before a chunk, computed without gradient.

    The keys/values of those steps are in_proj(layer_inputs[l]) with the current weights, so
    the context carries no gradient into earlier steps but the projections still see it.
    """
    layer_inputs: Tensor  # (n_layers, B, C, d_model)
    starts: Tensor  # (B, C) bool: a segment (episode) starts here


@dataclass
class PolicyOutput:
    mean: Tensor  # (B, T, act_dim)
    log_std: Tensor  # (act_dim,), state-independent, clamped
    value: Tensor  # (B, T)
    gate_mean: Optional[Tensor]  # (B, T) for gated fusion, else None
    lstm_state: Optional[Tuple[Tensor, Tensor]]  # (1, B, H) each, after the last step


@dataclass
class StreamState:
    """Memory of one stream for `PolicyNet.step`; reset at an episode start (and at t_max)."""
    h: Optional[Tensor]  # (H,)
    c: Optional[Tensor]  # (H,)
    keys: Optional[Tensor]  # (n_layers, n_heads, W, head_dim) ring: W-1 past steps + the current one
    values: Optional[Tensor]
    count: int = 0  # valid past steps in the ring, <= W-1
    head: int = 0  # ring slot of the next step
    step: int = 0  # episode step index of the next observation
    started: bool = field(default=False)


@dataclass
class StepOutput:
    mean: Tensor  # (act_dim,)
    log_std: Tensor  # (act_dim,)
    value: Tensor  # () scalar
    gate_mean: Optional[Tensor]  # () scalar or None


def _band_allowed(starts: Tensor, window: int, n_queries: int) -> Tensor:
    """(B, Q, S) bool: key s visible to query t (the last Q positions) iff same episode and
    t - W + 1 <= s <= t. `starts` is (B, S) over the whole key sequence."""
    seq = starts.shape[1]
    episode = torch.cumsum(starts.to(torch.long), dim=1)  # (B, S)
    t = torch.arange(seq - n_queries, seq, device=starts.device)[:, None]
    s = torch.arange(seq, device=starts.device)[None, :]
    band = (s <= t) & (s > t - window)  # (Q, S)
    same = episode[:, seq - n_queries:, None] == episode[:, None, :]  # (B, Q, S)
    return band[None] & same


def scale_state_inputs(model: "PolicyNet", gain: float) -> None:
    """Multiplies the first encoder layer's weights of the non-lidar inputs by gain. At the
    orthogonal init the 360 lidar inputs make ~95 % of a unit's pre-activation and the three
    goal inputs ~4 %; Adam moves every weight at about the same rate, so the policy's response
    to the goal grows slowly from that start (docs/training.md, probe R1). An init choice only:
    the weight file and inference are unchanged."""
    with torch.no_grad():
        model.encoder[0].weight[:, LIDAR_BINS:] *= gain


def _orthogonal(layer: nn.Linear, gain: float) -> None:
    nn.init.orthogonal_(layer.weight, gain)
    nn.init.zeros_(layer.bias)


class PolicyNet(nn.Module):
    def __init__(self, config: PolicyConfig) -> None:
        super().__init__()
        self.config = config
        c = config
        self.register_buffer("obs_mean", torch.zeros(c.obs_dim))
        self.register_buffer("obs_std", torch.ones(c.obs_dim))
        layers: List[nn.Module] = []
        width = c.obs_dim
        for size in c.encoder_sizes:
            layers += [nn.Linear(width, size), nn.ReLU()]
            width = size
        self.encoder = nn.Sequential(*layers)
        embed = width
        head_in = embed
        if c.has_lstm:
            self.lstm = nn.LSTM(embed, c.lstm_hidden, num_layers=1, batch_first=True)
            head_in = c.lstm_hidden
        if c.has_transformer:
            self.register_buffer("pe", sinusoidal_table(c.t_max, c.d_model))
            layer = nn.TransformerEncoderLayer(
                d_model=c.d_model, nhead=c.n_heads, dim_feedforward=c.ff_dim, dropout=0.0,
                activation="relu", batch_first=True, norm_first=False, layer_norm_eps=c.layer_norm_eps)
            self.transformer = nn.TransformerEncoder(layer, num_layers=c.n_layers,
                                                     enable_nested_tensor=False)
            head_in = c.d_model
        if c.variant == "dual":
            self.proj_lstm = nn.Linear(c.lstm_hidden, c.d_model)
            self.proj_trans = nn.Linear(c.d_model, c.d_model)
            if c.fusion == "gate":
                self.gate = nn.Linear(2 * c.d_model, c.d_model)
            elif c.fusion == "concat":
                self.fuse = nn.Linear(2 * c.d_model, c.d_model)
            head_in = c.d_model
        self.actor_mean = nn.Linear(head_in, c.act_dim)
        self.actor_logstd = nn.Parameter(torch.zeros(c.act_dim))
        self.critic = nn.Linear(head_in, 1)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """CleanRL init (docs/model.md). nn.TransformerEncoder deep-copies one layer, so every
        layer is re-drawn with torch's own init: identical layers would hide layer mix-ups."""
        for m in self.encoder:
            if isinstance(m, nn.Linear):
                _orthogonal(m, math.sqrt(2))
        if self.config.has_lstm:
            self.lstm.reset_parameters()
        if self.config.has_transformer:
            for layer in self.transformer.layers:
                layer.self_attn._reset_parameters()
                for sub in (layer.linear1, layer.linear2, layer.norm1, layer.norm2):
                    sub.reset_parameters()
        for name in ("proj_lstm", "proj_trans", "gate", "fuse"):
            if hasattr(self, name):
                _orthogonal(getattr(self, name), math.sqrt(2))
        _orthogonal(self.actor_mean, 0.01)
        _orthogonal(self.critic, 1.0)
        with torch.no_grad():
            self.actor_logstd.copy_(torch.tensor(self.config.log_std_inits))

    # ----- pieces of both forms: a vector (one step) or (B, T, .) rows -----
    def normalise(self, obs: Tensor) -> Tensor:
        clip = self.config.obs_clip
        return torch.clamp((obs - self.obs_mean) / self.obs_std, -clip, clip)

    def encode(self, obs: Tensor) -> Tensor:
        """e_t: the normalised observation through the encoder MLP (each Linear is followed by a
        ReLU, applied as a tensor method: cheaper per step than the module)."""
        x = self.normalise(obs)
        for m in self.encoder:
            if isinstance(m, nn.Linear):
                x = _linear(m, x).relu()
        return x

    def clamped_log_std(self) -> Tensor:
        return torch.clamp(self.actor_logstd, self.config.log_std_min, self.config.log_std_max)

    def _fuse(self, e: Tensor, h_lstm: Optional[Tensor], h_trans: Optional[Tensor]
              ) -> Tuple[Tensor, Optional[Tensor]]:
        """The heads' input h and the gate g (None without a gate)."""
        c = self.config
        if c.variant == "mlp":
            return e, None
        if c.variant == "lstm":
            return h_lstm, None
        if c.variant == "transformer":
            return h_trans, None
        p_l = _linear(self.proj_lstm, h_lstm)
        p_t = _linear(self.proj_trans, h_trans)
        if c.fusion == "sum":
            return p_l + p_t, None
        both = torch.cat([p_l, p_t], dim=-1)
        if c.fusion == "concat":
            return _linear(self.fuse, both).relu(), None
        g = _linear(self.gate, both).sigmoid()
        # g*pL + (1-g)*pT written as the C++ core computes it.
        return p_t + g * (p_l - p_t), g

    def _attention_mask(self, key_starts: Tensor, n_queries: int) -> Tensor:
        """(B*heads, Q, S) bool, True where attention is blocked (batch-major, as nn.MultiheadAttention
        takes it)."""
        c = self.config
        return (~_band_allowed(key_starts, c.window, n_queries)).repeat_interleave(c.n_heads, dim=0)

    # ----- full-sequence form -----
    def forward(self, obs: Tensor, starts: Tensor, steps: Tensor,
                lstm_state: Optional[Tuple[Tensor, Tensor]] = None,
                context: Optional[TransformerContext] = None) -> PolicyOutput:
        """obs (B, T, obs_dim); starts (B, T) bool, True at an episode's first step (memory is
        zero there: lstm_state and context are ignored for a row whose first step starts);
        steps (B, T) long, the episode step index (indexes pe); lstm_state (h0, c0), each
        (1, B, H), the state before the first step (zeros if None); context from
        `encode_context` for chunks that start mid-episode."""
        c = self.config
        starts = starts.to(torch.bool)
        e = self.encode(obs)
        h_lstm = h_trans = None
        final_state = None
        if c.has_lstm:
            h_lstm, final_state = self._lstm_full(e, starts, lstm_state)
        if c.has_transformer:
            h_trans = self._transformer_full(e, starts, steps, context)
        h, g = self._fuse(e, h_lstm, h_trans)
        return PolicyOutput(
            mean=self.actor_mean(h),
            log_std=self.clamped_log_std(),
            value=self.critic(h).squeeze(-1),
            gate_mean=None if g is None else g.mean(dim=-1),
            lstm_state=final_state,
        )

    def _lstm_full(self, e: Tensor, starts: Tensor, state: Optional[Tuple[Tensor, Tensor]]
                   ) -> Tuple[Tensor, Tuple[Tensor, Tensor]]:
        """self.lstm's maths over every row, its state zeroed at each episode start (fused_lstm:
        one autograd node instead of nn.LSTM's per-step cell ops)."""
        if state is None:
            zeros = e.new_zeros(e.shape[0], self.config.lstm_hidden)
            return lstm_sequence(self.lstm, e, starts, zeros, zeros)
        return lstm_sequence(self.lstm, e, starts, state[0][0], state[1][0])

    def _transformer_full(self, e: Tensor, starts: Tensor, steps: Tensor,
                          context: Optional[TransformerContext]) -> Tensor:
        """Every layer over the rows; with a context its inputs are extra keys/values before the
        rows (projected with the current weights)."""
        x = e + self.pe[steps]
        key_starts = starts if context is None else torch.cat([context.starts.to(torch.bool), starts], dim=1)
        mask = self._attention_mask(key_starts, starts.shape[1])
        for k, layer in enumerate(self.transformer.layers):
            kv = x if context is None else torch.cat([context.layer_inputs[k], x], dim=1)
            x = _encoder_layer(layer, x, kv, mask)
        return x

    @torch.no_grad()
    def encode_context(self, obs: Tensor, starts: Tensor, steps: Tensor) -> Optional[TransformerContext]:
        """Context for a chunk from the n_layers*(W-1) observations before it (fewer if the
        episode began inside them: left-pad with zeros and flag the episode's first step as a
        start). Returns each layer's inputs at the last W-1 of them; None without a Transformer.

        Layer j runs only at the positions the next layer's kept inputs depend on, the last
        (n_layers-1-j)*(W-1), and the last layer not at all: the numbers of the full pass over
        every position (test_model.py) at about half the cost."""
        c = self.config
        if not c.has_transformer:
            return None
        keep = min(c.window - 1, obs.shape[1])
        starts = starts.to(torch.bool)
        x = self.encode(obs) + self.pe[steps]
        layers = self.transformer.layers
        inputs = []
        for j, layer in enumerate(layers):
            inputs.append(x[:, -keep:])
            if j == len(layers) - 1:
                break
            n_q = min(x.shape[1], (len(layers) - 1 - j) * (c.window - 1))
            mask = self._attention_mask(starts[:, starts.shape[1] - x.shape[1]:], n_q)
            x = _encoder_layer(layer, x[:, -n_q:], x, mask)
        return TransformerContext(layer_inputs=torch.stack(inputs), starts=starts[:, -keep:].clone())

    # ----- streaming form -----
    def initial_state(self) -> StreamState:
        c = self.config
        ref = self.actor_logstd
        st = StreamState(h=None, c=None, keys=None, values=None)
        if c.has_lstm:
            st.h = ref.new_zeros(c.lstm_hidden)
            st.c = ref.new_zeros(c.lstm_hidden)
        if c.has_transformer:
            st.keys = ref.new_zeros(c.n_layers, c.n_heads, c.window, c.head_dim)
            st.values = ref.new_zeros(c.n_layers, c.n_heads, c.window, c.head_dim)
        return st

    def reset_state(self, st: StreamState) -> None:
        if st.h is not None:
            st.h.zero_()
            st.c.zero_()
        st.count = 0
        st.head = 0
        st.step = 0

    def step(self, obs: Tensor, start: bool, st: StreamState) -> StepOutput:
        """One observation (obs_dim,) of one stream; updates `st` in place. A stream is reset
        when `start` is set, on its first call, and when it reaches t_max steps (pe has no row
        t_max; the node resets its memory there too). Call under torch.no_grad()."""
        c = self.config
        if start or not st.started or st.step >= c.t_max:
            self.reset_state(st)
            st.started = True
        e = self.encode(obs)
        h_lstm = h_trans = None
        if c.has_lstm:
            lstm = self.lstm
            gates = torch.addmv(lstm.bias_ih_l0, lstm.weight_ih_l0, e)
            gates.add_(lstm.bias_hh_l0).addmv_(lstm.weight_hh_l0, st.h)
            i, f, _, o = gates.sigmoid().chunk(4)  # torch gate order i, f, g, o
            g = gates[2 * c.lstm_hidden:3 * c.lstm_hidden].tanh()
            st.c.mul_(f).addcmul_(i, g)
            torch.mul(o, st.c.tanh(), out=st.h)
            h_lstm = st.h
        if c.has_transformer:
            h_trans = self._transformer_step(e + self.pe[st.step], st)
        st.step += 1
        h, gate = self._fuse(e, h_lstm, h_trans)
        return StepOutput(mean=_linear(self.actor_mean, h), log_std=self.clamped_log_std(),
                          value=_linear(self.critic, h)[0], gate_mean=None if gate is None else gate.mean())

    def _transformer_step(self, x: Tensor, st: StreamState) -> Tensor:
        """Ring of W slots per layer: the new token's key/value goes into slot `head`, then the
        query attends to the valid slots (the W-1 previous steps of the episode and itself)."""
        c = self.config
        d, heads, hd = c.d_model, c.n_heads, c.head_dim
        valid = st.count + 1
        scale = 1.0 / math.sqrt(hd)
        for k, layer in enumerate(self.transformer.layers):
            attn = layer.self_attn
            qkv = torch.addmv(attn.in_proj_bias, attn.in_proj_weight, x).view(3, heads, hd)
            st.keys[k, :, st.head] = qkv[1]
            st.values[k, :, st.head] = qkv[2]
            keys = st.keys[k, :, :valid]  # (heads, valid, hd)
            scores = torch.bmm(keys, (qkv[0] * scale).unsqueeze(-1))  # (heads, valid, 1)
            weights = torch.softmax(scores, dim=1)
            ctx = torch.bmm(weights.transpose(1, 2), st.values[k, :, :valid]).view(d)  # (heads, 1, hd)
            x = _post_norm(layer, x, _linear(attn.out_proj, ctx))
        st.head = (st.head + 1) % c.window
        st.count = min(valid, c.window - 1)
        return x


def _linear(layer: nn.Linear, x: Tensor) -> Tensor:
    """layer(x), a vector through addmv: F.linear on a vector costs 3-4x more in torch 1.13."""
    if x.dim() == 1:
        return torch.addmv(layer.bias, layer.weight, x)
    return F.linear(x, layer.weight, layer.bias)


def _norm(norm: nn.LayerNorm, x: Tensor) -> Tensor:
    return F.layer_norm(x, norm.normalized_shape, norm.weight, norm.bias, norm.eps)


def _post_norm(layer: nn.TransformerEncoderLayer, x: Tensor, attended: Tensor) -> Tensor:
    """nn.TransformerEncoderLayer's maths (post-norm, ReLU, dropout 0) after its attention, whose
    output for the queries x is `attended`."""
    x = _norm(layer.norm1, x + attended)
    return _norm(layer.norm2, x + _linear(layer.linear2, _linear(layer.linear1, x).relu()))


def _encoder_layer(layer: nn.TransformerEncoderLayer, q: Tensor, kv: Tensor, mask: Tensor) -> Tensor:
    """The layer for the queries q (B, Q, d) over the keys/values kv (B, S, d); with kv = q it
    is nn.TransformerEncoderLayer's own computation, one packed q/k/v projection included."""
    return _post_norm(layer, q, layer.self_attn(q, kv, kv, attn_mask=mask, need_weights=False)[0])


def _replay_obs(model: PolicyNet, inputs: np.ndarray) -> Tensor:
    c = model.config
    if inputs.ndim != 2 or inputs.shape[1] != 1 + c.obs_dim:
        raise ValueError(f"inputs must be (T, {1 + c.obs_dim}), got {inputs.shape}")
    if c.act_dim * 2 + 2 != OUTPUT_COLUMNS:
        raise ValueError(f"act_dim {c.act_dim} does not fit the {OUTPUT_COLUMNS}-column output")
    return torch.from_numpy(np.ascontiguousarray(inputs[:, 1:], dtype=np.float32))


@torch.no_grad()
def replay_stream(model: PolicyNet, inputs: np.ndarray) -> np.ndarray:
    """Streams a (T, 1 + obs_dim) array (column 0 = 1.0 at an episode start) through `step`;
    returns (T, 10): mean (act_dim), log_std (act_dim), value, gate_mean (NaN without a gate)."""
    c = model.config
    obs = _replay_obs(model, inputs)
    out = np.full((inputs.shape[0], OUTPUT_COLUMNS), np.nan, dtype=np.float32)
    st = model.initial_state()
    a = c.act_dim
    for t in range(inputs.shape[0]):
        r = model.step(obs[t], bool(inputs[t, 0] == 1.0), st)
        out[t, :a] = r.mean.numpy()
        out[t, a:2 * a] = r.log_std.numpy()
        out[t, 2 * a] = float(r.value)
        if r.gate_mean is not None:
            out[t, 2 * a + 1] = float(r.gate_mean)
    return out


@torch.no_grad()
def replay_sequence(model: PolicyNet, inputs: np.ndarray) -> np.ndarray:
    """`replay_stream`'s rows from the full-sequence form in one pass: the same numbers within
    1e-5 (test_model.py) at a tenth of the cost. A memory reset of the stream (its first step,
    an episode start, t_max steps) is an episode start here."""
    c = model.config
    obs = _replay_obs(model, inputs)
    starts = np.zeros(inputs.shape[0], bool)
    steps = np.zeros(inputs.shape[0], np.int64)
    p = 0
    for t in range(inputs.shape[0]):
        if t == 0 or inputs[t, 0] == 1.0 or p >= c.t_max:
            starts[t], p = True, 0
        steps[t] = p
        p += 1
    r = model(obs[None], torch.from_numpy(starts)[None], torch.from_numpy(steps)[None])
    out = np.full((inputs.shape[0], OUTPUT_COLUMNS), np.nan, dtype=np.float32)
    a = c.act_dim
    out[:, :a] = r.mean[0].numpy()
    out[:, a:2 * a] = r.log_std.numpy()
    out[:, 2 * a] = r.value[0].numpy()
    if r.gate_mean is not None:
        out[:, 2 * a + 1] = r.gate_mean[0].numpy()
    return out


# ----- action distribution (DESIGN 4.3) -----
def distribution(mean: Tensor, log_std: Tensor) -> torch.distributions.Normal:
    return torch.distributions.Normal(mean, torch.exp(log_std).expand_as(mean))


def log_prob(mean: Tensor, log_std: Tensor, u: Tensor) -> Tensor:
    """log N(u; mean, exp(log_std)^2) summed over the action dimensions."""
    z = (u - mean) * torch.exp(-log_std)
    return (-0.5 * z * z - log_std - 0.5 * math.log(2.0 * math.pi)).sum(dim=-1)


def entropy(log_std: Tensor, batch_shape: Tuple[int, ...] = ()) -> Tensor:
    """Entropy of the diagonal Normal (state-independent), broadcast to batch_shape."""
    ent = (0.5 + 0.5 * math.log(2.0 * math.pi) + log_std).sum(dim=-1)
    return ent.expand(batch_shape)


# ----- parameter counts -----
def param_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


def all_configs() -> List[PolicyConfig]:
    return [PolicyConfig(variant="mlp"), PolicyConfig(variant="lstm"),
            PolicyConfig(variant="transformer")] + [PolicyConfig(variant="dual", fusion=f) for f in FUSIONS]


def config_label(c: PolicyConfig) -> str:
    return c.variant if c.fusion is None else f"{c.variant}-{c.fusion}"


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", action="store_true", help="print the parameter count per variant")
    args = parser.parse_args(argv)
    if not args.params:
        parser.print_help()
        return 0
    print(f"{'variant':<14} {'parameters':>11} {'MB fp32':>8}")
    for c in all_configs():
        n = param_count(PolicyNet(c))
        print(f"{config_label(c):<14} {n:>11,d} {n * 4 / 1e6:>8.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
