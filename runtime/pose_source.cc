#include "runtime/pose_source.h"

#include "sim/camera.h"

namespace diffctl {

bool SimCameraSource::Poll(double now_s, PoseFix* out) {
  CameraSample sample;
  if (!camera_->Pop(now_s, &sample)) return false;
  out->t_s = sample.t_capture_s;
  out->pose = sample.pose;
  return true;
}

}  // namespace diffctl
