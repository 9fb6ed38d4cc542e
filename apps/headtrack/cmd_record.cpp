// `headtrack record --input SOURCE --out DIR`: copies any frame source to a recording folder.
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "cli.hpp"
#include "input/open_input.hpp"
#include "interrupt.hpp"
#include "io/frame_source.hpp"
#include "io/recording.hpp"
#include "log.hpp"
#include "progress.hpp"

namespace headtrack::app {

namespace {

namespace fs = std::filesystem;

struct RecordOptions {
  std::string input;
  std::string out;
  int64_t frames = 0;  // 0: all
  double fps = 0;      // 0: the source's own
  std::string frame_format = "png";
  bool force = false;
};

// Ctrl-C (or SIGTERM) is seen between frames (interrupt.hpp). A file source is then abandoned: the
// temporary folder is removed, DIR left as it was, exit 130/143. A live source has no end, so there it
// ends the recording, which is kept (and the exit status still says it was interrupted).

// "LABEL: done/total frames (N%)" on the shared terminal progress line.
class Progress {
 public:
  Progress(std::string label, int64_t total) : label_(std::move(label)), total_(total) {}

  void update(int64_t done, bool force = false) {
    if (!line_.on()) return;
    // A video's frame count is the container's estimate and may be exceeded.
    if (total_ > 0 && done <= total_) {
      line_.show(fmt::format("{}: {}/{} frames ({:.0f}%)", label_, done, total_,
                             100.0 * static_cast<double>(done) / static_cast<double>(total_)),
                 force);
    } else {
      line_.show(fmt::format("{}: {} frames", label_, done), force);
    }
  }

