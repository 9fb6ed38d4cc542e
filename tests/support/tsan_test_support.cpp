// Linked into the test programs of a ThreadSanitizer build only (tests/CMakeLists.txt).
#include <opencv2/core/utility.hpp>

// OpenCV runs its own parallel_for_ on oneTBB, but through TBB code inlined into libopencv_core, which is
// not TSan-instrumented: TSan then misses the hand-offs of OpenCV's tasks and reports TBB's reuse of
// their memory as races (seen on test_flow_graph). With OpenCV serial, every thread that TSan watches is
// one of ours or one of the graph's, scheduled by the TSan-built libtbb (scripts/tsan-tbb).
namespace {

const bool kOpenCvSerial = [] {
  cv::setNumThreads(1);
  return true;
}();

}  // namespace
