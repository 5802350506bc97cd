#pragma once

#include <string>

namespace simip {

/// The learned parts (libtorch) live in a plugin, `libsimip_torch.so`, that is loaded the first
/// time a command needs a network: commands that run none never map libtorch (it alone costs
/// about 0.5 s and 160 MiB at start-up). The plugin is looked for in `SIMIP_TORCH_PLUGIN` (a
/// file), else beside the running executable.
///
/// Returns the address of the `extern "C"` symbol `name` of the plugin, loading it on the
/// first call. Throws InputError naming the file when the plugin is missing or does not load.
void* TorchPluginSymbol(const char* name);

/// Where the plugin is looked for (whether or not it is there).
std::string TorchPluginPath();

/// Whether the plugin has been loaded into this process (for tests of the above).
bool TorchPluginLoaded();

}  // namespace simip
