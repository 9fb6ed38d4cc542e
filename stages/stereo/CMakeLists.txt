headtrack_stage(stereo SOURCES plane_refine.cpp stereo_matcher.cpp triangulation.cpp STAGES base
                LIBS headtrack::kernels opencv_core)
