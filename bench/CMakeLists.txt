# Micro-benchmarks (Google Benchmark). Figures for issues come from `alight bench ...`.

# Ellipse detector vs OpenCV's EdgeDrawing (EDCircles) on synthetic cluttered frames.
if(TARGET alight::ellipse)
  add_executable(ellipse_bench ellipse_bench.cpp)
  target_link_libraries(ellipse_bench PRIVATE alight::ellipse opencv_ximgproc opencv_imgcodecs
                                              benchmark::benchmark)
  target_include_directories(ellipse_bench PRIVATE ${PROJECT_SOURCE_DIR}/src/ellipse)
  alight_set_warnings(ellipse_bench)
endif()

# Renderer: 640x360, 2x2 supersampling, single thread (the simulator renders 30 frames per second).
if(TARGET alight::render)
  add_executable(render_bench render_bench.cpp)
  target_link_libraries(render_bench PRIVATE alight::render benchmark::benchmark)
  alight_set_warnings(render_bench)
endif()

# How the machine charges thread CPU time (tells a VM's stolen time from real work).
add_executable(cpu_clock_probe cpu_clock_probe.cpp)
alight_set_warnings(cpu_clock_probe)
