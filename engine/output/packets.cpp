#include "engine/output/packets.hpp"

namespace headtrack::engine::output {

packet::Mode packet_mode(Mode mode) noexcept {
  switch (mode) {
    case Mode::recognize:
    case Mode::pending:  // the tracker is recognizing (an earlier frame, beside this one)
      return packet::Mode::recognize;
    case Mode::track:
      return packet::Mode::track;
    case Mode::none:
      break;
  }
  return packet::Mode::none;
}

}  // namespace headtrack::engine::output
