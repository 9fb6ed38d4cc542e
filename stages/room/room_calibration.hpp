// The rigs' placements in the room from one chessboard they all see (`headtrack calibrate room`): the
// board's pose in each rig's frame (the left rectified camera: solvePnP in the left image with the rig's
// stereo calibration, then its rectifying rotation) gives each rig's transform into the first rig's
// frame, which is the room's: p_room = R_0b R_ib^T (p_i - t_ib) + t_0b.
#pragma once

#include <string>
#include <vector>

#include "calib/chessboard.hpp"
#include "calib/stereo_calibration.hpp"
#include "room/room.hpp"

namespace headtrack::room {

struct RigBoardView {
  std::string name, topic;
  calib::StereoCalibration calibration;  // the rig's own
  cv::Mat left;                          // its left camera's image of the board (8-bit gray, raw)
  std::string image_name;                // for messages
};

// The board's pose in a rig's frame: x_rig = R * x_board + t (board units, e.g. mm). Throws
// io::InputError naming the image when the whole board is not found in it, or when the image is not of
// the calibration's size.
struct BoardPose {
  cv::Matx33d R;
  cv::Vec3d t;
  double reprojection_px = 0;  // RMS of the corners' reprojection
};
BoardPose board_pose(const RigBoardView& view, const calib::Board& board);

// The room: the first rig at the origin, the others placed by the board. At least two views.
Room calibrate_room(const std::vector<RigBoardView>& views, const calib::Board& board,
                    std::vector<BoardPose>* poses = nullptr);

}  // namespace headtrack::room
