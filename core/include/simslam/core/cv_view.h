// simslam images seen as OpenCV matrices without a copy, for the modules
// that use OpenCV. Header-only: core itself does not link OpenCV.
#pragma once

#include <opencv2/core.hpp>

#include "simslam/core/image.h"

namespace simslam {

// A view that writes through to the image; valid while the image's pixels
// are not reallocated.
template <typename T>
cv::Mat CvView(Image<T>& image) {
  return cv::Mat(image.height, image.width, CV_MAKETYPE(cv::DataType<T>::depth, image.channels),
                 image.data.data());
}

// The same for a const image: OpenCV has no read-only matrix, so the caller
// must only read through it.
template <typename T>
cv::Mat CvView(const Image<T>& image) {
  return CvView(const_cast<Image<T>&>(image));
}

}  // namespace simslam
