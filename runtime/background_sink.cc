#include "runtime/background_sink.h"

#include <stdexcept>
#include <utility>

namespace diffctl {

BackgroundSink::BackgroundSink(CycleSink* target, int batch_rows, int max_batches)
    : target_(target),
      batch_rows_(static_cast<std::size_t>(batch_rows)),
      max_batches_(static_cast<std::size_t>(max_batches)) {
  if (target == nullptr || batch_rows < 1 || max_batches < 1) {
    throw std::invalid_argument("BackgroundSink: needs a target, batch_rows >= 1, max_batches >= 1");
  }
  current_.reserve(batch_rows_);
  worker_ = std::thread([this] { Work(); });
}

BackgroundSink::~BackgroundSink() {
  try {
    Finish();
  } catch (...) {  // NOLINT(bugprone-empty-catch): Finish() is the place to see it
  }
}

void BackgroundSink::OnCycle(const CycleRecord& record, const Pose2& true_pose,
                             double cross_track_m) {
  current_.push_back({record, true_pose, cross_track_m});
  if (current_.size() >= batch_rows_) Hand(std::move(current_));
}

void BackgroundSink::Hand(Batch&& batch) {
  Batch next;
  {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return queue_.size() < max_batches_ || error_ != nullptr; });
    if (error_ == nullptr) queue_.push_back(std::move(batch));
    if (!spare_.empty()) {
      next = std::move(spare_.back());
      spare_.pop_back();
    }
  }
  changed_.notify_all();
  next.clear();
  next.reserve(batch_rows_);
  current_ = std::move(next);
}

void BackgroundSink::Work() {
  for (;;) {
    Batch batch;
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] { return !queue_.empty() || stop_; });
      if (queue_.empty()) return;  // stop_ and nothing left
      batch = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    changed_.notify_all();
    std::exception_ptr error;
    try {
      for (const Row& row : batch) target_->OnCycle(row.record, row.truth, row.cross_track_m);
    } catch (...) {
      error = std::current_exception();
    }
    {
      std::lock_guard lock(mutex_);
      busy_ = false;
      if (error != nullptr && error_ == nullptr) {
        error_ = error;
        queue_.clear();  // the rest cannot be written either
      }
      spare_.push_back(std::move(batch));
    }
    changed_.notify_all();
  }
}

void BackgroundSink::Finish() {
  if (!finished_) {
    finished_ = true;
    if (!current_.empty()) Hand(std::move(current_));
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    worker_.join();
    if (error_ == nullptr) {
      try {
        target_->Finish();
      } catch (...) {
        error_ = std::current_exception();
      }
    }
  }
  if (error_ != nullptr) std::rethrow_exception(error_);
}

}  // namespace diffctl
