#include "base/realtime.hpp"

#include <pthread.h>
#include <sched.h>

namespace headtrack::base {

bool make_realtime(int priority) {
  sched_param p{};
  p.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
}

void make_normal() {
  sched_param p{};
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &p);
}

}  // namespace headtrack::base
