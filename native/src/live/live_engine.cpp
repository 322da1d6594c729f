#include "live/live_engine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/error.hpp"
#include "geometry/pose.hpp"
#include "live/joint_covariance.hpp"
#include "live/reference_pull_calibration.hpp"

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace semtwin::live {
namespace {

// Hand knobs: a 0.5 mm/s (2 deg/s) turn starts and stops within a few tenths of a second.
constexpr double kPrismaticDensity = 4.0;   // mm^2 / s^3
constexpr double kRevoluteDensity = 64.0;   // deg^2 / s^3
// Lost this many frames in a row, the live engine renders a reference at the last good pose.
constexpr int kLostFramesBeforeReference = 10;
// Without a pose covariance a frame is taken as this uncertain (mm or degrees).
constexpr double kFallbackSigma = 0.2;

geometry::Pose pose_of(const Eigen::Isometry3d& t) { return {t.linear(), t.translation()}; }

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(p * v.size())) - (p > 0 ? 1 : 0));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

MotionFilterOptions filter_options(const KinematicTree& tree, const std::vector<int>& solved, const LiveOptions& o) {
  MotionFilterOptions f;
  f.rest_density_fraction = o.rest_density_fraction;
  if (o.acceleration_density.size() > 0) {
    if (o.acceleration_density.size() != static_cast<Eigen::Index>(solved.size()))
      throw InvalidInput("LiveEngine: " + std::to_string(o.acceleration_density.size()) +
                         " acceleration densities for " + std::to_string(solved.size()) + " mapped joints");
    f.acceleration_density = o.acceleration_density;
  } else {
    f.acceleration_density.resize(static_cast<Eigen::Index>(solved.size()));
    for (std::size_t k = 0; k < solved.size(); ++k)
      f.acceleration_density[static_cast<Eigen::Index>(k)] =
          tree.joint(solved[k]).type == JointType::Revolute ? kRevoluteDensity : kPrismaticDensity;
  }
  return f;
}

geometry::Camera camera_of(const Setup& setup) {
  const auto& d = setup.camera.distortion;
  return geometry::Camera::from_matrix(setup.camera.K(), geometry::Distortion{d[0], d[1], d[2], d[3], d[4]});
}

}  // namespace

LiveEngine::LiveEngine(const Setup& setup, const Configuration& start, const LiveOptions& options)
    : setup_(setup),
      tree_(setup_),
      options_(options),
      // In line (batch), a reference holds up every frame after it: it takes every core. Live, it
      // takes every core too, at the reference thread's low priority (its workers inherit it):
      // the mapper and the operator's window still come first, and a reference sooner is a
      // reference nearer the stage.
      renderer_(setup_, [&] {
        render::IrRenderOptions o = options.renderer;
        if (o.threads == 1) o.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
        return o;
      }()),
      marker_(mapping::MarkerModel::from_setup(setup_)),
      camera_(camera_of(setup_)),
      filter_(MotionFilterOptions{Eigen::VectorXd::Ones(1)}) {
  // Each option named with the value given: the caller sees which one to correct.
  auto require = [](bool ok, const char* option, double value, const char* rule) {
    if (!ok) throw InvalidInput(std::string("LiveEngine: ") + option + " = " + std::to_string(value) + ": must be " + rule);
  };
  require(options.reference_drift_mm > 0, "reference_drift_mm", options.reference_drift_mm, "positive");
  require(options.reference_drift_deg > 0, "reference_drift_deg", options.reference_drift_deg, "positive");
  require(std::isfinite(options.replay_rate_hz), "replay_rate_hz", options.replay_rate_hz,
          "a finite number (below 0: the recording's own rate)");
  require(options.covariance_scale > 0, "covariance_scale", options.covariance_scale, "positive");
  require(options.pose_floor_deg >= 0, "pose_floor_deg", options.pose_floor_deg, "0 or more");
  require(options.pose_floor_mm >= 0, "pose_floor_mm", options.pose_floor_mm, "0 or more");
  require(options.keep_results > 0, "keep_results", static_cast<double>(options.keep_results), "at least 1");
  require(!options.reference_pull || (options.pull_delta_deg > 0 && options.pull_delta_deg <= 10), "pull_delta_deg",
          options.pull_delta_deg, "within (0, 10]");
  reference_q_ = shown_ = tree_.validated(start);
  solved_ = tree_.joints_moving("marker");
  for (const std::string& j : solved_) solved_index_.push_back(tree_.joint_index(j));
  filter_ = MotionFilter(filter_options(tree_, solved_index_, options_));
  double ms = 0;
  mapping::ReferenceMap map = build_reference(reference_q_, ms);
  if (options_.reference_pull && !options_.lossless) {
    pull_ = measure_pull(map.image);
    stats_.reference_pull = pull_.matrix();
    if (!pull_.known())
      stats_.last_message = "the reference pull could not be measured: frames are mapped without its correction";
  }
  mapper_ = std::make_unique<mapping::FrameMapper>(setup_, std::move(map), reference_q_, options_.mapper);
  stats_.references = 1;
  stats_.reference_ms = ms;
  t0_ = std::chrono::steady_clock::now();
}

