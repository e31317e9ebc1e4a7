// The scene, object and configurations that the ServiceScorer tests score
// (in process against one server, and over a ring of replicas in
// tests/scaleout): a table with a cube on it, a small cube to hold, and arm
// configurations of which some reach down into the table.
#pragma once

#include <random>
#include <vector>

namespace scn::client::scorer_testing {

// A table top (z = 0) over x in [0.2, 1.0], y in [-0.4, 0.4] in B, with a
// 10 cm cube standing at (0.5, 0.1).
inline std::vector<float> SceneCloud_B() {
  std::vector<float> c;
  for (double x = 0.2; x <= 1.0; x += 0.02)
    for (double y = -0.4; y <= 0.4; y += 0.02) c.insert(c.end(), {float(x), float(y), 0.f});
  for (double x = 0.45; x <= 0.55; x += 0.01)
    for (double y = 0.05; y <= 0.15; y += 0.01)
      for (double z = 0.0; z <= 0.10; z += 0.05) c.insert(c.end(), {float(x), float(y), float(z)});
  return c;
}

// A 4 cm cube about its centre.
inline std::vector<float> ObjectCloud_O() {
  std::vector<float> c;
  for (double x = -0.02; x <= 0.02; x += 0.01)
    for (double y = -0.02; y <= 0.02; y += 0.01)
      for (double z = -0.02; z <= 0.02; z += 0.01)
        c.insert(c.end(), {float(x), float(y), float(z)});
  return c;
}

// n configurations (n x 7, radians) about the ready pose, seeded, the
// shoulder leaning forward by up to 1.4 rad: some reach down to the table.
inline std::vector<double> ReadyConfigurations(int n) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.4);
  const double ready[7] = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};
  std::vector<double> q;
  std::uniform_real_distribution<double> lean(0.0, 1.4);
  for (int i = 0; i < n; ++i) {
    const double forward = lean(rng);
    for (int j = 0; j < 7; ++j) q.push_back(ready[j] + noise(rng) + (j == 1 ? forward : 0.0));
  }
  return q;
}

}  // namespace scn::client::scorer_testing
