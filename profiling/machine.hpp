// What a measurement ran on, for the heads of reports: CPU, cores, kernel, compiler, library versions.
#pragma once

#include <string>

namespace headtrack::profiling {

// One line, e.g. "AMD EPYC ... (2 logical cores, avx512), Linux 6.1, GCC 12.2.0, OpenCV 4.6.0".
std::string describe_machine();

}  // namespace headtrack::profiling
