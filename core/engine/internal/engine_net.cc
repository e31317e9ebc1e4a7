#include "core/engine/internal/engine_net.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <string>
#include <type_traits>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"

namespace scn::internal {
namespace {

constexpr int kPointChunk = 256;   // rows per point-MLP product (scratch stays in L2)
constexpr int kPanelsPerItem = 2;  // panels per parallel work item of the big products

template <typename Get>
PackedMatrix Pack(int k, int n, bool bf16, const Get& get) {
  PackedMatrix m;
  m.k = k;
  m.n = n;
  const int panels = m.panels();
  m.f32.Resize(static_cast<size_t>(panels) * k * kPanel);
  for (int p = 0; p < panels; ++p)
    for (int kk = 0; kk < k; ++kk)
      for (int l = 0; l < kPanel; ++l) {
        const int col = p * kPanel + l;
        m.f32[(static_cast<size_t>(p) * k + kk) * kPanel + l] = col < n ? get(kk, col) : 0.0f;
      }
  if (bf16) {
    m.bf16.Resize(m.f32.size());
    for (int p = 0; p < panels; ++p)
      for (int kk = 0; kk < k; ++kk)
        for (int l = 0; l < kPanel; ++l) {
          const float v = m.f32[(static_cast<size_t>(p) * k + kk) * kPanel + l];
          m.bf16[((static_cast<size_t>(p) * (k / 2) + kk / 2) * kPanel + l) * 2 + kk % 2] =
              FloatToBf16(v);
        }
  }
  return m;
}

absl::StatusOr<const NamedTensor*> Get(const ModelFile& file, const std::string& name,
                                       std::vector<int64_t> shape) {
  const NamedTensor* t = file.Find(name);
  if (t == nullptr) return absl::InvalidArgumentError(absl::StrCat("missing tensor '", name, "'"));
  if (t->shape != shape)
    return absl::InvalidArgumentError(absl::StrCat("tensor '", name, "' has the wrong shape"));
  return t;
}

// torch.nn.Linear(in, out): weight [out, in], bias [out].
absl::StatusOr<PackedLayer> PackLinear(const ModelFile& file, const std::string& prefix, int in,
                                       int out, bool bf16) {
  SCN_ASSIGN_OR_RETURN(const NamedTensor* w, Get(file, prefix + ".weight", {out, in}));
  SCN_ASSIGN_OR_RETURN(const NamedTensor* b, Get(file, prefix + ".bias", {out}));
  PackedLayer l;
  l.w = Pack(in, out, bf16, [&](int k, int n) { return w->data[static_cast<size_t>(n) * in + k]; });
  l.bias = b->data;
  return l;
}

// `bf16`: layers after the first also get bf16 weights when their input
// width is even (the first layer's inputs are coordinates, kept in float).
absl::StatusOr<std::vector<PackedLayer>> PackMlp(const ModelFile& file, const std::string& prefix,
                                                 int in, const std::vector<int>& widths,
                                                 bool bf16 = false) {
  std::vector<PackedLayer> layers;
  for (size_t i = 0; i < widths.size(); ++i) {
    SCN_ASSIGN_OR_RETURN(PackedLayer l, PackLinear(file, absl::StrCat(prefix, i), in, widths[i],
                                                   bf16 && i > 0 && in % 2 == 0));
    layers.push_back(std::move(l));
    in = widths[i];
  }
  return layers;
}

// 3x3x3, padding 1 convolution tables on a grid of dims d whose output rows
// are ordered by 2x2x2 pooling block: rows[r] = voxel, out[r] = pooled voxel,
// nbr[t * V + r] = input voxel of tap t (or -1).
void ConvTables(const std::array<int, 3>& d, std::vector<int32_t>* rows, std::vector<int32_t>* out,
                std::vector<int32_t>* nbr) {
  const int v = d[0] * d[1] * d[2];
  const std::array<int, 3> p{d[0] / 2, d[1] / 2, d[2] / 2};
  rows->clear();
  out->clear();
  for (int a = 0; a < p[0]; ++a)
    for (int b = 0; b < p[1]; ++b)
      for (int c = 0; c < p[2]; ++c)
        for (int da = 0; da < 2; ++da)
          for (int db = 0; db < 2; ++db)
            for (int dc = 0; dc < 2; ++dc) {
              rows->push_back(((2 * a + da) * d[1] + 2 * b + db) * d[2] + 2 * c + dc);
              out->push_back((a * p[1] + b) * p[2] + c);
            }
  nbr->assign(static_cast<size_t>(27) * v, -1);
  for (int r = 0; r < v; ++r) {
    const int x = (*rows)[r];
    const int i0 = x / (d[1] * d[2]), i1 = (x / d[2]) % d[1], i2 = x % d[2];
    for (int t = 0; t < 27; ++t) {
      const int j0 = i0 + t / 9 - 1, j1 = i1 + (t / 3) % 3 - 1, j2 = i2 + t % 3 - 1;
      if (j0 < 0 || j0 >= d[0] || j1 < 0 || j1 >= d[1] || j2 < 0 || j2 >= d[2]) continue;
      (*nbr)[static_cast<size_t>(t) * v + r] = (j0 * d[1] + j1) * d[2] + j2;
    }
  }
}

// Buffers that live across the parallel stages of one encode (owned by the
// calling thread; workers use their own Scratch).
struct EncodeBuffers {
  std::vector<float> grid, pooled1, pooled2, deconv, h1, h2, h3, x, y;
  std::vector<uint16_t> grid16, pooled16;
  std::vector<const float*> ptrs;
  std::vector<const uint16_t*> ptrs16;
  std::vector<std::array<int, 2>> items;
  std::vector<int32_t> zeros, out_row;
};
EncodeBuffers& ThreadEncodeBuffers() {
  thread_local EncodeBuffers b;
  return b;
}

template <typename T>
T* Grow(std::vector<T>& v, size_t n) {
  if (v.size() < n) v.resize(n);
  return v.data();
}

template <typename T>
GemmArgsT<T> Args(const PackedLayer& l, int m, const GemmSegment<T>* segs, int nseg) {
  GemmArgsT<T> a;
  a.m = m;
  a.segs = segs;
  a.nseg = nseg;
  if constexpr (std::is_same_v<T, float>) {
    a.b = l.w.f32.data();
  } else {
    a.b = l.w.bf16.data();
  }
  a.k_total = l.w.k;
  a.n = l.w.n;
  a.panel_begin = 0;
  a.panel_end = l.w.panels();
  a.bias = l.bias_or_null();
  return a;
}

void RunGemm(const KernelTable& k, const GemmArgs& a) { k.gemm(a); }
void RunGemm(const KernelTable& k, const GemmArgsBf16& a) { k.gemm_bf16(a); }

// Runs `a` over its panels in parallel items of kPanelsPerItem panels.
template <typename T>
void ParallelPanels(ThreadPool& pool, const KernelTable& k, const GemmArgsT<T>& a) {
  const int panels = a.panel_end - a.panel_begin;
  const int items = (panels + kPanelsPerItem - 1) / kPanelsPerItem;
  pool.ParallelFor(items, 1, [&](int64_t b, int64_t e) {
    Scratch& s = ThreadScratch();
    GemmArgsT<T> x = a;
    x.scratch = Grow(s.gemm, GemmScratchFloats(a.m));
    for (int64_t i = b; i < e; ++i) {
      x.panel_begin = a.panel_begin + static_cast<int>(i) * kPanelsPerItem;
      x.panel_end = std::min(a.panel_end, x.panel_begin + kPanelsPerItem);
      RunGemm(k, x);
    }
  });
}

// A 3x3x3 convolution + ReLU + 2x max pool as one product over the rows of
// `in` (v_in x c_in): tap t of output row r reads nbr[t * rows + r], rows
// whose input voxel is absent (or, with `occupied`, empty) are skipped.
template <typename T>
void RunConv(ThreadPool& pool, const KernelTable& k, const PackedLayer& conv, const T* in, int c_in,
             int rows, const int32_t* nbr, const int32_t* occupied_start, const int32_t* out_row,
             std::vector<const T*>* ptr_buf, float* out, int ldo) {
  ptr_buf->resize(static_cast<size_t>(27) * rows);
  const T** ptrs = ptr_buf->data();
  GemmSegment<T> segs[27];
  for (int t = 0; t < 27; ++t) {
    for (int r = 0; r < rows; ++r) {
      const int x = nbr[static_cast<size_t>(t) * rows + r];
      const bool present =
          x >= 0 && (occupied_start == nullptr || occupied_start[x + 1] > occupied_start[x]);
      ptrs[static_cast<size_t>(t) * rows + r] =
          present ? in + static_cast<size_t>(x) * c_in : nullptr;
    }
    segs[t].rows = ptrs + static_cast<size_t>(t) * rows;
    segs[t].k = c_in;
    segs[t].b_offset = t * c_in;
  }
  GemmArgsT<T> a = Args(conv, rows, segs, 27);
  a.relu = true;
  a.mode = EpilogueMode::kMax;
  a.out = out;
  a.ldo = ldo;
  a.out_row = out_row;
  ParallelPanels(pool, k, a);
}

// Distinct leading rows of ball c (all k without counts).
int Distinct(const int32_t* hits, size_t c, int k) {
  return hits == nullptr ? k : std::min(std::max(hits[c], 1), k);
}

}  // namespace

Scratch& ThreadScratch() {
  thread_local Scratch s;
  return s;
}

bool EngineNet::ClassifierAllowsBf16(const ModelConfig& c) {
  const int layers = static_cast<int>(c.classifier.size());
  bool ok = layers >= 2;
  for (int i = 0; i + 1 < layers; ++i) ok = ok && c.classifier[i] % 2 == 0;
  return ok;
}

absl::StatusOr<std::unique_ptr<EngineNet>> EngineNet::Create(const ModelConfig& c,
                                                             const ModelFile& file, bool bf16,
                                                             bool bf16_encoders) {
  std::unique_ptr<EngineNet> net(new EngineNet());
  net->config_ = c;
  net->kernels_ = &Kernels();
  SCN_ASSIGN_OR_RETURN(net->scene_mlp_,
                       PackMlp(file, "scene.mlp.", 3, c.scene_point_mlp, bf16_encoders));
  const int c0 = c.scene_point_mlp.back(), c1 = c.scene_conv1, c2 = c.scene_conv2;
  {
    SCN_ASSIGN_OR_RETURN(const NamedTensor* w, Get(file, "scene.conv1.weight", {c1, c0, 3, 3, 3}));
    SCN_ASSIGN_OR_RETURN(const NamedTensor* b, Get(file, "scene.conv1.bias", {c1}));
    net->conv1_.w = Pack(27 * c0, c1, bf16_encoders && c0 % 2 == 0, [&](int k, int o) {
      return w->data[(static_cast<size_t>(o) * c0 + k % c0) * 27 + k / c0];
    });
    net->conv1_.bias = b->data;
  }
  {
    SCN_ASSIGN_OR_RETURN(const NamedTensor* w, Get(file, "scene.conv2.weight", {c2, c1, 3, 3, 3}));
    SCN_ASSIGN_OR_RETURN(const NamedTensor* b, Get(file, "scene.conv2.bias", {c2}));
    net->conv2_.w = Pack(27 * c1, c2, bf16_encoders && c1 % 2 == 0, [&](int k, int o) {
      return w->data[(static_cast<size_t>(o) * c1 + k % c1) * 27 + k / c1];
    });
    net->conv2_.bias = b->data;
  }
  {
    // ConvTranspose3d weight [in, out, 2, 2, 2]; B row r * c2 + c is (in c, offset r).
    SCN_ASSIGN_OR_RETURN(const NamedTensor* w, Get(file, "scene.deconv.weight", {c2, c1, 2, 2, 2}));
    SCN_ASSIGN_OR_RETURN(const NamedTensor* b, Get(file, "scene.deconv.bias", {c1}));
    net->deconv_.w = Pack(8 * c2, c1, false, [&](int k, int o) {
      return w->data[(static_cast<size_t>(k % c2) * c1 + o) * 8 + k / c2];
    });
    net->deconv_.bias = b->data;
  }
  SCN_ASSIGN_OR_RETURN(net->sa1_, PackMlp(file, "object.sa1.mlp.", 3, c.sa1.mlp, bf16_encoders));
  SCN_ASSIGN_OR_RETURN(net->sa2_, PackMlp(file, "object.sa2.mlp.", c.sa1.mlp.back() + 3,
                                          c.sa2.mlp, bf16_encoders));
  SCN_ASSIGN_OR_RETURN(net->sa3_,
                       PackMlp(file, "object.sa3.mlp.", c.sa2.mlp.back() + 3, c.sa3_mlp));
  SCN_ASSIGN_OR_RETURN(net->fc_, PackMlp(file, "object.fc.", c.sa3_mlp.back(), c.object_fc));

  // Classifier: fc.0 split into object, voxel and pose columns.
  ClassifierWeights& cls = net->cls_;
  const int wo = c.ObjectFeatureWidth(), wv = c.SceneFeatureWidth(), in = c.ClassifierInputWidth();
  const int h1 = c.classifier[0];
  cls.h1 = h1;
  {
    SCN_ASSIGN_OR_RETURN(const NamedTensor* w, Get(file, "classifier.fc.0.weight", {h1, in}));
    SCN_ASSIGN_OR_RETURN(const NamedTensor* b, Get(file, "classifier.fc.0.bias", {h1}));
    const auto at = [&](int n, int k) { return w->data[static_cast<size_t>(n) * in + k]; };
    cls.w_obj = Pack(wo, h1, false, [&](int k, int n) { return at(n, k); });
    cls.w_vox = Pack(wv, h1, false, [&](int k, int n) { return at(n, wo + k); });
    cls.w_pose.resize(static_cast<size_t>(9) * h1);
    for (int j = 0; j < 9; ++j)
      for (int n = 0; n < h1; ++n) cls.w_pose[static_cast<size_t>(j) * h1 + n] = at(n, wo + wv + j);
    cls.b1 = b->data;
  }
  const int layers = static_cast<int>(c.classifier.size());
  if (bf16 && !ClassifierAllowsBf16(c))
    return absl::InvalidArgumentError(
        "bf16 needs at least two hidden classifier layers of even width");
  for (int i = 1; i < layers; ++i) {
    SCN_ASSIGN_OR_RETURN(PackedLayer l, PackLinear(file, absl::StrCat("classifier.fc.", i),
                                                   c.classifier[i - 1], c.classifier[i], bf16));
    cls.hidden.push_back(std::move(l));
  }
  {
    const int last = c.classifier.back();
    const std::string name = absl::StrCat("classifier.fc.", layers);
    SCN_ASSIGN_OR_RETURN(const NamedTensor* w, Get(file, name + ".weight", {1, last}));
    SCN_ASSIGN_OR_RETURN(const NamedTensor* b, Get(file, name + ".bias", {1}));
    cls.w_out = w->data;
    cls.b_out = b->data[0];
  }
  net->has_bf16_ = bf16;

  const auto fine = c.GridDims(), coarse = c.CoarseGridDims();
  ConvTables(fine, &net->conv1_rows_, &net->conv1_out_, &net->conv1_nbr_);
  ConvTables(coarse, &net->conv2_rows_, &net->conv2_out_, &net->conv2_nbr_);
  const std::array<int, 3> p2{coarse[0] / 2, coarse[1] / 2, coarse[2] / 2};
  const int v2 = p2[0] * p2[1] * p2[2];
  net->deconv_child_.assign(static_cast<size_t>(8) * v2, 0);
  for (int i = 0; i < v2; ++i) {
    const int i0 = i / (p2[1] * p2[2]), i1 = (i / p2[2]) % p2[1], i2 = i % p2[2];
    for (int r = 0; r < 8; ++r) {
      const int j0 = 2 * i0 + r / 4, j1 = 2 * i1 + (r / 2) % 2, j2 = 2 * i2 + r % 2;
      net->deconv_child_[static_cast<size_t>(r) * v2 + i] = (j0 * coarse[1] + j1) * coarse[2] + j2;
    }
  }
  return net;
}

void EngineNet::RunPointMlp(const std::vector<PackedLayer>& layers, int m,
                            const GemmSegment<float>* segs0, int nseg0, float* out, int64_t ldo,
                            const int32_t* out_row, Scratch& s) const {
  const GemmSegment<float>* segs = segs0;
  int nseg = nseg0;
  GemmSegment<float> seg;
  std::vector<float>* bufs[2] = {&s.a, &s.b};
  for (size_t l = 0; l < layers.size(); ++l) {
    const bool last = l + 1 == layers.size();
    // Layers packed in bf16 (bf16_encoders, layers after the first) take
    // the previous layer's float output rounded to bf16.
    const bool bf16 = l > 0 && layers[l].w.bf16.size() > 0;
    GemmArgs a = Args(layers[l], m, segs, nseg);
    GemmArgsBf16 a16;
    GemmSegment<uint16_t> seg16;
    if (bf16) {
      uint16_t* in16 = Grow(s.a16, static_cast<size_t>(m) * seg.k);
      kernels_->to_bf16(seg.base, static_cast<int64_t>(m) * seg.k, in16);
      seg16.base = in16;
      seg16.stride = seg.k;
      seg16.k = seg.k;
      a16 = Args(layers[l], m, &seg16, 1);
    }
    auto finish = [&](auto& x) {
      x.relu = true;
      x.scratch = Grow(s.gemm, GemmScratchFloats(m));
      float* dst = nullptr;
      if (last) {
        x.mode = EpilogueMode::kMax;
        x.out = out;
        x.ldo = ldo;
        x.out_row = out_row;
      } else {
        dst = Grow(*bufs[l % 2], static_cast<size_t>(m) * layers[l].w.n);
        x.mode = EpilogueMode::kStore;
        x.out = dst;
        x.ldo = layers[l].w.n;
      }
      RunGemm(*kernels_, x);
      return dst;
    };
    float* dst = bf16 ? finish(a16) : finish(a);
    if (!last) {
      seg = GemmSegment<float>();
      seg.base = dst;
      seg.stride = layers[l].w.n;
      seg.k = layers[l].w.n;
      segs = &seg;
      nseg = 1;
    }
  }
}

void EngineNet::EncodeScene(const SortedScene& scene, ThreadPool& pool, float* vox_term) const {
  const KernelTable& k = *kernels_;
  EncodeBuffers& eb = ThreadEncodeBuffers();
  const int v = config_.NumFineVoxels(), vc = config_.NumCoarseVoxels();
  const int c0 = scene_mlp_.back().w.n, c1 = config_.scene_conv1, c2 = config_.scene_conv2;
  const auto coarse = config_.CoarseGridDims();
  const int v2 = (coarse[0] / 2) * (coarse[1] / 2) * (coarse[2] / 2);

  // 1. Point MLP, max-pooled per fine voxel (empty voxels stay 0). Work items
  // are runs of whole voxels, so no two threads write one grid row.
  float* grid = Grow(eb.grid, static_cast<size_t>(v) * c0);
  std::fill(grid, grid + static_cast<size_t>(v) * c0, 0.0f);
  eb.items.clear();
  for (int b = 0; b < v;) {
    int e = b + 1;
    while (e < v && scene.start[e] - scene.start[b] < kPointChunk) ++e;
    if (scene.start[e] > scene.start[b]) eb.items.push_back({b, e});
    b = e;
  }
  pool.ParallelFor(static_cast<int64_t>(eb.items.size()), 1, [&](int64_t ib, int64_t ie) {
    Scratch& s = ThreadScratch();
    for (int64_t it = ib; it < ie; ++it) {
      const int r0 = scene.start[eb.items[it][0]], r1 = scene.start[eb.items[it][1]];
      for (int r = r0; r < r1; r += kPointChunk) {
        const int m = std::min(kPointChunk, r1 - r);
        GemmSegment<float> seg;
        seg.base = scene.rel.data() + static_cast<size_t>(r) * 3;
        seg.stride = 3;
        seg.k = 3;
        RunPointMlp(scene_mlp_, m, &seg, 1, grid, c0, scene.voxel.data() + r, s);
      }
    }
  });

  // 2. conv1 (3x3x3, pad 1) + ReLU + 2x max pool, over occupied input voxels.
  float* pooled1 = Grow(eb.pooled1, static_cast<size_t>(vc) * c1);
  std::fill(pooled1, pooled1 + static_cast<size_t>(vc) * c1, 0.0f);
  // Convolutions packed in bf16 (bf16_encoders) take their input rounded.
  if (conv1_.w.bf16.size() > 0) {
    uint16_t* g16 = Grow(eb.grid16, static_cast<size_t>(v) * c0);
    k.to_bf16(grid, static_cast<int64_t>(v) * c0, g16);
    RunConv<uint16_t>(pool, k, conv1_, g16, c0, v, conv1_nbr_.data(), scene.start.data(),
                      conv1_out_.data(), &eb.ptrs16, pooled1, c1);
  } else {
    RunConv<float>(pool, k, conv1_, grid, c0, v, conv1_nbr_.data(), scene.start.data(),
                   conv1_out_.data(), &eb.ptrs, pooled1, c1);
  }

  // 3. conv2 + ReLU + 2x max pool on the coarse grid.
  float* pooled2 = Grow(eb.pooled2, static_cast<size_t>(v2) * c2);
  std::fill(pooled2, pooled2 + static_cast<size_t>(v2) * c2, 0.0f);
  if (conv2_.w.bf16.size() > 0) {
    uint16_t* p16 = Grow(eb.pooled16, static_cast<size_t>(vc) * c1);
    k.to_bf16(pooled1, static_cast<int64_t>(vc) * c1, p16);
    RunConv<uint16_t>(pool, k, conv2_, p16, c1, vc, conv2_nbr_.data(), nullptr, conv2_out_.data(),
                      &eb.ptrs16, pooled2, c2);
  } else {
    RunConv<float>(pool, k, conv2_, pooled1, c1, vc, conv2_nbr_.data(), nullptr, conv2_out_.data(),
                   &eb.ptrs, pooled2, c2);
  }

  // 4. Transposed conv (k2, s2): one product per output offset r.
  float* dec = Grow(eb.deconv, static_cast<size_t>(vc) * c1);
  {
    GemmSegment<float> dsegs[8];
    for (int r = 0; r < 8; ++r) {
      dsegs[r].base = pooled2;
      dsegs[r].stride = c2;
      dsegs[r].k = c2;
      dsegs[r].b_offset = r * c2;
    }
    const int panels = deconv_.w.panels();
    const int per_r = (panels + kPanelsPerItem - 1) / kPanelsPerItem;
    pool.ParallelFor(8 * per_r, 1, [&](int64_t ib, int64_t ie) {
      Scratch& s = ThreadScratch();
      for (int64_t it = ib; it < ie; ++it) {
        const int r = static_cast<int>(it / per_r), q = static_cast<int>(it % per_r);
        GemmArgs a = Args(deconv_, v2, &dsegs[r], 1);
        a.mode = EpilogueMode::kStore;
        a.out = dec;
        a.ldo = c1;
        a.out_row = deconv_child_.data() + static_cast<size_t>(r) * v2;
        a.panel_begin = q * kPanelsPerItem;
        a.panel_end = std::min(panels, a.panel_begin + kPanelsPerItem);
        a.scratch = Grow(s.gemm, GemmScratchFloats(v2));
        k.gemm(a);
      }
    });
  }

  // 5. Voxel terms W_vox [A, B] per coarse voxel (no bias: it is in the object term).
  {
    GemmSegment<float> vsegs[2];
    vsegs[0].base = pooled1;
    vsegs[0].stride = c1;
    vsegs[0].k = c1;
    vsegs[0].b_offset = 0;
    vsegs[1].base = dec;
    vsegs[1].stride = c1;
    vsegs[1].k = c1;
    vsegs[1].b_offset = c1;
    GemmArgs a;
    a.m = vc;
    a.segs = vsegs;
    a.nseg = 2;
    a.b = cls_.w_vox.f32.data();
    a.k_total = cls_.w_vox.k;
    a.n = cls_.w_vox.n;
    a.panel_begin = 0;
    a.panel_end = cls_.w_vox.panels();
    a.mode = EpilogueMode::kStore;
    a.out = vox_term;
    a.ldo = cls_.h1;
    ParallelPanels(pool, k, a);
  }
}

void EngineNet::EncodeObject(const ObjectInput& in, ThreadPool& pool, float* obj_term) const {
  const KernelTable& k = *kernels_;
  EncodeBuffers& eb = ThreadEncodeBuffers();
  const int s1 = config_.sa1.centroids, k1 = config_.sa1.neighbours;
  const int s2 = config_.sa2.centroids, k2 = config_.sa2.neighbours;
  const int w1 = sa1_.back().w.n, w2 = sa2_.back().w.n, w3 = sa3_.back().w.n;

  // A ball's rows past its distinct hits repeat its first neighbour, and the
  // max over neighbours does not change when a row is dropped that equals
  // another, so only the distinct rows go through the MLPs: for partial
  // views about half of the SA2 rows and more of SA1's. The rows are packed
  // back to back; a work item is a run of whole balls (no two threads max
  // into one output row) of at most kPointChunk rows.
  // Without hit counts (an input made by hand) every row counts.
  const int32_t* hits1 = in.n1.size() == static_cast<size_t>(s1) ? in.n1.data() : nullptr;
  const int32_t* hits2 = in.n2.size() == static_cast<size_t>(s2) ? in.n2.data() : nullptr;
  auto pack = [&](int balls, int k, const int32_t* hits, std::vector<int32_t>* out_row) {
    out_row->clear();
    eb.items.clear();
    int item_begin = 0;
    for (int c = 0; c < balls; ++c) {
      const int h = Distinct(hits, c, k);
      const int rows = static_cast<int>(out_row->size());
      if (rows > item_begin && rows + h - item_begin > kPointChunk) {
        eb.items.push_back({item_begin, rows});
        item_begin = rows;
      }
      out_row->insert(out_row->end(), h, c);
    }
    if (static_cast<int>(out_row->size()) > item_begin)
      eb.items.push_back({item_begin, static_cast<int>(out_row->size())});
  };

  // SA1: MLP over each centroid's neighbours, max over them.
  float* h1 = Grow(eb.h1, static_cast<size_t>(s1) * w1);
  std::fill(h1, h1 + static_cast<size_t>(s1) * w1, 0.0f);
  pack(s1, k1, hits1, &eb.out_row);
  {
    const size_t rows = eb.out_row.size();
    float* g = Grow(eb.x, 3 * rows);
    for (size_t r = 0, c = 0; r < rows; ++c) {
      const size_t h = Distinct(hits1, c, k1);
      std::copy_n(in.g1.data() + c * k1 * 3, 3 * h, g + 3 * r);
      r += h;
    }
    pool.ParallelFor(static_cast<int64_t>(eb.items.size()), 1, [&](int64_t ib, int64_t ie) {
      Scratch& s = ThreadScratch();
      for (int64_t it = ib; it < ie; ++it) {
        const int r0 = eb.items[it][0], r1 = eb.items[it][1];
        GemmSegment<float> seg;
        seg.base = g + static_cast<size_t>(r0) * 3;
        seg.stride = 3;
        seg.k = 3;
        RunPointMlp(sa1_, r1 - r0, &seg, 1, h1, w1, eb.out_row.data() + r0, s);
      }
    });
  }

  // SA2: [relative xyz, SA1 features of the neighbour] -> MLP -> max.
  float* h2 = Grow(eb.h2, static_cast<size_t>(s2) * w2);
  std::fill(h2, h2 + static_cast<size_t>(s2) * w2, 0.0f);
  pack(s2, k2, hits2, &eb.out_row);
  {
    const size_t rows = eb.out_row.size();
    float* g = Grow(eb.x, 3 * rows);
    const float** nb = Grow(eb.ptrs, rows);
    for (size_t r = 0, c = 0; r < rows; ++c) {
      const size_t h = Distinct(hits2, c, k2);
      std::copy_n(in.g2.data() + c * k2 * 3, 3 * h, g + 3 * r);
      for (size_t j = 0; j < h; ++j) nb[r + j] = h1 + static_cast<size_t>(in.idx2[c * k2 + j]) * w1;
      r += h;
    }
    pool.ParallelFor(static_cast<int64_t>(eb.items.size()), 1, [&](int64_t ib, int64_t ie) {
      Scratch& s = ThreadScratch();
      for (int64_t it = ib; it < ie; ++it) {
        const int r0 = eb.items[it][0], r1 = eb.items[it][1];
        GemmSegment<float> segs[2];
        segs[0].base = g + static_cast<size_t>(r0) * 3;
        segs[0].stride = 3;
        segs[0].k = 3;
        segs[1].rows = nb + r0;
        segs[1].k = w1;
        segs[1].b_offset = 3;
        RunPointMlp(sa2_, r1 - r0, segs, 2, h2, w2, eb.out_row.data() + r0, s);
      }
    });
  }

  // SA3 (group all): [centroid xyz, features] -> MLP -> max over centroids.
  Scratch& s = ThreadScratch();
  float* h3 = Grow(eb.h3, static_cast<size_t>(w3));
  std::fill(h3, h3 + w3, 0.0f);
  {
    int32_t* zeros = Grow(eb.zeros, static_cast<size_t>(s2));
    std::fill(zeros, zeros + s2, 0);
    GemmSegment<float> segs[2];
    segs[0].base = in.c2.data();
    segs[0].stride = 3;
    segs[0].k = 3;
    segs[1].base = h2;
    segs[1].stride = w2;
    segs[1].k = w2;
    segs[1].b_offset = 3;
    RunPointMlp(sa3_, s2, segs, 2, h3, w3, zeros, s);
  }

  // FC layers on the one row, then the object term W_obj f + b1.
  const float* x = h3;
  std::vector<float>* bufs[2] = {&eb.x, &eb.y};
  for (size_t l = 0; l < fc_.size(); ++l) {
    GemmSegment<float> seg;
    seg.base = x;
    seg.stride = 0;
    seg.k = fc_[l].w.k;
    float* y = Grow(*bufs[l % 2], static_cast<size_t>(fc_[l].w.n));
    GemmArgs a = Args(fc_[l], 1, &seg, 1);
    a.relu = true;
    a.mode = EpilogueMode::kStore;
    a.out = y;
    a.ldo = fc_[l].w.n;
    a.scratch = Grow(s.gemm, GemmScratchFloats(1));
    k.gemm(a);
    x = y;
  }
  GemmSegment<float> seg;
  seg.base = x;
  seg.k = cls_.w_obj.k;
  GemmArgs a;
  a.m = 1;
  a.segs = &seg;
  a.nseg = 1;
  a.b = cls_.w_obj.f32.data();
  a.k_total = cls_.w_obj.k;
  a.n = cls_.w_obj.n;
  a.panel_begin = 0;
  a.panel_end = cls_.w_obj.panels();
  a.bias = cls_.b1.data();
  a.mode = EpilogueMode::kStore;
  a.out = obj_term;
  a.ldo = cls_.h1;
  a.scratch = Grow(s.gemm, GemmScratchFloats(1));
  k.gemm(a);
}

void EngineNet::ScoreBlock(int p, const float* features, const int32_t* voxel,
                           const float* obj_term, const float* vox_term, bool bf16, Scratch& s,
                           float* logits) const {
  const KernelTable& k = *kernels_;
  const int h1 = cls_.h1;
  bf16 = bf16 && has_bf16_ && !cls_.hidden.empty();
  FirstLayerArgs f;
  f.p = p;
  f.h = h1;
  f.features = features;
  f.voxel = voxel;
  f.obj_term = obj_term;
  f.vox_term = vox_term;
  f.w_pose = cls_.w_pose.data();
  for (int i = 0; i < p; ++i) logits[i] = cls_.b_out;
  if (bf16) {
    f.out_bf16 = Grow(s.a16, static_cast<size_t>(p) * h1);
    f.ldo_bf16 = h1;
    k.first_layer_bf16(f);
  } else {
    f.out = Grow(s.a, static_cast<size_t>(p) * h1);
    f.ldo = h1;
    k.first_layer(f);
  }
  if (cls_.hidden.empty()) {
    for (int i = 0; i < p; ++i) {
      float acc = 0.0f;
      for (int c = 0; c < h1; ++c) acc += s.a[static_cast<size_t>(i) * h1 + c] * cls_.w_out[c];
      logits[i] += acc;
    }
    return;
  }
  const float* in = f.out;
  const uint16_t* in16 = f.out_bf16;
  int width = h1;
  for (size_t l = 0; l < cls_.hidden.size(); ++l) {
    const PackedLayer& layer = cls_.hidden[l];
    const bool last = l + 1 == cls_.hidden.size();
    float* dst = nullptr;
    auto setup = [&](auto& a) {
      a.m = p;
      a.nseg = 1;
      a.k_total = layer.w.k;
      a.n = layer.w.n;
      a.panel_begin = 0;
      a.panel_end = layer.w.panels();
      a.bias = layer.bias_or_null();
      a.relu = true;
      a.scratch = Grow(s.gemm, GemmScratchFloats(p));
      if (last) {
        a.mode = EpilogueMode::kDot;
        a.dot = cls_.w_out.data();
        a.out = logits;
        a.ldo = 0;
      } else {
        dst = Grow(l % 2 == 0 ? s.b : s.c, static_cast<size_t>(p) * layer.w.n);
        a.mode = EpilogueMode::kStore;
        a.out = dst;
        a.ldo = layer.w.n;
      }
    };
    if (bf16) {
      GemmSegment<uint16_t> seg;
      seg.base = in16;
      seg.stride = width;
      seg.k = width;
      GemmArgsBf16 a;
      setup(a);
      a.segs = &seg;
      a.b = layer.w.bf16.data();
      k.gemm_bf16(a);
      if (!last) {
        uint16_t* d16 = Grow(l % 2 == 0 ? s.b16 : s.a16, static_cast<size_t>(p) * layer.w.n);
        for (size_t i = 0; i < static_cast<size_t>(p) * layer.w.n; ++i)
          d16[i] = FloatToBf16(dst[i]);
        in16 = d16;
      }
    } else {
      GemmSegment<float> seg;
      seg.base = in;
      seg.stride = width;
      seg.k = width;
      GemmArgs a;
      setup(a);
      a.segs = &seg;
      a.b = layer.w.f32.data();
      k.gemm(a);
      in = dst;
    }
    width = layer.w.n;
  }
}

}  // namespace scn::internal
