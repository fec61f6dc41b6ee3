// Pose fixes from the RoboCup Small Size League's SSL-Vision (docs/pose-sources.md): one
// UDP datagram is one SSL_WrapperPacket (proto/ssl_vision_wrapper.proto), a camera's
// detection frame, the field's geometry, or both. The decoder picks our robot out of a
// detection frame; the encoder writes the frames of diffctl's camera publisher and of
// the tests. PoseReject and kMaxDatagramBytes are shared with the plain UDP JSON stream
// (io/udp_pose.h).
//
// Decoding allocates (protobuf): it runs on a vision thread, never on the control task.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/types.h"

namespace diffctl {

/// Why a datagram gave no fix (or kNone when it gave one). Names are stable (status, logs).
enum class PoseReject : std::uint8_t {
  kNone,
  kMalformed,      // not a wrapper packet / required fields missing / trailing garbage
  kOversized,      // > kMaxDatagramBytes
  kNoDetection,    // a wrapper without detection (e.g. geometry only)
  kCamera,         // camera_id not selected
  kWrongRobot,     // our team+id not in the frame
  kLowConfidence,  // ours present but every detection below min_confidence
  kNonFinite,      // NaN/Inf x, y, orientation, t_capture or t_sent
  kNoOrientation,  // ours lacks orientation
};

/// "none", "malformed", "oversized", "no_detection", "camera", "wrong_robot",
/// "low_confidence", "non_finite", "no_orientation"; "?" for a value outside the enum.
const char* PoseRejectName(PoseReject r);

/// Larger datagrams are rejected (kOversized): no UDP payload over IPv4 is larger, so
/// such bytes did not come off a socket whole; the bound also caps the parsers' work.
inline constexpr std::size_t kMaxDatagramBytes = 65507;

/// Which detections are ours.
struct SslSelect {
  bool yellow = true;  // team: robots_yellow, else robots_blue
  std::uint32_t robot_id = 0;
  double min_confidence = 0.0;  // [0, 1]; a detection at exactly this passes
  // Bit i: camera id i is used (ids >= 64: used only when cameras == ~0ull).
  std::uint64_t cameras = ~0ull;
};

struct SslDecoded {
  PoseReject reject = PoseReject::kMalformed;
  bool geometry = false;  // the packet carried geometry (ignored by diffctl; counted)
  std::uint32_t camera_id = 0, frame_number = 0;
  double t_capture_s = NAN, t_sent_s = NAN;  // the sender's clock [s]
  // [m, m, rad]: x, y converted from mm; h = orientation wrapped to [-pi, pi).
  Pose2 pose;
  double confidence = 0.0;
  int candidates = 0;  // detections of our team+id in the frame (before the confidence test)
};

/// Decodes one datagram. Never throws, never crashes on any input. Within one camera
/// frame, the most confident detection of our robot at or above min_confidence wins (the
/// first of equals). The tests run in this order and the first that fails is the reject:
/// size (kOversized), parse and required fields (kMalformed), a detection frame
/// (kNoDetection), its camera (kCamera), our team+id in it (kWrongRobot), confidence
/// (kLowConfidence), the winner's x, y, orientation and the frame's t_capture, t_sent
/// finite (kNonFinite), the winner's orientation present (kNoOrientation). `geometry` is
/// set on every packet that parsed; camera_id, frame_number and the times from kCamera
/// on, candidates from kWrongRobot on, confidence from kNonFinite on, the pose only with
/// kNone. A robot without robot_id is nobody's.
SslDecoded DecodeSslVision(std::span<const std::uint8_t> datagram, const SslSelect& select);

/// A robot for the encoder, in diffctl's units: [m, m, rad], confidence [0, 1].
struct SslRobotOut {
  std::uint32_t id;
  double x_m, y_m, h_rad, confidence;
};

/// The encoder for diffctl's camera publisher and the tests: one wrapper packet with a
/// detection frame and nothing else (no balls, no geometry). x, y are sent in mm and every
/// float field rounded to float, as the league's messages hold them; pixel_x and pixel_y
/// (required) are 0, height and t_capture_camera are left out. The fields come in field
/// number order, as protoc's serialiser writes them.
std::vector<std::uint8_t> EncodeSslDetection(std::uint32_t camera_id, std::uint32_t frame_number,
                                             double t_capture_s, double t_sent_s,
                                             std::span<const SslRobotOut> yellow,
                                             std::span<const SslRobotOut> blue);

}  // namespace diffctl
