#include "fluid_in_video/common/param_list.h"

#include <cmath>
#include <sstream>

namespace fiv {

ParamValue ParamValue::boolean(bool v) {
  ParamValue p;
  p.kind_ = Kind::kBool;
  p.b_ = v;
  return p;
}
ParamValue ParamValue::integer(long long v) {
  ParamValue p;
  p.kind_ = Kind::kInt;
  p.i_ = v;
  return p;
}
ParamValue ParamValue::real(double v) {
  ParamValue p;
  p.kind_ = Kind::kDouble;
  p.d_ = v;
  return p;
}
ParamValue ParamValue::string(std::string v) {
  ParamValue p;
  p.kind_ = Kind::kString;
  p.s_ = std::move(v);
  return p;
}
ParamValue ParamValue::list(std::vector<ParamValue> items) {
  ParamValue p;
  p.kind_ = Kind::kList;
  p.list_ = std::move(items);
  return p;
}
ParamValue ParamValue::map() {
  ParamValue p;
  p.kind_ = Kind::kMap;
  return p;
}

const ParamValue& ParamValue::operator[](const std::string& key) const {
  static const ParamValue none;
  const auto it = map_.find(key);
  return it == map_.end() ? none : it->second;
}

double ParamValue::number(const std::string& key, double def) const {
  const ParamValue& v = (*this)[key];
  return v.isNumber() ? v.asDouble() : def;
}

bool ParamValue::vec3(const std::string& key, Eigen::Vector3d* out) const {
  const ParamValue& v = (*this)[key];
  if (v.kind() != Kind::kList || v.items().size() != 3) return false;
  for (const ParamValue& c : v.items())
    if (!c.isNumber()) return false;
  for (int i = 0; i < 3; ++i) (*out)[i] = v.items()[i].asDouble();
  return true;
}

std::string ParamValue::str() const {
  std::ostringstream s;
  switch (kind_) {
    case Kind::kNone: return "(none)";
    case Kind::kBool: return b_ ? "true" : "false";
    case Kind::kInt: s << i_; break;
    case Kind::kDouble: s << d_; break;
    case Kind::kString: return "'" + s_ + "'";
    case Kind::kList:
      s << "[";
      for (std::size_t i = 0; i < list_.size(); ++i) s << (i ? ", " : "") << list_[i].str();
      s << "]";
      break;
    case Kind::kMap: {
      s << "{";
      bool first = true;
      for (const auto& kv : map_) {
        s << (first ? "" : ", ") << kv.first << ": " << kv.second.str();
        first = false;
      }
      s << "}";
      break;
    }
  }
  return s.str();
}

namespace {

std::string rangeText(const ParamInfo& info) {
  std::ostringstream s;
  s << "[" << info.min << ", " << info.max << "]";
  return s.str();
}

bool inRange(const ParamInfo& info, double v) { return v >= info.min && v <= info.max; }

}  // namespace

ParamList& ParamList::push(ParamInfo info, Setter set, Getter get) {
  infos_.push_back(std::move(info));
  setters_.push_back(std::move(set));
  getters_.push_back(std::move(get));
  return *this;
}

ParamList& ParamList::add(const std::string& name, bool* field, const std::string& doc) {
  ParamInfo info;
  info.name = name;
  info.type = ParamInfo::Type::kBool;
  info.doc = doc;
  info.default_value = ParamValue::boolean(*field);
  return push(std::move(info),
              [field, name](const ParamValue& v) -> std::string {
                if (v.kind() != ParamValue::Kind::kBool) return name + ": expected true or false, got " + v.str();
                *field = v.asBool();
                return std::string();
              },
              [field]() { return ParamValue::boolean(*field); });
}

namespace {

// Integer entries of any integral field type.
template <class T>
std::function<std::string(const ParamValue&)> integerSetter(T* field, ParamInfo info) {
  return [field, info](const ParamValue& v) -> std::string {
    if (v.kind() != ParamValue::Kind::kInt) return info.name + ": expected an integer, got " + v.str();
    const long long i = v.asInt();
    if (!inRange(info, static_cast<double>(i)))
      return info.name + ": " + std::to_string(i) + " is outside " + rangeText(info);
    *field = static_cast<T>(i);
    return std::string();
  };
}

template <class T>
std::function<std::string(const ParamValue&)> realSetter(T* field, ParamInfo info) {
  return [field, info](const ParamValue& v) -> std::string {
    if (!v.isNumber()) return info.name + ": expected a number, got " + v.str();
    const double d = v.asDouble();
    if (!std::isfinite(d) || !inRange(info, d)) return info.name + ": " + v.str() + " is outside " + rangeText(info);
    *field = static_cast<T>(d);
    return std::string();
  };
}

template <class V>
std::function<std::string(const ParamValue&)> vectorSetter(V* field, ParamInfo info) {
  return [field, info](const ParamValue& v) -> std::string {
    if (v.kind() != ParamValue::Kind::kList || v.items().size() != 3)
      return info.name + ": expected a list of 3 numbers, got " + v.str();
    V out = V::Zero();
    for (int i = 0; i < 3; ++i) {
      const ParamValue& c = v.items()[i];
      if (!c.isNumber() || !std::isfinite(c.asDouble()) || !inRange(info, c.asDouble()))
        return info.name + ": component " + std::to_string(i) + " (" + c.str() + ") is not a number in " +
               rangeText(info);
      out[i] = static_cast<typename V::Scalar>(c.asDouble());
    }
    *field = out;
    return std::string();
  };
}

template <class V>
ParamValue vectorValue(const V& v) {
  return ParamValue::list({ParamValue::real(v[0]), ParamValue::real(v[1]), ParamValue::real(v[2])});
}

ParamInfo numberInfo(const std::string& name, ParamInfo::Type type, const std::string& unit, ParamList::Range r,
                     const std::string& doc) {
  ParamInfo info;
  info.name = name;
  info.type = type;
  info.unit = unit;
  info.min = r.min;
  info.max = r.max;
  info.doc = doc;
  return info;
}

}  // namespace

ParamList& ParamList::add(const std::string& name, int* field, const std::string& unit, Range range,
                          const std::string& doc) {
  ParamInfo info = numberInfo(name, ParamInfo::Type::kInt, unit, range, doc);
  info.default_value = ParamValue::integer(*field);
  auto set = integerSetter(field, info);
  return push(std::move(info), set, [field]() { return ParamValue::integer(*field); });
}

ParamList& ParamList::add(const std::string& name, unsigned* field, const std::string& unit, Range range,
                          const std::string& doc) {
  if (range.min < 0) range.min = 0;
  ParamInfo info = numberInfo(name, ParamInfo::Type::kInt, unit, range, doc);
  info.default_value = ParamValue::integer(*field);
  auto set = integerSetter(field, info);
  return push(std::move(info), set, [field]() { return ParamValue::integer(*field); });
}

ParamList& ParamList::add(const std::string& name, std::size_t* field, const std::string& unit, Range range,
                          const std::string& doc) {
  if (range.min < 0) range.min = 0;
  ParamInfo info = numberInfo(name, ParamInfo::Type::kInt, unit, range, doc);
  info.default_value = ParamValue::integer(static_cast<long long>(*field));
  auto set = integerSetter(field, info);
  return push(std::move(info), set, [field]() { return ParamValue::integer(static_cast<long long>(*field)); });
}

ParamList& ParamList::add(const std::string& name, double* field, const std::string& unit, Range range,
                          const std::string& doc) {
  ParamInfo info = numberInfo(name, ParamInfo::Type::kDouble, unit, range, doc);
  info.default_value = ParamValue::real(*field);
  auto set = realSetter(field, info);
  return push(std::move(info), set, [field]() { return ParamValue::real(*field); });
}

ParamList& ParamList::add(const std::string& name, float* field, const std::string& unit, Range range,
                          const std::string& doc) {
  ParamInfo info = numberInfo(name, ParamInfo::Type::kDouble, unit, range, doc);
  info.default_value = ParamValue::real(*field);
  auto set = realSetter(field, info);
  return push(std::move(info), set, [field]() { return ParamValue::real(*field); });
}

ParamList& ParamList::add(const std::string& name, std::string* field, std::vector<std::string> choices,
                          const std::string& doc) {
  ParamInfo info;
  info.name = name;
  info.type = ParamInfo::Type::kString;
  info.choices = std::move(choices);
  info.doc = doc;
  info.default_value = ParamValue::string(*field);
  const std::vector<std::string> allowed = info.choices;
  return push(std::move(info),
              [field, name, allowed](const ParamValue& v) -> std::string {
                if (v.kind() != ParamValue::Kind::kString) return name + ": expected a string, got " + v.str();
                if (!allowed.empty()) {
                  bool ok = false;
                  std::string all;
                  for (const std::string& c : allowed) {
                    ok |= c == v.asString();
                    all += (all.empty() ? "" : ", ") + c;
                  }
                  if (!ok) return name + ": '" + v.asString() + "' is not one of " + all;
                }
                *field = v.asString();
                return std::string();
              },
              [field]() { return ParamValue::string(*field); });
}

ParamList& ParamList::add(const std::string& name, Eigen::Vector3d* field, const std::string& unit, Range range,
                          const std::string& doc) {
  ParamInfo info = numberInfo(name, ParamInfo::Type::kVector3, unit, range, doc);
  info.default_value = vectorValue(*field);
  auto set = vectorSetter(field, info);
  return push(std::move(info), set, [field]() { return vectorValue(*field); });
}

ParamList& ParamList::add(const std::string& name, Eigen::Vector3f* field, const std::string& unit, Range range,
                          const std::string& doc) {
  ParamInfo info = numberInfo(name, ParamInfo::Type::kVector3, unit, range, doc);
  info.default_value = vectorValue(*field);
  auto set = vectorSetter(field, info);
  return push(std::move(info), set, [field]() { return vectorValue(*field); });
}

ParamList& ParamList::add(const std::string& name, std::array<bool, 6>* field, const std::string& doc) {
  ParamInfo info;
  info.name = name;
  info.type = ParamInfo::Type::kBoolList;
  info.doc = doc;
  auto get = [field]() {
    ParamValue v = ParamValue::list();
    for (bool b : *field) v.push(ParamValue::boolean(b));
    return v;
  };
  info.default_value = get();
  return push(std::move(info),
              [field, name](const ParamValue& v) -> std::string {
                if (v.kind() != ParamValue::Kind::kList || v.items().size() != field->size())
                  return name + ": expected a list of " + std::to_string(field->size()) + " booleans, got " + v.str();
                for (const ParamValue& b : v.items())
                  if (b.kind() != ParamValue::Kind::kBool) return name + ": expected booleans, got " + v.str();
                for (std::size_t i = 0; i < field->size(); ++i) (*field)[i] = v.items()[i].asBool();
                return std::string();
              },
              get);
}

ParamList& ParamList::add(const std::string& name, std::vector<std::string>* field, const std::string& doc) {
  ParamInfo info;
  info.name = name;
  info.type = ParamInfo::Type::kStringList;
  info.doc = doc;
  auto get = [field]() {
    ParamValue v = ParamValue::list();
    for (const std::string& s : *field) v.push(ParamValue::string(s));
    return v;
  };
  info.default_value = get();
  return push(std::move(info),
              [field, name](const ParamValue& v) -> std::string {
                if (v.kind() != ParamValue::Kind::kList || v.items().empty())
                  return name + ": expected a list of strings, got " + v.str();
                for (const ParamValue& s : v.items())
                  if (s.kind() != ParamValue::Kind::kString) return name + ": expected strings, got " + v.str();
                field->clear();
                for (const ParamValue& s : v.items()) field->push_back(s.asString());
                return std::string();
              },
              get);
}

const ParamInfo* ParamList::find(const std::string& name) const {
  for (const ParamInfo& i : infos_)
    if (i.name == name) return &i;
  return nullptr;
}

ParamValue ParamList::get(const std::string& name) const {
  for (std::size_t i = 0; i < infos_.size(); ++i)
    if (infos_[i].name == name) return getters_[i]();
  return ParamValue();
}

std::string ParamList::set(const std::string& name, const ParamValue& value) {
  for (std::size_t i = 0; i < infos_.size(); ++i)
    if (infos_[i].name == name) return setters_[i](value);
  return name + ": unknown parameter";
}

std::string ParamList::load(const ParamSource& source) {
  for (std::size_t i = 0; i < infos_.size(); ++i) {
    ParamValue v;
    if (!source.lookup(infos_[i].name, &v)) continue;
    const std::string e = setters_[i](v);
    if (!e.empty()) return e;
  }
  return std::string();
}

namespace {

const ParamValue* findNested(const ParamValue& map, const std::string& key) {
  const ParamValue* node = &map;
  std::size_t start = 0;
  while (true) {
    const std::size_t slash = key.find('/', start);
    const std::string part = key.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (node->kind() != ParamValue::Kind::kMap || !node->has(part)) return nullptr;
    node = &(*node)[part];
    if (slash == std::string::npos) return node;
    start = slash + 1;
  }
}

}  // namespace

bool LayeredParamSource::lookup(const std::string& key, ParamValue* value) const {
  for (auto it = layers_.rbegin(); it != layers_.rend(); ++it)
    if (const ParamValue* v = findNested(*it, key)) {
      *value = *v;
      return true;
    }
  return false;
}

}  // namespace fiv
