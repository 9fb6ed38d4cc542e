# The engine: core/ (frames, pooled buffers, clocks, per-frame latency records and their log) and output/
# (UDP). Each subfolder with a CMakeLists.txt adds its sources to the one headtrack_engine library with
# target_sources(); headers are included as "engine/<sub>/file.hpp".
find_package(fmt REQUIRED)
add_library(headtrack_engine STATIC)
target_include_directories(headtrack_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(headtrack_engine
  PUBLIC opencv_core Threads::Threads
  PRIVATE fmt::fmt headtrack_warnings)
add_library(headtrack::engine ALIAS headtrack_engine)

file(GLOB _engine_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _engine_dirs)
foreach(dir ${_engine_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
