// One camera's simulation loop (simulator.hpp): renderer + sensor model + capture plan → RawFrame
// and GroundTruth.
#include "tofpipe/sim/simulator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "format_text.hpp"
#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/sim/capture_plan.hpp"
#include "tofpipe/sim/scene_loader.hpp"

namespace tofpipe::sim {
namespace {

using msgs::Limits;

/// Ground truth of one rendered transient, in b_0 units, laid out as GroundTruth's prefix.
struct TruthPlanes {
  std::uint32_t return_count_max = 0;
  std::vector<float> range_m, velocity_mps, direct, indirect;
  std::vector<std::uint8_t> return_count;
  std::vector<float> returns_range_m, returns_weight;  ///< [r·pixels + p]
};

bool own_light(const Scene& scene, std::uint32_t camera, std::uint32_t light) {
  return light < scene.lights.size() &&
         scene.lights[light].device == static_cast<std::int32_t>(camera);
}

void compute_truth(const Scene& scene, std::uint32_t camera, const TransientImage& image,
                   double gain, TruthPlanes& out) {
  const std::size_t pixels = image.pixel_count();
  out.range_m.assign(pixels, 0.0F);
  out.velocity_mps.assign(pixels, 0.0F);
  out.direct.assign(pixels, 0.0F);
  out.indirect.assign(pixels, 0.0F);
  out.return_count.assign(pixels, 0);
  out.returns_range_m.assign(Limits::MAX_RETURNS * pixels, 0.0F);
  out.returns_weight.assign(Limits::MAX_RETURNS * pixels, 0.0F);
  out.return_count_max = 0;
  const auto g = static_cast<float>(gain);
  const bool from_cube = scene.transient_cube.has_value();
  const bool has_gt = image.first_range_m.size() == pixels;
  for (std::size_t p = 0; p < pixels; ++p) {
    if (has_gt) {
      out.range_m[p] = image.first_range_m[p];
      out.velocity_mps[p] = image.radial_velocity_mps[p];
    }
    if (from_cube && image.direct.size() == pixels) {
      out.direct[p] = image.direct[p] * g;
      out.indirect[p] = image.indirect[p] * g;
    }
    // The strongest MAX_RETURNS analytic returns of this camera's lights (kept sorted by weight,
    // descending), then ordered by path length.
    std::array<const PathReturn*, Limits::MAX_RETURNS> top{};
    std::uint32_t kept = 0;
    std::uint32_t count = 0;
    double direct = 0.0;
    double indirect = 0.0;
    const std::uint32_t begin = image.return_begin.empty() ? 0 : image.return_begin[p];
    const std::uint32_t end = image.return_begin.empty() ? 0 : image.return_begin[p + 1];
    for (std::uint32_t r = begin; r < end; ++r) {
      const PathReturn& ret = image.returns[r];
      if (!own_light(scene, camera, ret.light) || !(ret.weight > 0.0F)) continue;
      ++count;
      (ret.bounces == 0 ? direct : indirect) += ret.weight;
      std::uint32_t at = kept;
      while (at > 0 && top[at - 1]->weight < ret.weight) --at;
      if (at >= Limits::MAX_RETURNS) continue;
      for (std::uint32_t k = std::min<std::uint32_t>(kept, Limits::MAX_RETURNS - 1); k > at; --k) {
        top[k] = top[k - 1];
      }
      top[at] = &ret;
      kept = std::min<std::uint32_t>(kept + 1, Limits::MAX_RETURNS);
    }
    for (std::uint32_t k = 1; k < kept; ++k) {  // insertion sort by path length (≤ 4)
      for (std::uint32_t i = k; i > 0 && top[i]->path_length_m < top[i - 1]->path_length_m; --i) {
        std::swap(top[i], top[i - 1]);
      }
    }
    for (std::uint32_t k = 0; k < kept; ++k) {
      out.returns_range_m[k * pixels + p] = 0.5F * top[k]->path_length_m;
      out.returns_weight[k * pixels + p] = top[k]->weight * g;
    }
    out.return_count[p] = static_cast<std::uint8_t>(std::min<std::uint32_t>(count, 255));
    out.return_count_max = std::max(out.return_count_max, kept);
    if (!from_cube) {
      for (std::size_t c = 0; c < image.bin_lights.size(); ++c) {
        if (!own_light(scene, camera, image.bin_lights[c])) continue;
        const float* bins = image.bins.data() + (c * pixels + p) * image.bin_count;
        for (std::uint32_t b = 0; b < image.bin_count; ++b) indirect += bins[b];
      }
      out.direct[p] = static_cast<float>(direct * gain);
      out.indirect[p] = static_cast<float>(indirect * gain);
    }
  }
}

void copy_truth(const TruthPlanes& t, std::uint32_t width, std::uint32_t height,
                msgs::GroundTruth& truth) noexcept {
  const std::size_t pixels = std::size_t(width) * height;
  truth.width = width;
  truth.height = height;
  truth.return_count_max = t.return_count_max;
  std::memcpy(truth.range_m.data(), t.range_m.data(), pixels * sizeof(float));
  std::memcpy(truth.velocity_mps.data(), t.velocity_mps.data(), pixels * sizeof(float));
  std::memcpy(truth.direct.data(), t.direct.data(), pixels * sizeof(float));
  std::memcpy(truth.indirect.data(), t.indirect.data(), pixels * sizeof(float));
  std::memcpy(truth.return_count.data(), t.return_count.data(), pixels);
  // Planes of returns are prefix-packed with stride width·height (all MAX_RETURNS written, the
  // unused ones zero, so a reader never sees stale memory of a loaned chunk).
  std::memcpy(truth.returns_range_m.data(), t.returns_range_m.data(),
              Limits::MAX_RETURNS * pixels * sizeof(float));
  std::memcpy(truth.returns_weight.data(), t.returns_weight.data(),
              Limits::MAX_RETURNS * pixels * sizeof(float));
}

}  // namespace

struct Simulator::Impl {
  Scene scene;  // first: the renderer and sensor models are built from this copy
  SimulatorOptions options;
  Renderer renderer;
  std::vector<SensorModel> sensors;  // one per frame of the plan cycle (their own precompute)
  std::unique_ptr<msgs::CapturePlan> plan = std::make_unique<msgs::CapturePlan>();
  std::unique_ptr<msgs::CapturePlan> pending = std::make_unique<msgs::CapturePlan>();
  bool has_pending = false;
  int device = 0;
  std::vector<std::vector<QuadDrive>> drives;  // per cycle frame, frame start 0
  std::vector<QuadDrive> current;              // drives of the frame being exposed
  TransientImage transient;
  TruthPlanes truth;
  ExposureInfo exposure{};
  double gain = 0.0;
  bool rendered = false;         // transient holds the render at rendered_time_s
  double rendered_time_s = 0.0;  // [s]
  bool needs_precompute = true;  // a new plan or a new render since the last precompute
  std::uint32_t width = 0, height = 0;
  std::string frame_id;  // "<camera name>_optical"

