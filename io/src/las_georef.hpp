// Internal: LAS georeferencing VLRs (GeoTIFF keys, OGC WKT) -> EPSG code and length units.
#pragma once

#include <voxfuse/io/las.hpp>

#include <filesystem>
#include <string>

namespace voxfuse::io::detail {

/// Walks the `vlr_count` VLRs after the header and fills has_geotiff_keys / has_wkt / epsg / units.
/// GeoTIFF keys win over WKT. @throw voxfuse::Error naming the file when a VLR runs past the point data.
void ReadLasGeoreference(const std::string& bytes, size_t header_size, size_t vlr_count, size_t point_offset,
                         const std::filesystem::path& file, LasHeaderInfo& header);

/// Unit of an EPSG unit-of-measure code (9001 metre, 9002 foot, 9003 US survey foot, ...), or nullopt.
std::optional<LasUnit> UnitFromEpsg(int code);

/// Linear UNIT of the PROJCS (horizontal) or VERT_CS (vertical) node of WKT1 (WKT2: PROJCRS / VERTCRS with
/// LENGTHUNIT), or nullopt when absent.
std::optional<LasUnit> UnitFromWkt(const std::string& wkt, bool vertical);

}  // namespace voxfuse::io::detail
