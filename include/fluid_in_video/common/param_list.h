// One description per Params struct: each field listed once, with its key, unit, range, choices
// and default. That one list serves every front end:
//   - the ROS parameter loader (src/fiv_ros/ros_params.h: a ParamSource over the private handle),
//   - the YAML loader of fiv_batch (pipeline/yaml_params.h: layered config/*.yaml files),
//   - the dynamic_reconfigure mapping (src/fiv_ros/reconfigure.h: by key, both ways),
//   - the agreement test (test/nodes/test_param_agreement.cpp: structs = YAML = .cfg).
//
//   GraphCutStereoParams p;          // defaults
//   ParamList list;
//   describeGraphCut(&p, &list);     // the stage's describe function: list.add(key, &p.field, ...)
//   std::string err = list.load(source);   // every listed key present in the source
//
// Values are type- and range-checked when set; a failure names the key. The default of an entry
// is the field's value when it was added (so a list built over default-constructed params
// carries the struct defaults).
#pragma once

#include <Eigen/Core>

#include <array>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace fiv {

// A parameter value as the sources hold it (YAML node, XmlRpc value): scalar, list or map.
class ParamValue {
 public:
  enum class Kind { kNone, kBool, kInt, kDouble, kString, kList, kMap };

  ParamValue() = default;
  static ParamValue boolean(bool v);
  static ParamValue integer(long long v);
  static ParamValue real(double v);
  static ParamValue string(std::string v);
  static ParamValue list(std::vector<ParamValue> items = {});
  static ParamValue map();

  Kind kind() const { return kind_; }
  bool none() const { return kind_ == Kind::kNone; }
  bool isNumber() const { return kind_ == Kind::kInt || kind_ == Kind::kDouble; }
  bool asBool() const { return b_; }
  long long asInt() const { return i_; }
  double asDouble() const { return kind_ == Kind::kInt ? static_cast<double>(i_) : d_; }  // int or double
  const std::string& asString() const { return s_; }
  const std::vector<ParamValue>& items() const { return list_; }
  void push(ParamValue v) { list_.push_back(std::move(v)); }
  const std::map<std::string, ParamValue>& members() const { return map_; }
  bool has(const std::string& key) const { return map_.count(key) > 0; }
  const ParamValue& operator[](const std::string& key) const;  // kNone when absent
  void set(const std::string& key, ParamValue v) { map_[key] = std::move(v); }

  // A number (int or double) of a map member, or def when absent / not a number.
  double number(const std::string& key, double def) const;
  // A list of three numbers of a map member into *v; false when absent or malformed.
  bool vec3(const std::string& key, Eigen::Vector3d* v) const;
  std::string str() const;  // for messages: the value as YAML would print it

 private:
  Kind kind_ = Kind::kNone;
  bool b_ = false;
  long long i_ = 0;
  double d_ = 0.0;
  std::string s_;
  std::vector<ParamValue> list_;
  std::map<std::string, ParamValue> map_;
};

// Where a loader reads from. Keys may be nested with '/' ("sgbm/P1").
class ParamSource {
 public:
  virtual ~ParamSource() = default;
  // False when the key is absent.
  virtual bool lookup(const std::string& key, ParamValue* value) const = 0;
};

struct ParamInfo {
  enum class Type { kBool, kInt, kDouble, kString, kVector3, kBoolList, kStringList };
  std::string name;
  Type type = Type::kDouble;
  std::string unit;                  // "m", "px", "s", ... ("" = dimensionless)
  double min = -std::numeric_limits<double>::infinity();  // inclusive; numbers and vector components
  double max = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices;  // strings: the allowed values (empty = any)
  std::string doc;
  ParamValue default_value;          // the field's value when the entry was added
  bool bounded() const { return min > -std::numeric_limits<double>::infinity() || max < std::numeric_limits<double>::infinity(); }
};

class ParamList {
 public:
  struct Range {
    double min = -std::numeric_limits<double>::infinity();
    double max = std::numeric_limits<double>::infinity();
  };
  static Range atLeast(double v) { return {v, std::numeric_limits<double>::infinity()}; }
  static Range any() { return {}; }

