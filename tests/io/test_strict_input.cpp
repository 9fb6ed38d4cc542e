// Strict, bounded reading of every kind of input (issue 14): numbers, text files, YAML files, image
// headers; each case here is one of the bad inputs that got through before (the finding's number in
// brackets).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "io/frame_source.hpp"
#include "io/image_input.hpp"
#include "io/limits.hpp"
#include "io/strict_number.hpp"
#include "io/text_input.hpp"
#include "io/yaml_file.hpp"
#include "support/test_support.hpp"

namespace headtrack::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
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

TEST(StrictNumber, RealsAreFiniteDecimalsAndNothingElse) {
  EXPECT_EQ(parse_real("1677.24"), 1677.24);
  EXPECT_EQ(parse_real("-0.5"), -0.5);
  EXPECT_EQ(parse_real("1e3"), 1000.0);
  for (const char* bad : {"", "nan", "NaN", "inf", "-inf", "infinity", "1e400", "1677.24abc", " 1", "1 ",
                          "+1", "0x10", "1,5", "--1"}) {
    EXPECT_FALSE(parse_real(bad).has_value()) << bad;
  }
}

TEST(StrictNumber, IntegersAreIntegersAndFlagsZeroOrOne) {
  EXPECT_EQ(parse_integer("-42"), -42);
  for (const char* bad : {"", "2.5", "1e3", "2.0", "12abc", "99999999999999999999", " 3"})
    EXPECT_FALSE(parse_integer(bad).has_value()) << bad;
  EXPECT_EQ(parse_flag("1"), true);
  EXPECT_EQ(parse_flag("0"), false);
  for (const char* bad : {"2", "true", "", "01", "-1"}) EXPECT_FALSE(parse_flag(bad).has_value()) << bad;
}

TEST(TextInput, DevicesFifosAndFoldersAreRefusedBeforeAnyRead) {  // [4]
  EXPECT_THAT(error_of([] { TextLines lines(fs::path("/dev/zero"), "truth file"); }),
              HasSubstr("/dev/zero: is a character device, not a truth file"));
  test::TempDir tmp;
  const fs::path fifo = tmp.path() / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THAT(error_of([&] { TextLines lines(fifo, "latency log"); }), HasSubstr("is a FIFO"));
  EXPECT_THAT(error_of([&] { TextLines lines(tmp.path(), "poses file"); }), HasSubstr("is a folder"));
  EXPECT_THAT(error_of([&] { TextLines lines(tmp.path() / "none.csv", "poses file"); }),
              HasSubstr("none.csv: no such file"));
}

TEST(TextInput, FileSizeAndLineLengthAreBounded) {
  test::TempDir tmp;
  write_text(tmp.path() / "big.csv", std::string(2000, 'x'));
  EXPECT_THAT(error_of([&] { TextLines lines(tmp.path() / "big.csv", "poses file", 1000); }),
              HasSubstr("more than a poses file may have"));
  std::istringstream in("short\n" + std::string(100, 'y') + "\nnext\n");
  TextLines lines(in, "mem.csv", 1 << 20, 64);
  std::string line;
  ASSERT_TRUE(lines.next(line));
  EXPECT_EQ(line, "short");
  EXPECT_THAT(error_of([&] { lines.next(line); }), HasSubstr("mem.csv line 2: longer than 64 bytes"));
  std::istringstream nul(std::string("a,b\n1,\0\n", 8));
  TextLines nul_lines(nul, "nul.csv");
  ASSERT_TRUE(nul_lines.next(line));
  EXPECT_THAT(error_of([&] { nul_lines.next(line); }), HasSubstr("NUL byte"));
  std::istringstream crlf("a\r\nb");
  TextLines crlf_lines(crlf, "crlf");
  ASSERT_TRUE(crlf_lines.next(line));
  EXPECT_EQ(line, "a");
  ASSERT_TRUE(crlf_lines.next(line));
  EXPECT_EQ(line, "b");
  EXPECT_FALSE(crlf_lines.next(line));
}

