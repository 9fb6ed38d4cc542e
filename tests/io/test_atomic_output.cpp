// Outputs are replaced in one step, never through a name another writer uses, and never replaced when
// they are not regular files; what a killed run leaves behind is cleaned or restored (issue 14, findings
// 5, 6 and 7).
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <thread>

#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"
#include "support/test_support.hpp"

namespace headtrack::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Collects notices instead of printing them.
struct Notices {
  std::vector<std::string> lines;
  Notices() {
    set_notice_handler([this](const std::string& s) { lines.push_back(s); });
  }
  ~Notices() { set_notice_handler({}); }
};

TEST(OutputFile, TwoOutputsOfOneNameNeverShareATemporaryFile) {  // [5]
  test::TempDir tmp;
  const fs::path x = tmp.path() / "x.csv";
  {
    OutputFile a(x, "--poses"), b(x, "--latency-log");
    EXPECT_NE(a.writing(), b.writing());
    a.write("poses\n");
    b.write("latency\n");
    a.commit();
    b.commit();
  }
  EXPECT_EQ(read_text(x), "latency\n");  // one whole file, not both in one
  EXPECT_THAT(names_in(tmp.path()), ::testing::ElementsAre("x.csv"));
  EXPECT_THAT(error_of([&] {
                check_distinct_outputs({{"--poses", x}, {"--latency-log", tmp.path() / "." / "x.csv"}});
              }),
              HasSubstr("--poses and --latency-log both name"));
  EXPECT_THAT(error_of([&] {
                check_distinct_outputs(
                    {{"--poses", tmp.path() / "new.csv"}, {"--latency-log", tmp.path() / "new.csv"}});
              }),
              HasSubstr("both name"));
  EXPECT_NO_THROW(check_distinct_outputs({{"--poses", "/dev/null"}, {"--latency-log", "/dev/null"}}));
  EXPECT_NO_THROW(check_distinct_outputs({{"--poses", x}, {"--latency-log", tmp.path() / "y.csv"}}));
}

TEST(OutputFile, ADeviceIsWrittenInPlaceNeverReplaced) {  // [6]
  struct stat before {};
  ASSERT_EQ(::stat("/dev/null", &before), 0);
  {
    OutputFile out("/dev/null", "--poses");
    EXPECT_TRUE(out.in_place());
    out.write("discarded\n");
    out.commit();
  }
  struct stat after {};
  ASSERT_EQ(::stat("/dev/null", &after), 0);
  EXPECT_TRUE(S_ISCHR(after.st_mode));
  EXPECT_EQ(before.st_ino, after.st_ino);
  EXPECT_THAT(error_of([] { OutputFile out("/dev/loop-control-not-here/x", "--poses"); }),
              HasSubstr("does not exist"));
}

TEST(OutputFile, AFifoIsWrittenInPlaceAndOneWithoutReaderIsAnError) {  // [6]
  test::TempDir tmp;
  const fs::path fifo = tmp.path() / "poses.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THAT(error_of([&] { OutputFile out(fifo, "--poses"); }), HasSubstr("a FIFO that nobody reads"));
  std::string got;
  const int rd = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(rd, 0);
  {
    OutputFile out(fifo, "--poses");
    EXPECT_TRUE(out.in_place());
    out.write("row\n");
    out.commit();
  }
  char buf[16] = {};
  const ssize_t n = ::read(rd, buf, sizeof buf);
  ::close(rd);
  EXPECT_EQ(std::string(buf, n > 0 ? static_cast<size_t>(n) : 0), "row\n");
  struct stat st {};
  ASSERT_EQ(::stat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));  // still the FIFO
}

