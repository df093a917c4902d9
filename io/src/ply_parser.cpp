#include "ply_parser.hpp"

#include <limits>

namespace voxfuse::io::detail {
namespace {

bool ParsePlyType(std::string_view name, ScalarType& type) {
  struct Entry {
    const char* name;
    ScalarType type;
  };
  static const Entry kTypes[] = {
      {"char", {ScalarType::kInt, 1}},     {"int8", {ScalarType::kInt, 1}},      {"uchar", {ScalarType::kUInt, 1}},
      {"uint8", {ScalarType::kUInt, 1}},   {"short", {ScalarType::kInt, 2}},     {"int16", {ScalarType::kInt, 2}},
      {"ushort", {ScalarType::kUInt, 2}},  {"uint16", {ScalarType::kUInt, 2}},   {"int", {ScalarType::kInt, 4}},
      {"int32", {ScalarType::kInt, 4}},    {"uint", {ScalarType::kUInt, 4}},     {"uint32", {ScalarType::kUInt, 4}},
      {"float", {ScalarType::kFloat, 4}},  {"float32", {ScalarType::kFloat, 4}}, {"double", {ScalarType::kFloat, 8}},
      {"float64", {ScalarType::kFloat, 8}}};
  for (const auto& e : kTypes)
    if (name == e.name) return type = e.type, true;
  return false;
}

}  // namespace

int PlyElement::Find(const std::string& property) const {
  for (size_t i = 0; i < properties.size(); ++i)
    if (properties[i].name == property) return static_cast<int>(i);
  return -1;
}

std::string PlyHeader::FormatName() const {
  return format == kAscii                ? "ply ascii"
         : format == kBinaryLittleEndian ? "ply binary_little_endian"
                                         : "ply binary_big_endian";
}

PlyHeader ParsePlyHeader(const std::string& bytes, const std::filesystem::path& file) {
  LineReader lines(bytes);
  std::string_view line;
  if (!lines.Next(line) || Trim(line) != "ply") Fail(file, "bad PLY header: first line is not 'ply'");
  PlyHeader h;
  bool have_format = false;
  while (true) {
    if (!lines.Next(line)) Fail(file, "bad PLY header: no end_header (truncated?)");
    const auto words = SplitWords(line);
    if (words.empty()) continue;
    const std::string where = "header line " + std::to_string(lines.line_number());
    if (words[0] == "end_header") break;
    if (words[0] == "comment" || words[0] == "obj_info") continue;
    if (words[0] == "format") {
      if (words.size() < 2) Fail(file, where + ": format line needs a format");
      if (words[1] == "ascii")
        h.format = PlyHeader::kAscii;
      else if (words[1] == "binary_little_endian")
        h.format = PlyHeader::kBinaryLittleEndian;
      else if (words[1] == "binary_big_endian")
        h.format = PlyHeader::kBinaryBigEndian;
      else
        Fail(file, where + ": unknown format '" + std::string(words[1]) + "'");
      have_format = true;
    } else if (words[0] == "element") {
      if (words.size() != 3) Fail(file, where + ": expected 'element <name> <count>'");
      PlyElement e;
      e.name = std::string(words[1]);
      e.count = ParseOrFail<size_t>(words[2], file, where + " element count");
      // Readers look elements and properties up by name: a second one of a name would be ambiguous.
      for (const auto& other : h.elements)
        if (other.name == e.name) Fail(file, where + ": element '" + e.name + "' is declared twice");
      h.elements.push_back(std::move(e));
    } else if (words[0] == "property") {
      if (h.elements.empty()) Fail(file, where + ": property before any element");
      PlyProperty p;
      if (words.size() == 5 && words[1] == "list") {
        p.is_list = true;
        if (!ParsePlyType(words[2], p.count_type) || p.count_type.kind == ScalarType::kFloat ||
            !ParsePlyType(words[3], p.type))
          Fail(file, where + ": bad list property types");
        p.name = std::string(words[4]);
      } else if (words.size() == 3) {
        if (!ParsePlyType(words[1], p.type))
          Fail(file, where + ": unknown property type '" + std::string(words[1]) + "'");
        p.name = std::string(words[2]);
      } else {
        Fail(file, where + ": malformed property line");
      }
      if (h.elements.back().Find(p.name) >= 0)
        Fail(file, where + ": property '" + p.name + "' of element '" + h.elements.back().name + "' is declared twice");
      h.elements.back().properties.push_back(std::move(p));
    } else {
      Fail(file, where + ": unknown PLY header keyword '" + std::string(words[0]) + "'");
    }
  }
  if (!have_format) Fail(file, "bad PLY header: no format line");
  h.data_offset = lines.position();
  return h;
}

std::vector<PlyElementData> ReadPlyBody(const std::string& bytes, const PlyHeader& h,
                                        const std::vector<PlyRequest>& requests, const std::filesystem::path& file) {
  std::vector<PlyElementData> out(requests.size());
  const bool ascii = h.format == PlyHeader::kAscii;
  const bool swap = h.format == PlyHeader::kBinaryBigEndian;
  size_t pos = h.data_offset;
  NumberScanner scanner(bytes, h.data_offset);
  for (const PlyElement& e : h.elements) {
    // Which request (if any) wants this element, and where each property goes.
    int request = -1;
    for (size_t r = 0; r < requests.size(); ++r)
      if (requests[r].element == e.name) request = static_cast<int>(r);
    std::vector<int> column(e.properties.size(), -1);
    int list_property = -1;
    bool fixed_size = true;
    size_t record = 0;
    for (size_t p = 0; p < e.properties.size(); ++p) {
      fixed_size = fixed_size && !e.properties[p].is_list;
      record += static_cast<size_t>(e.properties[p].type.size);
    }
    const size_t remaining =
        bytes.size() - std::min(bytes.size(), ascii ? static_cast<size_t>(scanner.position() - bytes.data()) : pos);
    // Each item takes at least one byte (binary) or one character (ascii) per property: reject absurd counts.
    const size_t min_item = std::max<size_t>(1, (!ascii && fixed_size) ? record : e.properties.size());
    if (e.count > remaining / min_item && e.count > 0)
      Fail(file, "truncated PLY: element '" + e.name + "' declares " + std::to_string(e.count) + " items but only " +
                     std::to_string(remaining) + " bytes remain");
    if (request >= 0) {
      PlyElementData& d = out[request];
      const PlyRequest& req = requests[request];
      d.scalars.resize(req.scalars.size());
      d.scalar_types.resize(req.scalars.size());
      for (size_t s = 0; s < req.scalars.size(); ++s) {
        const int p = e.Find(req.scalars[s]);
        // A list where a scalar belongs would leave the column short of the element count.
        if (p >= 0 && e.properties[p].is_list)
          Fail(file, "PLY property '" + req.scalars[s] + "' of element '" + e.name + "' is a list, expected a scalar");
        if (p >= 0) {
          column[p] = static_cast<int>(s);
          d.scalars[s].resize(e.count);
          d.scalar_types[s] = e.properties[p].type;
        }
      }
      if (!req.list.empty()) {
        list_property = e.Find(req.list);
        if (list_property >= 0 && !e.properties[list_property].is_list)
          Fail(file, "PLY property '" + req.list + "' of element '" + e.name + "' is a scalar, expected a list");
        if (list_property >= 0) d.list_offsets.assign(1, 0);
      }
    } else if (!ascii && fixed_size) {
      pos += e.count * record;  // skip the whole element at once
      continue;
    }
    PlyElementData* d = request >= 0 ? &out[request] : nullptr;
    for (size_t i = 0; i < e.count; ++i) {
      for (size_t p = 0; p < e.properties.size(); ++p) {
        const PlyProperty& prop = e.properties[p];
        size_t items = 1;
        if (prop.is_list) {
          double count = 0.0;
          if (ascii) {
            if (!scanner.Next(count)) Fail(file, "truncated PLY: element '" + e.name + "' item " + std::to_string(i));
          } else {
            if (pos + prop.count_type.size > bytes.size())
              Fail(file, "truncated PLY: element '" + e.name + "' item " + std::to_string(i));
            count = LoadScalar(bytes.data() + pos, prop.count_type, swap);
            pos += prop.count_type.size;
          }
          if (!(count >= 0.0) || count > 1e6)
            Fail(file, "corrupt PLY: list length " + std::to_string(count) + " in element '" + e.name + "'");
          items = static_cast<size_t>(count);
        }
        for (size_t k = 0; k < items; ++k) {
          double v = 0.0;
          if (ascii) {
            if (!scanner.Next(v))
              Fail(file, "truncated or malformed ascii PLY: element '" + e.name + "' item " + std::to_string(i) +
                             " of " + std::to_string(e.count));
          } else {
            if (pos + prop.type.size > bytes.size())
              Fail(file, "truncated PLY: element '" + e.name + "' item " + std::to_string(i) + " of " +
                             std::to_string(e.count));
            v = LoadScalar(bytes.data() + pos, prop.type, swap);
            pos += prop.type.size;
          }
          if (d && column[p] >= 0) d->scalars[column[p]][i] = v;
          if (d && static_cast<int>(p) == list_property) d->list_values.push_back(v);
        }
        if (d && static_cast<int>(p) == list_property) d->list_offsets.push_back(d->list_values.size());
      }
    }
  }
  return out;
}

}  // namespace voxfuse::io::detail
