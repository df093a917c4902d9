// Internal: a general PLY parser (header + element data) shared by the point-cloud and mesh readers.
#pragma once

#include "scalar_type.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace voxfuse::io::detail {

struct PlyProperty {
  std::string name;
  ScalarType type;  ///< value type (list items for lists)
  bool is_list = false;
  ScalarType count_type;  ///< list length type
};

struct PlyElement {
  std::string name;
  size_t count = 0;
  std::vector<PlyProperty> properties;
  int Find(const std::string& property) const;  ///< index or -1
};

struct PlyHeader {
  enum Format { kAscii, kBinaryLittleEndian, kBinaryBigEndian } format = kAscii;
  std::vector<PlyElement> elements;
  size_t data_offset = 0;
  std::string FormatName() const;
};

PlyHeader ParsePlyHeader(const std::string& bytes, const std::filesystem::path& file);

/// What to keep of one element: scalar properties by name (missing ones are left empty) and one list property.
struct PlyRequest {
  std::string element;
  std::vector<std::string> scalars;
  std::string list;  ///< e.g. "vertex_indices"; empty for none
};

struct PlyElementData {
  /// One column per requested scalar: element-count values, or empty if the file lacks it (a list or a second
  /// element or property of the same name is refused, so no column is ever short).
  std::vector<std::vector<double>> scalars;
  std::vector<ScalarType> scalar_types;      ///< declared type per requested scalar
  std::vector<double> list_values;           ///< concatenated list items
  std::vector<size_t> list_offsets;          ///< item i spans [list_offsets[i], list_offsets[i + 1])
};

/// Reads the body, keeping the requested columns (one PlyElementData per request, in request order) and
/// skipping everything else. @throw voxfuse::Error naming the file on truncation or absurd counts.
std::vector<PlyElementData> ReadPlyBody(const std::string& bytes, const PlyHeader& header,
                                        const std::vector<PlyRequest>& requests, const std::filesystem::path& file);

}  // namespace voxfuse::io::detail