TEST(YamlFile, DuplicateKeysAreRefusedAtAnyDepth) {  // [14]
  EXPECT_THAT(error_of([] { YamlFile::from_text("a: 1\nb: 2\na: 3\n", "dup.yml"); }),
              HasSubstr("dup.yml: 'a' is given twice"));
  EXPECT_THAT(error_of([] { YamlFile::from_text("banks:\n  x: 1\n  x: 2\n", "dup.yml"); }),
              HasSubstr("'banks.x' is given twice"));
}

// Found by tests/fuzz/fuzz_scene (regressions/scene/): OpenCV 4.6's parser threw std::length_error
// (basic_string::_M_create) on this scene file, which ended headtrack with "terminate called". The
// reader's subset check (io/yaml_subset.hpp) now refuses it first (a byte that is not UTF-8).
TEST(YamlFile, AParserFailureOutsideOpenCVsOwnErrorsIsAnInputError) {
  const std::string text =
      "frames: 2\nb:\n  - type: face\n    \xa7mage: f.png\n    ://jectory:\n      type: sweep\n"
      "      from: [0, 0, 1000]";
  EXPECT_THAT(error_of([&] { YamlFile::from_text(text, "scene.yml"); }),
              HasSubstr("scene.yml: line 4: not UTF-8 text (byte 0xa7)"));
  EXPECT_THAT(
      error_of([&] { YamlFile::from_text("frames: 2\nb:\n  - type: face\n    ://jectory:\n", "s.yml"); }),
      HasSubstr("s.yml: line 4: '://jectory:' is not a field"));
}

// Found by tests/fuzz (regressions/scene/, regressions/calibration/): OpenCV 4.6's parser never returned
// from these (the first field indented, then a later line less so or a document marker, then a block
// list; a list at the top, then end markers). The reader refuses them before OpenCV sees them; the same
// fields lined up still load.
TEST(YamlFile, ATopLevelLineIndentedLessThanTheFirstFieldIsRefusedNotParsedForever) {
  EXPECT_THAT(error_of([] { YamlFile::from_text(" s: 2\nb:\n-\n", "scene.yml"); }),
              HasSubstr("scene.yml: line 2: indented by 0 spaces, less than the first field's 1 (line 1)"));
  EXPECT_THAT(error_of([] { YamlFile::from_text("# c\n\n   s: 2\n  b:\n  - 1\n", "calib.yml"); }),
              HasSubstr("calib.yml: line 4: indented by 2 spaces, less than the first field's 3 (line 3)"));
  EXPECT_THAT(error_of([] { YamlFile::from_text(" h: 0\n---\n-\n", "calib.yml"); }),
              HasSubstr("calib.yml: line 2: a document marker ('---') after the fields (line 1)"));
  // "h:0" is not a field (YAML's colon takes a space after it): the fuzzers' second find stops there.
  EXPECT_THAT(error_of([] { YamlFile::from_text(" h:0\n----\n  ", "calib.yml"); }),
              HasSubstr("calib.yml: line 1: 'h:0' is not a field"));
  EXPECT_THAT(error_of([] { YamlFile::from_text("# c\n h: 0\n---\n  -\n", "calib.yml"); }),
              HasSubstr("calib.yml: line 3: a document marker ('---') after the fields (line 2)"));
  EXPECT_THAT(error_of([] { YamlFile::from_text("---  s: 2\n b:\n -\n", "scene.yml"); }),
              HasSubstr("scene.yml: line 1: text after the document marker '---'"));
  // The third and fourth finds (fuzz_recording, fuzz_calibration), minimised: a list at the top, then
  // end markers with text after them.
  EXPECT_THAT(error_of([] { YamlFile::from_text("\xEF\xBB\xBF-a\n...-/s\n=.", "meta.yml"); }),
              HasSubstr("meta.yml: line 1: '-a' is not a field"));
  EXPECT_THAT(error_of([] { YamlFile::from_text("a: 1\n...-/s\n", "meta.yml"); }),
              HasSubstr("meta.yml: line 2: text after the document end marker '...'"));
  EXPECT_THAT(error_of([] { YamlFile::from_text("a: 1\n...\nb: 2\n", "meta.yml"); }),
              HasSubstr("meta.yml: line 3: text after the end of the document ('...' on line 2)"));
  const YamlFile lined_up = YamlFile::from_text(" s: 2\n b:\n   - 1\n# a comment\n", "ok.yml");
  EXPECT_EQ(static_cast<int>(lined_up.root()["s"]), 2);
  // OpenCV's own files: a directive and a document marker at the start of the line, fields after them.
  const YamlFile opencv = YamlFile::from_text("%YAML:1.0\n---\na: 1\nb:\n  - 2\n", "cv.yml");
  EXPECT_EQ(static_cast<int>(opencv.root()["a"]), 1);
}

