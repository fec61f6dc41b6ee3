// BackgroundSink (runtime/background_sink.h): every row reaches the target,
// in order, on one other thread; Finish() waits for them and rethrows the
// target's error; a lockstep run through it logs exactly what a direct sink
// logs.
#include "runtime/background_sink.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "config/scenario.h"

namespace diffctl {
namespace {

const std::string kRoot = DIFFCTL_SOURCE_DIR;

class Recorder : public CycleSink {
 public:
  void OnCycle(const CycleRecord& r, const Pose2& truth, double xt) override {
    if (throw_at >= 0 && static_cast<int>(t.size()) == throw_at) throw std::runtime_error("disk full");
    t.push_back(r.t_s);
    x.push_back(truth.x);
    cross.push_back(xt);
    threads.push_back(std::this_thread::get_id());
  }
  void Finish() override { ++finished; }
  std::vector<double> t, x, cross;
  std::vector<std::thread::id> threads;
  int finished = 0;
  int throw_at = -1;
};

void Feed(CycleSink* sink, int rows) {
  for (int k = 0; k < rows; ++k) {
    CycleRecord r;
    r.t_s = k;
    sink->OnCycle(r, {2.0 * k, 0.0, 0.0}, 0.5 * k);
  }
}

TEST(BackgroundSinkTest, EveryRowInOrderOnOneWorkerThread) {
  for (int batch : {1, 3, 256}) {
    Recorder target;
    {
      BackgroundSink sink(&target, batch, /*max_batches=*/2);
      Feed(&sink, 1001);  // not a multiple of the batch: the last one is partial
      sink.Finish();
      EXPECT_EQ(target.finished, 1);
      sink.Finish();  // idempotent
      EXPECT_EQ(target.finished, 1);
    }
    ASSERT_EQ(target.t.size(), 1001u) << batch;
    for (int k = 0; k < 1001; ++k) {
      EXPECT_EQ(target.t[k], k);
      EXPECT_EQ(target.x[k], 2.0 * k);
      EXPECT_EQ(target.cross[k], 0.5 * k);
      EXPECT_EQ(target.threads[k], target.threads[0]);
    }
    EXPECT_NE(target.threads[0], std::this_thread::get_id());
  }
}

TEST(BackgroundSinkTest, TheTargetsErrorComesOutOfFinish) {
  Recorder target;
  target.throw_at = 10;
  BackgroundSink sink(&target, /*batch_rows=*/4, /*max_batches=*/1);
  Feed(&sink, 200);  // must not block once the worker has failed
  try {
    sink.Finish();
    ADD_FAILURE() << "Finish() did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "disk full");
  }
  EXPECT_EQ(target.t.size(), 10u);
  EXPECT_EQ(target.finished, 0);
  EXPECT_THROW(sink.Finish(), std::runtime_error);  // and again
}

TEST(BackgroundSinkTest, RejectsBadArguments) {
  Recorder target;
  EXPECT_THROW(BackgroundSink(nullptr), std::invalid_argument);
  EXPECT_THROW(BackgroundSink(&target, 0), std::invalid_argument);
  EXPECT_THROW(BackgroundSink(&target, 4, 0), std::invalid_argument);
}

TEST(BackgroundSinkTest, ALockstepRunLogsTheSameThroughIt) {
  const Scenario s = LoadScenarioFile(kRoot + "/scenarios/demo/square_trajectory.yaml");
  Recorder direct, behind;
  const RunSummary a = RunLockstep(s, &direct);
  BackgroundSink sink(&behind, 16, 2);
  const RunSummary b = RunLockstep(s, &sink);  // RunLockstep calls Finish()
  EXPECT_EQ(direct.finished, 1);
  EXPECT_EQ(behind.finished, 1);
  EXPECT_EQ(a.cycles, b.cycles);
  ASSERT_EQ(static_cast<std::int64_t>(behind.t.size()), a.cycles);
  EXPECT_EQ(behind.t, direct.t);
  EXPECT_EQ(behind.x, direct.x);
  for (std::size_t k = 0; k < direct.cross.size(); ++k) {
    EXPECT_TRUE(behind.cross[k] == direct.cross[k] ||
                (std::isnan(behind.cross[k]) && std::isnan(direct.cross[k])));
  }
}

}  // namespace
}  // namespace diffctl
