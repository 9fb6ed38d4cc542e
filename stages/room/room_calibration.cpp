#include "room/room_calibration.hpp"

#include <fmt/format.h>

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "io/frame_source.hpp"

namespace headtrack::room {

BoardPose board_pose(const RigBoardView& view, const calib::Board& board) {
  if (view.left.size() != view.calibration.image_size)
    throw io::InputError(fmt::format("{}: {}x{}, not the {}x{} of rig {}'s calibration", view.image_name,
                                     view.left.cols, view.left.rows, view.calibration.image_size.width,
                                     view.calibration.image_size.height, view.name));
  std::vector<cv::Point2f> corners;
  if (!calib::find_corners(view.left, board.inner_corners, corners))
    throw io::InputError(fmt::format("{}: no {}x{} chessboard found (rig {})", view.image_name,
                                     board.inner_corners.width, board.inner_corners.height, view.name));
  const std::vector<cv::Point3f> object = calib::board_points(board);
  cv::Vec3d rvec, tvec;
  cv::solvePnP(object, corners, view.calibration.K1, view.calibration.D1, rvec, tvec, false,
               cv::SOLVEPNP_IPPE);
  cv::solvePnPRefineLM(object, corners, view.calibration.K1, view.calibration.D1, rvec, tvec);
  std::vector<cv::Point2f> back;
  cv::projectPoints(object, rvec, tvec, view.calibration.K1, view.calibration.D1, back);
  double sq = 0;
  for (size_t i = 0; i < back.size(); ++i) {
    const cv::Point2f d = back[i] - corners[i];
    sq += d.dot(d);
  }
  cv::Matx33d r_cam;
  cv::Rodrigues(rvec, r_cam);
  // The rig's frame is the left camera's after rectification: x_rect = R1 x_cam.
  const calib::Rectification rect = calib::rectify(view.calibration);
  const cv::Matx33d r1(rect.R1);
  BoardPose p;
  p.R = r1 * r_cam;
  p.t = r1 * tvec;
  p.reprojection_px = std::sqrt(sq / static_cast<double>(back.size()));
  return p;
}

Room calibrate_room(const std::vector<RigBoardView>& views, const calib::Board& board,
                    std::vector<BoardPose>* poses) {
  if (views.size() < 2) throw io::InputError("a room needs at least two rigs' views of the board");
  std::vector<BoardPose> p;
  p.reserve(views.size());
  for (const auto& v : views) p.push_back(board_pose(v, board));
  Room room;
  for (size_t i = 0; i < views.size(); ++i) {
    RigPlacement r;
    r.name = views[i].name;
    r.topic = views[i].topic;
    // x_0 = R0 x_b + t0, x_b = Ri^T (x_i - ti)  =>  x_0 = R0 Ri^T x_i + (t0 - R0 Ri^T ti); the first
    // rig is the room's frame exactly.
    if (i > 0) {
      r.R = p[0].R * p[i].R.t();
      r.t_mm = p[0].t - r.R * p[i].t;
    }
    room.rigs.push_back(r);
  }
  if (poses != nullptr) *poses = p;
  return room;
}

}  // namespace headtrack::room
