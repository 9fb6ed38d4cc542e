#include "io/image_input.hpp"

#include <fmt/format.h>

#include <cctype>
#include <cstdint>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "io/frame_source.hpp"
#include "io/limits.hpp"
#include "io/text_input.hpp"

namespace headtrack::io {

namespace {

struct Bytes {
  const unsigned char* p;
  std::size_t n;
  bool has(std::size_t offset, std::size_t count) const { return offset <= n && count <= n - offset; }
  uint32_t be16(std::size_t o) const { return (uint32_t{p[o]} << 8) | p[o + 1]; }
  uint32_t be32(std::size_t o) const { return (be16(o) << 16) | be16(o + 2); }
  uint32_t le16(std::size_t o) const { return (uint32_t{p[o + 1]} << 8) | p[o]; }
  uint32_t le32(std::size_t o) const { return (le16(o + 2) << 16) | le16(o); }
  bool starts(const char* magic, std::size_t len) const {
    return n >= len && std::memcmp(p, magic, len) == 0;
  }
};

ProbeResult ok(const char* format, int64_t w, int64_t h) {
  ProbeResult r;
  if (w <= 0 || h <= 0 || w > (int64_t{1} << 30) || h > (int64_t{1} << 30)) {
    r.error = fmt::format("{} header gives a size of {}x{}", format, w, h);
    return r;
  }
  r.header = ImageHeader{format, cv::Size(static_cast<int>(w), static_cast<int>(h))};
  return r;
}

ProbeResult bad(std::string why) {
  ProbeResult r;
  r.error = std::move(why);
  return r;
}

ProbeResult probe_png(const Bytes& b) {
  // Signature, then the IHDR chunk first: length 13, "IHDR", width, height (big-endian).
  if (!b.has(8, 16) || b.be32(8) != 13 || std::memcmp(b.p + 12, "IHDR", 4) != 0)
    return bad("PNG without its IHDR header (truncated or corrupt)");
  return ok("PNG", b.be32(16), b.be32(20));
}

ProbeResult probe_jpeg(const Bytes& b) {
  std::size_t o = 2;
  while (b.has(o, 4)) {
    if (b.p[o] != 0xFF) return bad("JPEG with a corrupt marker before its frame header");
    const unsigned char m = b.p[o + 1];
    if (m == 0xFF) {  // fill byte
      ++o;
      continue;
    }
    if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {  // markers without a length
      o += 2;
      continue;
    }
    if (m == 0xD9 || m == 0xDA) break;  // end of image, start of scan: no frame header came first
    const uint32_t len = b.be16(o + 2);
    if (len < 2) return bad("JPEG with a corrupt segment length");
    const bool sof = (m >= 0xC0 && m <= 0xCF) && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (!b.has(o + 4, 5)) break;
      const uint32_t h = b.be16(o + 5), w = b.be16(o + 7);
      if (h == 0) return bad("JPEG whose height is given later (DNL marker), not read here");
      return ok("JPEG", w, h);
    }
    o += 2 + len;
  }
  return bad("JPEG without a frame header (truncated or corrupt)");
}

ProbeResult probe_bmp(const Bytes& b) {
  if (!b.has(14, 4)) return bad("BMP without its header (truncated)");
  const uint32_t dib = b.le32(14);
  if (dib == 12) {
    if (!b.has(18, 4)) return bad("BMP without its header (truncated)");
    return ok("BMP", b.le16(18), b.le16(20));
  }
  if (dib < 40 || !b.has(18, 8)) return bad("BMP with an unknown header");
  const auto w = static_cast<int32_t>(b.le32(18));
  const auto h = static_cast<int32_t>(b.le32(22));
  return ok("BMP", w, h == INT32_MIN ? 0 : (h < 0 ? -int64_t{h} : h));
}

// "P5 320 240 255": whitespace-separated tokens, '#' comments to the end of the line.
ProbeResult probe_pnm(const Bytes& b) {
  const unsigned char kind = b.p[1];
  // OpenCV's PNM and PAM decoders take "P1".."P7" only with white space after it; anything else goes to
  // whichever decoder claims it next.
  if (b.n < 3 || !std::isspace(b.p[2])) return bad("PNM whose 'P' and digit are not followed by white space");
  std::size_t o = 2;
  auto token = [&](std::string& out) {
    out.clear();
    while (o < b.n) {
      if (b.p[o] == '#') {
        while (o < b.n && b.p[o] != '\n' && b.p[o] != '\r') ++o;
      } else if (std::isspace(b.p[o])) {
        ++o;
      } else {
        break;
      }
    }
    while (o < b.n && !std::isspace(b.p[o]) && b.p[o] != '#' && out.size() < 32)
      out += static_cast<char>(b.p[o++]);
    return !out.empty();
  };
  auto number = [](const std::string& s) -> int64_t {
    if (s.empty() || s.size() > 10) return -1;
    int64_t v = 0;
    for (char c : s) {
      if (!std::isdigit(static_cast<unsigned char>(c))) return -1;
      v = v * 10 + (c - '0');
    }
    return v;
  };
  std::string t;
  if (kind == '7') {  // PAM: "WIDTH w", "HEIGHT h" lines up to ENDHDR
    int64_t w = -1, h = -1;
    for (int i = 0; i < 64 && token(t); ++i) {
      if (t == "ENDHDR") break;
      std::string v;
      if (t == "WIDTH" && token(v)) w = number(v);
      if (t == "HEIGHT" && token(v)) h = number(v);
    }
    if (w < 0 || h < 0) return bad("PAM without WIDTH and HEIGHT");
    return ok("PNM", w, h);
  }
  std::string ws, hs;
  if (!token(ws) || !token(hs)) return bad("PNM without its width and height (truncated)");
  const int64_t w = number(ws), h = number(hs);
  if (w < 0 || h < 0) return bad("PNM whose width or height is not a number");
  ProbeResult r = ok("PNM", w, h);
  std::string ms;
  if (r.header && (kind == '5' || kind == '6')) {
    // One whitespace byte after the maximum value, then the pixels: 1 or 2 bytes a sample.
    if (!token(ms)) return bad("PNM without its maximum value (truncated)");
    const int64_t maxval = number(ms);
    if (maxval < 1 || maxval > 65535) return bad("PNM whose maximum value is not 1 to 65535");
    const auto samples = static_cast<uint64_t>(w) * static_cast<uint64_t>(h) * (kind == '6' ? 3 : 1);
    r.header->min_bytes = static_cast<std::size_t>(o + 1 + samples * (maxval > 255 ? 2 : 1));
  }
  return r;
}

ProbeResult probe_tiff(const Bytes& b) {
  const bool le = b.p[0] == 'I';
  auto u16 = [&](std::size_t o) { return le ? b.le16(o) : b.be16(o); };
  auto u32 = [&](std::size_t o) { return le ? b.le32(o) : b.be32(o); };
  if (!b.has(4, 4)) return bad("TIFF without its header (truncated)");
  const uint32_t ifd = u32(4);
  if (!b.has(ifd, 2)) return bad("TIFF whose first directory is outside the file");
  const uint32_t entries = u16(ifd);
  int64_t w = -1, h = -1;
  for (uint32_t i = 0; i < entries; ++i) {
    const std::size_t e = ifd + 2 + 12 * static_cast<std::size_t>(i);
    if (!b.has(e, 12)) return bad("TIFF directory runs past the end of the file");
    const uint32_t tag = u16(e), type = u16(e + 2);
    if (tag != 256 && tag != 257) continue;
    const int64_t v = type == 3 ? u16(e + 8) : type == 4 ? u32(e + 8) : -1;
    if (v < 0) return bad("TIFF image width or length of an unknown type");
    (tag == 256 ? w : h) = v;
  }
  if (w < 0 || h < 0) return bad("TIFF without an image width and length");
  return ok("TIFF", w, h);
}

ProbeResult probe_webp(const Bytes& b) {
  if (!b.has(12, 8)) return bad("WebP without a chunk (truncated)");
  const unsigned char* c = b.p + 12;
  if (std::memcmp(c, "VP8X", 4) == 0 && b.has(24, 6)) {
    const uint32_t w = 1 + (b.p[24] | (b.p[25] << 8) | (uint32_t{b.p[26]} << 16));
    const uint32_t h = 1 + (b.p[27] | (b.p[28] << 8) | (uint32_t{b.p[29]} << 16));
    return ok("WebP", w, h);
  }
  if (std::memcmp(c, "VP8L", 4) == 0 && b.has(21, 5) && b.p[20] == 0x2F) {
    const uint32_t bits = b.le32(21);
    return ok("WebP", 1 + (bits & 0x3FFF), 1 + ((bits >> 14) & 0x3FFF));
  }
  if (std::memcmp(c, "VP8 ", 4) == 0 && b.has(20, 10) && b.p[23] == 0x9D && b.p[24] == 0x01 &&
      b.p[25] == 0x2A) {
    return ok("WebP", b.le16(26) & 0x3FFF, b.le16(28) & 0x3FFF);
  }
  return bad("WebP with an unknown or truncated first chunk");
}

}  // namespace

