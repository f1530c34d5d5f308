// Streaming forward pass of docs/model.md for N streams; every matrix is (features, streams).
#include "dual_memory_policy/policy.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace dual_memory_policy {

namespace {

std::string layerPrefix(int k) { return "transformer.layers." + std::to_string(k) + "."; }

}  // namespace

PolicyBatch::PolicyBatch(const WeightFile& weights, int num_streams)
    : config_(weights.config()), num_streams_(num_streams) {
  if (num_streams < 1) throw std::invalid_argument("PolicyBatch needs at least one stream");
  const ModelConfig& c = config_;
  const int n = num_streams;
  const int e1 = c.embeddingSize();
  const int d = c.d_model;

  obs_mean_ = Eigen::Map<const Eigen::VectorXf>(weights.data("obs_mean"), c.obs_dim);
  obs_std_ = Eigen::Map<const Eigen::VectorXf>(weights.data("obs_std"), c.obs_dim);
  x_.resize(c.obs_dim, n);
  int width = c.obs_dim;
  for (size_t i = 0; i < c.encoder_sizes.size(); ++i) {
    const std::string p = "encoder." + std::to_string(2 * i) + ".";
    encoder_.emplace_back(weights.data(p + "weight"), weights.data(p + "bias"),
                          c.encoder_sizes[i], width);
    enc_.emplace_back(c.encoder_sizes[i], n);
    width = c.encoder_sizes[i];
  }

  if (c.hasLstm()) {
    lstm_ = LstmCell(weights.data("lstm.weight_ih_l0"), weights.data("lstm.weight_hh_l0"),
                     weights.data("lstm.bias_ih_l0"), weights.data("lstm.bias_hh_l0"), e1,
                     c.lstm_hidden, n);
    saved_h_.resize(c.lstm_hidden, n);
    saved_c_.resize(c.lstm_hidden, n);
  }
  if (c.hasTransformer()) {
    // pe is stored (t_max, d) row-major, i.e. exactly a column-major (d, t_max) matrix.
    pe_ = Eigen::Map<const Eigen::MatrixXf>(weights.data("pe"), d, c.t_max);
    layers_.reserve(c.n_layers);
    for (int k = 0; k < c.n_layers; ++k) {
      const std::string p = layerPrefix(k);
      EncoderLayerWeights w;
      w.in_proj_weight = weights.data(p + "self_attn.in_proj_weight");
      w.in_proj_bias = weights.data(p + "self_attn.in_proj_bias");
      w.out_proj_weight = weights.data(p + "self_attn.out_proj.weight");
      w.out_proj_bias = weights.data(p + "self_attn.out_proj.bias");
      w.linear1_weight = weights.data(p + "linear1.weight");
      w.linear1_bias = weights.data(p + "linear1.bias");
      w.linear2_weight = weights.data(p + "linear2.weight");
      w.linear2_bias = weights.data(p + "linear2.bias");
      w.norm1_weight = weights.data(p + "norm1.weight");
      w.norm1_bias = weights.data(p + "norm1.bias");
      w.norm2_weight = weights.data(p + "norm2.weight");
      w.norm2_bias = weights.data(p + "norm2.bias");
      layers_.emplace_back(w, d, c.n_heads, c.ff_dim, c.window, c.layer_norm_eps, n);
    }
    trans_.resize(d, n);
    context_len_ = c.n_layers * (c.window - 1);
    const int cl = context_len_;
    history_ = Eigen::MatrixXf::Zero(c.obs_dim, static_cast<Eigen::Index>(n) * cl);
    ctx_x_.resize(c.obs_dim, cl);
    for (int size : c.encoder_sizes) ctx_enc_.emplace_back(size, cl);
    ctx_trans_.resize(d, cl);
    ctx_scratch_.qkv.resize(3 * d, cl);
    ctx_scratch_.attn.resize(d, cl);
    ctx_scratch_.proj.resize(d, cl);
    ctx_scratch_.ff.resize(c.ff_dim, cl);
  }
  if (c.variant == Variant::kDual) {
    proj_lstm_ = Linear(weights.data("proj_lstm.weight"), weights.data("proj_lstm.bias"), d,
                        c.lstm_hidden);
    proj_trans_ = Linear(weights.data("proj_trans.weight"), weights.data("proj_trans.bias"), d, d);
    cat_.resize(2 * d, n);
    fused_.resize(d, n);
    if (c.fusion == Fusion::kGate) {
      fusion_ = Linear(weights.data("gate.weight"), weights.data("gate.bias"), d, 2 * d);
      gate_.resize(d, n);
    } else if (c.fusion == Fusion::kConcat) {
      fusion_ = Linear(weights.data("fuse.weight"), weights.data("fuse.bias"), d, 2 * d);
    }
  }

  const int h = c.headInputSize();
  const int a = c.act_dim;
  // One (act + 1, h) product for both heads: rows [actor_mean; critic].
  std::vector<float> head_w(static_cast<size_t>((a + 1) * h));
  std::vector<float> head_b(static_cast<size_t>(a + 1));
  std::copy_n(weights.data("actor_mean.weight"), a * h, head_w.begin());
  std::copy_n(weights.data("critic.weight"), h, head_w.begin() + a * h);
  std::copy_n(weights.data("actor_mean.bias"), a, head_b.begin());
  head_b[a] = weights.data("critic.bias")[0];
  heads_ = Linear(head_w.data(), head_b.data(), a + 1, h);
  head_out_.resize(a + 1, n);
  log_std_ = Eigen::Map<const Eigen::VectorXf>(weights.data("actor_logstd"), a)
                 .cwiseMax(c.log_std_min)
                 .cwiseMin(c.log_std_max);

  step_index_.assign(n, 0);
  slot_.assign(n, 0);
  count_.assign(n, 0);
  reset();
}

