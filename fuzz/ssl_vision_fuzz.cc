// libFuzzer target of the SSL-Vision decoder (io/ssl_vision.h, docs/pose-sources.md):
// arbitrary bytes as one datagram, decoded under four selections (each team, a
// confidence bound, a camera mask); every fix re-encoded with EncodeSslDetection and
// decoded again. A violated invariant traps (a finding), as does any crash or sanitizer
// report.
//
// Invariants: the reject is one of the enum's and has a name; a fix has a finite pose,
// h in [-pi, pi), finite times, a candidate, a confidence at or above the bound and a
// selected camera; the selections agree on what does not depend on them (a packet that
// is oversized, malformed or without a detection frame is so for all; the geometry flag;
// past those, the frame's camera_id, frame_number and times); with no camera selected,
// a packet with a detection frame is kCamera; a fix re-encoded alone decodes to the same
// fix (x, y, times, camera, frame, confidence exactly; h as its float, wrapped).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <span>
#include <vector>

#include "core/types.h"
#include "io/ssl_vision.h"

namespace {

using namespace diffctl;

void Check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "ssl_vision_fuzz invariant violated: %s\n", what);
  __builtin_trap();
}

bool Same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

SslSelect Select(bool yellow, std::uint32_t id, double min_confidence, std::uint64_t cameras) {
  SslSelect s;
  s.yellow = yellow;
  s.robot_id = id;
  s.min_confidence = min_confidence;
  s.cameras = cameras;
  return s;
}

// Rejects decided before the selection is looked at.
bool BeforeCamera(PoseReject r) {
  return r == PoseReject::kMalformed || r == PoseReject::kOversized ||
         r == PoseReject::kNoDetection;
}

void CheckFix(const SslDecoded& d, const SslSelect& s) {
  Check(IsFinite(d.pose), "a fix with a non-finite pose");
  Check(d.pose.h >= -kPi && d.pose.h < kPi, "a fix's heading outside [-pi, pi)");
  Check(std::isfinite(d.t_capture_s) && std::isfinite(d.t_sent_s), "a fix with bad times");
  Check(d.candidates >= 1, "a fix without candidates");
  Check(d.confidence >= s.min_confidence, "a fix below the confidence bound");
  Check(s.cameras == ~0ull || (d.camera_id < 64 && ((s.cameras >> d.camera_id) & 1u) != 0),
        "a fix from a camera not selected");

  // Our robot alone, through the encoder: the same fix.
  const SslRobotOut robot{s.robot_id, d.pose.x, d.pose.y, d.pose.h, d.confidence};
  const std::span<const SslRobotOut> one(&robot, 1);
  const std::vector<std::uint8_t> bytes =
      EncodeSslDetection(d.camera_id, d.frame_number, d.t_capture_s, d.t_sent_s,
                         s.yellow ? one : std::span<const SslRobotOut>(),
                         s.yellow ? std::span<const SslRobotOut>() : one);
  const SslDecoded e = DecodeSslVision(bytes, s);
  Check(e.reject == PoseReject::kNone, "a re-encoded fix is not a fix");
  Check(e.pose.x == d.pose.x && e.pose.y == d.pose.y, "a re-encoded fix moved");
  Check(e.pose.h == WrapAngle(static_cast<double>(static_cast<float>(d.pose.h))),
        "a re-encoded fix turned");
  Check(e.camera_id == d.camera_id && e.frame_number == d.frame_number &&
            e.t_capture_s == d.t_capture_s && e.t_sent_s == d.t_sent_s,
        "a re-encoded fix's frame differs");
  Check(e.confidence == d.confidence && e.candidates == 1 && !e.geometry,
        "a re-encoded fix's detection differs");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> datagram(data, size);
  const SslSelect selects[] = {
      Select(true, 0, 0.0, ~0ull),
      Select(false, 1, 0.0, ~0ull),
      Select(true, 3, 0.5, 0b0101),
      Select(false, 0, 0.9, (1ull << 63) | 0b10),
  };
  SslDecoded first;
  for (std::size_t i = 0; i < std::size(selects); ++i) {
    const SslDecoded d = DecodeSslVision(datagram, selects[i]);
    Check(static_cast<int>(d.reject) <= static_cast<int>(PoseReject::kNoOrientation),
          "a reject outside the enum");
    Check(PoseRejectName(d.reject)[0] != '?', "a reject without a name");
    if (d.reject == PoseReject::kNone) CheckFix(d, selects[i]);
    if (i == 0) {
      first = d;
      continue;
    }
    Check(BeforeCamera(d.reject) == BeforeCamera(first.reject) &&
              (!BeforeCamera(d.reject) || d.reject == first.reject),
          "selections disagree on a reject that does not depend on them");
    Check(d.geometry == first.geometry, "selections disagree on the geometry flag");
    if (!BeforeCamera(d.reject)) {
      Check(d.camera_id == first.camera_id && d.frame_number == first.frame_number &&
                Same(d.t_capture_s, first.t_capture_s) && Same(d.t_sent_s, first.t_sent_s),
            "selections disagree on the frame");
    }
  }
  const SslDecoded none = DecodeSslVision(datagram, Select(true, 0, 0.0, 0));
  Check(
      BeforeCamera(first.reject) ? none.reject == first.reject : none.reject == PoseReject::kCamera,
      "no camera selected, yet the packet got past the camera test");
  return 0;
}
