#include "sim/render/gl_api.h"

#include <dlfcn.h>

#include <mutex>
#include <stdexcept>
#include <string>

namespace simip::sim {

void LoadGl() {
  static std::once_flag once;
  std::call_once(once, [] {
    void* lib = nullptr;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so"}) {
      if ((lib = dlopen(name, RTLD_NOW | RTLD_LOCAL))) break;
    }
    if (!lib) {
      const char* why = dlerror();
      throw std::runtime_error(std::string("cannot load libOSMesa (the off-screen renderer): ") +
                               (why ? why : "not found"));
    }
    using GetProc = OSMESAproc (*)(const char*);
    const auto get_proc = reinterpret_cast<GetProc>(dlsym(lib, "OSMesaGetProcAddress"));
    auto load = [&](const char* name) -> void* {
      void* f = dlsym(lib, name);
      if (!f && get_proc) f = reinterpret_cast<void*>(get_proc(name));
      if (!f) throw std::runtime_error(std::string("libOSMesa has no ") + name);
      return f;
    };
#define SIMIP_GL_LOAD(name) name = reinterpret_cast<decltype(name)>(load(#name));
    SIMIP_GL_FUNCTIONS(SIMIP_GL_LOAD)
#undef SIMIP_GL_LOAD
  });
}

}  // namespace simip::sim
