#include "core/commands.h"
namespace diffctl {
std::string_view CommandName(CommandType type) {
  switch (type) {
    case CommandType::kSetVelocity: return "set_velocity";
    case CommandType::kSetAngularVelocity: return "set_angular_velocity";
    case CommandType::kSetPoint: return "set_point";
    case CommandType::kSetTrajectory: return "set_trajectory";
    case CommandType::kFollowPath: return "follow_path";
    case CommandType::kHalt: return "halt";
  }
  return "unknown";
}
bool ValidateCommand(const Command&, const Params&, Message*) { return true; }  // TODO(helper)
}  // namespace diffctl
