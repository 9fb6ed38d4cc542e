// A Gaussian-blob "face" over a random texture: a target image for simulated recordings that need no
// third-party data (the flow-graph tests, the live-camera tracking test, bench_pipeline).
#pragma once

#include <filesystem>

namespace headtrack::sim {

// Writes DIR/blob_face.png (100 x 120, the same pixels every time) and returns its path; the simulator
// takes it as "--target image:PATH@0,0,100,120".
std::filesystem::path write_blob_face(const std::filesystem::path& dir);

}  // namespace headtrack::sim
