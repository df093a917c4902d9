#include <voxfuse/io/imu_csv.hpp>

#include "io_test_util.hpp"
#include "test_data.hpp"

#include <cmath>
#include <string>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

const char* kHeader = "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n";

std::string Row(long long t, double v) {
  return std::to_string(t) + "," + std::to_string(v) + ",0.1,0.2,9.8,0.3,-0.4\n";
}

std::string Rows(int n, long long step = 5000000) {
  std::string s = kHeader;
  for (int i = 0; i < n; ++i) s += Row(1403715273262142976LL + i * step, i * 0.01);
  return s;
}

TEST(ImuCsv, RealEurocLog) {
  VOXFUSE_REQUIRE_DATA("euroc_v101_stereo_imu/mav0/imu0/data.csv");
  const ImuLog log = ReadEurocImuCsv(test::DataPath("euroc_v101_stereo_imu/mav0/imu0/data.csv"));
  // SOURCE.md: 29120 samples at 200 Hz, 145.6 s, accel norm median 9.808 m/s^2.
  ASSERT_EQ(log.size(), 29120u);
  ASSERT_EQ(log.samples.rows(), 29120);
  ASSERT_EQ(log.samples.cols(), 6);
  EXPECT_EQ(log.timestamps_ns.front(), 1403715273262142976LL);
  const double seconds = static_cast<double>(log.timestamps_ns.back() - log.timestamps_ns.front()) * 1e-9;
  EXPECT_NEAR(seconds, 145.6, 0.01);
  EXPECT_DOUBLE_EQ(log.samples(0, 0), -0.0020943951023931952);  // first data row of the file
  EXPECT_DOUBLE_EQ(log.samples(0, 3), 9.0874956666666655);
  std::vector<double> norms(log.size());
  for (size_t i = 0; i < log.size(); ++i) norms[i] = log.samples.row(static_cast<long>(i)).tail<3>().norm();
  std::nth_element(norms.begin(), norms.begin() + norms.size() / 2, norms.end());
  EXPECT_NEAR(norms[norms.size() / 2], 9.808, 0.005);
}

TEST(ImuCsv, RoundTripIsExact) {
  const fs::path dir = test::ScratchDir("imu_csv_round_trip");
  ImuLog log;
  log.samples = Eigen::MatrixXd::Random(50, 6) * 20;
  for (int i = 0; i < 50; ++i) log.timestamps_ns.push_back(1000000000LL + 5000000LL * i);
  WriteEurocImuCsv(dir / "imu.csv", log);
  const ImuLog back = ReadEurocImuCsv(dir / "imu.csv");
  EXPECT_EQ(back.timestamps_ns, log.timestamps_ns);
  EXPECT_EQ(back.samples, log.samples);
}

TEST(ImuCsv, AcceptsCrlfBlankLinesAndJitter) {
  const fs::path dir = test::ScratchDir("imu_csv_crlf");
  std::string text = "#header\r\n1000000000,1,2,3,4,5,6\r\n\r\n1005200000, 1,2,3,4,5,6\r\n1009900000,1,2,3,4,5,6\r\n";
  test::WriteBytes(dir / "a.csv", text);
  const ImuLog log = ReadEurocImuCsv(dir / "a.csv");
  EXPECT_EQ(log.size(), 3u);
  EXPECT_EQ(log.samples(1, 5), 6.0);
}

TEST(ImuCsv, BadRowsNameFileAndLine) {
  const fs::path dir = test::ScratchDir("imu_csv_bad");
  std::string text = Rows(10);
  test::WriteBytes(dir / "fields.csv", text + "1403715273312142976,1,2,3\n");
  ExpectErrorNaming([&] { ReadEurocImuCsv(dir / "fields.csv"); }, dir / "fields.csv", "line 12: expected 7");
  test::WriteBytes(dir / "junk.csv", text + "1403715273312142976,1,2,x,4,5,6\n");
  ExpectErrorNaming([&] { ReadEurocImuCsv(dir / "junk.csv"); }, dir / "junk.csv", "line 12: field 4: cannot parse 'x'");
  test::WriteBytes(dir / "nan.csv", text + "1403715273312142976,1,2,nan,4,5,6\n");
  ExpectErrorNaming([&] { ReadEurocImuCsv(dir / "nan.csv"); }, dir / "nan.csv", "line 12: field 4 is not finite");
  test::WriteBytes(dir / "stamp.csv", text + "1.4e18,1,2,3,4,5,6\n");
  ExpectErrorNaming([&] { ReadEurocImuCsv(dir / "stamp.csv"); }, dir / "stamp.csv", "line 12: timestamp");
}

TEST(ImuCsv, NonMonotonicTimestampsAndGapsAreErrors) {
  const fs::path dir = test::ScratchDir("imu_csv_time");
  std::string text = Rows(10);
  test::WriteBytes(dir / "back.csv", text + Row(1403715273262142976LL + 8 * 5000000LL, 1));
  ExpectErrorNaming([&] { ReadEurocImuCsv(dir / "back.csv"); }, dir / "back.csv", "line 12: timestamp");
  test::WriteBytes(dir / "same.csv", text + Row(1403715273262142976LL + 9 * 5000000LL, 1));
  ExpectErrorNaming([&] { ReadEurocImuCsv(dir / "same.csv"); }, dir / "same.csv", "is not after the previous");
  // One dropped sample (a 10 ms step among 5 ms steps) is a gap; the error names the line after it.
  test::WriteBytes(dir / "gap.csv", text + Row(1403715273262142976LL + 11 * 5000000LL, 1));
  ExpectErrorNaming([&] { ReadEurocImuCsv(dir / "gap.csv"); }, dir / "gap.csv", "line 12: gap of 10");
}

TEST(ImuCsv, MissingOrTooShortFiles) {
  const fs::path dir = test::ScratchDir("imu_csv_short");
  ExpectErrorNaming([&] { ReadEurocImuCsv(dir / "none.csv"); }, dir / "none.csv");
  test::WriteBytes(dir / "one.csv", Rows(1));
  ExpectErrorNaming([&] { ReadEurocImuCsv(dir / "one.csv"); }, dir / "one.csv", "fewer than 2");
}

}  // namespace
}  // namespace voxfuse::io
