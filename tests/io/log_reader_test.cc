// Tests of the log reader (io/log_reader.h, docs/log.md): a hand-written CSV
// cell by cell, a real log written by the lockstep host through CsvLogWriter
// and read back, every malformed input with the file and line in its message,
// and RowAt.
#include "io/log_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "config/scenario.h"
#include "io/log_writer.h"
#include "runtime/lockstep.h"

namespace diffctl {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kRoot = DIFFCTL_SOURCE_DIR;

// A file in the temporary directory, removed at the end of the test.
class TempFile {
 public:
  explicit TempFile(const std::string& name, const std::string& content = {})
      : path_((std::filesystem::temp_directory_path() /
               ("diffctl_" + std::to_string(::getpid()) + "_" + name))
                  .string()) {
    if (!content.empty() || name.find(".csv") != std::string::npos) {
      std::ofstream out(path_, std::ios::binary);
      out << content;
    }
  }
  ~TempFile() { std::filesystem::remove(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// The message of ReadLog's error on `content`.
std::string ErrorOf(const std::string& content, const std::string& name = "bad.csv") {
  TempFile file(name, content);
  try {
    ReadLog(file.path());
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << content;
  return {};
}

TEST(LogReaderTest, ReadsCellsNumbersAndText) {
  TempFile file("cells.csv",
                "\xEF\xBB\xBFt,x,mode,v\r\n"   // a BOM and CRLF line ends
                "0,1.5,path,\r\n"              // empty cell
                "\r\n"                         // blank line: skipped
                "0.052,-2e-3,halted,1.5abc\r\n"  // junk number: NaN, kept as text
                "0.104, 7 ,path,nan\n"           // spaces around a number, "nan"
                "0.104,+4,hold,1e999");          // no final newline; out of range: inf
  const LogTable log = ReadLog(file.path());
  EXPECT_EQ(log.path, file.path());
  ASSERT_EQ(log.columns, (std::vector<std::string>{"t", "x", "mode", "v"}));
  ASSERT_EQ(log.rows(), 4u);
  EXPECT_EQ(log.Column("t"), 0);
  EXPECT_EQ(log.Column("mode"), 2);
  EXPECT_EQ(log.Column("nope"), -1);
  const int x = log.Column("x"), v = log.Column("v"), mode = log.Column("mode");
  EXPECT_EQ(log.At(0, 0), 0.0);
  EXPECT_EQ(log.At(0, x), 1.5);
  EXPECT_TRUE(std::isnan(log.At(0, v)));
  EXPECT_EQ(log.Text(0, v), "");
  EXPECT_EQ(log.At(1, x), -2e-3);
  EXPECT_TRUE(std::isnan(log.At(1, v)));
  EXPECT_EQ(log.Text(1, v), "1.5abc");
  EXPECT_EQ(log.At(2, x), 7.0);
  EXPECT_TRUE(std::isnan(log.At(2, v)));
  EXPECT_EQ(log.Text(2, v), "");  // "nan" is a number
  EXPECT_EQ(log.At(3, x), 4.0);
  EXPECT_TRUE(std::isinf(log.At(3, v)));
  EXPECT_EQ(log.Text(0, mode), "path");
  EXPECT_EQ(log.Text(1, mode), "halted");
  EXPECT_EQ(log.Text(2, mode), "path");
  EXPECT_EQ(log.Text(3, mode), "hold");
  EXPECT_TRUE(std::isnan(log.At(0, mode)));
  // Numeric cells have no text; out-of-range columns and rows are NaN / "".
  EXPECT_EQ(log.Text(0, x), "");
  EXPECT_TRUE(std::isnan(log.At(0, -1)));
  EXPECT_TRUE(std::isnan(log.At(0, 99)));
  EXPECT_TRUE(std::isnan(log.At(99, 0)));
  EXPECT_EQ(log.Text(0, -1), "");
  EXPECT_EQ(log.Text(99, mode), "");
  // Text is interned: 3 distinct modes (+ "").
  EXPECT_EQ(log.text[static_cast<std::size_t>(mode)].strings.size(), 4u);
  EXPECT_TRUE(log.text[0].ids.empty());  // t has no text
}

TEST(LogReaderTest, HeaderOnlyHasNoRows) {
  TempFile file("header_only.csv", "t,x,mode\n");
  const LogTable log = ReadLog(file.path());
  EXPECT_EQ(log.columns.size(), 3u);
  EXPECT_EQ(log.rows(), 0u);
  EXPECT_EQ(RowAt(log, 1.0), 0u);
  EXPECT_EQ(log.Text(0, 2), "");
}

// Tees the records to the log writer and keeps what the log should hold.
class TeeSink : public CycleSink {
 public:
  explicit TeeSink(CsvLogWriter* writer) : writer_(writer) {}
  void OnCycle(const CycleRecord& r, const Pose2& truth, double cross_track) override {
    writer_->OnCycle(r, truth, cross_track);
    t.push_back(r.t_s);
    x.push_back(truth.x);
    x_est.push_back(r.estimate.x);
    duty_l.push_back(r.duty_pct.left);
    mode.push_back(std::string(MotionModeName(r.mode)));
    vision.push_back(r.fixes_fused > 0 ? 1.0 : 0.0);
  }
  std::vector<double> t, x, x_est, duty_l, vision;
  std::vector<std::string> mode;

 private:
  CsvLogWriter* writer_;
};

TEST(LogReaderTest, ReadsALogOfTheLockstepHost) {
  TempFile file("lockstep.csv");
  const Scenario s = LoadScenarioText(
      "duration: 4.0\nseed: 3\nconfig: profiles/rac.yaml\nplant: {model: dynamic}\n"
      "commands:\n  - {t: 0.5, cmd: set_trajectory, points: [[0.4, 0.0], [0.4, 0.3]]}\n",
      "report_log.yaml", kRoot);
  CsvLogWriter writer(file.path());
  TeeSink tee(&writer);
  const RunSummary summary = RunLockstep(s, &tee);
  writer.Close();

  const LogTable log = ReadLog(file.path());
  ASSERT_EQ(static_cast<std::int64_t>(log.rows()), summary.cycles);
  ASSERT_EQ(log.rows(), tee.t.size());
  std::vector<std::string> header;
  std::stringstream names(LogHeader());
  for (std::string name; std::getline(names, name, ',');) header.push_back(name);
  EXPECT_EQ(log.columns, header);
  const int t = log.Column("t"), x = log.Column("x"), xe = log.Column("x_est"),
            duty = log.Column("duty_l"), mode = log.Column("mode"), vision = log.Column("vision");
  bool idle_then_trajectory = false;
  for (std::size_t r = 0; r < log.rows(); ++r) {
    // 9 significant digits in the file.
    EXPECT_NEAR(log.At(r, t), tee.t[r], 1e-8 * std::max(1.0, std::abs(tee.t[r]))) << r;
    EXPECT_NEAR(log.At(r, x), tee.x[r], 1e-8 * std::max(1.0, std::abs(tee.x[r]))) << r;
    EXPECT_NEAR(log.At(r, xe), tee.x_est[r], 1e-8 * std::max(1.0, std::abs(tee.x_est[r]))) << r;
    EXPECT_NEAR(log.At(r, duty), tee.duty_l[r], 1e-6 * std::max(1.0, std::abs(tee.duty_l[r])))
        << r;
    EXPECT_EQ(log.At(r, vision), tee.vision[r]) << r;
    EXPECT_EQ(log.Text(r, mode), tee.mode[r]) << r;
    if (r > 0 && tee.mode[r - 1] != tee.mode[r]) idle_then_trajectory = true;
  }
  EXPECT_TRUE(idle_then_trajectory) << "the mode changes during the run";
  EXPECT_EQ(log.Text(log.rows() - 1, mode), summary.final_mode);
  // RowAt on the real time grid.
  const double t_mid = log.At(log.rows() / 2, t);
  EXPECT_EQ(RowAt(log, t_mid), log.rows() / 2);
  EXPECT_EQ(RowAt(log, t_mid + 1e-6), log.rows() / 2);
  EXPECT_EQ(RowAt(log, 1e9), log.rows() - 1);
}

TEST(LogReaderTest, MissingFileIsNamed) {
  const std::string path = "/nonexistent/dir/log.csv";
  try {
    ReadLog(path);
    FAIL() << "accepted a missing file";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), StartsWith(path + ": cannot open the log"));
    EXPECT_THAT(e.what(), HasSubstr("No such file"));
  }
}

TEST(LogReaderTest, DirectoryIsRefused) {
  EXPECT_THAT(
      [] {
        try {
          ReadLog(std::filesystem::temp_directory_path().string());
        } catch (const std::runtime_error& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      HasSubstr("directory"));
}

TEST(LogReaderTest, EmptyFileHasNoHeader) {
  const std::string e = ErrorOf("", "empty.csv");
  EXPECT_THAT(e, HasSubstr("empty.csv:1: no header"));
  EXPECT_THAT(ErrorOf("\n\n  \n", "blank.csv"), HasSubstr("no header"));
}

TEST(LogReaderTest, DataWithoutHeader) {
  const std::string e = ErrorOf("0,1,2\n0.1,1,2\n", "data.csv");
  EXPECT_THAT(e, HasSubstr("data.csv:1: no header: the first line is data"));
}

TEST(LogReaderTest, HeaderWithoutT) {
  EXPECT_THAT(ErrorOf("time,x\n0,1\n", "no_t.csv"), HasSubstr("no_t.csv:1: header: no 't' column"));
}

TEST(LogReaderTest, BadHeaderNames) {
  EXPECT_THAT(ErrorOf("t,x,,y\n", "hole.csv"), HasSubstr("hole.csv:1: header: column 3 has no name"));
  EXPECT_THAT(ErrorOf("t,x,x\n", "twice.csv"),
              HasSubstr("twice.csv:1: header: column 'x' appears twice (columns 2 and 3)"));
}

TEST(LogReaderTest, ShortAndLongRowsNameTheLine) {
  // A short row with rows after it: malformed, not cut.
  EXPECT_THAT(ErrorOf("t,x,y\n0,1,2\n0.1,1\n0.2,1,2\n", "short.csv"),
              HasSubstr("short.csv:3: 2 fields, the header has 3"));
  EXPECT_THAT(ErrorOf("t,x,y\n0,1,2\n0.1,1\n\n0.2,1,2\n", "short_blank.csv"),
              HasSubstr("short_blank.csv:3: 2 fields, the header has 3"));
  EXPECT_THAT(ErrorOf("t,x,y\n0,1,2\n\n0.1,1,2,3,4\n", "long.csv"),
              HasSubstr("long.csv:4: 5 fields, the header has 3"));
  // Too many fields is never a cut, even on the last row.
  EXPECT_THAT(ErrorOf("t,x,y\n0,1,2\n0.1,1,2,3", "long_last.csv"),
              HasSubstr("long_last.csv:3: 4 fields, the header has 3"));
}

TEST(LogReaderTest, LastRowCutShortIsLeftOutWithAWarning) {
  // Cut mid-row, without its newline, and with one (blank lines after it).
  for (const std::string tail : {"0.2,1", "0.2,1\n", "0.2\n\n"}) {
    TempFile file("cut.csv", "t,x,y\n0,1,2\n0.1,1,2\n" + tail);
    const LogTable log = ReadLog(file.path());
    EXPECT_EQ(log.rows(), 2u) << tail;
    EXPECT_EQ(log.At(1, log.Column("t")), 0.1) << tail;
    ASSERT_EQ(log.warnings.size(), 1u) << tail;
    EXPECT_THAT(log.warnings[0], HasSubstr(file.path() + ":4: the last row is cut short ("));
    EXPECT_THAT(log.warnings[0], HasSubstr(", the header has 3), as by a run that stopped"));
  }
  TempFile whole("whole.csv", "t,x,y\n0,1,2\n0.1,1,2");  // no newline, but every field
  const LogTable log = ReadLog(whole.path());
  EXPECT_EQ(log.rows(), 2u);
  EXPECT_TRUE(log.warnings.empty());
}

TEST(LogReaderTest, ALogOfTheLockstepHostCutAnywhereInItsLastRowReadsTheRowsBefore) {
  Scenario s = LoadScenarioFile(kRoot + "/scenarios/demo/straight_offset.yaml");
  s.duration_s = 0.5;
  TempFile full("full.csv");
  {
    CsvLogWriter writer(full.path());
    RunLockstep(s, &writer);
    writer.Close();
  }
  std::ifstream in(full.path(), std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  const std::string csv = text.str();
  const std::size_t rows = ReadLog(full.path()).rows();
  ASSERT_GT(rows, 3u);
  // The last row starts after the second-to-last newline.
  const std::size_t last_start = csv.rfind('\n', csv.size() - 2) + 1;
  const std::size_t first_comma = csv.find(',', last_start);
  // Every cut after the last row's first field, up to its last cell.
  const std::size_t last_comma = csv.rfind(',');
  for (std::size_t cut = first_comma; cut <= last_comma; cut += 7) {
    TempFile file("cut_real.csv", csv.substr(0, cut));
    const LogTable log = ReadLog(file.path());
    EXPECT_EQ(log.rows(), rows - 1) << "cut at byte " << cut;
    EXPECT_EQ(log.warnings.size(), 1u) << "cut at byte " << cut;
  }
}

TEST(LogReaderTest, DecreasingTNamesTheLine) {
  const std::string e = ErrorOf("t,x\n0,1\n0.2,1\n0.1,1\n", "back.csv");
  EXPECT_THAT(e, HasSubstr("back.csv:4: t = 0.1 is before the previous row's t = 0.2"));
}

TEST(LogReaderTest, TMustBeANumber) {
  EXPECT_THAT(ErrorOf("t,x\n0,1\nsoon,1\n", "word.csv"),
              HasSubstr("word.csv:3: t is not a number ('soon')"));
  EXPECT_THAT(ErrorOf("t,x\n,1\n", "empty_t.csv"), HasSubstr("empty_t.csv:2: t is not a number"));
}

TEST(LogReaderTest, EqualTIsAllowed) {
  TempFile file("equal.csv", "t,x\n0,1\n0,2\n0.5,3\n");
  EXPECT_EQ(ReadLog(file.path()).rows(), 3u);
}

// A table in memory, rows with the given t.
LogTable TableOfT(const std::vector<double>& ts) {
  LogTable log;
  log.columns = {"x", "t"};
  for (double t : ts) log.values.push_back({0.0, t});
  log.text.resize(2);
  return log;
}

TEST(LogReaderTest, RowAtFindsTheRowAtOrBefore) {
  const LogTable log = TableOfT({0.0, 0.5, 1.0, 1.0, 2.0});
  EXPECT_EQ(RowAt(log, -1.0), 0u);
  EXPECT_EQ(RowAt(log, 0.0), 0u);
  EXPECT_EQ(RowAt(log, 0.49), 0u);
  EXPECT_EQ(RowAt(log, 0.5), 1u);
  EXPECT_EQ(RowAt(log, 0.99), 1u);
  EXPECT_EQ(RowAt(log, 1.0), 3u);  // the last of equal times
  EXPECT_EQ(RowAt(log, 1.5), 3u);
  EXPECT_EQ(RowAt(log, 2.0), 4u);
  EXPECT_EQ(RowAt(log, 100.0), 4u);
  EXPECT_EQ(RowAt(TableOfT({}), 1.0), 0u);
  EXPECT_EQ(RowAt(LogTable{}, 1.0), 0u);  // no t column
}

TEST(LogReaderTest, LongLogRoundTrip) {
  // 100 000 rows: lines longer than nothing special, but across many buffer
  // refills; every value read back.
  std::string text = "t,a,mode\n";
  for (int i = 0; i < 100000; ++i) {
    text += std::to_string(i * 1e-3) + "," + std::to_string(i % 97) + "," +
            (i % 1000 < 500 ? "path" : "hold") + "\n";
  }
  TempFile file("long.csv", text);
  const LogTable log = ReadLog(file.path());
  ASSERT_EQ(log.rows(), 100000u);
  for (std::size_t i = 0; i < log.rows(); i += 997) {
    EXPECT_EQ(log.At(i, 1), static_cast<double>(i % 97));
    EXPECT_EQ(log.Text(i, 2), i % 1000 < 500 ? "path" : "hold");
  }
  EXPECT_EQ(RowAt(log, 12.3455), 12345u);
}

}  // namespace
}  // namespace diffctl
