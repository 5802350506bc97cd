#pragma once

#include <string>

namespace simip {

/// Heavy libraries live in plugins beside the program, loaded the first time they are needed:
/// a command that needs none of them starts in milliseconds.
/// - `libsimip_torch.so`: the networks and the train/eval commands (libtorch alone costs about
///   0.5 s and 160 MiB at start-up); looked for in `SIMIP_TORCH_PLUGIN` (a file) first.
/// - `libsimip_codecs.so`: OpenCV's image files (PNG, JPEG, …; image_codecs.h), whose
///   libopencv_imgcodecs pulls in GDAL and about 140 libraries (50 MiB, 0.1 s); looked for in
///   `SIMIP_CODECS_PLUGIN` first.
/// Else each is looked for beside the running executable, then in the build folder.
///
/// Returns the address of the `extern "C"` symbol `name` of the plugin `file`, loading it on
/// the first call. Throws InputError naming the file when the plugin is missing or does not
/// load.
void* PluginSymbol(const std::string& file, const char* name);

/// Where the plugin `file` is looked for first, and where it is found (empty when nowhere).
std::string PluginPath(const std::string& file);

/// PluginSymbol of the torch plugin.
void* TorchPluginSymbol(const char* name);

}  // namespace simip