PolicyBatch::~PolicyBatch() = default;

void PolicyBatch::reset() noexcept {
  for (int s = 0; s < num_streams_; ++s) resetStream(s);
}

void PolicyBatch::reset(int stream) noexcept { resetStream(stream); }

void PolicyBatch::resetStream(int stream) noexcept {
  step_index_[stream] = 0;
  if (config_.hasLstm()) lstm_.reset(stream);
  // The key/value rings need no clearing: a stream attends only to slots written since reset.
}

const Eigen::MatrixXf& PolicyBatch::headInput() const noexcept {
  switch (config_.variant) {
    case Variant::kMlp: return enc_.back();
    case Variant::kLstm: return lstm_.hidden();
    case Variant::kTransformer: return trans_;
    case Variant::kDual: break;
  }
  return fused_;
}

Eigen::Ref<const Eigen::VectorXf> PolicyBatch::lstmHidden(int stream) const {
  if (!config_.hasLstm()) return empty_;
  return lstm_.hidden().col(stream);
}

Eigen::Ref<const Eigen::VectorXf> PolicyBatch::lstmCell(int stream) const {
  if (!config_.hasLstm()) return empty_;
  return lstm_.cell().col(stream);
}

void PolicyBatch::beginStep() noexcept {
  const ModelConfig& c = config_;
  for (int s = 0; s < num_streams_; ++s) {
    if (step_index_[s] >= c.t_max) resetStream(s);
    slot_[s] = step_index_[s] % c.window;
    count_[s] = std::min(step_index_[s] + 1, c.window);
  }
}

void PolicyBatch::step(const float* obs, PolicyOutput* out) noexcept {
  beginStep();
  compute(obs, out);
  const int cl = context_len_;
  for (int s = 0; s < num_streams_; ++s) {
    if (cl > 0) {
      history_.col(static_cast<Eigen::Index>(s) * cl + step_index_[s] % cl) =
          Eigen::Map<const Eigen::VectorXf>(obs + static_cast<size_t>(s) * config_.obs_dim,
                                            config_.obs_dim);
    }
    ++step_index_[s];
  }
}