ProbeResult probe_image(const unsigned char* data, std::size_t size) {
  const Bytes b{data, size};
  if (size == 0) return bad("empty file, not an image");
  // OpenCV hands a file with "DICM" at byte 128 to GDCM, whose reader aborts the process on malformed
  // input (an assertion; found by tests/fuzz/fuzz_frame_image with a PAM header in front): headtrack
  // reads no DICOM, so it is refused whatever its first bytes say.
  if (b.has(128, 4) && std::memcmp(b.p + 128, "DICM", 4) == 0)
    return bad("a DICOM file ('DICM' at byte 128), not a format headtrack reads");
  if (b.starts("\x89PNG\r\n\x1a\n", 8)) return probe_png(b);
  if (b.starts("\xFF\xD8", 2)) return probe_jpeg(b);
  if (b.starts("BM", 2)) return probe_bmp(b);
  if (size >= 2 && b.p[0] == 'P' && b.p[1] >= '1' && b.p[1] <= '7') return probe_pnm(b);
  if (b.starts("II*\0", 4) || b.starts("MM\0*", 4)) return probe_tiff(b);
  if (b.starts("RIFF", 4) && b.has(8, 4) && std::memcmp(b.p + 8, "WEBP", 4) == 0) return probe_webp(b);
  return bad("not an image of a format headtrack reads (PNG, JPEG, BMP, PNM, TIFF, WebP)");
}

