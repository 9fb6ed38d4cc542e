// The engine's one decision about other libraries' threads: the flow graph's task arena is the only
// thread pool that runs frames. OpenCV (built on the same oneTBB in Debian) is set to one thread, so
// its loops inside a stage neither nest a second level of parallelism under the graph's (two frames in
// flight already fill the cores) nor make the "serial" runner use several cores. Eigen is not used in
// stages/ (and would only parallelize with OpenMP, which nothing here enables).
#pragma once

namespace headtrack::engine {

// Once per process (later calls do nothing); the runners call it before their first frame.
void use_engine_threads_only();

}  // namespace headtrack::engine
