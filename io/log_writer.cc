#include "io/log_writer.h"

#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

namespace diffctl {

const std::string& LogHeader() {
  static const std::string header =
      "t,x,y,h,x_est,y_est,h_est,p_xx,p_xy,p_xh,p_yy,p_yh,p_hh,x_ref,y_ref,h_ref,e_x,e_y,e_h,"
      "v_ref,w_ref,v_d,w_d,v,w,tau_l,tau_r,duty_l,duty_r,theta_1,theta_2,theta_3,theta_4,"
      "vision,mode,a_l,a_r,g_track,a_ref,alpha_ref,cross_track,saturated,fault,"
      "link_age_ms,link_lost,link_bad_frames,link_duty_lost,board_status,battery_mv";
  return header;
}

CsvLogWriter::CsvLogWriter(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    throw std::runtime_error(
        fmt::format("cannot write the log '{}': {}", path, std::strerror(errno)));
  }
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 16);
  std::fputs(LogHeader().c_str(), file_);
  std::fputc('\n', file_);
  row_.reserve(512);
}

CsvLogWriter::~CsvLogWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void CsvLogWriter::Close() {
  if (file_ == nullptr) return;
  const bool failed = std::ferror(file_) != 0;
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (failed || close_failed)
    throw std::runtime_error(fmt::format("writing the log '{}' failed", path_));
}

namespace {
// One number (9 significant digits), or an empty field when it is not
// finite. std::to_chars: no locale, no allocation beyond the row's buffer.
void Field(std::string* row, double value) {
  if (std::isfinite(value)) {
    char text[32];
    const auto end = std::to_chars(text, text + sizeof text, value, std::chars_format::general, 9);
    row->append(text, end.ptr);
  }
  row->push_back(',');
}
void Empty(std::string* row, int count) { row->append(static_cast<size_t>(count), ','); }
}  // namespace

void CsvLogWriter::OnCycle(const CycleRecord& r, const Pose2& truth, double cross_track_m) {
  OnCycle(r, truth, cross_track_m, nullptr);
}

void CsvLogWriter::OnCycle(const CycleRecord& r, const Pose2& truth, double cross_track_m,
                           const LinkHealth* link) {
  std::string& row = row_;
  row.clear();
  Field(&row, r.t_s);
  Field(&row, truth.x);
  Field(&row, truth.y);
  Field(&row, truth.h);
  Field(&row, r.estimate.x);
  Field(&row, r.estimate.y);
  Field(&row, r.estimate.h);
  if (r.has_covariance) {
    for (double p : r.covariance) Field(&row, p);
  } else {
    Empty(&row, 6);
  }
  const bool track = r.reference.track;
  Field(&row, track ? r.reference.pose.x : NAN);
  Field(&row, track ? r.reference.pose.y : NAN);
  Field(&row, track ? r.reference.pose.h : NAN);
  Field(&row, track ? r.error.x : NAN);
  Field(&row, track ? r.error.y : NAN);
  Field(&row, track ? r.error.h : NAN);
  Field(&row, r.reference.twist.v);
  Field(&row, r.reference.twist.w);
  Field(&row, r.desired.v);
  Field(&row, r.desired.w);
  Field(&row, r.measured.v);
  Field(&row, r.measured.w);
  Field(&row, r.torque_Nm.left);
  Field(&row, r.torque_Nm.right);
  Field(&row, r.duty_pct.left);
  Field(&row, r.duty_pct.right);
  for (double theta : r.theta) Field(&row, theta);
  row.append(r.fixes_fused > 0 ? "1," : "0,");
  row.append(MotionModeName(r.mode));
  row.push_back(',');
  if (r.has_bias) {
    for (double b : r.bias) Field(&row, b);
  } else {
    Empty(&row, 3);
  }
  Field(&row, r.reference.accel.v);
  Field(&row, r.reference.accel.w);
  Field(&row, cross_track_m);
  row.append(r.clamped || r.wheel_saturated || r.duty_saturated ? "1," : "0,");
  row.append(r.fault ? "1," : "0,");
  if (link != nullptr) {
    Field(&row, link->state_age_s * 1e3);
    row.append(link->lost ? "1," : "0,");
    Field(&row, static_cast<double>(link->bad_frames_host + link->bad_frames_board));
    Field(&row, static_cast<double>(link->duty_dropped + link->duty_not_applied));
    Field(&row, link->status);
    Field(&row, link->battery_mv);
    row.back() = '\n';
  } else {
    Empty(&row, 5);
    row.push_back('\n');
  }
  std::fwrite(row.data(), 1, row.size(), file_);
}

}  // namespace diffctl
