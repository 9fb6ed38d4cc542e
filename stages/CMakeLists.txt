# Pipeline stages: plain classes, no threads, no TBB (tests/arch checks this). Each subfolder with a
# CMakeLists.txt adds its sources to the one headtrack_stages library with target_sources().
find_package(fmt REQUIRED)
add_library(headtrack_stages STATIC)
target_include_directories(headtrack_stages PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(headtrack_stages
  PUBLIC headtrack::kernels ${OpenCV_LIBS} Eigen3::Eigen
  PRIVATE fmt::fmt headtrack_warnings)
add_library(headtrack::stages ALIAS headtrack_stages)

file(GLOB _stage_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _stage_dirs)
foreach(dir ${_stage_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
