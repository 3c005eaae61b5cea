// Files written by long jobs are written atomically: a temp file beside the target, then rename.
#pragma once

#include <string>
#include <string_view>

namespace autodig::core {

// Writes `contents` to `path` via `path.tmp.<pid>` + fsync + rename. Throws std::runtime_error
// naming the path on failure; the previous file (if any) is left intact.
void WriteFileAtomic(const std::string& path, std::string_view contents);

// Reads a whole file; throws std::runtime_error naming the path if it cannot be read.
std::string ReadFile(const std::string& path);

// Directory of the shipped assets (URDF, scene, default configs). Honors $AUTODIG_ASSETS,
// otherwise the source tree's assets/ folder compiled in.
std::string AssetsDir();
std::string AssetPath(std::string_view relative);

}  // namespace autodig::core
