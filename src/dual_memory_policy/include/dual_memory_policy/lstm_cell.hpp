// One-layer LSTM cell in torch nn.LSTM layout (gate order i, f, g, o; b_ih + b_hh), stepping N
// independent streams at once. The state (h, c) of each stream is a column of hidden()/cell().
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <vector>

#include "dual_memory_policy/linear.hpp"

namespace dual_memory_policy {

class LstmCell {
 public:
  LstmCell() = default;
  // w_ih (4H, E), w_hh (4H, H), b_ih (4H), b_hh (4H): torch row-major tensors.
  LstmCell(const float* w_ih, const float* w_hh, const float* b_ih, const float* b_hh,
           int input_size, int hidden_size, int num_streams)
      : xh_(input_size + hidden_size, num_streams),
        gates_(4 * hidden_size, num_streams),
        h_(hidden_size, num_streams),
        c_(hidden_size, num_streams) {
    // [W_ih | W_hh] (4H, E+H) so that one product over [x; h] yields all four gates.
    const int gates = 4 * hidden_size, width = input_size + hidden_size;
    std::vector<float> w(static_cast<size_t>(gates) * width), b(gates);
    for (int r = 0; r < gates; ++r) {
      std::copy_n(w_ih + static_cast<size_t>(r) * input_size, input_size, &w[r * width]);
      std::copy_n(w_hh + static_cast<size_t>(r) * hidden_size, hidden_size, &w[r * width + input_size]);
      b[r] = b_ih[r] + b_hh[r];
    }
    gate_layer_ = Linear(w.data(), b.data(), gates, width);
    h_.setZero();
    c_.setZero();
  }

  void reset(int stream) noexcept {
    h_.col(stream).setZero();
    c_.col(stream).setZero();
  }

  // x (E, N): the new input of every stream; updates h and c.
  void forward(const Eigen::Ref<const Eigen::MatrixXf>& x) noexcept {
    const Eigen::Index in = x.rows();
    const Eigen::Index hid = h_.rows();
    xh_.topRows(in) = x;
    xh_.bottomRows(hid) = h_;
    gate_layer_.forward(xh_, gates_);  // (4H, E+H) x (E+H, N)
    auto i = gates_.topRows(hid).array().logistic();
    auto f = gates_.middleRows(hid, hid).array().logistic();
    auto g = gates_.middleRows(2 * hid, hid).array().tanh();
    auto o = gates_.bottomRows(hid).array().logistic();
    c_.array() = f * c_.array() + i * g;
    h_.array() = o * c_.array().tanh();
  }

  const Eigen::MatrixXf& hidden() const { return h_; }  // (H, N)
  const Eigen::MatrixXf& cell() const { return c_; }    // (H, N)
  Eigen::MatrixXf& hidden() { return h_; }
  Eigen::MatrixXf& cell() { return c_; }

 private:
  Linear gate_layer_;      // [W_ih | W_hh] (4H, E+H), b_ih + b_hh
  Eigen::MatrixXf xh_;     // (E+H, N) scratch: [x; h_prev]
  Eigen::MatrixXf gates_;  // (4H, N) scratch
  Eigen::MatrixXf h_;      // (H, N)
  Eigen::MatrixXf c_;      // (H, N)
};

}  // namespace dual_memory_policy
