# Helpers shared by every module: one library target per module, tests next to the code.

function(alight_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Wnon-virtual-dtor)
  if(ALIGHT_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# alight_add_module(NAME SOURCES a.cpp ... DEPS target ...)
# Creates alight_<NAME> (alias alight::<NAME>) with public headers in include/alight/<NAME>/.
function(alight_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(alight_${name} STATIC ${ARG_SOURCES})
  add_library(alight::${name} ALIAS alight_${name})
  target_include_directories(alight_${name}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(alight_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_definitions(alight_${name} PUBLIC ALIGHT_DATA_DIR="${ALIGHT_DATA_DIR}")
  set_target_properties(alight_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  alight_set_warnings(alight_${name})
endfunction()

# alight_add_test(NAME SOURCES a_test.cpp ... DEPS target ... [LABELS label ...])
# LABELS: one label for every discovered test (e.g. "realtime" for tests that fly in real time).
function(alight_add_test name)
  if(NOT ALIGHT_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ALIGHT_DATA_DIR="${ALIGHT_DATA_DIR}")
  alight_set_warnings(${name})
  if(ARG_LABELS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()