LiveEngine::~LiveEngine() { stop(); }

double LiveEngine::now_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

mapping::ReferenceMap LiveEngine::build_reference(const Configuration& q, double& ms) const {
  return build_reference(renderer_, q, ms);
}

mapping::ReferenceMap LiveEngine::build_reference(const render::IrRenderer& renderer, const Configuration& q,
                                                  double& ms) const {
  const auto begin = std::chrono::steady_clock::now();
  const render::IrRender view = renderer.render_marker_box(q);
  const Eigen::Isometry3d camera_from_marker = tree_.chamber_from_camera(q).inverse() * tree_.chamber_from_frame("marker", q);
  mapping::ReferenceMapOptions o;
  o.surf.hessian_threshold = options_.reference_hessian_threshold;
  mapping::ReferenceMap map = mapping::build_reference_map(view.image, view.marker_mask, marker_, camera_,
                                                           pose_of(camera_from_marker), o);
  ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - begin).count();
  return map;
}

void LiveEngine::launch() {
  if (running_) throw InvalidInput("LiveEngine: already running; stop() it first");
  if (mapper_thread_.joinable()) throw InvalidInput("LiveEngine: an engine runs once; make a new one to follow again");
  t0_ = std::chrono::steady_clock::now();
  stopping_ = false;
  running_ = true;
  stats_.running = true;
  mapper_thread_ = std::thread(&LiveEngine::mapper_loop, this);
  if (!options_.lossless) reference_thread_ = std::thread(&LiveEngine::reference_loop, this);
}

void LiveEngine::start(const std::string& source_spec) {
  std::unique_ptr<FrameSource> source = open_frame_source(source_spec);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    capturing_ = true;
    has_source_ = true;
  }
  launch();
  capture_thread_ = std::thread(&LiveEngine::capture_loop, this, std::move(source));
}

void LiveEngine::start() { launch(); }

void LiveEngine::push(GrayImage frame, const std::string& name, int index, double time_s) {
  if (!running_) throw InvalidInput("LiveEngine: push() needs a started engine");
  Pending p;
  p.image = std::move(frame);
  p.name = name;
  p.index = index;
  p.arrival_s = now_s();
  p.time_s = time_s >= 0 ? time_s : p.arrival_s;
  enqueue(std::move(p));
}

void LiveEngine::enqueue(Pending p) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (options_.lossless) {
    frame_taken_.wait(lock, [&] { return !pending_ || stopping_; });
    // A batch's frame arrives when the mapper can take it: its latency is its mapping's.
    const double waited_until = now_s();
    if (p.time_s == p.arrival_s) p.time_s = waited_until;
    p.arrival_s = waited_until;
  }
  if (stopping_) return;
  if (pending_) ++stats_.dropped;
  if (p.index < 0) p.index = static_cast<int>(stats_.received);
  ++stats_.received;
  pending_ = std::move(p);
  frame_ready_.notify_one();
}

void LiveEngine::capture_loop(std::unique_ptr<FrameSource> source) {
  double rate = options_.replay_rate_hz;
  if (rate < 0) rate = source->native_rate_hz() > 0 ? source->native_rate_hz() : setup_.camera.frame_rate_hz;
  const bool paced = source->is_recording() && rate > 0;
  // Unpaced recordings keep their own clock for the motion filter: a frame per camera period.
  const double period = 1.0 / (source->native_rate_hz() > 0 ? source->native_rate_hz()
                                                            : std::max(1.0, setup_.camera.frame_rate_hz));
  const auto begin = std::chrono::steady_clock::now();
  int n = 0;
  while (!stopping_) {
    if (paced) {
      // The frame's time on the recording's clock: sleep until then, waking for stop().
      const auto due = begin + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(n / rate));
      while (!stopping_ && std::chrono::steady_clock::now() < due)
        std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(due - std::chrono::steady_clock::now(),
                                                                                  std::chrono::milliseconds(5)));
    }
    if (stopping_) break;
    std::optional<CapturedFrame> f = source->next();
    if (!f) break;
    ++n;
    Pending p;
    p.image = std::move(f->image);
    p.error = f->error;
    p.name = f->name;
    p.index = f->index;
    p.arrival_s = now_s();
    p.time_s = source->is_recording() && !paced ? f->index * period : p.arrival_s;
    enqueue(std::move(p));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  capturing_ = false;
  stats_.source_ended = true;
  stats_.source_error = source->end_reason();
  frame_ready_.notify_all();
  done_.notify_all();
}

