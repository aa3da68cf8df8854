#include "vision/video_codec.h"

#include <dlfcn.h>

#include <stdexcept>

namespace vorbench::vision {

const VideoCodec& load_video_codec(const std::string& path) {
  // RTLD_LOCAL: the module's ~240 libraries stay out of the process's symbol lookups.
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = ::dlerror();
    throw std::runtime_error("cannot load the video codec module " + path + " (" +
                             (why ? why : "unknown error") +
                             "). Fix: build vorbench again (./vorbench version), which builds the "
                             "module beside the program");
  }
  using Entry = const VideoCodec* (*)();
  const auto entry = reinterpret_cast<Entry>(::dlsym(handle, kVideoCodecEntry));
  const VideoCodec* codec = entry ? entry() : nullptr;
  if (codec == nullptr)
    throw std::runtime_error("the video codec module " + path + " has no " + kVideoCodecEntry +
                             ": it belongs to another vorbench version. Fix: build vorbench "
                             "again (./vorbench version)");
  return *codec;  // the module stays loaded: its objects are in use until the process ends
}

const VideoCodec& video_codec() {
  static const VideoCodec& codec = load_video_codec(VORBENCH_VIDEO_CODEC_MODULE);
  return codec;
}

}  // namespace vorbench::vision
