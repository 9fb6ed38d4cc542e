// The LAMSTAR detector of thesis chapter 6 (stages/lamstar) as the tracker's recognizer (tracker.hpp,
// Recognizer): where the SOM recognizers lock on the user (5.2 (4)-(7)), one LAMSTAR network per camera
// scans every pyramid level; the TRACK mode's detector and tracker networks are the profile's SOM ones.
// Its training runs beside a user's SOM training (`train --recognizer lamstar`): the face windows the
// training collectors take (thesis 6.9: "the system will train whatever face appears in the training
// sub-window") and the rig's background snapshot as the non-face cases (6.9's background training).
//
// Per side and level one scan (refine 4), the levels' best windows compared by margin (ties to the lower
// level). SideCandidate: found when the best margin is above the model's threshold; `sad` is the
// ordering key round((1 - margin) * 1e8) (lower is better, as a SAD); `confidence` is (1 - margin) * 50 %,
// 0 % a perfect face, 50 % a tie between the face and non-face neurons.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "lamstar/model.hpp"
#include "lamstar/scan.hpp"
#include "track/profile.hpp"
#include "track/tracker.hpp"

namespace headtrack::track {

// PROFILES/USER/left_lamstar.bin or right_lamstar.bin (lamstar::save_model's format).
std::filesystem::path lamstar_model_file(const std::filesystem::path& profile_folder, Side side);

class LamstarRecognizer final : public Recognizer {
 public:
  LamstarRecognizer(lamstar::Model left, lamstar::Model right,
                    const kernels::Table& kernels = kernels::active());
  void recognize(const ImagePyramid& left, const ImagePyramid& right, const TaskRunner& run, SideCandidate& l,
                 SideCandidate& r) override;
  const lamstar::Model& model(Side side) const { return side == Side::kRight ? right_ : left_; }

 private:
  lamstar::Model left_, right_;
  std::vector<std::unique_ptr<lamstar::LevelScan>> scans_;  // [side * kLevels + level]
};

// Both models of PROFILES/USER/. io::InputError naming the file when one is missing ("train the user with
// --recognizer lamstar"), bad, or trained for another face window than the profile's.
std::unique_ptr<LamstarRecognizer> load_lamstar_recognizer(const std::filesystem::path& profiles,
                                                           const Profile& profile,
                                                           const kernels::Table& kernels = kernels::active());

// A LAMSTAR training collected beside a SOM training: give TrainOptions::on_frame = hook(), run
// train_user, then train() with the rig's background snapshot.
class LamstarTraining {
 public:
  LamstarTraining(cv::Size face, const lamstar::LamstarParams& params,
                  const kernels::Table& kernels = kernels::active());

  std::function<void(const cv::Mat&, const cv::Mat&, cv::Point, cv::Point)> hook();

  struct Result {
    lamstar::Model left, right;
    lamstar::TrainingReport left_report, right_report;
    double seconds = 0;  // collecting the windows (in the hook) and training both networks
  };
  // std::invalid_argument when no frame was collected or the snapshot is of another size.
  Result train(const Background& background);
  // Writes both models into a profile folder (save_profile's `extra`).
  static void save(const Result& result, const std::filesystem::path& folder);

 private:
  lamstar::Trainer left_, right_;
  double collect_seconds_ = 0;
};

}  // namespace headtrack::track
