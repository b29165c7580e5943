#include "tofpipe/outputs/truth_ring.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "tofpipe/msgs/limits.hpp"

namespace tofpipe::outputs {

TruthRing::TruthRing(std::size_t capacity, float multipath_ratio)
    : multipath_ratio_(multipath_ratio) {
  if (capacity == 0 || capacity > 256) {
    throw std::invalid_argument("TruthRing: capacity must be in [1, 256] (got " +
                                std::to_string(capacity) + ")");
  }
  if (!(std::isfinite(multipath_ratio) && multipath_ratio >= 0.0F)) {
    throw std::invalid_argument("TruthRing: multipath ratio must be finite and >= 0");
  }
  slots_.resize(capacity);
  for (auto& slot : slots_) {
    slot.range_m.resize(msgs::Limits::MAX_PIXELS);
    slot.known.resize(msgs::Limits::MAX_PIXELS);
    slot.multipath.resize(msgs::Limits::MAX_PIXELS);
  }
}

bool TruthRing::store(const msgs::GroundTruth& truth) noexcept {
  if (truth.width == 0 || truth.height == 0 || truth.width > msgs::Limits::MAX_WIDTH ||
      truth.height > msgs::Limits::MAX_HEIGHT || truth.header.stamp_capture_ns == 0) {
    return false;
  }
  TruthFrame& slot = slots_[next_];
  next_ = (next_ + 1) % slots_.size();
  slot.stamp_capture_ns = truth.header.stamp_capture_ns;
  slot.width = truth.width;
  slot.height = truth.height;
  const std::size_t n = static_cast<std::size_t>(truth.width) * truth.height;
  for (std::size_t i = 0; i < n; ++i) {
    const float r = truth.range_m[i];
    const bool known = truth.return_count[i] > 0 && std::isfinite(r) && r > 0.0F;
    slot.range_m[i] = known ? r : 0.0F;
    slot.known[i] = known ? 1 : 0;
    const float direct = truth.direct[i];
    const float indirect = truth.indirect[i];
    // indirect / direct > ratio, written without the division (direct > 0 required).
    slot.multipath[i] = (known && std::isfinite(direct) && std::isfinite(indirect) &&
                         direct > 0.0F && indirect > multipath_ratio_ * direct)
                            ? 1
                            : 0;
  }
  return true;
}

const TruthFrame* TruthRing::find(std::uint64_t stamp_capture_ns) const noexcept {
  if (stamp_capture_ns == 0) return nullptr;
  for (const auto& slot : slots_) {
    if (slot.stamp_capture_ns == stamp_capture_ns) return &slot;
  }
  return nullptr;
}

}  // namespace tofpipe::outputs