// The subset of YAML the reader takes (io/yaml_subset.hpp): what OpenCV writes and headtrack's files use
// loads; each line of what lies outside it is refused with its line and what is wrong.
TEST(YamlFile, ReadsTheStatedSubsetOfYamlAndNamesTheLineOfAnythingElse) {
  const YamlFile y = YamlFile::from_text(
      "%YAML:1.0\r\n---\r\n# a comment\r\nsize: [ 320, 240 ]  # trailing\r\n"
      "K: !!opencv-matrix\n   rows: 1\n   cols: 3\n   dt: d\n   data: [ 5.2e+02, -0.5,\n       .5 ]\n"
      "rig: {width: 320, from: [0, -1, 1000], name: \"a b\", sub: {k: v}}\n"
      "people:\n  - name: target\n    trajectory:\n      type: sweep\n  - name: 'other one'\n"
      "list:\n  - 1\n  - two\n  -\n    nested: 3\npath: faces/a-b_c.png\nsource: \"aravis:127.0.0.1,x\"\n"
      "text: \"tab\\there \\\"q\\\" \\\\\"\nlast: .nan\n...\n# done\n",
      "ok.yml");
  const cv::FileNode& r = y.root();
  EXPECT_EQ(static_cast<int>(r["size"][1]), 240);
  EXPECT_DOUBLE_EQ(y.matrix(r, "K", 1, 3).at<double>(0, 2), 0.5);
  EXPECT_EQ(static_cast<int>(r["rig"]["from"][2]), 1000);
  EXPECT_EQ(static_cast<std::string>(r["rig"]["sub"]["k"]), "v");
  EXPECT_EQ(static_cast<std::string>(r["people"][1]["name"]), "other one");
  EXPECT_EQ(static_cast<std::string>(r["people"][0]["trajectory"]["type"]), "sweep");
  EXPECT_EQ(static_cast<int>(r["list"][2]["nested"]), 3);
  EXPECT_EQ(static_cast<std::string>(r["path"]), "faces/a-b_c.png");
  EXPECT_EQ(static_cast<std::string>(r["source"]), "aravis:127.0.0.1,x");
  EXPECT_EQ(static_cast<std::string>(r["text"]), "tab\there \"q\" \\");
  const std::pair<const char*, const char*> refused[] = {
      {"a: 1\n\tb: 2\n", "line 2: a tab in the indentation"},
      {"a: 1\nb: 2\x01\n", "line 2: a control character (byte 0x01)"},
      {"a: 1\rb: 2\n", "line 1: a carriage return inside the line"},
      {"<?xml version=\"1.0\"?>\n<opencv_storage/>\n",
       "line 1: '<' at the start: headtrack reads YAML fields ('key: value' lines), not XML"},
      {"{\"a\": 1}\n",
       "line 1: '{' at the start: headtrack reads YAML fields ('key: value' lines), not JSON"},
      {"- 1\n- 2\n", "line 1: a list at the top"},
      {"a: 1\n  b: 2\n", "line 2: indented by 2 spaces: the block it would belong to is at 0 spaces"},
      {"a:\n  b: 1\n - 2\n", "line 3: indented by 1 space: the block it would belong to is at 0 spaces"},
      {"a:\n  - 1\n  b: 2\n", "line 3: a field where a list item ('- ...') is expected"},
      {"a:\n  b: 1\n  - 2\n", "line 3: a list item where a field ('key: value') is expected"},
      {"a: - 1\n", "line 1: a list item after a field on one line"},
      {"a:\n  - - 1\n", "line 2: a list inside a list item on one line"},
      {"a: b: c\n", "line 1: ': ' inside a value"},
      {"a: x]\n", "line 1: ']' inside a value"},
      {"a: &x 1\n", "line 1: a value may not start with '&'"},
      {"a: |\n  text\n", "line 1: a value may not start with '|'"},
      {"a: \"open\n", "line 1: quoted text (\"...\") not closed on its line"},
      {"a: \"C:\\data\"\n", "line 1: the escape '\\d' in quoted text"},
      {"a: \"x\" y\n", "line 1: text after the value: 'y'"},
      {"a: [1, 2\nb: 3\n", "line 2: the '[' opened on line 1 is not closed"},
      {"a: [1, 2\n", "line 1: the '[' opened here is never closed"},
      {"a: [1, , 2]\n", "line 1: a value may not start with ','"},
      {"a: [1, 2,]\n", "line 1: a value may not start with ']'"},
      {"a: [1 2]\n", "line 1: '2' where ',' or ']' is expected"},
      {"a: {b 1}\n", "line 1: 'b' in '{...}' is not followed by ': '"},
      {"a: {1: 2}\n", "line 1: '1' where a field's name is expected"},
      {"a: [1] x\n", "line 1: text after the value: 'x'"},
      {"a:\n- 1\n", "line 2: the list under 'a:' (line 1) lines up with its key"},
      {"a:\nb: 1\n", "line 1: 'a:' has no value"},
      {"a: 1\nb:\n", "line 2: 'b:' has no value"},
      {"a:\n  -\n  - 2\n", "line 2: a list item with no value"},
      {"a: aravis:1\n", "line 1: ':' inside an unquoted value"},
      {"a: \"t\tb\"\n", "line 1: a tab in quoted text"},
      {"a: \"x\"y\n", "line 1: text after the value: 'y'"},
      {"m: !!opencv-matrix\nb: 1\n", "line 1: 'm' is a matrix (!!opencv-matrix) with no fields"},
      {"m: !!opencv-matrix\n", "line 1: 'm' is a matrix (!!opencv-matrix) with no fields"},
      {"m: !!str x\n", "line 1: the tag '!!str'"},
      {"%TAG ! x\na: 1\n", "line 1: the directive '%TAG ! x'"},
      {"a: 1\n%YAML:1.0\n", "line 2: a directive ('%...') not on the first line"},
      {"---\n---\na: 1\n", "line 2: a second document marker"},
      {"a: 1\nb c: 2\n", "line 2: 'b' is not a field"},
      {"a: 1\n\"b\": 2\n", "line 2: '\"b\":' is not a field: a field's name starts with a letter or '_'"},
      {"a: \xc3\x28\n", "line 1: not UTF-8 text (byte 0xc3)"},
      {"a: \xed\xa0\x80\n", "line 1: not UTF-8 text (byte 0xed)"},
  };
  for (const auto& [text, message] : refused) {
    EXPECT_THAT(error_of([&] { YamlFile::from_text(text, "f.yml"); }),
                HasSubstr(std::string("f.yml: ") + message))
        << "text: " << text;
  }
}

