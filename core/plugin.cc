#include "core/plugin.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>

#include "core/errors.h"

namespace simip {
namespace {

std::mutex g_mutex;
std::map<std::string, void*> g_handles;

const char* EnvOf(const std::string& file) {
  if (file == "libsimip_torch.so") return "SIMIP_TORCH_PLUGIN";
  if (file == "libsimip_codecs.so") return "SIMIP_CODECS_PLUGIN";
  return nullptr;
}

}  // namespace

std::string PluginPath(const std::string& file) {
  if (const char* var = EnvOf(file)) {
    if (const char* env = std::getenv(var); env && *env) return env;
  }
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path beside = (ec ? std::filesystem::path(".") : exe.parent_path()) / file;
  if (std::filesystem::exists(beside, ec)) return beside;
#ifdef SIMIP_PLUGIN_DIR
  // Tests, benchmarks and the Python module live elsewhere in the build folder.
  const std::filesystem::path built = std::filesystem::path(SIMIP_PLUGIN_DIR) / file;
  if (std::filesystem::exists(built, ec)) return built;
#endif
  return beside;
}

void* PluginSymbol(const std::string& file, const char* name) {
  const std::lock_guard<std::mutex> lock(g_mutex);
  void*& handle = g_handles[file];
  const std::string path = PluginPath(file);
  if (!handle) {
    if (!std::filesystem::exists(path)) {
      throw InputError(path, 0, "",
                       file == "libsimip_torch.so"
                           ? "the learned parts (libtorch) are not here: this build has no "
                             "networks (SIMIP_WITH_TORCH=OFF), or SIMIP_TORCH_PLUGIN names the "
                             "wrong file"
                           : "this plugin of simip is missing (build it: make build)");
    }
    // RTLD_NOW: a missing symbol is an error here, not a crash later. RTLD_LOCAL: the plugin's
    // libraries stay out of every later lookup.
    handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      throw InputError(path, 0, "",
                       std::string("cannot load it: ") + (why ? why : "unknown dlopen error"));
    }
  }
  dlerror();
  void* sym = dlsym(handle, name);
  if (!sym) {
    throw InputError(
        path, 0, "",
        std::string("the plugin has no '") + name + "': it is from another build of simip");
  }
  return sym;
}

void* TorchPluginSymbol(const char* name) { return PluginSymbol("libsimip_torch.so", name); }

}  // namespace simip
