#include "core/baselines/marching_cubes.h"

#include <array>
#include <cstdint>
#include <vector>

#include "core/common/status.h"

namespace scn::baselines {
namespace {

// Cube corner c sits at (c & 1, (c >> 1) & 1, (c >> 2) & 1).
Vec3 CornerPos(int c) { return Vec3(c & 1, (c >> 1) & 1, (c >> 2) & 1); }

// The 12 edges, axis-major: edge 4 a + m runs along axis a from corner
// kEdge[e][0] (bit a clear) to kEdge[e][1] (bit a set).
struct CubeTopology {
  int edge_corner[12][2];
  int edge_axis[12];
  int edge_faces[12];     // bit f set when edge lies on face f
  int face_corner[6][4];  // cyclic corner order around face f = 2 a + side
  Vec3 face_normal[6];
  // Edge joining cyclic corners q and q+1 of face f.
  int face_edge[6][4];
};

int EdgeBetween(const CubeTopology& t, int c0, int c1) {
  for (int e = 0; e < 12; ++e)
    if ((t.edge_corner[e][0] == c0 && t.edge_corner[e][1] == c1) ||
        (t.edge_corner[e][0] == c1 && t.edge_corner[e][1] == c0))
      return e;
  SCN_CHECK(false);
  return -1;
}

CubeTopology MakeTopology() {
  CubeTopology t{};
  for (int a = 0; a < 3; ++a) {
    int m = 0;
    for (int c = 0; c < 8; ++c) {
      if (c & (1 << a)) continue;
      const int e = 4 * a + m++;
      t.edge_corner[e][0] = c;
      t.edge_corner[e][1] = c | (1 << a);
      t.edge_axis[e] = a;
    }
  }
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      const int f = 2 * a + side;
      const int uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      for (int q = 0; q < 4; ++q)
        t.face_corner[f][q] = (side << a) | (uv[q][0] << b) | (uv[q][1] << c);
      t.face_normal[f] = Vec3::Zero();
      t.face_normal[f][a] = side ? 1.0 : -1.0;
    }
  }
  for (int f = 0; f < 6; ++f)
    for (int q = 0; q < 4; ++q) {
      const int e = EdgeBetween(t, t.face_corner[f][q], t.face_corner[f][(q + 1) % 4]);
      t.face_edge[f][q] = e;
      t.edge_faces[e] |= 1 << f;
    }
  return t;
}

// Triangles of one case. A vertex v < 12 is the point on cube edge v;
// v >= 12 is the centre of loop centres[v - 12] (the mean of its points).
struct CaseTriangles {
  std::vector<std::array<int8_t, 3>> triangles;
  std::vector<std::vector<int8_t>> centres;
};