TEST(YamlFile, NumbersFlagsAndTextAreReadStrictly) {  // [14]
  const YamlFile y = YamlFile::from_text(
      "i: 2\nr: 2.5\nt: true\nhalf: 0.5\ns: abc\nn: .nan\nbig: 1e400\nf: 3.0\nflag: 1\n", "c.yml");
  const cv::FileNode& root = y.root();
  EXPECT_EQ(y.integer(root, "i", 0, 10), 2);
  EXPECT_EQ(y.integer(root, "f", 0, 10), 3);  // 3.0 is the integer 3
  EXPECT_THAT(error_of([&] { y.integer(root, "r", 0, 10); }), HasSubstr("'r' = 2.5 is not an integer"));
  EXPECT_THAT(error_of([&] { y.integer(root, "s", 0, INT32_MAX); }), HasSubstr("'s' is not a number"));
  EXPECT_THAT(error_of([&] { y.real(root, "s", 0, 1e9); }), HasSubstr("'s' is not a number"));
  EXPECT_THAT(error_of([&] { y.real(root, "n", -1e9, 1e9); }), HasSubstr("not a finite number"));
  EXPECT_THAT(error_of([&] { y.real(root, "big", -1e9, 1e9); }), HasSubstr("not a finite number"));
  EXPECT_THAT(error_of([&] { y.integer(root, "i", 3, 10); }), HasSubstr("'i' = 2 is outside [3, 10]"));
  EXPECT_TRUE(y.flag(root, "t"));
  EXPECT_TRUE(y.flag(root, "flag"));
  EXPECT_THAT(error_of([&] { y.flag(root, "half"); }), HasSubstr("not 0, 1, true or false"));
  EXPECT_THAT(error_of([&] { y.flag(root, "i"); }), HasSubstr("not 0, 1, true or false"));
  EXPECT_THAT(error_of([&] { y.text(root, "i"); }), HasSubstr("'i' is an integer, not text"));
  EXPECT_THAT(error_of([&] { y.integer(root, "missing", 0, 1); }), HasSubstr("missing 'missing'"));
}

