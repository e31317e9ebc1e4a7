#!/bin/sh
# Open3D's ScalableTSDFVolume against the project's TsdfVolume on the same
# rendered frames (docs/perception.md, "Open3D, PCL or our own"): the
# compile time of one translation unit that uses it beside tsdf_fusion.cc's,
# then both volumes' clouds scored the same way by scn_bench_fusion. Needs
# libopen3d-dev (Debian 12: 0.16), which the project does not depend on;
# run from the repository root after building scn_bench_fusion.
#   scripts/open3d_tsdf_compare.sh [BUILD_DIR] [--noise]
set -eu
build=${1:-build}
noise=${2:-}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "== compile time: one translation unit with ScalableTSDFVolume (g++ -O2)"
# pkg-config's -std=c++14 comes first; the later -std=c++17 wins.
/usr/bin/time -f "%e s wall, %M KB max resident" \
  g++ -O2 $(pkg-config --cflags Open3D) -isystem /usr/include/eigen3 -std=c++17 \
  -c bench/fusion/open3d_compare.cc -o "$out/o3d.o"
echo "== compile time: the project's tsdf_fusion.cc (the same g++ -O2)"
/usr/bin/time -f "%e s wall, %M KB max resident" \
  g++ -O2 -std=c++17 -I. -isystem /usr/include/eigen3 -c core/perception/tsdf_fusion.cc -o "$out/own.o"
g++ "$out/o3d.o" $(pkg-config --libs Open3D) -o "$out/open3d_compare"
"$build/bench/fusion/scn_bench_fusion" $noise --dump "$out/dump" > /dev/null
echo "== Open3D ScalableTSDFVolume on the frames"
"$out/open3d_compare" "$out/dump"
echo "== scored side by side (scn_bench_fusion $noise --score-open3d)"
"$build/bench/fusion/scn_bench_fusion" $noise --score-open3d "$out/dump"