bool LiveEngine::needs_reference(const Configuration& q, double drift_mm, double drift_deg) const {
  const Eigen::Isometry3d a = tree_.chamber_from_frame("marker", reference_q_), b = tree_.chamber_from_frame("marker", q);
  return (a.translation() - b.translation()).norm() > drift_mm ||
         geometry::rotation_angle_deg(a.linear(), b.linear()) > drift_deg;
}

void LiveEngine::mapper_loop() {
  for (;;) {
    Pending p;
    if (!take_frame(p)) break;
    LiveResult r;
    r.frame_index = p.index;
    r.name = p.name;
    r.arrival_s = p.arrival_s;
    r.time_s = p.time_s;
    mapping::FrameResult& f = r.frame;
    f = map_frame(p);
    if (f.status == mapping::FrameStatus::lost) {
      f.joints = f.measured_joints = mapper_->configuration();
      ask_reference_when_lost();
    } else {
      lost_in_a_row_ = 0;
      if (registering_) collect_registration(f);
    }
    const Eigen::Index n = static_cast<Eigen::Index>(solved_index_.size());
    r.sigma = r.raw_sigma = Eigen::VectorXd::Zero(n);
    if (f.status != mapping::FrameStatus::lost) {
      filter_joints(f, p.time_s, r);
      follow_with_reference();
    }
    r.joints = shown_;
    r.reference_joints = reference_q_;
    r.rest_probability = options_.filter ? filter_.rest_probability() : 0.0;
    const Eigen::Isometry3d camera_from_marker = displayed_camera_from_marker(shown_);
    for (const Eigen::Vector3d& c : marker_.corners()) {
      const Eigen::Vector3d p3 = camera_from_marker * c;
      if (p3.z() > 0) r.outline_px.push_back(camera_.pixel(camera_.distort({p3.x() / p3.z(), p3.y() / p3.z()})));
      else r.outline_px.emplace_back(NAN, NAN);
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!p.image.empty()) newest_frame_ = std::move(p.image);
    }
    publish(std::move(r));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  mapping_busy_ = false;
  running_ = false;
  done_.notify_all();
}

bool LiveEngine::take_frame(Pending& p) {
  std::unique_lock<std::mutex> lock(mutex_);
  // Pushed frames keep coming until stop(); a source's end ends the run once its frames are mapped.
  frame_ready_.wait(lock, [&] { return pending_.has_value() || stopping_ || (has_source_ && !capturing_); });
  if (!pending_) return false;
  p = std::move(*pending_);
  pending_.reset();
  mapping_busy_ = true;
  frame_taken_.notify_all();
  if (reference_ready_) {
    mapper_->set_reference(std::move(reference_ready_->first));
    reference_q_ = reference_ready_->second;
    reference_ready_.reset();
  }
  if (registration_request_) {
    registering_ = std::move(registration_request_);
    registration_request_.reset();
  }
  return true;
}

mapping::FrameResult LiveEngine::map_frame(const Pending& p) {
  mapping::FrameResult f;
  const int w = setup_.camera.width, h = setup_.camera.height;
  if (!p.error.empty()) {
    f.message = p.error;
  } else if (p.image.width() != w || p.image.height() != h) {
    f.message = "the frame is " + std::to_string(p.image.width()) + "x" + std::to_string(p.image.height()) +
                ", the set-up's camera " + std::to_string(w) + "x" + std::to_string(h);
  } else {
    try {
      f = mapper_->process(p.image);
    } catch (const std::exception& e) {
      f = mapping::FrameResult();
      f.message = std::string("the mapper refused the frame: ") + e.what();
    }
  }
  return f;
}

void LiveEngine::ask_reference_when_lost() {
  // Lost for a while against a reference away from the last good pose: render one there.
  if (++lost_in_a_row_ >= kLostFramesBeforeReference && !options_.lossless &&
      needs_reference(shown_, options_.rest_reference_drift_mm, options_.rest_reference_drift_deg)) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!reference_busy_ && !reference_ready_) {
      reference_request_ = shown_;
      reference_wanted_.notify_one();
    }
  }
}

