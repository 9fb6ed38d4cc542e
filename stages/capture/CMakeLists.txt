# Live capture. The camera-independent parts (spec, options, pairing) always build; the Aravis source
# and fake cameras only with HEADTRACK_WITH_ARAVIS, and capture/aravis/ is the only code that
# includes Aravis (tests/arch). HEADTRACK_HAVE_ARAVIS tells the apps and tests which they got.
target_sources(headtrack_stages PRIVATE camera_source.cpp capture_types.cpp roi_feedback.cpp timestamp_pairer.cpp
                                         realtime.cpp trigger_moments.cpp)
if(HEADTRACK_WITH_ARAVIS)
  target_sources(headtrack_stages PRIVATE aravis/aravis_source.cpp aravis/fake_cameras.cpp)
  target_link_libraries(headtrack_stages PUBLIC PkgConfig::ARAVIS)
  target_compile_definitions(headtrack_stages PUBLIC HEADTRACK_HAVE_ARAVIS=1)
endif()