  Impl(const Scene& s, SimulatorOptions o)
      : scene(s), options(o), renderer(validated(scene, o), o.camera) {
    const CameraSpec& cam = scene.cameras[options.camera];
    width = cam.width;
    height = cam.height;
    frame_id = cam.name + "_optical";
    make_default_plan(scene, *plan, 1);
    adopt_plan();
  }

  static const Scene& validated(const Scene& s, const SimulatorOptions& o) {
    validate_scene(s);  // SceneError naming the field and value (a scene built in code too)
    if (o.camera >= s.cameras.size()) {
      throw std::invalid_argument(
          detail::format_text("simulator: camera {} does not exist (the scene '{}' has {} cameras)",
                              o.camera, s.name, s.cameras.size()));
    }
    const CameraSpec& c = s.cameras[o.camera];
    if (c.width == 0 || c.height == 0 || c.width > Limits::MAX_WIDTH ||
        c.height > Limits::MAX_HEIGHT) {
      throw std::invalid_argument(
          detail::format_text("simulator: camera '{}' is {}x{}; RawFrame holds 1x1 to {}x{}",
                              c.name, c.width, c.height, Limits::MAX_WIDTH, Limits::MAX_HEIGHT));
    }
    return s;
  }

  /// Builds the drives and sensor models of *plan (its precompute waits for the next frame).
  void adopt_plan() {
    const std::uint32_t cycle = std::max<std::uint32_t>(plan->frames_per_cycle, 1);
    drives.assign(cycle, {});
    std::size_t most = 0;
    for (std::uint32_t f = 0; f < cycle; ++f) {
      quad_drives(scene, *plan, options.camera, f, 0.0, drives[f]);
      most = std::max(most, drives[f].size());
    }
    current.resize(most);
    while (sensors.size() < cycle) sensors.emplace_back(scene, options.camera);
    sensors.erase(sensors.begin() + cycle, sensors.end());
    needs_precompute = true;
  }

