#include <voxfuse/io/atomic_file.hpp>

#include "io_test_util.hpp"
#include "test_data.hpp"

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

size_t CountFiles(const fs::path& dir) {
  return static_cast<size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(AtomicFile, WritesAndReplaces) {
  const auto dir = test::ScratchDir("atomic_write");
  const auto file = dir / "a.txt";
  WriteFileAtomically(file, "first");
  EXPECT_EQ(test::ReadBytes(file), "first");
  WriteFileAtomically(file, "second, longer");
  EXPECT_EQ(test::ReadBytes(file), "second, longer");
  EXPECT_EQ(CountFiles(dir), 1u);  // no temporary left behind
}

TEST(AtomicFile, FailedWriteKeepsOldFileAndLeavesNoTemporary) {
  const auto dir = test::ScratchDir("atomic_fail");
  const auto file = dir / "map.bin";
  WriteFileAtomically(file, "precious");
  fs::path seen_temporary;
  EXPECT_THROW(WriteAtomically(file,
                               [&](const fs::path& temporary) {
                                 seen_temporary = temporary;
                                 test::WriteBytes(temporary, "half-writ");
                                 throw std::runtime_error("simulated disk full");
                               }),
               Error);
  EXPECT_EQ(seen_temporary.parent_path(), dir);   // same folder, so rename is atomic
  EXPECT_EQ(seen_temporary.extension(), ".bin");  // extension kept for format-by-extension writers
  EXPECT_EQ(test::ReadBytes(file), "precious");
  EXPECT_EQ(CountFiles(dir), 1u);
  ExpectErrorNaming([&] { WriteAtomically(file, [](const fs::path&) { throw std::runtime_error("x"); }); }, file);
}

TEST(AtomicFile, MissingFolderNamesFile) {
  const auto file = test::ScratchDir("atomic_nofolder") / "no" / "such" / "out.txt";
  ExpectErrorNaming([&] { WriteFileAtomically(file, "x"); }, file, "does not exist");
}

TEST(AtomicFile, WriterThatProducesNothingIsAnError) {
  const auto file = test::ScratchDir("atomic_nothing") / "out.txt";
  ExpectErrorNaming([&] { WriteAtomically(file, [](const fs::path&) {}); }, file);
  EXPECT_FALSE(fs::exists(file));
}

}  // namespace
}  // namespace voxfuse::io