void LiveEngine::filter_joints(const mapping::FrameResult& f, double time_s, LiveResult& r) {
  const Eigen::Index n = static_cast<Eigen::Index>(solved_index_.size());
  Eigen::VectorXd z(n);
  // The frame as it would have come out against a reference at its own pose (live/reference_pull.hpp).
  Eigen::VectorXd reference(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    z[k] = f.joints[solved_index_[k]];
    reference[k] = reference_q_[solved_index_[k]];
  }
  z = pull_.corrected(z, reference);
  Eigen::Matrix<double, 6, 6> pose_cov = f.covariance * options_.covariance_scale;
  pose_cov.diagonal().head<3>().array() += options_.pose_floor_deg * options_.pose_floor_deg;
  pose_cov.diagonal().tail<3>().array() += options_.pose_floor_mm * options_.pose_floor_mm;
  const auto cov = joint_covariance(tree_, f.joints, "marker", solved_index_, pose_cov);
  const Eigen::MatrixXd R = cov ? *cov : Eigen::MatrixXd(Eigen::MatrixXd::Identity(n, n) * (kFallbackSigma * kFallbackSigma));
  r.raw_sigma = R.diagonal().cwiseSqrt();
  Configuration shown = f.joints;
  for (Eigen::Index k = 0; k < n; ++k) shown[solved_index_[k]] = z[k];
  if (options_.filter) {
    if (start_at_registration_ > 0) filter_.start_at(time_s, z, R / start_at_registration_);
    else filter_.update(time_s, z, R);
    start_at_registration_ = 0;
    const Eigen::VectorXd x = filter_.position();
    for (Eigen::Index k = 0; k < n; ++k) {
      const Joint& j = tree_.joint(solved_index_[k]);
      shown[solved_index_[k]] = j.wraps ? x[k] : std::clamp(x[k], j.lower, j.upper);
    }
    r.sigma = filter_.sigma();
  } else {
    r.sigma = r.raw_sigma;
  }
  shown_ = tree_.quantised(shown);
}

void LiveEngine::follow_with_reference() {
  const bool at_rest = options_.filter && filter_.rest_probability() > options_.rest_probability;
  if (!needs_reference(shown_, options_.reference_drift_mm, options_.reference_drift_deg) &&
      !(at_rest && needs_reference(shown_, options_.rest_reference_drift_mm, options_.rest_reference_drift_deg)))
    return;
  if (options_.lossless) {
    double ms = 0;
    mapper_->set_reference(build_reference(shown_, ms));
    reference_q_ = shown_;
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.references;
    stats_.reference_ms = ms;
  } else {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!reference_busy_ && !reference_ready_) {
      reference_request_ = shown_;
      reference_wanted_.notify_one();
    }
  }
}

void LiveEngine::register_at(const Configuration& known, int frames) {
  if (frames < 1) throw InvalidInput("register_at: at least 1 frame, not " + std::to_string(frames));
  PendingRegistration r;
  r.known = tree_.validated(known);
  r.frames = frames;
  std::lock_guard<std::mutex> lock(mutex_);
  registration_request_ = std::move(r);
  stats_.registration_frames_left = frames;
}

void LiveEngine::collect_registration(mapping::FrameResult& f) {
  registering_->measured.push_back(f.camera_from_marker);
  const int left = registering_->frames - static_cast<int>(registering_->measured.size());
  if (left > 0) {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.registration_frames_left = left;
    return;
  }
  const CameraRegistration reg = register_camera(setup_, registering_->known, registering_->measured);
  // The reference map keeps its own render's pose: it serves the corrected camera as it is.
  mapper_->move_camera(reg.setup, registering_->known);
  camera_correction_ = reg.correction;
  start_at_registration_ = reg.frames;
  // This frame, as the others collected, stood at the known configuration: it starts the twin there.
  f.joints = f.measured_joints = registering_->known;
  registering_.reset();
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.registration_frames_left = 0;
  stats_.registered = true;
  stats_.registration_offset_mm = reg.offset_mm;
  stats_.registration_rotation_deg = reg.rotation_deg;
  stats_.registration_spread_mm = reg.spread_mm;
}

Eigen::Isometry3d LiveEngine::displayed_camera_from_marker(const Configuration& q) const {
  // The registered camera sits at chamber_from_camera * C.
  return camera_correction_.inverse() * tree_.chamber_from_camera(q).inverse() * tree_.chamber_from_frame("marker", q);
}

