#include "io/ssl_vision.h"

#include <cmath>

#include "ssl_vision_wrapper.pb.h"

namespace diffctl {
namespace {

// Division and multiplication by 1000 (exact in a double), not by 1e-3 (which is not):
// the metres are the correctly rounded quotient of the millimetres sent.
constexpr double kMmPerMetre = 1000.0;

// WrapAngle, kept in [-pi, pi) for headings of any size: past about 1e16 rad its
// floor((a + pi) / 2pi) loses whole turns (1.26e17 came out as -16). No sender means
// such a heading, but a fix must hold Pose2's range whatever arrives; std::remainder is
// exact at any size. Below that, WrapAngle's own value, so that fixes agree with it.
double WrapHeading(double a) {
  const double r = WrapAngle(a);
  if (r >= -kPi && r < kPi) return r;
  const double q = std::remainder(a, kTwoPi);  // [-pi, pi]
  return q >= kPi ? q - kTwoPi : q;
}

bool CameraUsed(std::uint64_t cameras, std::uint32_t id) {
  if (cameras == ~0ull) return true;  // every camera, also ids past the mask's 64 bits
  return id < 64 && ((cameras >> id) & 1u) != 0;
}

void AddRobots(std::span<const SslRobotOut> robots,
               google::protobuf::RepeatedPtrField<SSL_DetectionRobot>* out) {
  for (const SslRobotOut& r : robots) {
    SSL_DetectionRobot* d = out->Add();
    d->set_confidence(static_cast<float>(r.confidence));
    d->set_robot_id(r.id);
    d->set_x(static_cast<float>(r.x_m * kMmPerMetre));
    d->set_y(static_cast<float>(r.y_m * kMmPerMetre));
    d->set_orientation(static_cast<float>(r.h_rad));
    // Required by the league's message; a publisher without a camera image has none.
    d->set_pixel_x(0.0f);
    d->set_pixel_y(0.0f);
  }
}

}  // namespace

const char* PoseRejectName(PoseReject r) {
  switch (r) {
    case PoseReject::kNone:
      return "none";
    case PoseReject::kMalformed:
      return "malformed";
    case PoseReject::kOversized:
      return "oversized";
    case PoseReject::kNoDetection:
      return "no_detection";
    case PoseReject::kCamera:
      return "camera";
    case PoseReject::kWrongRobot:
      return "wrong_robot";
    case PoseReject::kLowConfidence:
      return "low_confidence";
    case PoseReject::kNonFinite:
      return "non_finite";
    case PoseReject::kNoOrientation:
      return "no_orientation";
  }
  return "?";
}

SslDecoded DecodeSslVision(std::span<const std::uint8_t> datagram, const SslSelect& select) {
  SslDecoded out;
  if (datagram.size() > kMaxDatagramBytes) {
    out.reject = PoseReject::kOversized;
    return out;
  }
  // One message per thread, reused: its repeated fields keep their storage between
  // datagrams. ParsePartialFromArray and IsInitialized rather than ParseFromArray: the
  // same test of proto2's required fields, without ParseFromArray's log line to stderr
  // for each such datagram (a sender could fill the log at its frame rate).
  thread_local SSL_WrapperPacket packet;
  try {
    if (!packet.ParsePartialFromArray(datagram.data(), static_cast<int>(datagram.size())) ||
        !packet.IsInitialized()) {
      out.reject = PoseReject::kMalformed;
      return out;
    }
  } catch (...) {  // protobuf does not throw on bad input; std::bad_alloc may still come
    packet.Clear();
    out.reject = PoseReject::kMalformed;
    return out;
  }
  out.geometry = packet.has_geometry();
  if (!packet.has_detection()) {
    out.reject = PoseReject::kNoDetection;
    return out;
  }
  const SSL_DetectionFrame& frame = packet.detection();
  out.camera_id = frame.camera_id();
  out.frame_number = frame.frame_number();
  out.t_capture_s = frame.t_capture();
  out.t_sent_s = frame.t_sent();
  if (!CameraUsed(select.cameras, frame.camera_id())) {
    out.reject = PoseReject::kCamera;
    return out;
  }

  // Our robot may be seen more than once in one image (a reflection, a second pattern
  // match): the most confident detection stands for it.
  const auto& team = select.yellow ? frame.robots_yellow() : frame.robots_blue();
  const SSL_DetectionRobot* best = nullptr;
  for (const SSL_DetectionRobot& r : team) {
    if (!r.has_robot_id() || r.robot_id() != select.robot_id) continue;
    ++out.candidates;
    const double c = r.confidence();
    if (!(c >= select.min_confidence)) continue;  // a NaN confidence never passes
    if (best == nullptr || c > best->confidence()) best = &r;
  }
  if (out.candidates == 0) {
    out.reject = PoseReject::kWrongRobot;
    return out;
  }
  if (best == nullptr) {
    out.reject = PoseReject::kLowConfidence;
    return out;
  }
  out.confidence = best->confidence();
  if (!std::isfinite(best->x()) || !std::isfinite(best->y()) ||
      (best->has_orientation() && !std::isfinite(best->orientation())) ||
      !std::isfinite(frame.t_capture()) || !std::isfinite(frame.t_sent())) {
    out.reject = PoseReject::kNonFinite;
    return out;
  }
  // A pose without a heading is no fix for a differential drive: the estimator would
  // have to take a heading from nowhere.
  if (!best->has_orientation()) {
    out.reject = PoseReject::kNoOrientation;
    return out;
  }
  out.pose.x = static_cast<double>(best->x()) / kMmPerMetre;
  out.pose.y = static_cast<double>(best->y()) / kMmPerMetre;
  out.pose.h = WrapHeading(static_cast<double>(best->orientation()));
  out.reject = PoseReject::kNone;
  return out;
}

std::vector<std::uint8_t> EncodeSslDetection(std::uint32_t camera_id, std::uint32_t frame_number,
                                             double t_capture_s, double t_sent_s,
                                             std::span<const SslRobotOut> yellow,
                                             std::span<const SslRobotOut> blue) {
  SSL_WrapperPacket packet;
  SSL_DetectionFrame* frame = packet.mutable_detection();
  frame->set_frame_number(frame_number);
  frame->set_t_capture(t_capture_s);
  frame->set_t_sent(t_sent_s);
  frame->set_camera_id(camera_id);
  AddRobots(yellow, frame->mutable_robots_yellow());
  AddRobots(blue, frame->mutable_robots_blue());
  std::vector<std::uint8_t> bytes(packet.ByteSizeLong());
  if (!packet.SerializeToArray(bytes.data(), static_cast<int>(bytes.size()))) bytes.clear();
  return bytes;
}

}  // namespace diffctl