  void apply_pending() {
    if (!has_pending) return;
    std::swap(plan, pending);
    has_pending = false;
    adopt_plan();
  }

  void render_at(double time_s, const ProgressCallback& progress) {
    renderer.render(time_s, transient, progress);
    rendered = true;
    rendered_time_s = time_s;
    needs_precompute = true;
  }

  void precompute_all() {
    gain = sensors[0].zeroth_moment_gain(drives[0]);
    for (std::size_t f = 0; f < sensors.size(); ++f) sensors[f].precompute(transient, drives[f]);
    compute_truth(scene, options.camera, transient, gain, truth);
    needs_precompute = false;
  }

  double scene_time(std::uint64_t index) const noexcept {
    const double t = static_cast<double>(index) * plan->frame_period_s;
    if (options.loop && scene.duration_s > 0.0) return std::fmod(t, scene.duration_s);
    return t;
  }
};

Simulator::Simulator(const Scene& scene, SimulatorOptions options)
    : impl_(std::make_unique<Impl>(scene, options)) {}
Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

std::string Simulator::set_plan(const msgs::CapturePlan& plan) {
  std::string why = check_plan(impl_->scene, plan);
  if (!why.empty()) return why;
  *impl_->pending = plan;
  impl_->has_pending = true;
  return {};
}

const msgs::CapturePlan& Simulator::plan() const noexcept {
  return impl_->has_pending ? *impl_->pending : *impl_->plan;
}

void Simulator::prepare(const ProgressCallback& progress) {
  Impl& s = *impl_;
  s.apply_pending();
  // Static: the one render of the whole run. Moving: frame 0's, so the buffers are sized.
  s.render_at(s.scene.is_static() ? 0.0 : s.scene_time(0), progress);
  s.precompute_all();
}

void Simulator::prepare_from(const Simulator& prepared) {
  Impl& s = *impl_;
  const Impl& o = *prepared.impl_;
  if (!o.rendered || o.options.camera != s.options.camera || o.scene.name != s.scene.name ||
      o.width != s.width || o.height != s.height) {
    throw std::invalid_argument(detail::format_text(
        "Simulator::prepare_from: the source is {} scene '{}' camera {}; this is scene '{}' "
        "camera {}",
        o.rendered ? "prepared" : "an unprepared", o.scene.name, o.options.camera, s.scene.name,
        s.options.camera));
  }
  s.apply_pending();
  s.transient = o.transient;
  s.rendered = true;
  s.rendered_time_s = o.rendered_time_s;
  s.precompute_all();
}

void Simulator::frame(std::uint64_t index, msgs::RawFrame& raw, msgs::GroundTruth& truth,
                      std::uint64_t capture_stamp_ns) {
  Impl& s = *impl_;
  s.apply_pending();  // a new plan from the topic: new drives, re-precompute below
  if (!s.scene.is_static()) {
    const double t = s.scene_time(index);
    if (!s.rendered || s.rendered_time_s != t) s.render_at(t, {});
  } else if (!s.rendered) {
    s.render_at(0.0, {});
  }
  if (s.needs_precompute) s.precompute_all();
  const auto cycle = static_cast<std::uint32_t>(s.drives.size());
  const std::uint32_t cycle_frame = static_cast<std::uint32_t>(index % cycle);
  const std::vector<QuadDrive>& base = s.drives[cycle_frame];
  const auto count = static_cast<std::uint32_t>(base.size());
  const double frame_start_s = static_cast<double>(index) * s.plan->frame_period_s;
  for (std::uint32_t q = 0; q < count; ++q) {
    s.current[q] = base[q];
    s.current[q].start_s = base[q].start_s + frame_start_s;
  }
  const std::size_t pixels = std::size_t(s.width) * s.height;
  const std::span<const QuadDrive> quads(s.current.data(), count);
  s.sensors[cycle_frame].expose(
      index, quads, std::span<std::uint16_t>(raw.quad_images.data(), count * pixels), &s.exposure);

  const CameraSpec& cam = s.scene.cameras[s.options.camera];
  auto fill_header = [&](msgs::Header& h) {
    h.stamp_capture_ns = capture_stamp_ns;
    h.stamp_publish_ns = 0;
    h.sequence = index;
    h.sensor_id = cam.sensor_id;
    h.capture_plan_id = s.plan->plan_id;
    msgs::set_string(h.frame_id, s.frame_id);  // REP-103 optical frame (truncated at 63)
  };
  fill_header(raw.header);
  raw.width = s.width;
  raw.height = s.height;
  raw.quad_count = count;
  raw.saturation_level = s.sensors[cycle_frame].saturation_level();
  for (std::uint32_t q = count; q < Limits::MAX_QUADS; ++q) raw.quads[q] = msgs::QuadSettings{};
  for (std::uint32_t q = 0; q < count; ++q) raw.quads[q] = base[q].sensor;
  fill_header(truth.header);
  copy_truth(s.truth, s.width, s.height, truth);
  stamp(raw, truth, capture_stamp_ns);
}

void Simulator::stamp(msgs::RawFrame& raw, msgs::GroundTruth& truth,
                      std::uint64_t capture_stamp_ns) const noexcept {
  raw.header.stamp_capture_ns = capture_stamp_ns;
  truth.header.stamp_capture_ns = capture_stamp_ns;
  const std::uint32_t count = std::min<std::uint32_t>(raw.quad_count, Limits::MAX_QUADS);
  const double first_half_exposure_ns = count > 0 ? 0.5e9 * raw.quads[0].exposure_s : 0.0;
  const double slot_ns = impl_->plan->slot_duration_s * 1e9;
  for (std::uint32_t q = 0; q < count; ++q) {
    // stamp_capture_ns is mid-exposure of the first quad (msgs/Header.msg); 0 stays "no stamp".
    raw.quads[q].stamp_exposure_start_ns =
        capture_stamp_ns == 0 ? 0
                              : static_cast<std::uint64_t>(static_cast<double>(capture_stamp_ns) -
                                                           first_half_exposure_ns +
                                                           raw.quads[q].exposure_slot * slot_ns);
  }
}

double Simulator::frame_period_s() const noexcept {
  return impl_->plan->frame_period_s;
}
const Scene& Simulator::scene() const noexcept {
  return impl_->scene;
}
std::uint32_t Simulator::camera() const noexcept {
  return impl_->options.camera;
}
const CameraSpec& Simulator::camera_spec() const noexcept {
  return impl_->scene.cameras[impl_->options.camera];
}
double Simulator::scene_time_s(std::uint64_t index) const noexcept {
  return impl_->scene_time(index);
}
std::uint32_t Simulator::quad_count(std::uint64_t index) const noexcept {
  const auto& d = impl_->drives;
  return d.empty() ? 0 : static_cast<std::uint32_t>(d[index % d.size()].size());
}
const TransientImage& Simulator::transient() const noexcept {
  return impl_->transient;
}
const ExposureInfo& Simulator::last_exposure() const noexcept {
  return impl_->exposure;
}
const RenderStatistics& Simulator::render_statistics() const noexcept {
  return impl_->renderer.statistics();
}
double Simulator::zeroth_moment_gain() const noexcept {
  return impl_->gain;
}

}  // namespace tofpipe::sim