CaseTriangles DeriveCase(const CubeTopology& t, int mask) {
  auto inside = [mask](int c) { return (mask >> c) & 1; };
  // Directed segments on the faces: next[e] is where the surface boundary
  // goes after crossing edge e.
  int next[12], incoming[12];
  for (int e = 0; e < 12; ++e) next[e] = incoming[e] = -1;
  auto add_segment = [&](int f, int e0, int e1, const Vec3& g) {
    // g: in-face direction from the inside corners to the outside ones.
    // Directed along g x n, the inside-to-outside normal of the surface
    // turns counter-clockwise (derivation in docs/baselines.md).
    const Vec3 p0 = 0.5 * (CornerPos(t.edge_corner[e0][0]) + CornerPos(t.edge_corner[e0][1]));
    const Vec3 p1 = 0.5 * (CornerPos(t.edge_corner[e1][0]) + CornerPos(t.edge_corner[e1][1]));
    if ((p1 - p0).dot(g.cross(t.face_normal[f])) < 0) std::swap(e0, e1);
    SCN_CHECK(next[e0] == -1 && incoming[e1] == -1);
    next[e0] = e1;
    incoming[e1] = e0;
  };
  for (int f = 0; f < 6; ++f) {
    const int* fc = t.face_corner[f];
    int crossed[4], nc = 0;
    for (int q = 0; q < 4; ++q)
      if (inside(fc[q]) != inside(fc[(q + 1) % 4])) crossed[nc++] = q;
    if (nc == 2) {
      Vec3 in_sum = Vec3::Zero(), out_sum = Vec3::Zero();
      int n_in = 0;
      for (int q = 0; q < 4; ++q) {
        if (inside(fc[q])) {
          in_sum += CornerPos(fc[q]);
          ++n_in;
        } else {
          out_sum += CornerPos(fc[q]);
        }
      }
      const Vec3 g = out_sum / (4 - n_in) - in_sum / n_in;
      add_segment(f, t.face_edge[f][crossed[0]], t.face_edge[f][crossed[1]], g);
    } else if (nc == 4) {
      // Ambiguous face: cut off each inside corner on its own.
      Vec3 centre = Vec3::Zero();
      for (int q = 0; q < 4; ++q) centre += 0.25 * CornerPos(fc[q]);
      for (int q = 0; q < 4; ++q) {
        if (!inside(fc[q])) continue;
        add_segment(f, t.face_edge[f][(q + 3) % 4], t.face_edge[f][q], centre - CornerPos(fc[q]));
      }
    }
  }
  CaseTriangles out;
  bool used[12] = {};
  for (int start = 0; start < 12; ++start) {
    if (next[start] < 0 || used[start]) continue;
    std::vector<int8_t> loop;
    for (int e = start; !used[e]; e = next[e]) {
      SCN_CHECK(next[e] >= 0);
      used[e] = true;
      loop.push_back(static_cast<int8_t>(e));
    }
    const int n = static_cast<int>(loop.size());
    SCN_CHECK(n >= 3);
    // Fan from an apex none of whose diagonals joins two edges of one cube
    // face: such a diagonal could also appear in the neighbouring cube and
    // make the mesh non-manifold.
    int apex = -1;
    for (int a = 0; a < n && apex < 0; ++a) {
      bool ok = true;
      for (int m = 2; m <= n - 2 && ok; ++m)
        ok = (t.edge_faces[loop[a]] & t.edge_faces[loop[(a + m) % n]]) == 0;
      if (ok) apex = a;
    }
    if (apex >= 0) {
      for (int m = 1; m + 1 < n; ++m)
        out.triangles.push_back({loop[apex], loop[(apex + m) % n], loop[(apex + m + 1) % n]});
    } else {
      const int8_t c = static_cast<int8_t>(12 + out.centres.size());
      out.centres.push_back(loop);
      for (int m = 0; m < n; ++m) out.triangles.push_back({c, loop[m], loop[(m + 1) % n]});
    }
  }
  for (int e = 0; e < 12; ++e) SCN_CHECK((next[e] >= 0) == (incoming[e] >= 0));
  SCN_CHECK(out.centres.size() <= 4);  // at most 4 loops in a cube
  return out;
}

struct Tables {
  CubeTopology topology;
  std::array<CaseTriangles, 256> cases;
};

const Tables& GetTables() {
  static const Tables* tables = [] {
    auto* t = new Tables();
    t->topology = MakeTopology();
    for (int mask = 0; mask < 256; ++mask) t->cases[mask] = DeriveCase(t->topology, mask);
    return t;
  }();
  return *tables;
}

// Derived at static-initialisation time (and on first use before that).
[[maybe_unused]] const Tables& kTablesAtInit = GetTables();

}  // namespace

