// The files the CLI writes (logs, summaries, reports): their folder is
// created when missing, so that `--log out/run.csv` works in a fresh checkout.
#pragma once

#include <string>
#include <string_view>

namespace diffctl {

/// Creates the parent folders of `path` when they are missing (nothing for a
/// bare file name). Throws std::runtime_error naming `what` ("log",
/// "summary", "report"), the path and the system's reason when it cannot.
void MakeParentFolders(const std::string& path, std::string_view what);

}  // namespace diffctl
