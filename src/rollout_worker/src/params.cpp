#include "params.hpp"

#include <yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "uav_sim/config_fields.hpp"
#include "uav_sim/simulator.hpp"

namespace rollout_worker {
namespace {

[[noreturn]] void bad(const std::string& name, const std::string& value, const std::string& what) {
  throw std::invalid_argument("parameter " + name + " = '" + value + "': " + what);
}

double toDouble(const std::string& name, const std::string& v) {
  try {
    std::size_t used = 0;
    const double x = std::stod(v, &used);
    if (used != v.size() || !std::isfinite(x)) bad(name, v, "not a finite number");
    return x;
  } catch (const std::logic_error&) {
    bad(name, v, "not a number");
  }
}

int64_t toInt(const std::string& name, const std::string& v) {
  try {
    std::size_t used = 0;
    const long long x = std::stoll(v, &used);
    if (used != v.size()) bad(name, v, "not an integer");
    return x;
  } catch (const std::logic_error&) {
    bad(name, v, "not an integer");
  }
}

// SimConfig fields by type, with the ranges of uav_sim/config_fields.hpp.
void setSimField(double& field, const std::string& k, const std::string& v) { field = toDouble(k, v); }
void setSimField(int& field, const std::string& k, const std::string& v) {
  const int64_t x = toInt(k, v);
  if (x < 0) bad(k, v, "must be >= 0");
  field = static_cast<int>(x);
}
void setSimField(uint32_t& field, const std::string& k, const std::string& v) {
  const int64_t x = toInt(k, v);
  if (x < 1) bad(k, v, "must be >= 1");
  field = static_cast<uint32_t>(x);
}

bool toBool(const std::string& name, const std::string& v) {
  if (v == "true" || v == "1" || v.empty()) return true;
  if (v == "false" || v == "0") return false;
  bad(name, v, "not a boolean (true/false)");
}

// Every settable name with its setter; the sim.* names mirror uav_sim.yaml.
using Setter = std::function<void(WorkerParams&, const std::string& name, const std::string& value)>;

std::map<std::string, Setter> setters() {
  std::map<std::string, Setter> s;
  auto str = [&](const char* n, std::string WorkerParams::*m) {
    s[n] = [m](WorkerParams& p, const std::string&, const std::string& v) { p.*m = v; };
  };
  auto i64 = [&](const char* n, int64_t WorkerParams::*m) {
    s[n] = [m](WorkerParams& p, const std::string& k, const std::string& v) { p.*m = toInt(k, v); };
  };
  auto dbl = [&](const char* n, double WorkerParams::*m) {
    s[n] = [m](WorkerParams& p, const std::string& k, const std::string& v) { p.*m = toDouble(k, v); };
  };
  i64("producer_id", &WorkerParams::producer_id);
  s["num_envs"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    const int64_t n = toInt(k, v);
    if (n < 1 || n > 4096) bad(k, v, "must be 1..4096");
    p.num_envs = static_cast<int>(n);
  };
  s["layouts"] = [](WorkerParams& p, const std::string&, const std::string& v) { p.layouts = parseLayouts(v); };
  s["seed"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    const int64_t x = toInt(k, v);
    if (x < 0) bad(k, v, "must be >= 0");
    p.seed = static_cast<uint64_t>(x);
  };
  s["steps_per_chunk"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    const int64_t n = toInt(k, v);
    if (n < 1 || n > 32) bad(k, v, "must be 1..32");
    p.steps_per_chunk = static_cast<int>(n);
  };
  str("lcm_url", &WorkerParams::lcm_url);
  str("channel_prefix", &WorkerParams::channel_prefix);
  str("key_file", &WorkerParams::key_file);
  s["weights_transport"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    if (v != "file" && v != "blob") bad(k, v, "must be file or blob");
    p.weights_transport = v;
  };
  str("weights", &WorkerParams::weights);
  i64("session_id", &WorkerParams::session_id);
  i64("quota", &WorkerParams::quota);
  i64("max_steps", &WorkerParams::max_steps);
  dbl("duration_s", &WorkerParams::duration_s);
  dbl("status_period_s", &WorkerParams::status_period_s);
  s["print_stats"] = [](WorkerParams& p, const std::string& k, const std::string& v) { p.print_stats = toBool(k, v); };
  s["deterministic"] = [](WorkerParams& p, const std::string& k, const std::string& v) { p.deterministic = toBool(k, v); };
  s["episodes"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    const int64_t n = toInt(k, v);
    if (n < 0 || n > 10000000) bad(k, v, "must be 0..10000000");
    p.episodes = n;
  };
  str("episodes_csv", &WorkerParams::episodes_csv);
  s["expert"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    if (!v.empty() && v != "oracle") bad(k, v, "must be oracle or empty");
    p.expert = v;
  };
  s["expert_share"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    const double f = toDouble(k, v);
    if (!(f >= 0.0 && f <= 1.0)) bad(k, v, "must be in [0, 1]");
    p.expert_share = f;
  };
  s["expert_noise"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    const double f = toDouble(k, v);
    if (!(f >= 0.0 && f <= 2.0)) bad(k, v, "must be in [0, 2]");
    p.expert_noise = f;
  };
  str("demo_out", &WorkerParams::demo_out);
  s["drop_fraction"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    const double f = toDouble(k, v);
    if (f < 0.0 || f >= 1.0) bad(k, v, "must be in [0, 1)");
    p.drop_fraction = f;
  };

  // The expert's uav_sim::OracleParams, "oracle.<field>" (docs/oracle_pilot.md has their meaning).
  auto odbl = [&](const std::string& n, double uav_sim::OracleParams::*m) {
    s["oracle." + n] = [m](WorkerParams& p, const std::string& k, const std::string& v) { p.oracle.*m = toDouble(k, v); };
  };
  auto oint = [&](const std::string& n, int uav_sim::OracleParams::*m) {
    s["oracle." + n] = [m](WorkerParams& p, const std::string& k, const std::string& v) {
      const int64_t x = toInt(k, v);
      if (x < 1 || x > 1000000) bad(k, v, "must be 1..1000000");
      p.oracle.*m = static_cast<int>(x);
    };
  };
  using O = uav_sim::OracleParams;
  odbl("horizon_s", &O::horizon_s);
  oint("n_vx", &O::n_vx);
  oint("n_vy", &O::n_vy);
  oint("n2_vx", &O::n2_vx);
  oint("n2_vy", &O::n2_vy);
  odbl("static_hard_m", &O::static_hard_m);
  odbl("static_soft_m", &O::static_soft_m);
  odbl("mover_hard_m", &O::mover_hard_m);
  odbl("mover_soft_m", &O::mover_soft_m);
  odbl("path_margin_m", &O::path_margin_m);
  odbl("grid_cell_m", &O::grid_cell_m);
  odbl("goal_distance_cost", &O::goal_distance_cost);
  odbl("contact_cost", &O::contact_cost);
  odbl("static_soft_cost", &O::static_soft_cost);
  odbl("mover_soft_cost", &O::mover_soft_cost);
  odbl("lane_lookahead_s", &O::lane_lookahead_s);
  odbl("lane_cost", &O::lane_cost);
  odbl("lane_margin_m", &O::lane_margin_m);
  odbl("goal_bonus", &O::goal_bonus);
  odbl("time_cost", &O::time_cost);
  odbl("goal_radius_margin_m", &O::goal_radius_margin_m);
  odbl("z_gain", &O::z_gain);
  odbl("yaw_gain", &O::yaw_gain);
  odbl("switch_cost", &O::switch_cost);
  odbl("switch_margin", &O::switch_margin);
  s["oracle.switch_to_flown"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    p.oracle.switch_to_flown = toBool(k, v);
  };
  s["oracle.mover_memory_s"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    const double x = toDouble(k, v);
    if (x < 0.0) bad(k, v, "must be >= 0");
    p.oracle.mover_memory_s = x;
  };
  s["oracle.movers_from_scan"] = [](WorkerParams& p, const std::string& k, const std::string& v) {
    p.oracle.movers_from_scan = toBool(k, v);
  };
  oint("fit_steps", &O::fit_steps);
  // The two arrays take a comma-separated list of their length (a YAML sequence flattens to one).
  auto oarr = [&](const std::string& n, auto O::*m) {
    s["oracle." + n] = [m](WorkerParams& p, const std::string& k, const std::string& v) {
      auto& field = p.oracle.*m;
      std::vector<double> xs;
      std::stringstream ss(v);
      for (std::string part; std::getline(ss, part, ',');) xs.push_back(toDouble(k, part));
      if (xs.size() != field.size()) bad(k, v, "needs " + std::to_string(field.size()) + " comma-separated numbers");
      std::copy(xs.begin(), xs.end(), field.begin());
    };
  };
  oarr("split_s", &O::split_s);
  oarr("path_speed_fraction", &O::path_speed_fraction);

  // Every numeric SimConfig field (uav_sim/config_fields.hpp), "vehicle/mass_kg" -> "sim.vehicle.mass_kg".
  // A setter finds its field by name in the target config; parameters are set once, at start-up.
  uav_sim::SimConfig names;
  uav_sim::forEachConfigField(names, [&s](const std::string& name, auto&) {
    std::string dotted = name;
    for (char& ch : dotted) ch = ch == '/' ? '.' : ch;
    s["sim." + dotted] = [name](WorkerParams& p, const std::string& k, const std::string& v) {
      uav_sim::forEachConfigField(p.sim, [&](const std::string& n, auto& field) {
        if (n == name) setSimField(field, k, v);
      });
    };
  });
  return s;
}

struct YamlParser {
  yaml_parser_t parser;
  yaml_document_t doc;
  bool has_doc = false;
  YamlParser() { yaml_parser_initialize(&parser); }
  ~YamlParser() {
    if (has_doc) yaml_document_delete(&doc);
    yaml_parser_delete(&parser);
  }
};

void flatten(yaml_document_t* doc, yaml_node_t* node, const std::string& prefix, FlatParams& out,
             const std::string& path) {
  auto where = [&](yaml_node_t* n) { return path + ":" + std::to_string(n->start_mark.line + 1); };
  switch (node->type) {
    case YAML_SCALAR_NODE:
      out[prefix] = std::string(reinterpret_cast<const char*>(node->data.scalar.value), node->data.scalar.length);
      break;
    case YAML_SEQUENCE_NODE: {
      std::string joined;
      for (yaml_node_item_t* it = node->data.sequence.items.start; it < node->data.sequence.items.top; ++it) {
        yaml_node_t* item = yaml_document_get_node(doc, *it);
        if (item->type != YAML_SCALAR_NODE) throw std::runtime_error(where(item) + ": " + prefix + ": nested lists are not supported");
        if (!joined.empty()) joined += ",";
        joined.append(reinterpret_cast<const char*>(item->data.scalar.value), item->data.scalar.length);
      }
      out[prefix] = joined;
      break;
    }
    case YAML_MAPPING_NODE:
      for (yaml_node_pair_t* pr = node->data.mapping.pairs.start; pr < node->data.mapping.pairs.top; ++pr) {
        yaml_node_t* key = yaml_document_get_node(doc, pr->key);
        if (key->type != YAML_SCALAR_NODE) throw std::runtime_error(where(key) + ": mapping keys must be scalars");
        const std::string k(reinterpret_cast<const char*>(key->data.scalar.value), key->data.scalar.length);
        flatten(doc, yaml_document_get_node(doc, pr->value), prefix.empty() ? k : prefix + "." + k, out, path);
      }
      break;
    default:
      break;
  }
}

}  // namespace

std::vector<int> parseLayouts(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    const auto b = part.find_first_not_of(" \t[");
    const auto e = part.find_last_not_of(" \t]");
    if (b == std::string::npos) bad("layouts", text, "empty entry");
    part = part.substr(b, e - b + 1);
    const auto dash = part.find('-', 1);
    const int64_t lo = toInt("layouts", dash == std::string::npos ? part : part.substr(0, dash));
    const int64_t hi = dash == std::string::npos ? lo : toInt("layouts", part.substr(dash + 1));
    if (hi < lo || hi - lo > 10000) bad("layouts", text, "bad range " + part);
    for (int64_t id = lo; id <= hi; ++id) {
      if (!uav_sim::isValidLayout(static_cast<int>(id))) bad("layouts", text, "invalid layout id " + std::to_string(id));
      out.push_back(static_cast<int>(id));
    }
  }
  if (out.empty()) bad("layouts", text, "no layout ids");
  return out;
}

