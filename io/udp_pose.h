// Pose fixes as plain UDP JSON (docs/pose-sources.md): one JSON object per datagram, for
// a motion-capture bridge, a phone, a script, anything that is not SSL-Vision
// (io/ssl_vision.h, whose PoseReject and kMaxDatagramBytes this shares):
//
//   {"t": 12.25, "x": 1.5, "y": -0.25, "h": 0.5, "sigma_xy": 0.002, "sigma_h": 0.01,
//    "id": 3, "t_sent": 12.27}
//
// t: capture time [s, the sender's clock]; x, y [m]; h [rad]; sigma_xy [m], sigma_h
// [rad], id (an integer) and t_sent [s, the sender's clock] are optional. Keys diffctl
// does not know are ignored, so a sender may add its own.
//
// Decoding allocates (nlohmann::json): it runs on a receiving thread, never on the
// control task.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <string>

#include "core/types.h"
#include "io/ssl_vision.h"

namespace diffctl {

struct UdpPoseDecoded {
  PoseReject reject = PoseReject::kMalformed;
  double t_s = NAN, t_sent_s = NAN;  // t_sent NaN when absent
  Pose2 pose;                        // h wrapped to [-pi, pi)
  // [m], [rad]: NaN when absent; must be > 0 and finite when present, else kMalformed.
  double sigma_xy = NAN, sigma_h = NAN;
  bool has_id = false;
  std::int64_t id = 0;
  // Why, in one line, for every reject (empty with kNone): e.g. "\"x\" is not a number
  // (got a string)".
  std::string error;
};

/// Decodes one datagram; never throws, never crashes on any input. Rejects, tested in
/// this order: kOversized (> kMaxDatagramBytes); kMalformed (not JSON, trailing bytes
/// after the object, not an object, t/x/y/h missing or not numbers, an optional field
/// present but not a number, sigma_xy or sigma_h not > 0, id not an integer in int64's
/// range); kNonFinite (a number too large for a double, e.g. 1e400, anywhere in the
/// datagram); kWrongRobot (`want_id` >= 0 and the datagram's id another; one without
/// "id" is accepted; `want_id` < 0: any id). A key given twice: the last one counts.
UdpPoseDecoded DecodeUdpPose(std::span<const std::uint8_t> datagram, std::int64_t want_id);

/// One datagram's text (no newline), keys in the order above, each number written so that
/// it parses back to the same double. sigma_xy, sigma_h, t_sent: NaN leaves the key out;
/// id < 0 leaves "id" out. A non-finite t, x, y or h is written as null (which the
/// decoder rejects as kMalformed): JSON has no NaN.
std::string EncodeUdpPose(double t, const Pose2& p, double sigma_xy, double sigma_h,
                          std::int64_t id, double t_sent);

}  // namespace diffctl
