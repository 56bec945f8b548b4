// Reading structured parameters (lists of dicts from YAML, e.g. a scene's emitters) from
// XmlRpc values, for the nodelets that share a scene file.
#pragma once

#include <Eigen/Core>
#include <xmlrpcpp/XmlRpcValue.h>

namespace fiv {

// [x, y, z] of ints or doubles; false for anything else.
bool readVec3(const XmlRpc::XmlRpcValue& v, Eigen::Vector3d* out);

// m[key] as a number (int or double), or def when absent or not a number.
double readNum(XmlRpc::XmlRpcValue& m, const char* key, double def);

}  // namespace fiv
