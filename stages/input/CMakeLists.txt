# Opens every input: file sources (io) and live cameras through the registered camera backends. The
# backends are linked whole (their registration is a static object nothing else references).
headtrack_stage(input SOURCES open_input.cpp STAGES io capture)
get_property(_backends GLOBAL PROPERTY HEADTRACK_CAMERA_BACKENDS)
foreach(b IN LISTS _backends)
  target_link_libraries(headtrack_input PUBLIC "$<LINK_LIBRARY:WHOLE_ARCHIVE,headtrack_${b}>")
endforeach()
