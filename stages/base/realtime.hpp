// Real-time scheduling for the threads that carry frames: the cameras' stream threads, the fake
// cameras' pacing threads, and the graph's reading and worker threads (engine/flow).
#pragma once

namespace headtrack::base {

// SCHED_FIFO at `priority` (1-99) for the calling thread; false if refused (needs root or
// CAP_SYS_NICE), the thread then keeps its policy.
bool make_realtime(int priority);

// The calling thread back to the normal policy (SCHED_OTHER).
void make_normal();

}  // namespace headtrack::base