TEST(OutputFile, ASymlinkIsFollowedAndKeptAndAFolderRefused) {  // [6]
  test::TempDir tmp;
  fs::create_directory(tmp.path() / "real");
  std::ofstream(tmp.path() / "real" / "poses.csv") << "old\n";
  ::chmod((tmp.path() / "real" / "poses.csv").c_str(), 0640);
  fs::create_symlink(tmp.path() / "real" / "poses.csv", tmp.path() / "link.csv");
  {
    OutputFile out(tmp.path() / "link.csv", "--poses");
    out.write("new\n");
    out.commit();
  }
  EXPECT_TRUE(fs::is_symlink(tmp.path() / "link.csv"));
  EXPECT_EQ(read_text(tmp.path() / "real" / "poses.csv"), "new\n");
  EXPECT_EQ(fs::status(tmp.path() / "real" / "poses.csv").permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  fs::create_symlink(tmp.path() / "nowhere", tmp.path() / "dangling.csv");
  EXPECT_THAT(error_of([&] { OutputFile out(tmp.path() / "dangling.csv", "--poses"); }),
              HasSubstr("a symbolic link to a file that does not exist"));
  EXPECT_THAT(error_of([&] { OutputFile out(tmp.path() / "real", "--poses"); }), HasSubstr("it is a folder"));
}

TEST(OutputFile, WithoutCommitTheOldFileStays) {
  test::TempDir tmp;
  const fs::path x = tmp.path() / "x.csv";
  std::ofstream(x) << "old\n";
  {
    OutputFile out(x, "--poses");
    out.write("half");
  }
  EXPECT_EQ(read_text(x), "old\n");
  EXPECT_THAT(names_in(tmp.path()), ::testing::ElementsAre("x.csv"));
}

// A child process that dies (SIGKILL) at `where` in a replace of `target`, as a kill of train would.
void killed_replace(const fs::path& target, const std::string& where) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    try {
      StagingFolder staging(target, true);
      std::ofstream(staging.path() / "profile.yml") << "new\n";
      if (where == "writing") ::raise(SIGKILL);
      // The two-step replace of earlier versions, killed between its renames.
      fs::rename(target, target.parent_path() / ("." + target.filename().string() + ".old." +
                                                 std::to_string(::getpid()) + ".1234abcd"));
      ::raise(SIGKILL);
    } catch (...) {
    }
    ::_exit(3);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
}

TEST(StagingFolder, AReplaceIsOneStepAndKeepsNothingElse) {  // [7]
  test::TempDir tmp;
  const fs::path target = tmp.path() / "me";
  fs::create_directory(target);
  std::ofstream(target / "profile.yml") << "old\n";
  {
    StagingFolder staging(target, true);
    std::ofstream(staging.path() / "profile.yml") << "new\n";
    staging.commit();
  }
  EXPECT_EQ(read_text(target / "profile.yml"), "new\n");
  EXPECT_THAT(names_in(tmp.path()), ::testing::ElementsAre("me"));
  EXPECT_THAT(error_of([&] { StagingFolder s(target, false); }), HasSubstr("already exists"));
  fs::create_symlink(target, tmp.path() / "alias");
  EXPECT_THAT(error_of([&] { StagingFolder s(tmp.path() / "alias", true); }), HasSubstr("symbolic link"));
}

TEST(StagingFolder, AKilledWriteIsCleanedAndAHalfSwappedProfileRestored) {  // [7], [8]
  test::TempDir tmp;
  const fs::path target = tmp.path() / "me";
  fs::create_directory(target);
  std::ofstream(target / "profile.yml") << "old\n";
  killed_replace(target, "writing");
  ASSERT_EQ(names_in(tmp.path()).size(), 2u);  // the profile and the killed run's staging folder
  {
    Notices notes;
    recover_interrupted(target);
    ASSERT_EQ(notes.lines.size(), 1u);
    EXPECT_THAT(notes.lines[0], HasSubstr("removed"));
    EXPECT_THAT(notes.lines[0], HasSubstr("which was killed"));
  }
  EXPECT_THAT(names_in(tmp.path()), ::testing::ElementsAre("me"));

  killed_replace(target, "between renames");
  EXPECT_FALSE(fs::exists(target));  // what `track` saw as "no profile"
  {
    Notices notes;
    recover_interrupted(target);
    EXPECT_THAT(notes.lines.at(0), HasSubstr("restored " + target.string()));
  }
  EXPECT_EQ(read_text(target / "profile.yml"), "old\n");
  EXPECT_THAT(names_in(tmp.path()), ::testing::ElementsAre("me"));
}

TEST(StagingFolder, ALiveWritersFolderIsLeftAlone) {
  test::TempDir tmp;
  const fs::path target = tmp.path() / "rec";
  StagingFolder mine(target, false);
  Notices notes;
  recover_interrupted(target);
  EXPECT_TRUE(notes.lines.empty());
  EXPECT_TRUE(fs::is_directory(mine.path()));
}

}  // namespace
}  // namespace headtrack::io