void PolicyBatch::evaluate(const float* obs, PolicyOutput* out) noexcept {
  beginStep();
  // The rings need no restoring: the token written at slot p % W is the one the next step at
  // position p writes again before any query reads it, and no later query looks further back.
  if (config_.hasLstm()) {
    saved_h_ = lstm_.hidden();
    saved_c_ = lstm_.cell();
  }
  compute(obs, out);
  if (config_.hasLstm()) {
    lstm_.hidden() = saved_h_;
    lstm_.cell() = saved_c_;
  }
}

bool PolicyBatch::continueFrom(const PolicyBatch& prev) noexcept {
  if (&prev == this) return true;
  const ModelConfig& c = config_;
  const bool fits = prev.num_streams_ == num_streams_ &&
                    (!c.hasLstm() || (prev.config_.hasLstm() &&
                                      prev.config_.lstm_hidden == c.lstm_hidden)) &&
                    prev.context_len_ >= context_len_ && prev.config_.obs_dim == c.obs_dim &&
                    prev.config_.obs_version == c.obs_version;  // the history is in prev's encoding
  reset();
  if (!fits) return false;
  for (int s = 0; s < num_streams_; ++s) {
    step_index_[s] = prev.step_index_[s];
    if (c.hasLstm()) {
      lstm_.hidden().col(s) = prev.lstm_.hidden().col(s);
      lstm_.cell().col(s) = prev.lstm_.cell().col(s);
    }
    // At t_max the next step starts a fresh memory anyway (and pe has no row t_max).
    if (context_len_ == 0 || step_index_[s] >= c.t_max) continue;
    // The observations go on with the memory: the next swap may reach back before this one.
    const int p = step_index_[s];
    const Eigen::Index mine = static_cast<Eigen::Index>(s) * context_len_;
    const Eigen::Index theirs = static_cast<Eigen::Index>(s) * prev.context_len_;
    for (int pos = std::max(0, p - context_len_); pos < p; ++pos) {
      history_.col(mine + pos % context_len_) = prev.history_.col(theirs + pos % prev.context_len_);
    }
    rebuildAttention(s);
  }
  return true;
}

void PolicyBatch::rebuildAttention(int stream) noexcept {
  const ModelConfig& c = config_;
  const int p = step_index_[stream];
  const int cl = context_len_;
  const int k = std::min(p, cl);  // context steps: positions [p - k, p)
  if (k == 0) return;
  const Eigen::Index base = static_cast<Eigen::Index>(stream) * cl;
  for (int j = 0; j < k; ++j) ctx_x_.col(j) = history_.col(base + (p - k + j) % cl);

  // The step's maths on k columns: normalise (obs_dim, k), encoder -> e (128, k), + pe
  auto x = ctx_x_.leftCols(k);
  x.array() = ((x.array().colwise() - obs_mean_.array()).colwise() / obs_std_.array())
                  .max(-c.obs_clip)
                  .min(c.obs_clip);
  for (size_t i = 0; i < encoder_.size(); ++i) {
    auto out = ctx_enc_[i].leftCols(k);
    if (i == 0) {
      encoder_[i].forward(x, out);
    } else {
      encoder_[i].forward(ctx_enc_[i - 1].leftCols(k), out);
    }
    out = out.cwiseMax(0.0f);
  }
  ctx_trans_.leftCols(k) = ctx_enc_.back().leftCols(k) + pe_.middleCols(p - k, k);

  // Layer l needs outputs only where layer l + 1 needs inputs: its last (L-1-l)*(W-1) steps.
  int m = k;
  const int n_layers = static_cast<int>(layers_.size());
  for (int l = 0; l < n_layers; ++l) {
    const int n_out = std::min(m, (n_layers - 1 - l) * (c.window - 1));
    layers_[l].rebuildStream(stream, ctx_trans_.middleCols(k - m, m), p - m, n_out, ctx_scratch_);
    m = n_out;
  }
}