TEST(YamlFile, AMatrixIsCheckedBeforeItIsAllocated) {
  const YamlFile y = YamlFile::from_text(
      "huge: !!opencv-matrix\n  rows: 100000\n  cols: 100000\n  dt: d\n  data: [1, 2]\n"
      "short: !!opencv-matrix\n  rows: 2\n  cols: 2\n  dt: d\n  data: [1, 2, 3]\n"
      "nan: !!opencv-matrix\n  rows: 1\n  cols: 2\n  dt: d\n  data: [1, .nan]\n",
      "m.yml");
  EXPECT_THAT(error_of([&] { y.matrix(y.root(), "huge", 3, 3); }),
              HasSubstr("'huge.rows' = 100000 is outside"));
  EXPECT_THAT(error_of([&] { y.matrix(y.root(), "short", 3, 3); }),
              HasSubstr("has 3 numbers, rows x cols is 4"));
  EXPECT_THAT(error_of([&] { y.matrix(y.root(), "nan", 3, 3); }), HasSubstr("not a finite number"));
}

TEST(YamlFile, FilesAreBoundedAndNotDevices) {
  EXPECT_THAT(error_of([] { YamlFile y(fs::path("/dev/zero"), "tracker config"); }),
              HasSubstr("is a character device"));
  test::TempDir tmp;
  write_text(tmp.path() / "big.yml", "a: " + std::string(kMaxYamlBytes, '1') + "\n");
  EXPECT_THAT(error_of([&] { YamlFile y(tmp.path() / "big.yml", "tracker config"); }),
              HasSubstr("more than a tracker config may have"));
  write_text(tmp.path() / "deep.yml", "a: " + std::string(200, '[') + std::string(200, ']') + "\n");
  EXPECT_THAT(error_of([&] { YamlFile y(tmp.path() / "deep.yml", "scene file"); }), HasSubstr("deep.yml"));
}

// A PNG signature and IHDR chunk claiming `w` x `h`: what a 1 MB file that decodes to gigapixels starts
// with. The CRC and the data do not matter: the size is refused before anything is decoded.
std::string png_header(uint32_t w, uint32_t h) {
  std::string s("\x89PNG\r\n\x1a\n", 8);
  auto be32 = [&](uint32_t v) {
    for (int i = 3; i >= 0; --i) s += static_cast<char>((v >> (8 * i)) & 0xFF);
  };
  be32(13);
  s += "IHDR";
  be32(w);
  be32(h);
  s += std::string("\x08\x00\x00\x00\x00", 5);
  be32(0);
  return s + std::string(1000, '\0');
}

TEST(ImageInput, AnImageBeyondTheFrameLimitsIsRefusedFromItsHeader) {  // [3]
  test::TempDir tmp;
  write_text(tmp.path() / "bomb.png", png_header(32768, 32768));
  EXPECT_THAT(error_of([&] { read_image(tmp.path() / "bomb.png", cv::IMREAD_UNCHANGED, "image"); }),
              HasSubstr("bomb.png (PNG image): frame size 32768x32768 is larger than 8192 pixels a side"));
  write_text(tmp.path() / "wide.png", png_header(8000, 8000));
  EXPECT_THAT(error_of([&] { read_image(tmp.path() / "wide.png", cv::IMREAD_UNCHANGED, "image"); }),
              HasSubstr("has more than 8388608 pixels"));
  // Within the limits the header passes and the broken data is the decoder's error.
  write_text(tmp.path() / "small.png", png_header(64, 48));
  EXPECT_THAT(error_of([&] { read_image(tmp.path() / "small.png", cv::IMREAD_UNCHANGED, "image"); }),
              HasSubstr("small.png: cannot decode the image"));
}

