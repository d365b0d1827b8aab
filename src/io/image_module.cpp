#include "ntraycer/io/image_module.h"

#include <dlfcn.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <filesystem>
#include <future>
#include <mutex>
#include <thread>

#include "ntraycer/core/error.h"
#include "ntraycer/io/file_ext.h"

namespace ntraycer {
namespace {

/// The modules: OpenImageIO for every format, OpenEXR for .exr (loaded in milliseconds).
constexpr const char* kModuleFiles[] = {"libntraycer_oiio.so", "libntraycer_exr.so"};
constexpr int kOiio = 0, kExr = 1, kModules = 2;

int module_for(const std::string& path) { return lower_extension(path) == ".exr" ? kExr : kOiio; }

struct Loaded {
    const ImageModule* module = nullptr;
    std::string error;
};

/// Module m's path beside this executable ("" if /proc/self/exe cannot be read).
std::string beside_executable(int m) {
    std::error_code ec;
    std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    return ec ? std::string() : (exe.parent_path() / kModuleFiles[m]).string();
}

/// dlopen next to the executable first, then the loader's search path (LD_LIBRARY_PATH).
Loaded load(int mi) {
    const char* kModuleFile = kModuleFiles[mi];
    Loaded r;
    std::string tried;
    const std::string beside = beside_executable(mi);
    void* h = nullptr;
    if (!beside.empty()) {
        // RTLD_NOW: all of OpenImageIO's binding happens here (off the main thread when preloaded).
        h = dlopen(beside.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!h) tried = dlerror();
    }
    if (!h) {
        h = dlopen(kModuleFile, RTLD_NOW | RTLD_LOCAL);
        if (!h) {
            const char* e = dlerror();
            r.error = std::string("cannot load the image module ") + kModuleFile +
                      " (it is built next to the ntraycer executable and must stay beside it): " +
                      (tried.empty() ? std::string(e ? e : "not found") : tried);
            return r;
        }
    }
    using Entry = const ImageModule* (*)();
    auto entry = reinterpret_cast<Entry>(dlsym(h, "ntraycer_image_module"));
    const ImageModule* m = entry ? entry() : nullptr;
    if (!m || m->abi != kImageModuleAbi) {
        r.error = std::string(kModuleFile) + " is not this ntraycer's image module (rebuild both)";
        return r;
    }
    r.module = m;
    return r;
}

std::once_flag g_once[kModules];
std::shared_future<Loaded> g_loaded[kModules];
std::thread* g_thread[kModules] = {};  ///< joined by finish_image_module_loads, never freed

void start(int m) {
    std::call_once(g_once[m], [m] {
        // dlopen holds the dynamic loader's lock for the whole load, and oneTBB dlopens its
        // allocator and thread pool libraries on first use: start TBB first, or the main
        // thread's first parallel loop waits for the whole preload (seen with strace).
        tbb::parallel_for(0, 1, [](int) {});
        std::promise<Loaded> p;
        g_loaded[m] = p.get_future().share();
        // main joins it before returning (finish_image_module_loads). Never destroyed, so a
        // process that ends another way (no such path today) is not terminated for it.
        g_thread[m] = new std::thread([p = std::move(p), m]() mutable { p.set_value(load(m)); });
    });
}

bool image_module_beside_executable(int m) {
    const std::string beside = beside_executable(m);
    std::error_code ec;
    return !beside.empty() && std::filesystem::exists(beside, ec);
}

const ImageModule& get(int m) {
    start(m);
    const Loaded& l = g_loaded[m].get();
    if (!l.module) throw IoError(l.error);
    return *l.module;
}

}  // namespace

void check_image_module(const std::string& path) {
    const int m = module_for(path);
    if (!image_module_beside_executable(m)) get(m);  // load now: a failure shows up front
}

void preload_image_module(const std::string& path) {
    const int m = module_for(path);
    if (image_module_beside_executable(m)) return start(m);
    get(m);
}

const ImageModule& image_module(const std::string& path) { return get(module_for(path)); }

void finish_image_module_loads() {
    for (int m = 0; m < kModules; ++m) {
        // Reading the future under the once flag's guarantee: start(m) set it before returning.
        bool started = true;
        std::call_once(g_once[m], [&] { started = false; });  // never started: now never will
        // Joined, not only waited for: the thread's own exit (its thread-local storage, which
        // holds allocations of OpenImageIO's libraries) must be over before the process's, or
        // LeakSanitizer reports them as leaks.
        if (started && g_thread[m] && g_thread[m]->joinable()) g_thread[m]->join();
    }
}

}  // namespace ntraycer