void PolicyBatch::compute(const float* obs, PolicyOutput* out) noexcept {
  const ModelConfig& c = config_;
  const int n = num_streams_;

  // x = clamp((obs - mean) / std, -clip, clip): (obs_dim, N)
  const Eigen::Map<const Eigen::MatrixXf> raw(obs, c.obs_dim, n);
  x_.array() = ((raw.array().colwise() - obs_mean_.array()).colwise() / obs_std_.array())
                   .max(-c.obs_clip)
                   .min(c.obs_clip);

  // Encoder: (256, obs_dim) x (obs_dim, N) -> ReLU -> (128, 256) x (256, N) -> ReLU = e_t
  for (size_t i = 0; i < encoder_.size(); ++i) {
    encoder_[i].forward(i == 0 ? x_ : enc_[i - 1], enc_[i]);
    enc_[i] = enc_[i].cwiseMax(0.0f);
  }
  const Eigen::MatrixXf& e = enc_.back();

  if (c.hasLstm()) lstm_.forward(e);  // hL = h_t: (H, N)
  if (c.hasTransformer()) {
    for (int s = 0; s < n; ++s) trans_.col(s) = e.col(s) + pe_.col(step_index_[s]);
    for (auto& layer : layers_) layer.forwardInPlace(trans_, slot_.data(), count_.data());
  }

  if (c.variant == Variant::kDual) {
    const int d = c.d_model;
    // pL (d, N) and pT (d, N) are written straight into the halves of [pL; pT]
    proj_lstm_.forward(lstm_.hidden(), cat_.topRows(d));
    proj_trans_.forward(trans_, cat_.bottomRows(d));
    switch (c.fusion) {
      case Fusion::kGate:
        fusion_.forward(cat_, gate_);  // (d, 2d) x (2d, N)
        gate_.array() = gate_.array().logistic();
        // h = pT + g * (pL - pT), the torch step's form of g*pL + (1-g)*pT
        fused_.array() = cat_.bottomRows(d).array() +
                         gate_.array() * (cat_.topRows(d).array() - cat_.bottomRows(d).array());
        break;
      case Fusion::kSum:
        fused_ = cat_.topRows(d) + cat_.bottomRows(d);
        break;
      case Fusion::kConcat:
        fusion_.forward(cat_, fused_);
        fused_ = fused_.cwiseMax(0.0f);
        break;
      case Fusion::kNone:
        break;
    }
  }

  heads_.forward(headInput(), head_out_);  // (act + 1, h) x (h, N)
  const int a = c.act_dim;
  for (int s = 0; s < n; ++s) {
    PolicyOutput& o = out[s];
    for (int i = 0; i < a; ++i) {
      o.mean[i] = head_out_(i, s);
      o.log_std[i] = log_std_[i];
    }
    o.value = head_out_(a, s);
    o.gate_mean = c.hasGate() ? gate_.col(s).mean() : std::numeric_limits<float>::quiet_NaN();
  }
}

void replaySequence(Policy& policy, const float* in, int64_t rows, float* out) {
  const int in_cols = 1 + kObsDim;
  for (int64_t r = 0; r < rows; ++r) {
    const float* row = in + r * in_cols;
    if (row[0] != 0.0f) policy.reset();
    const PolicyOutput o = policy.step(row + 1);
    float* dst = out + r * kOutputCols;
    std::copy(o.mean.begin(), o.mean.end(), dst);
    std::copy(o.log_std.begin(), o.log_std.end(), dst + kActDim);
    dst[2 * kActDim] = o.value;
    dst[2 * kActDim + 1] = o.gate_mean;
  }
}

}  // namespace dual_memory_policy