TEST(ImageInput, EveryFormatsHeaderGivesItsSize) {
  test::TempDir tmp;
  const cv::Mat img(23, 37, CV_8UC1, cv::Scalar(90));
  for (const char* ext : {".png", ".jpg", ".bmp", ".pgm", ".tif", ".webp"}) {
    std::vector<uchar> bytes;
    ASSERT_TRUE(cv::imencode(ext, img, bytes)) << ext;
    const ProbeResult p = probe_image(bytes.data(), bytes.size());
    ASSERT_TRUE(p.header.has_value()) << ext << ": " << p.error;
    EXPECT_EQ(p.header->size, img.size()) << ext;
  }
  const std::string sun = "\x59\xa6\x6a\x95" + std::string(60, '\x7f');  // Sun raster: decodable, refused
  EXPECT_THAT(probe_image(reinterpret_cast<const unsigned char*>(sun.data()), sun.size()).error,
              HasSubstr("not an image of a format headtrack reads"));
  const std::string pgm = "P5\n# comment\n 40000 3\n255\n";
  const ProbeResult big = probe_image(reinterpret_cast<const unsigned char*>(pgm.data()), pgm.size());
  ASSERT_TRUE(big.header.has_value());
  EXPECT_EQ(big.header->size, cv::Size(40000, 3));
}

// Found by tests/fuzz/fuzz_frame_image (regressions/frame_image/): "P7" without white space after it, and
// "DICM" at byte 128. The probe took it for a PAM header; OpenCV's PAM decoder did not, and GDCM's reader
// aborted the process on an assertion. A DICOM mark is refused whatever comes first, and so is a PNM
// magic number that OpenCV's PNM decoders would not take.
TEST(ImageInput, ADicomMarkOrAMagicNumberOpenCVDoesNotTakeIsRefusedBeforeDecoding) {
  std::string dicom = "P7\nWIDTH 4\nHEIGHT 4\nDEPTH 1\nMAXVAL 255\nTUPLTYPE GRAYSCALE\nENDHDR\n";
  dicom.resize(128, '\0');
  dicom += "DICM" + std::string(64, '\0');
  EXPECT_THAT(probe_image(reinterpret_cast<const unsigned char*>(dicom.data()), dicom.size()).error,
              HasSubstr("a DICOM file ('DICM' at byte 128)"));
  EXPECT_THAT(error_of([&] {
                decode_image_checked("f.pam", reinterpret_cast<const unsigned char*>(dicom.data()),
                                     dicom.size(), cv::IMREAD_UNCHANGED);
              }),
              HasSubstr("f.pam: cannot decode the image: a DICOM file"));
  const std::string glued = "P71\rHEIGHT 4\rWIDTH 4\r";
  EXPECT_THAT(probe_image(reinterpret_cast<const unsigned char*>(glued.data()), glued.size()).error,
              HasSubstr("PNM whose 'P' and digit are not followed by white space"));
  const std::string pam =
      "P7\nWIDTH 3\nHEIGHT 2\nDEPTH 1\nMAXVAL 255\nTUPLTYPE GRAYSCALE\nENDHDR\n" + std::string(6, '\x40');
  const cv::Mat m = decode_image_checked("ok.pam", reinterpret_cast<const unsigned char*>(pam.data()),
                                         pam.size(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(m.size(), cv::Size(3, 2));
}

TEST(ImageInput, LimitsCanBeRaised) {
  const InputLimits saved = input_limits();
  InputLimits l;
  l.max_frame_side = 40000;
  l.max_frame_pixels = int64_t{1} << 31;
  set_input_limits(l);
  EXPECT_NO_THROW(check_frame_size(cv::Size(32768, 32768), "x"));
  set_input_limits(saved);
  EXPECT_THAT(error_of([] { check_frame_size(cv::Size(32768, 2), "x"); }), HasSubstr("--max-frame-side"));
}

}  // namespace
}  // namespace headtrack::io
