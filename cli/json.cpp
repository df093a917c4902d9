#include "json.hpp"

#include <cmath>
#include <cstdio>

namespace voxfuse::cli {

std::string JsonEscape(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string JsonNumber(double value) {
  if (!std::isfinite(value)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.10g", value);
  return buf;
}

JsonObject& JsonObject::Add(const std::string& key, double value) { return AddRaw(key, JsonNumber(value)); }
JsonObject& JsonObject::Add(const std::string& key, long long value) { return AddRaw(key, std::to_string(value)); }
JsonObject& JsonObject::Add(const std::string& key, bool value) { return AddRaw(key, value ? "true" : "false"); }
JsonObject& JsonObject::Add(const std::string& key, const std::string& value) { return AddRaw(key, JsonEscape(value)); }
JsonObject& JsonObject::Add(const std::string& key, const JsonObject& object) { return AddRaw(key, object.str()); }

JsonObject& JsonObject::Add(const std::string& key, const Pose& pose) {
  std::string rows = "[";
  const Eigen::Matrix4d m = pose.matrix();
  for (int r = 0; r < 4; ++r) {
    rows += r ? ", [" : "[";
    for (int c = 0; c < 4; ++c) rows += (c ? ", " : "") + JsonNumber(m(r, c));
    rows += "]";
  }
  return AddRaw(key, rows + "]");
}

JsonObject& JsonObject::Add(const std::string& key, const std::vector<JsonObject>& objects) {
  std::string list = "[";
  for (size_t i = 0; i < objects.size(); ++i) list += (i ? ", " : "") + objects[i].str();
  return AddRaw(key, list + "]");
}

JsonObject& JsonObject::AddRaw(const std::string& key, const std::string& json) {
  fields_.emplace_back(key, json);
  return *this;
}

std::string JsonObject::str() const {
  std::string out = "{";
  for (size_t i = 0; i < fields_.size(); ++i)
    out += (i ? ", " : "") + JsonEscape(fields_[i].first) + ": " + fields_[i].second;
  return out + "}";
}

}  // namespace voxfuse::cli
