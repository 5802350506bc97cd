#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>

namespace simip {

using Json = nlohmann::ordered_json;

/// Creates `dir` and its parents. Throws InputError (a bad output folder) on failure.
void MakeDirs(const std::string& dir);
/// Removes the files in `dir` (not below) whose names start with `prefix` and end with `suffix`:
/// a command empties a reused output folder of the numbered files it owns before writing.
void RemoveOwnedFiles(const std::string& dir, const std::string& prefix, const std::string& suffix);
/// Writes `bytes` to `path` atomically: a temporary file in the same folder, fsync, rename.
/// Parent folders are created. Throws InputError when the file cannot be created.
void WriteFileAtomic(const std::string& path, std::string_view bytes);
/// PNG (8- or 16-bit, 1 or 3 channels), written atomically with fixed compression so the
/// bytes are reproducible.
void WritePngAtomic(const std::string& path, const cv::Mat& image);
/// JSON with two-space indent and a final newline, written atomically.
void WriteJsonAtomic(const std::string& path, const Json& json);
/// Reads a whole file; throws InputError (missing / unreadable).
std::string ReadFile(const std::string& path);
/// Lower-case hex SHA-256 of `bytes`.
std::string Sha256Hex(std::string_view bytes);
/// simip's cache folder for `kind` ("convex", "posedict"): $SIMIP_CACHE/kind, else
/// $XDG_CACHE_HOME/simip/kind, else ~/.cache/simip/kind (/tmp/simip-cache/kind without $HOME).
std::string CacheDir(const std::string& kind);

}  // namespace simip
