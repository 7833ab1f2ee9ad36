# Modules follow the data: camera -> ellipse -> landpad -> pose -> perception,
# with render (the simulator's eyes) at the edge. Each folder is one library target alight::<name>.
add_library(alight_core INTERFACE)
add_library(alight::core ALIAS alight_core)
target_include_directories(alight_core INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(alight_core INTERFACE Eigen3::Eigen fmt::fmt)
target_compile_features(alight_core INTERFACE cxx_std_20)
add_subdirectory(core)

# In dependency order.
set(ALIGHT_MODULES camera render ellipse pose landpad perception drone ardrone sim estimation slam control mission scenario report ardrone_sim)
set(ALIGHT_SKIP_MODULES "" CACHE STRING "Modules to leave out of this build (for partial builds)")
set(ALIGHT_PRESENT_MODULES "")
foreach(module ${ALIGHT_MODULES})
  if(module IN_LIST ALIGHT_SKIP_MODULES)
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
    list(APPEND ALIGHT_PRESENT_MODULES alight::${module})
  endif()
endforeach()
set(ALIGHT_PRESENT_MODULES ${ALIGHT_PRESENT_MODULES} PARENT_SCOPE)
