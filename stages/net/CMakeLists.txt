headtrack_stage(net SOURCES som_bank.cpp training.cpp bank_image.cpp STAGES io
                LIBS headtrack::kernels opencv_core opencv_imgcodecs)
