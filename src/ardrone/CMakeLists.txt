# AR.Drone 2.0 protocol layer: AT commands, navdata, PaVE video framing, H.264 via libavcodec.
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavcodec libavutil libswscale)

alight_add_module(ardrone
  SOURCES at_command.cpp navdata.cpp pave.cpp h264.cpp capture.cpp at_scheduler.cpp net.cpp
          link_clock.cpp input_decoder.cpp flight_recording.cpp driver.cpp
  DEPS alight::drone opencv_core Threads::Threads
  PRIVATE_DEPS PkgConfig::FFMPEG opencv_imgproc)
alight_add_test(ardrone_test
  SOURCES at_command_test.cpp navdata_test.cpp pave_test.cpp h264_test.cpp capture_test.cpp at_scheduler_test.cpp
          link_clock_test.cpp input_decoder_test.cpp driver_test.cpp flight_recording_test.cpp
  DEPS alight::ardrone opencv_imgproc)

# Fuzz builds (clang): coverage instrumentation and sanitizers on the parsers themselves.
if(ALIGHT_FUZZ)
  target_compile_options(alight_ardrone PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                                                -fno-omit-frame-pointer -g)
endif()