FlatParams readYamlFile(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw std::runtime_error("config " + path + ": cannot open (" + std::strerror(errno) + ")");
  YamlParser y;
  yaml_parser_set_input_file(&y.parser, f.get());
  if (!yaml_parser_load(&y.parser, &y.doc)) {
    throw std::runtime_error("config " + path + ":" + std::to_string(y.parser.problem_mark.line + 1) + ": " +
                             (y.parser.problem ? y.parser.problem : "YAML error"));
  }
  y.has_doc = true;
  FlatParams out;
  yaml_node_t* root = yaml_document_get_root_node(&y.doc);
  if (root == nullptr) return out;  // empty file
  if (root->type != YAML_MAPPING_NODE) throw std::runtime_error("config " + path + ": the top level must be a mapping");
  flatten(&y.doc, root, "", out, path);
  return out;
}

FlatParams parseFlags(int argc, const char* const* argv) {
  FlatParams out;
  for (int a = 0; a < argc; ++a) {
    std::string arg = argv[a];
    if (arg.rfind("--", 0) != 0 || arg.size() < 3) throw std::invalid_argument("unexpected argument '" + arg + "'");
    arg = arg.substr(2);
    const auto eq = arg.find('=');
    if (eq != std::string::npos) {
      out[arg.substr(0, eq)] = arg.substr(eq + 1);
    } else if (arg == "print_stats" || arg == "deterministic" || arg == "help") {
      out[arg] = "true";
    } else {
      if (a + 1 >= argc) throw std::invalid_argument("flag --" + arg + " needs a value");
      out[arg] = argv[++a];
    }
  }
  return out;
}