void LiveEngine::publish(LiveResult r) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double now = now_s();
  r.latency_ms = 1000 * (now - r.arrival_s);
  r.sequence = ++sequence_;
  r.reference = stats_.references;
  ++stats_.mapped;
  if (r.frame.status == mapping::FrameStatus::tracked) ++stats_.tracked;
  else if (r.frame.status == mapping::FrameStatus::low_confidence) ++stats_.low_confidence;
  else ++stats_.lost;
  if (r.frame.status == mapping::FrameStatus::lost && r.frame.features == 0 && r.frame.matches == 0 &&
      (r.frame.message.find("frame is") != std::string::npos || r.frame.message.find("read") != std::string::npos ||
       r.frame.message.find("image") != std::string::npos))
    ++stats_.unreadable;
  stats_.last_message = r.frame.message;
  // A shift is hundreds of thousands of frames: percentiles over the newest window keep stats()
  // (polled by the UI, under this mutex) as quick and as small at the end as at the start.
  latencies_ms_.push_back(r.latency_ms);
  if (latencies_ms_.size() > kLatencyWindow) latencies_ms_.pop_front();
  latency_max_ms_ = std::max(latency_max_ms_, r.latency_ms);
  mapped_times_.push_back(now);
  while (!mapped_times_.empty() && mapped_times_.front() < now - 2.0) mapped_times_.pop_front();
  newest_ = r;
  results_.push_back(std::move(r));
  while (results_.size() > options_.keep_results) results_.pop_front();
  mapping_busy_ = false;
  done_.notify_all();
}

void LiveEngine::reference_loop() {
#ifdef __linux__
  // Rendering a reference is background work: on a machine with few cores it must not take the
  // time the mapper and the operator's window need (the frame's path never waits for it).
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10);
#endif
  for (;;) {
    Configuration q;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      reference_wanted_.wait(lock, [&] { return reference_request_.has_value() || stopping_; });
      if (stopping_) break;
      q = *reference_request_;
      reference_request_.reset();
      reference_busy_ = true;
    }
    double ms = 0;
    std::optional<mapping::ReferenceMap> map;
    try {
      map = build_reference(q, ms);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.last_message = std::string("reference not rendered: ") + e.what();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    reference_busy_ = false;
    if (map) {
      reference_ready_ = std::make_pair(std::move(*map), q);
      ++stats_.references;
      stats_.reference_ms = ms;
    }
  }
}

ReferencePull LiveEngine::measure_pull(const GrayImage& frame) const {
  PullCalibration c(tree_, reference_q_, solved_index_, frame, options_.pull_delta_deg);
  render::IrRenderOptions o = options_.pull_renderer;
  o.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const render::IrRenderer renderer(setup_, o);
  while (!c.done()) {
    std::optional<Configuration> mapped;
    try {
      const Configuration at = c.next();
      double ms = 0;
      mapping::FrameMapper mapper(setup_, build_reference(renderer, at, ms), at, options_.mapper);
      const mapping::FrameResult f = mapper.process(c.frame());
      if (f.status != mapping::FrameStatus::lost) mapped = f.measured_joints;
    } catch (const InvalidInput&) {
      // a reference that cannot be rendered there (the marker out of view): the pull stays unknown
    }
    c.record(mapped);
  }
  return c.result();
}

void LiveEngine::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    frame_ready_.notify_all();
    frame_taken_.notify_all();
    reference_wanted_.notify_all();
  }
  if (capture_thread_.joinable()) capture_thread_.join();
  if (mapper_thread_.joinable()) mapper_thread_.join();
  if (reference_thread_.joinable()) reference_thread_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  running_ = false;
  stats_.running = false;
}

bool LiveEngine::wait_until_done(double timeout_s) {
  std::unique_lock<std::mutex> lock(mutex_);
  return done_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                        [&] { return !capturing_ && !pending_ && !mapping_busy_; });
}

std::optional<LiveResult> LiveEngine::latest(std::uint64_t after_sequence) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!newest_ || newest_->sequence <= after_sequence) return std::nullopt;
  return newest_;
}

std::vector<LiveResult> LiveEngine::drain() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<LiveResult> out(std::make_move_iterator(results_.begin()), std::make_move_iterator(results_.end()));
  results_.clear();
  return out;
}

LiveStats LiveEngine::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  LiveStats s = stats_;
  s.running = running_;
  const std::vector<double> window(latencies_ms_.begin(), latencies_ms_.end());
  s.latency_p50_ms = percentile(window, 0.5);
  s.latency_p99_ms = percentile(window, 0.99);
  s.latency_max_ms = latency_max_ms_;
  s.rate_hz = mapped_times_.size() > 1 ? (mapped_times_.size() - 1) / std::max(1e-9, mapped_times_.back() - mapped_times_.front()) : 0;
  return s;
}

GrayImage LiveEngine::latest_frame() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return newest_frame_;
}

Configuration LiveEngine::configuration() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return newest_ ? newest_->joints : shown_;
}

}  // namespace semtwin::live