TriangleMesh MarchingCubes(const ScalarGrid& grid, float iso) {
  TriangleMesh mesh;
  const int nx = grid.dims.x(), ny = grid.dims.y(), nz = grid.dims.z();
  if (nx < 2 || ny < 2 || nz < 2 || grid.values.size() != static_cast<size_t>(grid.num_nodes()))
    return mesh;
  const Tables& tables = GetTables();
  const CubeTopology& topo = tables.topology;
  std::vector<double> vertices;  // x y z, grid frame
  std::vector<int32_t> faces;
  // Vertex ids of crossed grid edges: x- and y-edges of two node layers
  // (by parity of k) and the z-edges between them.
  const size_t layer = static_cast<size_t>(nx) * ny;
  std::vector<int32_t> xe[2] = {std::vector<int32_t>(layer, -1), std::vector<int32_t>(layer, -1)};
  std::vector<int32_t> ye[2] = {std::vector<int32_t>(layer, -1), std::vector<int32_t>(layer, -1)};
  std::vector<int32_t> ze(layer, -1);
  const float* v = grid.values.data();

  for (int k = 0; k + 1 < nz; ++k) {
    std::fill(xe[(k + 1) & 1].begin(), xe[(k + 1) & 1].end(), -1);
    std::fill(ye[(k + 1) & 1].begin(), ye[(k + 1) & 1].end(), -1);
    std::fill(ze.begin(), ze.end(), -1);
    for (int j = 0; j + 1 < ny; ++j) {
      for (int i = 0; i + 1 < nx; ++i) {
        float cv[8];
        int mask = 0;
        for (int c = 0; c < 8; ++c) {
          cv[c] = v[grid.Index(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))];
          if (cv[c] < iso) mask |= 1 << c;
        }
        if (mask == 0 || mask == 255) continue;
        const CaseTriangles& cs = tables.cases[mask];
        int32_t ids[12];
        for (int e = 0; e < 12; ++e) ids[e] = -1;
        auto edge_vertex = [&](int e) -> int32_t {
          if (ids[e] >= 0) return ids[e];
          const int c0 = topo.edge_corner[e][0], c1 = topo.edge_corner[e][1];
          const int a = topo.edge_axis[e];
          const int ni = i + (c0 & 1), nj = j + ((c0 >> 1) & 1), nk = k + ((c0 >> 2) & 1);
          const size_t slot = static_cast<size_t>(nj) * nx + ni;
          int32_t& id = a == 0 ? xe[nk & 1][slot] : a == 1 ? ye[nk & 1][slot] : ze[slot];
          if (id < 0) {
            const double t =
                (static_cast<double>(iso) - cv[c0]) / (static_cast<double>(cv[c1]) - cv[c0]);
            Vec3 p = grid.Node(ni, nj, nk);
            p[a] += t * grid.pitch;
            id = static_cast<int32_t>(vertices.size() / 3);
            vertices.insert(vertices.end(), {p.x(), p.y(), p.z()});
          }
          return ids[e] = id;
        };
        int32_t centre_ids[4];
        for (size_t l = 0; l < cs.centres.size(); ++l) {
          Vec3 sum = Vec3::Zero();
          for (int8_t e : cs.centres[l]) {
            const int32_t id = edge_vertex(e);
            sum += Vec3(vertices[3 * id], vertices[3 * id + 1], vertices[3 * id + 2]);
          }
          sum /= static_cast<double>(cs.centres[l].size());
          centre_ids[l] = static_cast<int32_t>(vertices.size() / 3);
          vertices.insert(vertices.end(), {sum.x(), sum.y(), sum.z()});
        }
        for (const auto& tri : cs.triangles)
          for (int8_t e : tri) faces.push_back(e < 12 ? edge_vertex(e) : centre_ids[e - 12]);
      }
    }
  }
  mesh.vertices.resize(static_cast<int64_t>(vertices.size() / 3), 3);
  std::copy(vertices.begin(), vertices.end(), mesh.vertices.data());
  mesh.faces.resize(static_cast<int64_t>(faces.size() / 3), 3);
  std::copy(faces.begin(), faces.end(), mesh.faces.data());
  return mesh;
}

}  // namespace scn::baselines
