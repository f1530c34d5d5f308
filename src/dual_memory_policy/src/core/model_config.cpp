#include "dual_memory_policy/model_config.hpp"

namespace dual_memory_policy {

const char* variantName(Variant v) {
  switch (v) {
    case Variant::kMlp: return "mlp";
    case Variant::kLstm: return "lstm";
    case Variant::kTransformer: return "transformer";
    case Variant::kDual: return "dual";
  }
  return "?";
}

const char* fusionName(Fusion f) {
  switch (f) {
    case Fusion::kNone: return "none";
    case Fusion::kGate: return "gate";
    case Fusion::kSum: return "sum";
    case Fusion::kConcat: return "concat";
  }
  return "?";
}

int ModelConfig::headInputSize() const {
  switch (variant) {
    case Variant::kMlp: return embeddingSize();
    case Variant::kLstm: return lstm_hidden;
    case Variant::kTransformer:
    case Variant::kDual: return d_model;
  }
  return d_model;
}

}  // namespace dual_memory_policy
