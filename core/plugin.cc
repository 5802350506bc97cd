#include "core/plugin.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

#include "core/errors.h"

namespace simip {
namespace {

std::mutex g_mutex;
void* g_handle = nullptr;

}  // namespace

std::string TorchPluginPath() {
  if (const char* env = std::getenv("SIMIP_TORCH_PLUGIN"); env && *env) return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return (ec ? std::filesystem::path(".") : exe.parent_path()) / "libsimip_torch.so";
}

void* TorchPluginSymbol(const char* name) {
  const std::lock_guard<std::mutex> lock(g_mutex);
  if (!g_handle) {
    const std::string path = TorchPluginPath();
    if (!std::filesystem::exists(path)) {
      throw InputError(path, 0, "",
                       "the learned parts (libtorch) are not here: this build has no networks "
                       "(SIMIP_WITH_TORCH=OFF), or SIMIP_TORCH_PLUGIN names the wrong file");
    }
    // RTLD_NOW: a missing symbol is an error here, not a crash later. RTLD_LOCAL: the plugin's
    // libtorch stays out of the way of every later lookup.
    g_handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!g_handle) {
      const char* why = dlerror();
      throw InputError(
          path, 0, "",
          std::string("cannot load the learned parts: ") + (why ? why : "unknown dlopen error"));
    }
  }
  dlerror();
  void* sym = dlsym(g_handle, name);
  if (!sym) {
    throw InputError(
        TorchPluginPath(), 0, "",
        std::string("the plugin has no '") + name + "': it is from another build of simip");
  }
  return sym;
}

bool TorchPluginLoaded() {
  const std::lock_guard<std::mutex> lock(g_mutex);
  return g_handle != nullptr;
}

}  // namespace simip
