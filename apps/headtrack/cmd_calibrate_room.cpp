// `headtrack calibrate room`: the room file of several rigs from one chessboard they all see
// (stages/room/room_calibration.hpp): each rig's name, its DDS topic, its stereo calibration and its left
// camera's image of the board; the first rig's frame is the room's. Added under `calibrate` (its own file,
// registered after cmd_calibrate.cpp's command).
#include <fmt/format.h>

#include <cmath>
#include <cstdio>

#include "calib/chessboard.hpp"
#include "cli.hpp"
#include "room/room_calibration.hpp"

namespace headtrack::app {
namespace {

struct RoomArgs {
  std::vector<std::string> rigs;
  std::string board = "9x6", out;
  double square = 0;
};

void run_calibrate_room(const RoomArgs& a) {
  int cols = 0, rows = 0;
  char tail = 0;
  if (std::sscanf(a.board.c_str(), "%dx%d%c", &cols, &rows, &tail) != 2 || cols < 2 || rows < 2 ||
      cols > 999 || rows > 999)
    throw Error(
        fmt::format("--board {}: expected COLUMNSxROWS of inner corners (at least 2x2), e.g. 9x6", a.board));
  if (!(a.square > 0) || !std::isfinite(a.square))
    throw Error(fmt::format("--square {}: must be a positive size", a.square));
  const calib::Board board{{cols, rows}, a.square};
  std::vector<room::RigBoardView> views;
  for (const auto& spec : a.rigs) {
    // NAME,TOPIC,CALIB,IMAGE
    std::vector<std::string> parts;
    size_t start = 0;
    for (size_t i = 0; i <= spec.size(); ++i)
      if (i == spec.size() || spec[i] == ',') {
        parts.push_back(spec.substr(start, i - start));
        start = i + 1;
      }
    if (parts.size() != 4 || parts[0].empty() || parts[1].empty())
      throw Error(fmt::format("--rig {}: expected NAME,TOPIC,CALIB.yml,LEFT_IMAGE", spec));
    room::RigBoardView v;
    v.name = parts[0];
    v.topic = parts[1];
    v.calibration = calib::load_calibration(parts[2]);
    v.left = calib::read_gray(parts[3]);
    v.image_name = parts[3];
    views.push_back(std::move(v));
  }
  if (views.size() < 2) throw Error("--rig: give at least two rigs (the first one's frame is the room's)");
  std::vector<room::BoardPose> poses;
  const room::Room room = room::calibrate_room(views, board, &poses);
  room::save_room(a.out, room);  // load_room's checks: names and topics unique, R a rotation
  (void)room::load_room(a.out);
  for (size_t i = 0; i < room.rigs.size(); ++i) {
    const auto& r = room.rigs[i];
    fmt::print(
        "rig {}: board at {:.1f} mm, reprojection {:.3f} px RMS; in the room at ({:.1f}, {:.1f}, {:.1f}) "
        "mm\n",
        r.name, cv::norm(poses[i].t), poses[i].reprojection_px, r.t_mm[0], r.t_mm[1], r.t_mm[2]);
  }
  fmt::print("room file: {}\n", a.out);
}

void add_calibrate_room_command(CLI::App& app) {
  CLI::App* calibrate = app.get_subcommand("calibrate");
  auto* cmd = calibrate->add_subcommand(
      "room",
      "Place several rigs in one room from one chessboard they all see (the room file of headtrack fuse)");
  auto a = std::make_shared<RoomArgs>();
  cmd->add_option("--rig", a->rigs,
                  "NAME,TOPIC,CALIB.yml,LEFT_IMAGE for each rig: its name (track --dds-frame), its topic "
                  "(track --dds), its stereo calibration and its left camera's image of the board; the first "
                  "rig's frame is the room's")
      ->required();
  cmd->add_option("--board", a->board, "Inner corners COLUMNSxROWS")->capture_default_str();
  cmd->add_option("--square", a->square, "Side of one square (mm)")->required();
  cmd->add_option("--out", a->out, "Room file to write")->required();
  cmd->callback([a] { run_calibrate_room(*a); });
}

const CommandRegistration kCalibrateRoomRegistration{31, add_calibrate_room_command};

}  // namespace
}  // namespace headtrack::app
