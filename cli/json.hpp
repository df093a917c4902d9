// Writes one flat-or-nested JSON object for --json output; numbers print with full precision.
#pragma once

#include <voxfuse/core/types.hpp>

#include <sstream>
#include <string>
#include <vector>

namespace voxfuse::cli {

class JsonObject {
 public:
  JsonObject& Add(const std::string& key, double value);
  JsonObject& Add(const std::string& key, long long value);
  JsonObject& Add(const std::string& key, size_t value) { return Add(key, static_cast<long long>(value)); }
  JsonObject& Add(const std::string& key, int value) { return Add(key, static_cast<long long>(value)); }
  JsonObject& Add(const std::string& key, bool value);
  JsonObject& Add(const std::string& key, const std::string& value);
  JsonObject& Add(const std::string& key, const char* value) { return Add(key, std::string(value)); }
  JsonObject& Add(const std::string& key, const Pose& pose);  ///< 4x4 as a list of four rows
  JsonObject& Add(const std::string& key, const JsonObject& object);
  JsonObject& Add(const std::string& key, const std::vector<JsonObject>& objects);
  JsonObject& AddRaw(const std::string& key, const std::string& json);
  std::string str() const;

 private:
  std::vector<std::pair<std::string, std::string>> fields_;
};

std::string JsonEscape(const std::string& text);
std::string JsonNumber(double value);  ///< NaN and infinities become null

}  // namespace voxfuse::cli
