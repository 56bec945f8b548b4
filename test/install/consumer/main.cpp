// Uses fluid_in_video from an install prefix: a box through fiv_ros's message conversion and back,
// and a stereo core call. Prints one line; exit 0 when the round trip is exact.
#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/common/mesh.h>
#include <fluid_in_video/common/primitives.h>
#include <fiv_ros/conversions.h>
#include <fluid_in_video/stereo/graph_cut_stereo.h>

#include <cmath>
#include <cstdio>

int main() {
  const fiv::Mesh box = fiv::makeBox(Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 2, 3));
  fluid_in_video::Mesh msg;
  fiv::meshToMsg(box, &msg);
  fiv::Mesh back;
  std::string error;
  if (!fiv::msgToMesh(msg, &back, &error)) {
    std::printf("round trip failed: %s\n", error.c_str());
    return 1;
  }
  const fiv::MeshTopology topo = fiv::analyzeTopology(back);
  const double volume = fiv::signedVolume(back);
  const std::string stereo = fiv::stereo::GraphCutStereoParams().validate();
  std::printf("consumer: %zu vertices, %zu triangles, watertight %d, volume %.3f m^3, stereo params '%s'\n",
              back.positions.size(), back.triangles.size(), topo.watertight() ? 1 : 0, volume, stereo.c_str());
  const bool ok = back.positions.size() == box.positions.size() && back.triangles.size() == box.triangles.size() &&
                  topo.watertight() && std::abs(volume - 6.0) < 1e-4 && stereo.empty();
  return ok ? 0 : 1;
}
