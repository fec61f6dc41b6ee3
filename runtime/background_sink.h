// A CycleSink that hands the rows to another sink on a worker thread, so that
// formatting and writing the log (io/log_writer.h) runs on a second core
// beside the simulation instead of inside its loop. Lossless: when the worker
// falls behind by `max_batches` batches, OnCycle waits (this is the lockstep
// host, not the real-time control path; the real-time node's log task drops
// rows instead).
//
// Rows are copied into batches of `batch_rows`; the target sees them in
// order, on the worker thread only. Finish() (called by RunLockstep before it
// stops its clock) hands over the last partial batch, waits until the target
// has seen every row, then calls the target's Finish(); an exception thrown
// by the target on the worker is rethrown there.
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "runtime/lockstep.h"

namespace diffctl {

class BackgroundSink : public CycleSink {
 public:
  /// `target` must outlive this sink. batch_rows ≥ 1, max_batches ≥ 1.
  explicit BackgroundSink(CycleSink* target, int batch_rows = 256, int max_batches = 8);
  ~BackgroundSink() override;  // finishes, swallowing a target's error (call Finish to see it)
  BackgroundSink(const BackgroundSink&) = delete;
  BackgroundSink& operator=(const BackgroundSink&) = delete;

  void OnCycle(const CycleRecord& record, const Pose2& true_pose, double cross_track_m) override;
  void Finish() override;

 private:
  struct Row {
    CycleRecord record;
    Pose2 truth;
    double cross_track_m;
  };
  using Batch = std::vector<Row>;

  void Work();
  void Hand(Batch&& batch);  // to the worker, waiting while max_batches are queued

  CycleSink* target_;
  const std::size_t batch_rows_;
  const std::size_t max_batches_;
  Batch current_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Batch> queue_;   // full batches for the worker
  std::vector<Batch> spare_;  // emptied batches, reused
  bool busy_ = false;         // the worker holds a batch
  bool stop_ = false;
  bool finished_ = false;
  std::exception_ptr error_;
  std::thread worker_;
};

}  // namespace diffctl
