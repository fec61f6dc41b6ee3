#include "io/replay.h"

#include <algorithm>
#include <cmath>

namespace diffctl {
namespace {

MotionMode ModeOf(std::string_view name) {
  for (MotionMode m : {MotionMode::kIdle, MotionMode::kHalted, MotionMode::kVelocity,
                       MotionMode::kAngularVelocity, MotionMode::kPoint, MotionMode::kTrajectory,
                       MotionMode::kPath, MotionMode::kHold}) {
    if (name == MotionModeName(m)) return m;
  }
  return MotionMode::kIdle;
}

double OrZero(double v) { return std::isfinite(v) ? v : 0.0; }

}  // namespace

ReplayPort::ReplayPort(const LogTable& log, const Params& params, double speed, bool loop)
    : log_(log), params_(params), speed_(speed), loop_(loop) {
  t_ = log.Column("t");
  x_ = log.Column("x");
  y_ = log.Column("y");
  h_ = log.Column("h");
  xe_ = log.Column("x_est");
  ye_ = log.Column("y_est");
  he_ = log.Column("h_est");
  const char* cov[6] = {"p_xx", "p_xy", "p_xh", "p_yy", "p_yh", "p_hh"};
  for (int i = 0; i < 6; ++i) cov_[i] = log.Column(cov[i]);
  xr_ = log.Column("x_ref");
  yr_ = log.Column("y_ref");
  hr_ = log.Column("h_ref");
  ex_ = log.Column("e_x");
  ey_ = log.Column("e_y");
  eh_ = log.Column("e_h");
  vr_ = log.Column("v_ref");
  wr_ = log.Column("w_ref");
  vd_ = log.Column("v_d");
  wd_ = log.Column("w_d");
  v_ = log.Column("v");
  w_ = log.Column("w");
  dl_ = log.Column("duty_l");
  dr_ = log.Column("duty_r");
  const char* th[4] = {"theta_1", "theta_2", "theta_3", "theta_4"};
  for (int i = 0; i < 4; ++i) th_[i] = log.Column(th[i]);
  vision_ = log.Column("vision");
  mode_ = log.Column("mode");
  if (log.rows() > 0) {
    t_start_ = log.At(0, t_);
    t_end_ = log.At(log.rows() - 1, t_);
  }
  Anchor(t_start_);
}

void ReplayPort::Anchor(double t_s) {
  anchor_t_ = std::clamp(t_s, t_start_, t_end_);
  anchor_wall_ = Clock::now();
}

double ReplayPort::Now() const {
  const double elapsed = std::chrono::duration<double>(Clock::now() - anchor_wall_).count();
  double t = anchor_t_ + elapsed * speed_;
  const double span = t_end_ - t_start_;
  if (t > t_end_) t = loop_ && span > 0.0 ? t_start_ + std::fmod(t - t_start_, span) : t_end_;
  return t;
}

bool ReplayPort::ReplaySeek(double t_s) {
  Anchor(t_s);
  return true;
}

bool ReplayPort::ReplaySpeed(double speed) {
  if (!(speed >= 0.0 && speed <= 100.0)) return false;
  Anchor(Now());  // keep the position, change the rate
  speed_ = speed;
  return true;
}

bool ReplayPort::has_truth() const {
  for (std::size_t r = 0; r < log_.rows(); ++r) {
    if (std::isfinite(log_.At(r, x_))) return true;
  }
  return false;
}

const LiveStatus& ReplayPort::ReadStatus() {
  if (log_.rows() == 0) return status_;
  const std::size_t row = RowAt(log_, Now());
  auto at = [&](int col) { return OrZero(log_.At(row, col)); };
  LiveStatus& s = status_;
  s.t_s = log_.At(row, t_);
  s.estimate = {at(xe_), at(ye_), at(he_)};
  for (int i = 0; i < 6; ++i) s.covariance[static_cast<std::size_t>(i)] = at(cov_[i]);
  s.has_truth = std::isfinite(log_.At(row, x_));
  s.truth = {at(x_), at(y_), at(h_)};
  s.ref = std::isfinite(log_.At(row, xr_)) ? Pose2{at(xr_), at(yr_), at(hr_)} : s.estimate;
  s.error = {at(ex_), at(ey_), at(eh_)};
  s.reference = {at(vr_), at(wr_)};
  s.desired = {at(vd_), at(wd_)};
  s.measured = {at(v_), at(w_)};
  s.duty_pct = {at(dl_), at(dr_)};
  for (int i = 0; i < 4; ++i) s.theta[static_cast<std::size_t>(i)] = at(th_[i]);
  s.vision = at(vision_) != 0.0;
  s.mode = ModeOf(log_.Text(row, mode_));
  s.halt_reason = HaltReason::kNone;  // a log does not say why
  s.cycles = static_cast<std::int64_t>(row) + 1;
  return s;
}

}  // namespace diffctl
