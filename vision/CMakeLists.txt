# vision/: optical-flow retinal slip and video composition. OpenCV only (plus the engine's
# head-backend interface and common/). No highgui: nothing here opens a window, and the process
# also hosts an off-screen GL renderer.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc video videoio imgcodecs)
# The video and PNG codecs (OpenCV's videoio and imgcodecs, ~240 shared libraries with FFmpeg and
# GDAL) are a module loaded on first use (vision/video_codec.h), not a dependency of the program.
add_library(vorbench_video_codec MODULE video_codec_module.cpp)
target_include_directories(vorbench_video_codec PRIVATE "${CMAKE_SOURCE_DIR}")
target_include_directories(vorbench_video_codec SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(vorbench_video_codec PRIVATE opencv_core opencv_videoio opencv_imgcodecs)

file(GLOB VORBENCH_VISION_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
list(FILTER VORBENCH_VISION_SOURCES EXCLUDE REGEX "/video_codec_module\\.cpp$")
add_library(vorbench_vision STATIC ${VORBENCH_VISION_SOURCES})
target_include_directories(vorbench_vision PUBLIC "${CMAKE_SOURCE_DIR}")
target_include_directories(vorbench_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(vorbench_vision PUBLIC vorbench_engine vorbench_common opencv_core
                      opencv_imgproc opencv_video ${CMAKE_DL_LIBS})
target_compile_definitions(vorbench_vision
                           PRIVATE VORBENCH_VIDEO_CODEC_MODULE="$<TARGET_FILE:vorbench_video_codec>")
add_dependencies(vorbench_vision vorbench_video_codec)
