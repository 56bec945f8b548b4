#include "fiv_ros/ros_params.h"

namespace fiv {

ParamValue xmlRpcToParamValue(const XmlRpc::XmlRpcValue& cv) {
  XmlRpc::XmlRpcValue& v = const_cast<XmlRpc::XmlRpcValue&>(cv);  // XmlRpc's accessors are not const
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean: return ParamValue::boolean(static_cast<bool>(v));
    case XmlRpc::XmlRpcValue::TypeInt: return ParamValue::integer(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble: return ParamValue::real(static_cast<double>(v));
    case XmlRpc::XmlRpcValue::TypeString: return ParamValue::string(static_cast<std::string>(v));
    case XmlRpc::XmlRpcValue::TypeArray: {
      ParamValue list = ParamValue::list();
      for (int i = 0; i < v.size(); ++i) list.push(xmlRpcToParamValue(v[i]));
      return list;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      ParamValue map = ParamValue::map();
      for (auto it = v.begin(); it != v.end(); ++it) map.set(it->first, xmlRpcToParamValue(it->second));
      return map;
    }
    default: return ParamValue();
  }
}

bool RosParamSource::lookup(const std::string& key, ParamValue* value) const {
  XmlRpc::XmlRpcValue v;
  if (!nh_.getParam(key, v)) return false;
  *value = xmlRpcToParamValue(v);
  return true;
}

}  // namespace fiv
