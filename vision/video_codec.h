// The codecs of video files (H.264 or MPEG-4 in MP4, through OpenCV's FFmpeg video I/O) and of
// PNG images, in a module of their own (libvorbench_video_codec.so, vision/video_codec_module.cpp)
// that a process loads the first time it writes or reads one. OpenCV's video I/O and image codecs
// bring ~240 shared libraries (FFmpeg, GStreamer, GDAL, DICOM, ...) whose loading and start-up
// took ~0.1 s of every vorbench process, also of the many that never touch a video: a command, a
// test, a run of a batch or a sweep.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace vorbench::vision {

// Frames into a video file, 8-bit BGR of one size.
class VideoEncoder {
 public:
  virtual ~VideoEncoder() = default;
  virtual void write(const cv::Mat& bgr) = 0;
  // Finishes the file (idempotent).
  virtual void release() = 0;
};

// A video file's frames, in order, and what its container says.
class VideoDecoder {
 public:
  virtual ~VideoDecoder() = default;
  // The next frame (8-bit BGR); false after the last.
  virtual bool read(cv::Mat* bgr) = 0;
  virtual std::string fourcc() const = 0;  // e.g. "avc1" for H.264
  virtual int width() const = 0;
  virtual int height() const = 0;
  virtual double fps() const = 0;
};

// The module's functions. Each returns nullptr (empty) where the codec cannot, and throws nothing.
struct VideoCodec {
  // An encoder of `fourcc` ("avc1", "mp4v") writing `path`, or nullptr when FFmpeg has none.
  std::unique_ptr<VideoEncoder> (*open_encoder)(const std::string& path, const std::string& fourcc,
                                                double fps, cv::Size size);
  // A decoder of the video at `path`, or nullptr when it cannot be opened.
  std::unique_ptr<VideoDecoder> (*open_decoder)(const std::string& path);
  // PNG bytes of an 8-bit BGR image; false when it cannot be encoded.
  bool (*encode_png)(const cv::Mat& bgr, std::vector<unsigned char>* bytes);
  // An image file (PNG, ...) as 8-bit BGR; empty when it cannot be read.
  cv::Mat (*read_image)(const std::string& path);
};

// The module built with this vorbench, loaded on the first call (thread-safe). Throws
// std::runtime_error naming the module and the fix when it cannot be loaded.
const VideoCodec& video_codec();
// The module at `path` (a second load of one module is the first's). Throws as above.
const VideoCodec& load_video_codec(const std::string& path);

// The name of the module's entry point: `extern "C" const VideoCodec* vorbench_video_codec_v1()`.
inline constexpr const char* kVideoCodecEntry = "vorbench_video_codec_v1";

}  // namespace vorbench::vision