  ParamList& add(const std::string& name, bool* field, const std::string& doc);
  ParamList& add(const std::string& name, int* field, const std::string& unit, Range range, const std::string& doc);
  ParamList& add(const std::string& name, unsigned* field, const std::string& unit, Range range, const std::string& doc);
  ParamList& add(const std::string& name, std::size_t* field, const std::string& unit, Range range,
                 const std::string& doc);
  ParamList& add(const std::string& name, double* field, const std::string& unit, Range range, const std::string& doc);
  ParamList& add(const std::string& name, float* field, const std::string& unit, Range range, const std::string& doc);
  // choices empty: any string.
  ParamList& add(const std::string& name, std::string* field, std::vector<std::string> choices, const std::string& doc);
  ParamList& add(const std::string& name, Eigen::Vector3d* field, const std::string& unit, Range range,
                 const std::string& doc);
  ParamList& add(const std::string& name, Eigen::Vector3f* field, const std::string& unit, Range range,
                 const std::string& doc);
  // A fixed-size list of flags ([true, false, ...] in YAML).
  ParamList& add(const std::string& name, std::array<bool, 6>* field, const std::string& doc);
  // A list of strings, at least one ([a, b] in YAML).
  ParamList& add(const std::string& name, std::vector<std::string>* field, const std::string& doc);
  // An enum field given by name.
  template <class E>
  ParamList& addEnum(const std::string& name, E* field, const std::vector<std::pair<std::string, E>>& names,
                     const std::string& doc);

  const std::vector<ParamInfo>& entries() const { return infos_; }
  const ParamInfo* find(const std::string& name) const;
  bool contains(const std::string& name) const { return find(name) != nullptr; }
  // The field's current value; kNone for an unknown key.
  ParamValue get(const std::string& name) const;
  // Sets the field (type and range checked); empty, or "name: reason" (the field unchanged).
  std::string set(const std::string& name, const ParamValue& value);
  // Every listed key the source has; stops at the first error ("key: reason").
  std::string load(const ParamSource& source);

 private:
  using Setter = std::function<std::string(const ParamValue&)>;
  using Getter = std::function<ParamValue()>;
  ParamList& push(ParamInfo info, Setter set, Getter get);
  std::vector<ParamInfo> infos_;
  std::vector<Setter> setters_;
  std::vector<Getter> getters_;
};

// Maps (YAML files, command-line overrides) in layers: a later layer overrides an earlier one
// key by key, as `rosparam load` of several files into one namespace does.
class LayeredParamSource : public ParamSource {
 public:
  LayeredParamSource() = default;
  explicit LayeredParamSource(ParamValue map) { add(std::move(map)); }
  void add(ParamValue map) { layers_.push_back(std::move(map)); }
  bool lookup(const std::string& key, ParamValue* value) const override;

 private:
  std::vector<ParamValue> layers_;
};

// ---------------------------------------------------------------------------------------------
// Implementation.

template <class E>
ParamList& ParamList::addEnum(const std::string& name, E* field, const std::vector<std::pair<std::string, E>>& names,
                              const std::string& doc) {
  ParamInfo info;
  info.name = name;
  info.type = ParamInfo::Type::kString;
  info.doc = doc;
  for (const auto& n : names) info.choices.push_back(n.first);
  auto get = [field, names]() {
    for (const auto& n : names)
      if (n.second == *field) return ParamValue::string(n.first);
    return ParamValue::string("");
  };
  info.default_value = get();
  auto set = [field, names, name](const ParamValue& v) -> std::string {
    if (v.kind() != ParamValue::Kind::kString) return name + ": expected a string, got " + v.str();
    for (const auto& n : names)
      if (n.first == v.asString()) {
        *field = n.second;
        return std::string();
      }
    std::string all;
    for (const auto& n : names) all += (all.empty() ? "" : ", ") + n.first;
    return name + ": '" + v.asString() + "' is not one of " + all;
  };
  return push(std::move(info), set, get);
}

}  // namespace fiv
