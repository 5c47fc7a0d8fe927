#include "wellspaced/csg/openvdb_module.h"

#include <dlfcn.h>

#include <stdexcept>

namespace wellspaced {

void* openVdbModuleSymbol(const void* anchor, const std::string& fileName, const char* symbol) {
  std::string sibling;
  Dl_info info{};
  if (dladdr(anchor, &info) != 0 && info.dli_fname != nullptr) {
    const std::string self = info.dli_fname;
    const auto slash = self.rfind('/');
    if (slash != std::string::npos) sibling = self.substr(0, slash + 1) + fileName;
  }
  // dlerror() is null when nothing failed since its last call.
  auto lastError = [] {
    const char* e = dlerror();
    return std::string(e ? e : "unknown reason");
  };
  void* module = nullptr;
  std::string reason;
  if (!sibling.empty()) {
    module = dlopen(sibling.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!module) reason = lastError();
  }
  if (!module) module = dlopen(fileName.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!module)
    throw std::runtime_error("cannot load " + (sibling.empty() ? fileName : sibling) +
                             " (the OpenVDB part of wellspaced): " + (reason.empty() ? lastError() : reason));
  void* address = dlsym(module, symbol);
  if (!address) throw std::runtime_error(fileName + " lacks " + symbol + ": " + lastError());
  return address;
}

}  // namespace wellspaced