 private:
  TerminalProgress line_{/*interruptible=*/false};  // the loop below checks for signals itself
  std::string label_;
  int64_t total_;
};

// A recording's own file or folder, never one it links to: a truth.csv linked to /etc/shadow, or a
// labels/ linked to another tree, is refused rather than copied into the new recording.
fs::file_type own_entry(const fs::path& p) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(p, ec);
  if (fs::is_symlink(st))
    throw Error(p.string() +
                ": a symbolic link inside the recording; a recording is copied only with its own files");
  return st.type();
}

// labels/ entry by entry: folders and regular files only, no link followed.
void copy_tree(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::create_directory(to, ec);
  if (ec) throw Error("cannot create " + to.string() + ": " + ec.message());
  for (const auto& entry : fs::directory_iterator(from, ec)) {
    const fs::path target = to / entry.path().filename();
    const fs::file_type type = own_entry(entry.path());
    if (type == fs::file_type::directory) {
      copy_tree(entry.path(), target);
    } else if (type == fs::file_type::regular) {
      fs::copy_file(entry.path(), target, ec);
      if (ec) throw Error("cannot copy " + entry.path().string() + ": " + ec.message());
    } else {
      throw Error(entry.path().string() + ": not a regular file or folder; not copied");
    }
  }
  if (ec) throw Error("cannot list " + from.string() + ": " + ec.message());
}

// calib.yml belongs to the rig and is valid for any subset of frames; truth.csv and labels/ describe
// frames one by one, so they are copied only when every frame is.
void carry_along(const io::RecordingSource& source, const fs::path& staging, bool all_frames) {
  const fs::path calib = source.dir() / "calib.yml";
  std::error_code ec;
  if (own_entry(calib) == fs::file_type::regular) {
    fs::copy_file(calib, staging / "calib.yml", ec);
    if (ec) throw Error("cannot copy " + calib.string() + ": " + ec.message());
  }
  const fs::path truth = source.dir() / "truth.csv";
  const fs::path labels = source.dir() / "labels";
  const bool has_truth = own_entry(truth) == fs::file_type::regular;
  const bool has_labels = own_entry(labels) == fs::file_type::directory;
  if (!has_truth && !has_labels) return;
  if (!all_frames) {
    log::info("truth.csv and labels/ of {} not copied (not every frame was recorded)", source.dir().string());
    return;
  }
  if (has_truth) {
    fs::copy_file(truth, staging / "truth.csv", ec);
    if (ec) throw Error("cannot copy " + truth.string() + ": " + ec.message());
  }
  if (has_labels) copy_tree(labels, staging / "labels");
}

// The next pair. A live camera is polled so that Ctrl-C is seen while it waits for frames.
bool next_pair(const input::Input& in, cv::Mat& left, cv::Mat& right, io::FrameInfo& info) {
  if (in.live != nullptr) {
    while (!InterruptGuard::interrupted()) {
      if (in.live->poll(left, right, info, 100) == capture::LiveSource::PollResult::kPair) return true;
    }
    return false;
  }
  return in.source->read(left, right, info);
}

void run_record(const RecordOptions& opt) {
  const fs::path out(opt.out);
  std::error_code ec;
  if (fs::exists(fs::symlink_status(out, ec)) && !opt.force) {
    throw Error("--out " + out.string() + " already exists (use --force to replace it)");
  }
  input::InputOptions source_options;
  source_options.files.fps = opt.fps;
  if (opt.fps > 0) source_options.cameras.fps = opt.fps;
  const input::Input in = input::open_input(opt.input, source_options);
  const std::unique_ptr<io::FrameSource>& source = in.source;
  // A copy of a recording keeps where that one came from (a simulation's seed, the original videos).
  std::string provenance = source->describe();
  if (const auto* recording = dynamic_cast<const io::RecordingSource*>(source.get());
      recording != nullptr && !recording->meta().source.empty()) {
    provenance += ", recorded from " + recording->meta().source;
  }
  io::RecordingWriter writer(out, source->size(), source->fps(), provenance, opt.force,
                             *io::parse_frame_format(opt.frame_format));  // checked by the option

  int64_t total = source->frame_count();
  if (opt.frames > 0 && (total < 0 || opt.frames < total)) total = opt.frames;
  // One pair of buffers for the whole copy: the source fills them in place.
  cv::Mat left(source->size(), CV_8UC1), right(source->size(), CV_8UC1);
  io::FrameInfo info;
  const bool live = source->frame_count() < 0;
  bool source_ended = false;
  {
    Progress progress("recording " + out.string() + (live ? " (Ctrl-C to stop)" : ""), total);
    while (opt.frames == 0 || writer.frame_count() < opt.frames) {
      if (!InterruptGuard::interrupted() && next_pair(in, left, right, info)) {
        writer.write(left, right, info);
        progress.update(writer.frame_count());
        continue;
      }
      if (InterruptGuard::interrupted() && !live)
        throw Interrupted(std::string("interrupted by ") + interrupt_name() + ": " + out.string() +
                          " not written");
      source_ended = !InterruptGuard::interrupted();
      break;
    }
    progress.update(writer.frame_count(), true);
  }
  if (writer.frame_count() == 0)
    throw Error("--input " + opt.input + ": the source has no frames; nothing written");

  if (const auto* recording = dynamic_cast<const io::RecordingSource*>(source.get())) {
    const bool all_frames = source_ended || writer.frame_count() == recording->frame_count();
    carry_along(*recording, writer.staging_dir(), all_frames);
  }
  writer.finish();
  fmt::print("wrote {}: {} frames of {}x{} at {:g} fps from {}\n", out.string(), writer.frame_count(),
             source->size().width, source->size().height, source->fps(), source->describe());
}

void add_record_command(CLI::App& app) {
  auto opt = std::make_shared<RecordOptions>();
  auto* cmd =
      app.add_subcommand("record", "Copy a frame source (videos, images, a recording) to a recording folder");
  cmd->add_option("--input", opt->input,
                  "Source: " + input::input_spellings() +
                      " (images: folders or patterns such as left_%04d.png; Ctrl-C ends a live recording)")
      ->required();
  cmd->add_option("--out", opt->out, "Recording folder to write (meta.yml, left/, right/, timestamps.csv)")
      ->required();
  add_frame_format_option(*cmd, opt->frame_format);
  cmd->add_option("--frames", opt->frames, "Copy at most N frames (default: all)")->check(whole_at_least(1));
  cmd->add_option("--fps", opt->fps,
                  "Frame rate (default: the video's own; images: 30; cameras: the capture default); sets the "
                  "timestamps of video and image sources and the rate of cameras")
      ->check(CLI::Range(0.1, 100000.0));
  cmd->add_flag("--force", opt->force,
                "Replace --out if it already exists (only a recording or an empty folder)");
  cmd->callback([opt] { run_record(*opt); });
}

const CommandRegistration kRecordRegistration{40, add_record_command};

}  // namespace
}  // namespace headtrack::app
