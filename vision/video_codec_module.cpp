// libvorbench_video_codec.so: vision/video_codec.h's codecs on OpenCV's video I/O (FFmpeg) and
// image codecs. Built as a module of its own and loaded on first use (vision/video_codec.cpp), so
// that only a process that writes or reads a video or a PNG loads their libraries.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "vision/video_codec.h"

namespace vorbench::vision {
namespace {

class CvEncoder final : public VideoEncoder {
 public:
  cv::VideoWriter writer;
  void write(const cv::Mat& bgr) override { writer.write(bgr); }
  void release() override { writer.release(); }
};

class CvDecoder final : public VideoDecoder {
 public:
  cv::VideoCapture capture;
  bool read(cv::Mat* bgr) override { return capture.read(*bgr); }
  std::string fourcc() const override {
    const int code = static_cast<int>(capture.get(cv::CAP_PROP_FOURCC));
    std::string s(4, ' ');
    for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((code >> (8 * i)) & 0xff);
    return s;
  }
  int width() const override { return static_cast<int>(capture.get(cv::CAP_PROP_FRAME_WIDTH)); }
  int height() const override { return static_cast<int>(capture.get(cv::CAP_PROP_FRAME_HEIGHT)); }
  double fps() const override { return capture.get(cv::CAP_PROP_FPS); }
};

std::unique_ptr<VideoEncoder> open_encoder(const std::string& path, const std::string& fourcc,
                                           double fps, cv::Size size) {
  if (fourcc.size() != 4) return nullptr;
  auto e = std::make_unique<CvEncoder>();
  if (!e->writer.open(path, cv::CAP_FFMPEG,
                      cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]), fps,
                      size, true))
    return nullptr;
  return e;
}

std::unique_ptr<VideoDecoder> open_decoder(const std::string& path) {
  auto d = std::make_unique<CvDecoder>();
  if (!d->capture.open(path, cv::CAP_FFMPEG)) return nullptr;
  return d;
}

bool encode_png(const cv::Mat& bgr, std::vector<unsigned char>* bytes) {
  return !bgr.empty() && cv::imencode(".png", bgr, *bytes);
}

cv::Mat read_image(const std::string& path) { return cv::imread(path, cv::IMREAD_COLOR); }

const VideoCodec kCodec{open_encoder, open_decoder, encode_png, read_image};

}  // namespace
}  // namespace vorbench::vision

extern "C" __attribute__((visibility("default"))) const vorbench::vision::VideoCodec*
vorbench_video_codec_v1() {
  return &vorbench::vision::kCodec;
}
