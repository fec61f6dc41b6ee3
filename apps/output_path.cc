#include "apps/output_path.h"

#include <filesystem>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

namespace diffctl {

void MakeParentFolders(const std::string& path, std::string_view what) {
  namespace fs = std::filesystem;
  const fs::path parent = fs::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  if (fs::is_directory(parent, ec)) return;
  fs::create_directories(parent, ec);
  if (ec) {
    throw std::runtime_error(fmt::format("cannot create the folder '{}' for the {} '{}': {}",
                                         parent.string(), what, path, ec.message()));
  }
}

}  // namespace diffctl
