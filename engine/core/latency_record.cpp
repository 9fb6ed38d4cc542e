#include "engine/core/latency_record.hpp"

namespace headtrack::engine {
namespace {

constexpr std::array<std::string_view, kStageCount> kStageNames = {
#define HEADTRACK_ENGINE_STAGE_NAME(name) #name,
    HEADTRACK_ENGINE_STAGES(HEADTRACK_ENGINE_STAGE_NAME)
#undef HEADTRACK_ENGINE_STAGE_NAME
};
constexpr std::array<std::string_view, kModeCount> kModeNames = {"none", "recognize", "track", "pending"};
constexpr std::array<std::string_view, kDropReasonCount> kDropNames = {"", "pool_empty", "no_token",
                                                                       "capture_error"};

template <typename Enum, std::size_t N>
std::optional<Enum> find_name(const std::array<std::string_view, N>& names, std::string_view name) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i] == name) {
      return static_cast<Enum>(i);
    }
  }
  return std::nullopt;
}

}  // namespace

std::string_view stage_name(Stage s) noexcept {
  const auto i = index_of(s);
  return i < kStageCount ? kStageNames[i] : std::string_view("?");
}
std::optional<Stage> parse_stage(std::string_view name) noexcept {
  return find_name<Stage>(kStageNames, name);
}

std::string_view mode_name(Mode m) noexcept {
  const auto i = static_cast<std::size_t>(m);
  return i < kModeCount ? kModeNames[i] : std::string_view("?");
}
std::optional<Mode> parse_mode(std::string_view name) noexcept {
  return find_name<Mode>(kModeNames, name);
}

std::string_view drop_reason_name(DropReason r) noexcept {
  const auto i = static_cast<std::size_t>(r);
  return i < kDropReasonCount ? kDropNames[i] : std::string_view("?");
}
std::optional<DropReason> parse_drop_reason(std::string_view name) noexcept {
  return find_name<DropReason>(kDropNames, name);
}

}  // namespace headtrack::engine
