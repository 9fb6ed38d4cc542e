// The poses file of `headtrack track --poses OUT.csv`, one row per frame:
//   frame_id,mode,side,located,valid,x_mm,y_mm,z_mm,raw_x_mm,raw_y_mm,raw_z_mm,confidence,
//   centre_x,centre_y,window_w,window_h,disparity,level,stereo,user
// mode: recognize|track (the mode the frame was processed in); side: left|right|none; x, y, z: the
// smoothed 3D face centre in the rectified left camera's frame (mm; x right, y down, z forward), raw_*
// the unsmoothed one (both empty when not valid); confidence: thesis percent, 0 perfect; centre: face
// window centre in the tracked image (level-0 pixels); stereo: why the stereo match was rejected, if;
// user: the tracked user's name (empty when not located; the user database, track --user all). Files
// written before the user column (19 columns) still read, with no user. With several users at once
// (track --max-users N) every frame has N consecutive rows, one a track, in track order.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "io/atomic_file.hpp"
#include "track/tracker.hpp"

namespace headtrack::track {

std::string pose_csv_header();
// `user`: the name of the pose's user (written only when the pose is located).
std::string pose_csv_row(const Pose& p, std::string_view user = {});

// Writes rows to a temporary file beside `path`; finish() renames it into place. Without finish() (an
// error mid-run) the temporary file is removed and an existing `path` is left untouched. A FIFO or
// /dev/null is written in place; a folder or a device is refused (io/atomic_file.hpp).
class PoseCsvWriter {
 public:
  // `users`: the names of the tracker's users, by a pose's `user` index.
  explicit PoseCsvWriter(std::filesystem::path path, std::vector<std::string> users = {});
  ~PoseCsvWriter();
  PoseCsvWriter(const PoseCsvWriter&) = delete;
  PoseCsvWriter& operator=(const PoseCsvWriter&) = delete;
  void write(const Pose& p);
  void finish();

 private:
  std::filesystem::path path_;
  io::OutputFile out_;
  std::vector<std::string> users_;
  std::string row_;
  bool finished_ = false;
};

// Reads a poses file; io::InputError naming the file and line on anything malformed (a number that is
// not finite or not within the writer's ranges, flags other than 0/1, fields the flags say are empty).
// `lines`, when given, receives the line number of each pose; `users`, when given, the names of the user
// column in the order they first appear, a pose's `user` indexing them (-1: none).
std::vector<Pose> read_pose_csv(const std::filesystem::path& path, std::vector<int>* lines = nullptr,
                                std::vector<std::string>* users = nullptr);

}  // namespace headtrack::track
