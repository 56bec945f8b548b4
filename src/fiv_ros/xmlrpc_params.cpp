#include "fiv_ros/xmlrpc_params.h"

namespace fiv {

bool readVec3(const XmlRpc::XmlRpcValue& v, Eigen::Vector3d* out) {
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray || v.size() != 3) return false;
  for (int i = 0; i < 3; ++i) {
    const XmlRpc::XmlRpcValue& x = v[i];
    if (x.getType() == XmlRpc::XmlRpcValue::TypeDouble) (*out)[i] = static_cast<double>(x);
    else if (x.getType() == XmlRpc::XmlRpcValue::TypeInt) (*out)[i] = static_cast<int>(x);
    else return false;
  }
  return true;
}

double readNum(XmlRpc::XmlRpcValue& m, const char* key, double def) {
  if (!m.hasMember(key)) return def;
  XmlRpc::XmlRpcValue& x = m[key];
  if (x.getType() == XmlRpc::XmlRpcValue::TypeDouble) return static_cast<double>(x);
  if (x.getType() == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(x);
  return def;
}

}  // namespace fiv