cv::Mat decode_image_checked(const std::filesystem::path& file, const unsigned char* data, std::size_t size,
                             int flags) {
  const ProbeResult probe = probe_image(data, size);
  if (!probe.header)
    throw InputError(fmt::format("{}: cannot decode the image: {}", file.string(), probe.error));
  check_frame_size(probe.header->size, fmt::format("{} ({} image)", file.string(), probe.header->format));
  if (size < probe.header->min_bytes) {
    throw InputError(
        fmt::format("{}: cannot decode the image: a truncated {} file ({} bytes; its {}x{} header "
                    "needs {})",
                    file.string(), probe.header->format, size, probe.header->size.width,
                    probe.header->size.height, probe.header->min_bytes));
  }
  const cv::Mat raw(1, static_cast<int>(size), CV_8UC1, const_cast<unsigned char*>(data));
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(raw, flags);
  } catch (const cv::Exception& e) {
    throw InputError(fmt::format("{}: cannot decode the image: the {} decoder failed: {}", file.string(),
                                 probe.header->format, e.err));
  }
  if (decoded.empty())
    throw InputError(fmt::format("{}: cannot decode the image: a corrupt or truncated {} file", file.string(),
                                 probe.header->format));
  // The decoder must not have read another size than its header says (a second, larger image, say).
  const cv::Size h = probe.header->size;
  if (decoded.size() != h && decoded.size() != cv::Size(h.height, h.width))  // JPEG orientation
    throw InputError(fmt::format("{}: decoded to {}x{}, its header says {}x{}", file.string(), decoded.cols,
                                 decoded.rows, probe.header->size.width, probe.header->size.height));
  return decoded;
}

cv::Mat read_image(const std::filesystem::path& file, int flags, const std::string& what) {
  std::vector<unsigned char> bytes;
  read_input_bytes(file, kMaxImageFileBytes, what, bytes);
  if (bytes.size() > static_cast<std::size_t>(INT32_MAX))
    throw InputError(fmt::format("{}: too large an image file", file.string()));
  return decode_image_checked(file, bytes.data(), bytes.size(), flags);
}

}  // namespace headtrack::io
