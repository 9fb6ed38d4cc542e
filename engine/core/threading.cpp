#include "engine/core/threading.hpp"

#include <mutex>
#include <opencv2/core.hpp>

namespace headtrack::engine {

void use_engine_threads_only() {
  static std::once_flag once;
  std::call_once(once, [] { cv::setNumThreads(1); });
}

}  // namespace headtrack::engine
