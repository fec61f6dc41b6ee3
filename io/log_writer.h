// The run log: CSV, one row per control cycle (docs/log.md). Columns whose
// parts do not exist yet are present and empty.
#pragma once

#include <cstdio>
#include <string>

#include "runtime/lockstep.h"

namespace diffctl {

/// The header row, comma-separated, in column order.
const std::string& LogHeader();

class CsvLogWriter : public CycleSink {
 public:
  /// Opens (truncates) `path`; throws std::runtime_error naming it on failure.
  explicit CsvLogWriter(const std::string& path);
  ~CsvLogWriter() override;
  CsvLogWriter(const CsvLogWriter&) = delete;
  CsvLogWriter& operator=(const CsvLogWriter&) = delete;

  void OnCycle(const CycleRecord& record, const Pose2& true_pose, double cross_track_m) override;
  /// With a motor board: its link's columns filled (docs/log.md).
  void OnCycle(const CycleRecord& record, const Pose2& true_pose, double cross_track_m,
               const LinkHealth* link) override;
  /// Flushes and closes; throws std::runtime_error when the disk failed.
  void Close();

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  std::string row_;  // reused buffer
};

}  // namespace diffctl
