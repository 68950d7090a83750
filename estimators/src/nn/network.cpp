// Network: spec, layout, initialisation, parameters and inference.
#include "nn_internal.hpp"  // first: its diagnostic pragma must precede Eigen

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <pamctl/error.hpp>
#include <pamctl/estimators/nn.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "nn_kernels.hpp"

namespace pamctl::nn {

namespace {

std::string shape_string(const std::vector<int>& shape) {
  std::ostringstream s;
  s << "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
  s << "]";
  return s.str();
}

void add_block(std::vector<Block>& blocks, std::size_t& size, std::string name,
               std::vector<int> shape) {
  Block b;
  b.name = std::move(name);
  b.shape = std::move(shape);
  b.offset = (size + kBlockAlign - 1) / kBlockAlign * kBlockAlign;
  b.size = 1;
  for (int d : b.shape) b.size *= static_cast<std::size_t>(d);
  size = b.offset + b.size;
  blocks.push_back(std::move(b));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// NetworkSpec

void NetworkSpec::validate() const {
  validate_fields(*this);  // inputs, outputs, lookback, batchnorm_eps
  if (hidden.empty() || hidden.size() > 8)
    throw ConfigError("NetworkSpec.hidden",
                      std::to_string(hidden.size()) + " layers; expected 1 to 8 layers");
  for (std::size_t i = 0; i < hidden.size(); ++i)
    if (hidden[i] < 1 || hidden[i] > 4096)
      throw ConfigError("NetworkSpec.hidden[" + std::to_string(i) + "]",
                        std::to_string(hidden[i]) + " units not in [1, 4096]");
  if (arch == Arch::kMlp && lookback != 1)
    throw ConfigError("NetworkSpec.lookback",
                      std::to_string(lookback) + " for an MLP; an MLP sees one row (lookback 1)");
  if (recurrent_activation != "sigmoid" && recurrent_activation != "hard_sigmoid")
    throw ConfigError("NetworkSpec.recurrent_activation",
                      "'" + recurrent_activation + "'; expected 'sigmoid' or 'hard_sigmoid'");
}

NetworkSpec NetworkSpec::paper_lstm(int inputs, int outputs) {
  NetworkSpec s;
  s.arch = Arch::kLstm;
  s.inputs = inputs;
  s.outputs = outputs;
  s.hidden = {150, 150, 150};
  s.lookback = 30;
  return s;
}

NetworkSpec NetworkSpec::paper_mlp(int inputs, int outputs) {
  NetworkSpec s;
  s.arch = Arch::kMlp;
  s.inputs = inputs;
  s.outputs = outputs;
  s.hidden = {150, 150, 150};
  s.lookback = 1;
  return s;
}

// ---------------------------------------------------------------------------------------------
// Layout

Layout make_layout(const NetworkSpec& spec) {
  Layout lay;
  const bool lstm = spec.arch == Arch::kLstm;
  for (std::size_t l = 0; l < spec.hidden.size(); ++l) {
    const int h = spec.hidden[l];
    const int d = layer_input(spec, l);
    const std::string p = (lstm ? "lstm." : "dense.") + std::to_string(l) + ".";
    if (lstm) {
      lay.w_ih.push_back(static_cast<int>(lay.params.size()));
      add_block(lay.params, lay.param_size, p + "weight_ih", {4 * h, d});
      lay.w_hh.push_back(static_cast<int>(lay.params.size()));
      add_block(lay.params, lay.param_size, p + "weight_hh", {4 * h, h});
      lay.bias.push_back(static_cast<int>(lay.params.size()));
      add_block(lay.params, lay.param_size, p + "bias", {4 * h});
    } else {
      lay.w_ih.push_back(static_cast<int>(lay.params.size()));
      add_block(lay.params, lay.param_size, p + "weight", {h, d});
      lay.bias.push_back(static_cast<int>(lay.params.size()));
      add_block(lay.params, lay.param_size, p + "bias", {h});
    }
  }
  const int h = spec.hidden.back();
  if (spec.batchnorm) {
    lay.bn_w = static_cast<int>(lay.params.size());
    add_block(lay.params, lay.param_size, "bn.weight", {h});
    lay.bn_b = static_cast<int>(lay.params.size());
    add_block(lay.params, lay.param_size, "bn.bias", {h});
    lay.bn_mean = static_cast<int>(lay.buffers.size());
    add_block(lay.buffers, lay.buffer_size, "bn.running_mean", {h});
    lay.bn_var = static_cast<int>(lay.buffers.size());
    add_block(lay.buffers, lay.buffer_size, "bn.running_var", {h});
  }
  if (spec.prelu) {
    lay.alpha = static_cast<int>(lay.params.size());
    add_block(lay.params, lay.param_size, "prelu.alpha", {h});
  }
  lay.out_w = static_cast<int>(lay.params.size());
  add_block(lay.params, lay.param_size, "out.weight", {spec.outputs, h});
  lay.out_b = static_cast<int>(lay.params.size());
  add_block(lay.params, lay.param_size, "out.bias", {spec.outputs});
  for (const Block& b : lay.params) lay.param_count += b.size;
  return lay;
}

// ---------------------------------------------------------------------------------------------
// Impl

namespace {

constexpr std::size_t kAlignFloats = 16;  // 64 bytes

std::size_t round_up(std::size_t n) { return (n + kAlignFloats - 1) / kAlignFloats * kAlignFloats; }

// Offsets (in floats, from the aligned base) of the inference scratch buffers.
struct ScratchPlan {
  std::size_t proj = 0, h_a = 0, h_b = 0, cell = 0, head = 0, total = 0;
};

ScratchPlan plan_scratch(const NetworkSpec& spec) {
  const std::size_t t = static_cast<std::size_t>(spec.lookback);
  std::size_t hmax = 0;
  for (int h : spec.hidden) hmax = std::max<std::size_t>(hmax, static_cast<std::size_t>(h));
  const std::size_t unit = simd::kGemmPanel * simd::kLanes;  // the GEMM's whole panels
  const std::size_t gate_rows =
      spec.arch == Arch::kLstm ? (4 * hmax + unit - 1) / unit * unit : hmax;
  ScratchPlan p;
  std::size_t at = 0;
  p.proj = at;
  at += round_up(gate_rows * t);
  p.h_a = at;
  at += round_up(hmax * t);
  p.h_b = at;
  at += round_up(hmax * t);
  p.cell = at;
  at += round_up(hmax);
  p.head = at;
  at += round_up(hmax + static_cast<std::size_t>(spec.outputs));
  p.total = at + kAlignFloats;  // room to align the base
  return p;
}

float* aligned_base(std::vector<float>& v) {
  auto addr = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t mask = kAlignFloats * sizeof(float) - 1;
  const std::uintptr_t aligned = (addr + mask) & ~mask;
  return v.data() + (aligned - addr) / sizeof(float);
}

}  // namespace

void PackedMatrix::pack(const float* row_major, int r, int c, int panel_packets,
                        bool whole_panels) {
  rows = r;
  cols = c;
  panel = panel_packets;
  const int unit = whole_panels ? panel * simd::kLanes : simd::kLanes;
  padded_rows = (r + unit - 1) / unit * unit;
  data.assign(static_cast<std::size_t>(padded_rows) * c, 0.0f);
  for (int r0 = 0; r0 < padded_rows; r0 += panel * simd::kLanes) {
    const int width = std::min(panel * simd::kLanes, padded_rows - r0);
    float* dst = data.data() + static_cast<std::ptrdiff_t>(r0) * c;
    for (int k = 0; k < c; ++k)
      for (int i = 0; i < width; ++i) {
        const int row = r0 + i;
        dst[static_cast<std::ptrdiff_t>(k) * width + i] =
            row < r ? row_major[static_cast<std::ptrdiff_t>(row) * c + k] : 0.0f;
      }
  }
}

void Network::Impl::refresh() {
  const std::size_t layers = spec.hidden.size();
  const bool lstm = spec.arch == Arch::kLstm;
  w_ih_cm.resize(layers);
  bias.resize(layers);
  for (std::size_t l = 0; l < layers; ++l) {
    const Block& bi = layout.params[layout.w_ih[l]];
    w_ih_cm[l] = RowMap<float>(params.data() + bi.offset, bi.rows(), bi.cols());
    const Block& bb = layout.params[layout.bias[l]];
    bias[l] = VecMap<float>(params.data() + bb.offset, bb.rows());
  }
  w_ih_packed.resize(lstm ? layers : 0);
  w_hh_packed.resize(lstm ? layers : 0);
  bias_padded.resize(lstm ? layers : 0);
  for (std::size_t l = 0; lstm && l < layers; ++l) {
    const Block& bi = layout.params[layout.w_ih[l]];
    const Block& bh = layout.params[layout.w_hh[l]];
    w_ih_packed[l].pack(params.data() + bi.offset, bi.rows(), bi.cols(), simd::kGemmPanel, true);
    w_hh_packed[l].pack(params.data() + bh.offset, bh.rows(), bh.cols(), simd::kGemvPanel, false);
    bias_padded[l].assign(static_cast<std::size_t>(w_ih_packed[l].padded_rows), 0.0f);
    std::copy_n(bias[l].data(), bias[l].size(), bias_padded[l].begin());
  }
  const int h = spec.hidden.back();
  if (spec.batchnorm) {
    // Inference BN folded into one scale and shift per unit: the same arithmetic as
    // gamma * (x - mean) / sqrt(var + eps) + beta up to rounding.
    const VecMap<float> g(params.data() + layout.params[layout.bn_w].offset, h);
    const VecMap<float> b(params.data() + layout.params[layout.bn_b].offset, h);
    const VecMap<float> m(buffers.data() + layout.buffers[layout.bn_mean].offset, h);
    const VecMap<float> v(buffers.data() + layout.buffers[layout.bn_var].offset, h);
    Eigen::VectorXd inv = (v.cast<double>().array() + kBnEps).rsqrt();
    bn_scale = (g.cast<double>().array() * inv.array()).cast<float>();
    bn_shift = (b.cast<double>().array() -
                m.cast<double>().array() * g.cast<double>().array() * inv.array())
                   .cast<float>();
  } else {
    bn_scale = Eigen::VectorXf::Ones(h);
    bn_shift = Eigen::VectorXf::Zero(h);
  }
  if (spec.prelu)
    alpha = VecMap<float>(params.data() + layout.params[layout.alpha].offset, h);
  else
    alpha = Eigen::VectorXf::Ones(h);  // slope 1: identity
  const Block& bo = layout.params[layout.out_w];
  out_w = RowMap<float>(params.data() + bo.offset, bo.rows(), bo.cols());
  out_b = VecMap<float>(params.data() + layout.params[layout.out_b].offset, spec.outputs);
  scratch_floats = plan_scratch(spec).total;
}

// ---------------------------------------------------------------------------------------------
// Network

Network::Network(const NetworkSpec& spec, std::uint64_t seed) : impl_(std::make_unique<Impl>()) {
  spec.validate();
  Impl& m = *impl_;
  m.spec = spec;
  m.hard_sigmoid = spec.recurrent_activation == "hard_sigmoid";
  m.layout = make_layout(spec);
  m.params.assign(m.layout.param_size, 0.0f);
  m.buffers.assign(m.layout.buffer_size, 0.0f);
  std::mt19937_64 rng(seed);
  // Uniform in [-k, k] from 53 random bits (the same on every platform, unlike
  // std::uniform_real_distribution).
  auto uniform = [&rng](double k) {
    const double u = static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
    return static_cast<float>((2.0 * u - 1.0) * k);
  };
  auto fill = [&](int block, double k) {
    const Block& b = m.layout.params[block];
    for (std::size_t i = 0; i < b.size; ++i) m.params[b.offset + i] = uniform(k);
  };
  const bool lstm = spec.arch == Arch::kLstm;
  for (std::size_t l = 0; l < spec.hidden.size(); ++l) {
    const int h = spec.hidden[l];
    if (lstm) {
      const double k = 1.0 / std::sqrt(static_cast<double>(h));
      fill(m.layout.w_ih[l], k);
      fill(m.layout.w_hh[l], k);
      const Block& b = m.layout.params[m.layout.bias[l]];
      for (std::size_t i = 0; i < b.size; ++i)
        m.params[b.offset + i] = uniform(k) + uniform(k);  // bias_ih + bias_hh
    } else {
      const double k = 1.0 / std::sqrt(static_cast<double>(layer_input(spec, l)));
      fill(m.layout.w_ih[l], k);
      fill(m.layout.bias[l], k);
    }
  }
  const int h = spec.hidden.back();
  if (spec.batchnorm) {
    const Block& w = m.layout.params[m.layout.bn_w];
    std::fill_n(m.params.begin() + static_cast<std::ptrdiff_t>(w.offset), w.size, 1.0f);
    const Block& v = m.layout.buffers[m.layout.bn_var];
    std::fill_n(m.buffers.begin() + static_cast<std::ptrdiff_t>(v.offset), v.size, 1.0f);
  }
  if (spec.prelu) {
    const Block& a = m.layout.params[m.layout.alpha];
    std::fill_n(m.params.begin() + static_cast<std::ptrdiff_t>(a.offset), a.size, 0.25f);
  }
  const double k = 1.0 / std::sqrt(static_cast<double>(h));
  fill(m.layout.out_w, k);
  fill(m.layout.out_b, k);
  m.refresh();
}

Network::Network(const Network& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
Network& Network::operator=(const Network& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
Network::Network(Network&& other) noexcept = default;
Network& Network::operator=(Network&& other) noexcept = default;
Network::~Network() = default;

const NetworkSpec& Network::spec() const noexcept { return impl_->spec; }

std::size_t Network::parameter_count() const noexcept { return impl_->layout.param_count; }

std::vector<Tensor> Network::parameters() const {
  const Impl& m = *impl_;
  std::vector<Tensor> out;
  auto emit = [&out](const Block& b, const AlignedVector<float>& flat) {
    Tensor t;
    t.name = b.name;
    t.shape = b.shape;
    t.values.assign(flat.begin() + static_cast<std::ptrdiff_t>(b.offset),
                    flat.begin() + static_cast<std::ptrdiff_t>(b.offset + b.size));
    out.push_back(std::move(t));
  };
  // Parameters in layout order, with the BN buffers right after bn.bias (PyTorch's order).
  for (std::size_t i = 0; i < m.layout.params.size(); ++i) {
    emit(m.layout.params[i], m.params);
    if (static_cast<int>(i) == m.layout.bn_b) {
      emit(m.layout.buffers[m.layout.bn_mean], m.buffers);
      emit(m.layout.buffers[m.layout.bn_var], m.buffers);
    }
  }
  return out;
}

void Network::set_parameters(const std::vector<Tensor>& tensors) {
  const Impl& m = *impl_;
  std::map<std::string, const Tensor*> by_name;
  for (const Tensor& t : tensors) {
    if (!by_name.emplace(t.name, &t).second) throw ModelError("", t.name, "tensor given twice");
  }
  AlignedVector<float> params(m.params.size(), 0.0f), buffers(m.buffers.size(), 0.0f);
  std::size_t used = 0;
  auto take = [&](const Block& b, AlignedVector<float>& flat, bool positive) {
    auto it = by_name.find(b.name);
    if (it == by_name.end()) throw ModelError("", b.name, "missing tensor");
    const Tensor& t = *it->second;
    if (t.shape != b.shape)
      throw ModelError("", b.name,
                       "shape " + shape_string(t.shape) + "; expected " + shape_string(b.shape));
    if (t.values.size() != b.size)
      throw ModelError("", b.name,
                       std::to_string(t.values.size()) + " values; shape " + shape_string(b.shape) +
                           " needs " + std::to_string(b.size));
    for (std::size_t i = 0; i < b.size; ++i) {
      const float v = t.values[i];
      if (!std::isfinite(v))
        throw ModelError("", b.name, "non-finite value at index " + std::to_string(i));
      if (positive && !(v >= 0.0f))
        throw ModelError(
            "", b.name,
            "negative variance " + std::to_string(v) + " at index " + std::to_string(i));
      flat[b.offset + i] = v;
    }
    ++used;
  };
  for (const Block& b : m.layout.params) take(b, params, false);
  for (std::size_t i = 0; i < m.layout.buffers.size(); ++i)
    take(m.layout.buffers[i], buffers, static_cast<int>(i) == m.layout.bn_var);
  if (used != tensors.size()) {
    for (const Tensor& t : tensors) {
      bool known = false;
      for (const Block& b : m.layout.params) known = known || b.name == t.name;
      for (const Block& b : m.layout.buffers) known = known || b.name == t.name;
      if (!known) throw ModelError("", t.name, "unknown tensor for this architecture");
    }
  }
  Impl next = m;
  next.params = std::move(params);
  next.buffers = std::move(buffers);
  next.refresh();
  *impl_ = std::move(next);
}

std::unique_ptr<Network::Workspace> Network::make_workspace() const {
  auto ws = std::make_unique<Workspace>();
  ws->scratch.assign(impl_->scratch_floats, 0.0f);
  return ws;
}

void Network::infer(const float* window, float* out, Workspace& ws) const noexcept {
  const Impl& m = *impl_;
  if (ws.scratch.size() < m.scratch_floats) {
    std::fill_n(out, m.spec.outputs, std::numeric_limits<float>::quiet_NaN());
    return;
  }
  const ScratchPlan plan = plan_scratch(m.spec);
  float* base = aligned_base(ws.scratch);
  infer_window(m, window, out, base + plan.proj, base + plan.h_a, base + plan.h_b, base + plan.cell,
               base + plan.head);
}

void Network::infer_batch(const float* windows, std::size_t count, float* out, int threads) const {
  const Impl& m = *impl_;
  const std::size_t stride_in = static_cast<std::size_t>(m.spec.lookback * m.spec.inputs);
  const std::size_t stride_out = static_cast<std::size_t>(m.spec.outputs);
  auto run = [&](std::size_t begin, std::size_t end) {
    auto ws = make_workspace();
    for (std::size_t i = begin; i < end; ++i)
      infer(windows + i * stride_in, out + i * stride_out, *ws);
  };
  const std::size_t nthreads = std::max<std::size_t>(
      1, std::min<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), count / 64 + 1));
  if (nthreads == 1) {
    run(0, count);
    return;
  }
  std::vector<std::thread> pool;
  const std::size_t chunk = (count + nthreads - 1) / nthreads;
  for (std::size_t k = 1; k < nthreads; ++k) {
    const std::size_t b = std::min(count, k * chunk), e = std::min(count, (k + 1) * chunk);
    pool.emplace_back(run, b, e);
  }
  run(0, std::min(count, chunk));
  for (auto& t : pool) t.join();
}

}  // namespace pamctl::nn