void applyParams(const FlatParams& flat, WorkerParams& params) {
  static const std::map<std::string, Setter> table = setters();
  for (const auto& [name, value] : flat) {
    const auto it = table.find(name);
    if (it == table.end()) throw std::invalid_argument("unknown parameter '" + name + "' (see --help)");
    it->second(params, name, value);
  }
}

std::vector<std::string> paramNames(const std::string& prefix) {
  std::vector<std::string> out;
  for (const auto& [name, setter] : setters()) {
    if (name.compare(0, prefix.size(), prefix) == 0) out.push_back(name);
  }
  return out;
}

WorkerParams loadParams(int argc, const char* const* argv) {
  FlatParams flags = parseFlags(argc, argv);
  WorkerParams p;
  const auto cfg = flags.find("config");
  if (cfg != flags.end()) {
    applyParams(readYamlFile(cfg->second), p);
    flags.erase(cfg);
  }
  applyParams(flags, p);
  if (p.sim.world.goal_x_m >= p.sim.world.length_m || p.sim.world.start_x_m <= 0.0 ||
      p.sim.world.goal_x_m <= p.sim.world.start_x_m) {
    throw std::invalid_argument("parameters sim.world: need 0 < start_x_m < goal_x_m < length_m");
  }
  if (p.channel_prefix.empty()) throw std::invalid_argument("parameter channel_prefix is empty");
  // Mean actions are not samples of the policy: such chunks must never reach a trainer.
  if (p.deterministic && p.weights.empty()) {
    throw std::invalid_argument("parameter deterministic needs fixed weights (--weights): it is for evaluation");
  }
  if (p.episodes > 0 && p.weights.empty()) {
    throw std::invalid_argument("parameter episodes needs fixed weights (--weights): a trainer's versions change");
  }
  // An expert's actions are not the policy's: its steps must never reach a trainer either.
  if (!p.expert.empty() && !p.deterministic) {
    throw std::invalid_argument("parameter expert needs deterministic (and fixed weights): it records imitation data");
  }
  if (!p.demo_out.empty() && p.expert.empty()) {
    throw std::invalid_argument("parameter demo_out needs an expert (--expert=oracle) to label the steps");
  }
  return p;
}

std::string usage() {
  std::string names;
  for (const auto& [name, setter] : setters()) names += "  --" + name + "\n";
  return "usage: rollout_worker [--config FILE.yaml] [--name=value ...]\n"
         "Streams rollout chunks of N simulated corridors to ppo_trainer over LCM (docs/rollout_worker.md).\n"
         "Parameters (YAML keys, nested with dots):\n" + names;
}

}  // namespace rollout_worker
