// libFuzzer target of the plain UDP JSON pose stream (io/udp_pose.h,
// docs/pose-sources.md): arbitrary bytes as one datagram, decoded for any id and for a
// given one; every fix re-encoded with EncodeUdpPose and decoded again. A violated
// invariant traps (a finding), as does any crash or sanitizer report.
//
// Invariants: the reject is kNone, kMalformed, kOversized, kNonFinite or kWrongRobot;
// the error is empty exactly with kNone and is one line of printable ASCII; a fix has a
// finite t and pose, h in [-pi, pi), sigmas NaN or finite and > 0, t_sent NaN or finite;
// with an id wanted, the verdict is the same as for any id unless the datagram carries
// another id (then kWrongRobot); a fix re-encoded decodes to the same fix exactly (h
// wrapped once more; an id < 0 left out, as the encoder has it), twice over.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>

#include "core/types.h"
#include "io/udp_pose.h"

namespace {

using namespace diffctl;

void Check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "udp_pose_fuzz invariant violated: %s\n", what);
  __builtin_trap();
}

bool Same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

bool OneLine(const std::string& s) {
  for (const char c : s) {
    if (c < 0x20 || c >= 0x7F) return false;
  }
  return true;
}

bool OptionalSigma(double s) { return std::isnan(s) || (std::isfinite(s) && s > 0.0); }

std::span<const std::uint8_t> Bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

void CheckCommon(const UdpPoseDecoded& d) {
  Check(d.reject == PoseReject::kNone || d.reject == PoseReject::kMalformed ||
            d.reject == PoseReject::kOversized || d.reject == PoseReject::kNonFinite ||
            d.reject == PoseReject::kWrongRobot,
        "a reject the UDP stream does not give");
  Check(d.error.empty() == (d.reject == PoseReject::kNone), "error set iff rejected");
  Check(OneLine(d.error), "error is not one printable line");
}

void CheckFix(const UdpPoseDecoded& d) {
  Check(std::isfinite(d.t_s) && IsFinite(d.pose), "a fix with non-finite numbers");
  Check(d.pose.h >= -kPi && d.pose.h < kPi, "a fix's heading outside [-pi, pi)");
  Check(OptionalSigma(d.sigma_xy) && OptionalSigma(d.sigma_h), "a fix with a bad sigma");
  Check(std::isnan(d.t_sent_s) || std::isfinite(d.t_sent_s), "a fix with a bad t_sent");
  Check(d.has_id || d.id == 0, "an id without has_id");

  const std::string text =
      EncodeUdpPose(d.t_s, d.pose, d.sigma_xy, d.sigma_h, d.has_id ? d.id : -1, d.t_sent_s);
  const UdpPoseDecoded e = DecodeUdpPose(Bytes(text), -1);
  Check(e.reject == PoseReject::kNone, "a re-encoded fix is not a fix");
  Check(e.t_s == d.t_s && e.pose.x == d.pose.x && e.pose.y == d.pose.y &&
            e.pose.h == WrapAngle(d.pose.h),
        "a re-encoded fix moved");
  Check(Same(e.sigma_xy, d.sigma_xy) && Same(e.sigma_h, d.sigma_h) && Same(e.t_sent_s, d.t_sent_s),
        "a re-encoded fix's optional numbers differ");
  // An id < 0 in the datagram is left out by the encoder (its "omit").
  Check(d.has_id && d.id < 0 ? !e.has_id : (e.has_id == d.has_id && e.id == d.id),
        "a re-encoded fix's id differs");
  const std::string again =
      EncodeUdpPose(e.t_s, e.pose, e.sigma_xy, e.sigma_h, e.has_id ? e.id : -1, e.t_sent_s);
  const UdpPoseDecoded f = DecodeUdpPose(Bytes(again), -1);
  Check(f.reject == PoseReject::kNone && f.pose.h == WrapAngle(e.pose.h),
        "a twice re-encoded fix differs");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> datagram(data, size);
  const UdpPoseDecoded any = DecodeUdpPose(datagram, -1);
  CheckCommon(any);
  Check(any.reject != PoseReject::kWrongRobot, "kWrongRobot with any id wanted");
  if (any.reject == PoseReject::kNone) CheckFix(any);

  const std::int64_t want = 3;
  const UdpPoseDecoded one = DecodeUdpPose(datagram, want);
  CheckCommon(one);
  if (any.reject == PoseReject::kNone && any.has_id && any.id != want) {
    Check(one.reject == PoseReject::kWrongRobot, "another robot's fix accepted");
  } else {
    Check(one.reject == any.reject, "the wanted id changed a verdict it has no part in");
  }
  return 0;
}
