#include "sim/disturbances.h"

#include <iterator>

namespace diffctl {

namespace {
constexpr double kTimeEps = 1e-12;  // an event at t is due at the step at t
}

DisturbancePlayer::DisturbancePlayer(const std::vector<EventSpec>& events, Camera* camera,
                                     DynamicPlant* dynamic, KinematicPlant* kinematic)
    : events_(events), camera_(camera), dynamic_(dynamic), kinematic_(kinematic) {
  ongoing_.reserve(events_.size());
  for (const EventSpec& e : events_) {
    if (e.type == EventType::kVisionBlackout) camera_->Blackout(e.t_s, e.t_s + e.duration_s);
  }
}

void DisturbancePlayer::Advance(double t_s) {
  for (; next_ < events_.size() && events_[next_].t_s <= t_s + kTimeEps; ++next_) {
    const EventSpec& e = events_[next_];
    ++applied_;
    switch (e.type) {
      case EventType::kVisionBlackout:
        break;  // the camera has it
      case EventType::kKidnap:
        if (dynamic_ != nullptr) dynamic_->SetPose(e.pose);
        if (kinematic_ != nullptr) kinematic_->SetPose(e.pose);
        break;
      case EventType::kVisionOutlier:
        camera_->InjectOutlier(e.offset);
        break;
      case EventType::kBlockWheel:
        if (dynamic_ != nullptr) {
          dynamic_->BlockWheel(e.wheel, true);
          ongoing_.push_back({e.t_s + e.duration_s, e.type, e.wheel});
        }
        break;
      case EventType::kPush:
        if (dynamic_ != nullptr) {
          dynamic_->SetPushForce(e.force_N);
          ongoing_.push_back({e.t_s + e.duration_s, e.type, 0});
        }
        break;
    }
  }
  for (auto it = ongoing_.begin(); it != ongoing_.end();) {
    if (it->t_end > t_s + kTimeEps) {
      ++it;
      continue;
    }
    if (it->type == EventType::kBlockWheel) dynamic_->BlockWheel(it->wheel, false);
    if (it->type == EventType::kPush) dynamic_->SetPushForce({0.0, 0.0});
    it = ongoing_.erase(it);
  }
}

}  // namespace diffctl
