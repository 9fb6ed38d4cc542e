// Every input headtrack reads, from its command-line spelling: the file sources of stages/io
// (recording folders, videos, side-by-side videos, images) and live cameras through whichever camera
// backends this build registered (capture/backend.hpp: NAME:LEFT,RIGHT and NAME-sbs:CAM). This is the
// one place above both io and capture; apps, the engine's session and tests open inputs here.
#pragma once

#include <memory>
#include <string>

#include "capture/capture_types.hpp"
#include "capture/live_source.hpp"
#include "io/frame_source.hpp"

namespace headtrack::input {

struct InputOptions {
  io::SourceOptions files;          // videos and images (their frame rate)
  capture::CaptureOptions cameras;  // live cameras
};

struct Input {
  std::unique_ptr<io::FrameSource> source;
  capture::LiveSource* live = nullptr;  // the same object when the input is live cameras, else null
};

// Throws io::InputError naming the spelling on any failure; an unknown prefix lists the file kinds
// and the camera backends of this build.
Input open_input(const std::string& spec, const InputOptions& options = {});

// True for NAME:... or NAME-sbs:... of a camera backend this build has.
bool is_camera_input(const std::string& spec);

// One line for --help: the spellings this build takes.
std::string input_spellings();

}  // namespace headtrack::input
