// The work of each node of the graph, as plain functions over one frame's state, with the latency
// stamps taken here (stage code never sees the clock). The serial runner calls them one after the
// other; the flow graph (graph_runner) calls the same functions from its nodes, so both give the same
// poses bit for bit.
#pragma once

#include <array>
#include <functional>
#include <vector>

#include "engine/core/latency_log.hpp"
#include "engine/core/latency_record.hpp"
#include "engine/output/dds_output.hpp"
#include "engine/output/udp_sender.hpp"
#include "io/frame_source.hpp"
#include "prediction/pose_predictor.hpp"
#include "track/rig.hpp"
#include "track/tracker.hpp"

namespace headtrack::engine::flow {

// Everything one frame carries through the pipeline.
struct FrameWork {
  cv::Mat raw_left, raw_right;        // as captured
  cv::Mat shaded_left, shaded_right;  // shading scratch
  track::ImagePyramid left, right;    // rectified level 0 and its reductions
  io::FrameInfo info;
  LatencyRecord record;
  track::Pose pose;  // the first track's
  // With several users at once (Tracker::set_max_users, track --max-users N > 1): the other tracks'
  // poses, in track order (empty with one).
  std::vector<track::Pose> more_poses;
};

class RegionFeedback;  // region_feedback.hpp
class FrameTap;        // frame_tap.hpp

// Where results go, in the output stage, in frame order.
struct Outputs {
  output::PoseOutput* udp = nullptr;              // both UDP packets, when set
  output::DdsPoseOutput* dds = nullptr;           // the DDS topics, when set (after UDP)
  LatencyLogWriter* latency = nullptr;            // the latency log, when set
  std::function<void(const FrameWork&)> on_pose;  // e.g. the poses CSV; may be empty
  // The feedback edge to live cameras (region_feedback.hpp), when set: fed every frame's pose after its
  // output, in frame order (the graph runner wires it as a node of its own).
  RegionFeedback* regions = nullptr;
  // The head's position predicted ahead (prediction/pose_predictor.hpp), when set: fed every frame's
  // pose in frame order before the outputs, which then carry the prediction.
  prediction::PosePredictor* predictor = nullptr;
  // A tap (frame_tap.hpp), when set: told of each frame dropped at the head (the session calls its
  // on_frame from on_pose).
  FrameTap* tap = nullptr;
  // The tracker's users' names as the headtrack packet carries them (packet::user_name), by index.
  std::vector<std::array<char, packet::kUserNameSize>> user_names;
};

// Reads the next pair into w (stamping capture and arrival). False at the end of the source.
bool capture(io::FrameSource& source, FrameWork& w);

// One camera's shading -> rectify -> pyramid, stamped per stage: the whole frame, or with `areas`
// only those (the tracker's plan for this frame, Tracker::plan; the tracker requires what else it reads).
void front_end(track::CameraFrontEnd& fe, bool left, FrameWork& w, const track::LevelAreas* areas = nullptr);

// The tracker's part of the frame, recognition of both sides included (serially).
void track_frame(track::Tracker& tracker, FrameWork& w);

// Sends and logs the frame's result: the first track's pose in both UDP packets (and DDS, the latency
// log's record), every other track's in a headtrack packet of its own after it.
void output(Outputs& out, FrameWork& w);

// The prediction of one frame's pose: the predictor is fed the frame's camera time and its positions
// (none when not valid), and the pose gets the predicted position when there is one.
void predict(prediction::PosePredictor& predictor, const io::FrameInfo& info, track::Pose& pose);

// The frame's pose to the region feedback, when there is one.
void feed_back(Outputs& out, const FrameWork& w);

struct RunStats {
  int64_t frames = 0;         // frames that went through
  double seconds = 0;         // wall time of the run
  uint64_t latency_lost = 0;  // latency records the log's ring could not take
};

// The serial runner: every frame through every stage in order, one at a time.
RunStats run_serial(io::FrameSource& source, track::Rig& rig, track::Tracker& tracker, Outputs& outputs,
                    int64_t max_frames = -1);

}  // namespace headtrack::engine::flow
