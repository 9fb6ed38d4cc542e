#include "capture/aravis/buffer_lending.hpp"

#include <cstring>

namespace headtrack::capture {

namespace {

class BufferLender final : public cv::MatAllocator {
 public:
  // A Mat that later needs new memory (create() with another size) gets OpenCV's own.
  cv::UMatData* allocate(int dims, const int* sizes, int type, void* data, size_t* step, cv::AccessFlag flags,
                         cv::UMatUsageFlags usage) const override {
    return cv::Mat::getDefaultAllocator()->allocate(dims, sizes, type, data, step, flags, usage);
  }
  bool allocate(cv::UMatData* u, cv::AccessFlag access, cv::UMatUsageFlags usage) const override {
    return cv::Mat::getDefaultAllocator()->allocate(u, access, usage);
  }
  void deallocate(cv::UMatData* u) const override {
    if (u == nullptr) return;
    auto* buffer = static_cast<ArvBuffer*>(u->handle);
    auto* lending = static_cast<std::shared_ptr<Lending>*>(u->userdata);
    {
      std::lock_guard<std::mutex> lock((*lending)->mutex);
      if ((*lending)->stream != nullptr)
        arv_stream_push_buffer((*lending)->stream, buffer);
      else
        g_object_unref(buffer);
    }
    delete lending;
    delete u;
  }

  // OpenCV keeps allocators as non-const pointers; this one has no state.
  static BufferLender& instance() {
    static BufferLender lender;
    return lender;
  }
};

}  // namespace

cv::Mat lend(ArvBuffer* buffer, const uint8_t* data, cv::Size size, const std::shared_ptr<Lending>& lending) {
  cv::Mat m(size, CV_8UC1, const_cast<uint8_t*>(data), static_cast<size_t>(size.width));
  auto* u = new cv::UMatData(&BufferLender::instance());
  u->data = u->origdata = m.data;
  u->size = static_cast<size_t>(size.width) * static_cast<size_t>(size.height);
  u->flags = cv::UMatData::USER_ALLOCATED;
  u->handle = buffer;
  u->userdata = new std::shared_ptr<Lending>(lending);
  u->refcount = 1;
  m.u = u;
  m.allocator = &BufferLender::instance();
  return m;
}

BufferImage image_of(ArvBuffer* buffer) {
  BufferImage im;
  arv_buffer_get_image_region(buffer, &im.x, &im.y, &im.w, &im.h);
  gint y_padding = 0;
  arv_buffer_get_image_padding(buffer, &im.x_padding, &y_padding);
  im.data = static_cast<const uint8_t*>(arv_buffer_get_image_data(buffer, &im.size));
  im.stride = static_cast<size_t>(im.w) + static_cast<size_t>(std::max(0, im.x_padding));
  return im;
}

bool copy_region(const BufferImage& im, cv::Mat& out, cv::Size full, int half, cv::Rect& region) {
  const gint x = im.x, y = im.y, w = im.w, h = im.h;
  const uint8_t* data = im.data;
  const size_t stride = im.stride;
  if (!im.complete()) return false;
  size_t src_x = 0;
  if (half >= 0) {
    if (x != 0 || y != 0 || w != 2 * full.width || h != full.height) return false;
    region = cv::Rect(0, 0, full.width, full.height);
    src_x = static_cast<size_t>(half) * static_cast<size_t>(full.width);
  } else {
    region = cv::Rect(x, y, w, h);
    if ((region & cv::Rect({0, 0}, full)) != region) return false;
  }
  if (out.type() != CV_8UC1 || out.size() != full) out.create(full, CV_8UC1);
  if (region.size() != full) out.setTo(0);
  for (int row = 0; row < region.height; ++row)
    std::memcpy(out.ptr<uint8_t>(region.y + row) + region.x, data + stride * static_cast<size_t>(row) + src_x,
                static_cast<size_t>(region.width));
  return true;
}

}  // namespace headtrack::capture
