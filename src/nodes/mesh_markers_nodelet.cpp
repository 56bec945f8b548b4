// fluid_in_video/MeshMarkers: rviz cannot show fluid_in_video/Mesh, so this nodelet turns Mesh
// topics into visualization_msgs/MarkerArray on markers/<name> (TRIANGLE_LIST, plus
// velocity arrows when the mesh has velocities), stamped with the mesh's header.
// Parameters (private):
//   meshes          (string list) "<mesh topic>:<marker name>:<coloring>[:latched]", coloring one of
//                   uniform_grey | uniform_blue | uniform_orange | visibility | speed. Default:
//                   background/mesh:background_mesh:uniform_grey:latched,
//                   visible_mesh:visible_mesh:uniform_orange,
//                   object_mesh:object_mesh:visibility,
//                   fluid/surface:fluid_surface:uniform_blue
//   max_speed       (double, 1.0 m/s)   speed colouring saturates here
//   velocity_stride (int, 4)            one arrow per stride vertices
//   velocity_scale  (double, 0.1 s)     arrow length = velocity * scale
#include "fiv_ros/conversions.h"
#include "fiv_ros/stage_reporter.h"

#include <fluid_in_video/Mesh.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include <boost/bind/bind.hpp>

#include <sstream>
#include <string>
#include <vector>

namespace fiv {

struct MeshMarkerSpec {
  std::string topic, name, coloring;
  bool latched = false;
};

struct MeshMarkersParams {
  std::vector<MeshMarkerSpec> meshes;
  double max_speed = 1.0;      // m/s
  int velocity_stride = 4;     // vertices per arrow
  double velocity_scale = 0.1; // s
};

bool parseSpec(const std::string& text, MeshMarkerSpec* spec) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
  if (parts.size() < 3 || parts.size() > 4) return false;
  spec->topic = parts[0];
  spec->name = parts[1];
  spec->coloring = parts[2];
  spec->latched = parts.size() == 4 && parts[3] == "latched";
  static const char* kColorings[] = {"uniform_grey", "uniform_blue", "uniform_orange", "visibility", "speed"};
  for (const char* c : kColorings)
    if (spec->coloring == c) return !spec->topic.empty() && !spec->name.empty();
  return false;
}

class MeshMarkersNodelet : public nodelet::Nodelet {
 private:
  struct Channel {
    MeshMarkerSpec spec;
    ros::Subscriber sub;
    ros::Publisher pub;
  };

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::vector<std::string> specs = {"background/mesh:background_mesh:uniform_grey:latched",
                                      "visible_mesh:visible_mesh:uniform_orange",
                                      "object_mesh:object_mesh:visibility",
                                      "fluid/surface:fluid_surface:uniform_blue"};
    pnh.param("meshes", specs, specs);
    pnh.param("max_speed", p_.max_speed, p_.max_speed);
    pnh.param("velocity_stride", p_.velocity_stride, p_.velocity_stride);
    pnh.param("velocity_scale", p_.velocity_scale, p_.velocity_scale);
    reporter_.init(nh, "mesh_markers");
    channels_.reserve(specs.size());
    for (const std::string& s : specs) {
      MeshMarkerSpec spec;
      if (!parseSpec(s, &spec)) {
        NODELET_ERROR("mesh_markers: ignoring '%s' (need <topic>:<name>:<coloring>[:latched], coloring "
                      "uniform_grey|uniform_blue|uniform_orange|visibility|speed)", s.c_str());
        continue;
      }
      channels_.push_back(Channel{spec, {}, {}});
    }
    for (size_t i = 0; i < channels_.size(); ++i) {
      Channel& c = channels_[i];
      c.pub = nh.advertise<visualization_msgs::MarkerArray>("markers/" + c.spec.name, 2, c.spec.latched);
      c.sub = nh.subscribe<fluid_in_video::Mesh>(c.spec.topic, 2,
                                                 boost::bind(&MeshMarkersNodelet::onMesh, this, i, boost::placeholders::_1));
      NODELET_INFO("mesh_markers: %s -> markers/%s (%s)", c.spec.topic.c_str(), c.spec.name.c_str(),
                   c.spec.coloring.c_str());
    }
  }

  void onMesh(size_t index, const fluid_in_video::MeshConstPtr& msg) {
    Channel& c = channels_[index];
    reporter_.begin();
    Mesh mesh;
    std::string error;
    if (!msgToMesh(*msg, &mesh, &error)) {
      NODELET_ERROR_THROTTLE(5.0, "mesh_markers: invalid mesh on %s: %s", c.spec.topic.c_str(), error.c_str());
      reporter_.dropped(msg->header.stamp);
      return;
    }
    visualization_msgs::MarkerArray array;
    visualization_msgs::Marker m;
    m.header = msg->header;
    m.ns = c.spec.name;
    m.id = 0;
    const std::string& col = c.spec.coloring;
    MeshColoring coloring = col == "visibility" ? MeshColoring::kVisibility
                            : col == "speed"    ? MeshColoring::kSpeed
                                                : MeshColoring::kUniform;
    float r = 0.7f, g = 0.7f, b = 0.7f, a = 1.0f;
    if (col == "uniform_blue") r = 0.15f, g = 0.45f, b = 1.0f, a = 0.7f;
    if (col == "uniform_orange" || coloring != MeshColoring::kUniform) r = 1.0f, g = 0.55f, b = 0.1f;
    meshToMarker(mesh, coloring, r, g, b, a, static_cast<float>(p_.max_speed), &m);
    if (mesh.triangles.empty()) m.action = visualization_msgs::Marker::DELETE;
    array.markers.push_back(m);
    if (mesh.hasVelocities()) {
      visualization_msgs::Marker v;
      v.header = msg->header;
      v.ns = c.spec.name + "_velocities";
      v.id = 0;
      velocitiesToMarker(mesh, p_.velocity_stride, static_cast<float>(p_.velocity_scale), &v);
      array.markers.push_back(v);
    }
    c.pub.publish(array);
    reporter_.done(msg->header.stamp);
  }

  MeshMarkersParams p_;
  std::vector<Channel> channels_;
  StageReporter reporter_;
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::MeshMarkersNodelet, nodelet::Nodelet)
