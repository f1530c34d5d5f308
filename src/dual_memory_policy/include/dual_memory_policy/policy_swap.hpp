// Wait-free hand-over of a new model from a loading thread to the stepping thread.
//
//   loading thread:  auto next = std::make_unique<Policy>(WeightFile::load(path));  // validated
//                    swap.offer(std::move(next));   // frees whatever it gets back, never blocks
//   stepping thread: swap.adoptPending();           // between two steps; no lock, no free
//                    swap.current()->step(obs);
//
// The adopted model takes over the memory of the one it replaces (Model::continueFrom: the
// LSTM state kept, the attention rings rebuilt from the last n_layers*(W-1) observations with
// the new weights; fresh memory if the two cannot share one, see keptMemory()). That rebuild
// is the only work of an adoption that grows with the model: about n_layers*(W-1) encoder and
// layer evaluations per stream, allocation-free.
//
// The stepping thread never deletes a model (a destructor frees megabytes): the model it
// retires goes back through an atomic slot and the loading thread frees it in its next offer()
// or collectRetired(). Every call is a bounded number of atomic exchanges: nothing waits.
// Exactly one thread may act as the stepping thread and one as the loading thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "dual_memory_policy/policy.hpp"

namespace dual_memory_policy {

template <typename Model>  // Policy or PolicyBatch: needs bool continueFrom(const Model&)
class ModelSwap {
 public:
  explicit ModelSwap(std::unique_ptr<Model> initial) : current_(initial.release()) {}
  ~ModelSwap() {
    delete current_;
    delete held_;
    delete pending_.exchange(nullptr);
    delete retired_.exchange(nullptr);
  }
  ModelSwap(const ModelSwap&) = delete;
  ModelSwap& operator=(const ModelSwap&) = delete;

  // ---- loading thread ----
  // Publishes `next` for adoption. A previously offered model that was never adopted, and any
  // model the stepping thread retired, are freed here.
  void offer(std::unique_ptr<Model> next) {
    collectRetired();
    delete pending_.exchange(next.release(), std::memory_order_acq_rel);
  }
  // Frees the model the stepping thread retired, if any.
  void collectRetired() { delete retired_.exchange(nullptr, std::memory_order_acq_rel); }

  // ---- stepping thread ----
  // Adopts the pending model, if any, continuing the current model's memory; returns whether
  // it did. The old model is handed to the loading thread. If that thread has not yet
  // collected the previous one, the old model is held here and the adoption waits for a later
  // call.
  bool adoptPending() noexcept {
    if (held_ != nullptr) {
      Model* expected = nullptr;
      if (!retired_.compare_exchange_strong(expected, held_, std::memory_order_acq_rel)) {
        return false;
      }
      held_ = nullptr;
    }
    Model* next = pending_.exchange(nullptr, std::memory_order_acq_rel);
    if (next == nullptr) return false;
    kept_memory_ = next->continueFrom(*current_);
    Model* old = current_;
    current_ = next;
    ++adoptions_;
    Model* expected = nullptr;
    if (!retired_.compare_exchange_strong(expected, old, std::memory_order_acq_rel)) held_ = old;
    return true;
  }
  Model* current() noexcept { return current_; }
  const Model* current() const noexcept { return current_; }
  // Models adopted since construction (stepping thread).
  uint64_t adoptions() const noexcept { return adoptions_; }
  // Whether the last adoption continued the memory (false: it started fresh).
  bool keptMemory() const noexcept { return kept_memory_; }

 private:
  Model* current_;                        // stepping thread only
  Model* held_ = nullptr;                 // stepping thread only: retired, not yet handed back
  std::atomic<Model*> pending_{nullptr};  // loading -> stepping
  std::atomic<Model*> retired_{nullptr};  // stepping -> loading
  uint64_t adoptions_ = 0;
  bool kept_memory_ = false;
};

using PolicySwap = ModelSwap<Policy>;
using PolicyBatchSwap = ModelSwap<PolicyBatch>;

}  // namespace dual_memory_policy
