// The ellipse inscribed in a w x h window (thesis 5.2 (5): networks compare pixels only inside it), as
// row spans for the gather kernel.
#pragma once

#include <cstddef>
#include <vector>

#include "headtrack/kernels/kernels.hpp"

namespace headtrack::kernels {

// Pixel (x, y) is inside when its centre (x + 0.5, y + 0.5) lies within the ellipse of semi-axes w/2 and
// h/2 centred on the window. Rows with no pixel inside are omitted; spans are symmetric about the centre.
std::vector<Span> ellipse_spans(int w, int h);

// Sum of the span lengths: the length of the gathered vector.
size_t span_pixels(const std::vector<Span>& spans);

}  // namespace headtrack::kernels
