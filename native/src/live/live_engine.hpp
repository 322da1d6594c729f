// The live twin's engine: frames in on one thread, mapped on another, references rendered on a
// third, results out to whoever polls (Blender's timer, `semtwin follow`, `semtwin map`).
//
//   capture --(latest frame wins; a frame waiting when a newer one arrives is dropped)--> mapper
//   mapper  --(drift beyond the reference's reach: request)--> reference renderer (native, ms)
//   reference renderer --(new map, swapped in before the next frame)--> mapper
//   mapper  --> motion filter --> results (newest, and every one for recording)
//
// Nothing on the frame's path waits for a render: the mapper goes on against the last reference
// until the new one is ready. In lossless mode (batch) the capture waits for the mapper instead
// of dropping, and references are rendered in line, so a run is repeatable.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "live/camera_registration.hpp"
#include "live/frame_source.hpp"
#include "live/motion_filter.hpp"
#include "live/reference_pull.hpp"
#include "mapping/frame_mapper.hpp"
#include "render/ir_renderer.hpp"

namespace semtwin::live {

struct LiveOptions {
  mapping::MapperOptions mapper;
  render::IrRenderOptions renderer;
  double reference_hessian_threshold = mapping::kSmallMarkerHessianThreshold;
  // A new reference is rendered where the twin is once it is this far from the last one.
  double reference_drift_mm = 0.3;
  double reference_drift_deg = 0.5;
  // Once the stage has stopped (the motion filter's rest model likely above rest_probability), a
  // reference is rendered where it stands as soon as it is this far from the last: at rest the
  // twin is compared with a render of its own pose, which removes what the render's pose changes
  // in the shading (tens of um at 0.3 mm).
  double rest_reference_drift_mm = 0.03;
  double rest_reference_drift_deg = 0.05;
  double rest_probability = 0.9;
  // (Rendering it where the filter expects the stage once the render is done was tried twice: the
  // whole render time ahead overshot at stops and lost the marker; half of it was no better than
  // none, seed 4's x 119 um moving against 108, one run each.) Lost for 10 frames in a row, a
  // reference is rendered at the last good pose.
  // Each frame's joints freed of the pull of the reference it was mapped against
  // (live/reference_pull.hpp), measured on the twin at the start with references this far off
  // along each rotation joint, when the engine is made. Not in lossless mode,
  // whose references are rendered where the twin is.
  bool reference_pull = true;
  double pull_delta_deg = 1.0;
  // The calibration's references: fewer samples than the live ones (a third of the time: the
  // engine is made in 2.4-2.6 s instead of 0.8-1.0). Its columns are differences of two such
  // renders, so much of what their sampling does to the shading cancels: tilt on tilt 0.15-0.17
  // against 0.19-0.20 with the live references' samples, rz on rz 0.07-0.16 against 0.08-0.13.
  render::IrRenderOptions pull_renderer = [] {
    render::IrRenderOptions o;
    o.pixel_samples = 2;
    o.light_samples = 2;
    o.bounce_samples = 2;
    return o;
  }();
  // Replay rate of recordings, frames per second; 0 as fast as the mapper takes them (lossless
  // mode) or, live, as fast as they can be read; below 0, the recording's own rate (a video's),
  // else the set-up's camera rate.
  double replay_rate_hz = 0;
  bool lossless = false;               // batch: no drops, references in line
  bool filter = true;                  // the motion filter on the mapped joints
  // Acceleration density per mapped joint, in its units^2/s^3 (MotionFilterOptions); empty: the
  // defaults for hand knobs (mm for prismatic joints, degrees for revolute ones).
  Eigen::VectorXd acceleration_density;
  double rest_density_fraction = MotionFilterOptions{}.rest_density_fraction;  // its rest model's walk
  // The mapper's pose covariance is multiplied by this for the filter. It measured 2-3 times the
  // native frames' scatter; a quarter (with a quarter of the walk) was tried and is no better
  // where the twin's bias changes with the pose (docs/live.md).
  double covariance_scale = 1.0;
  // ...and gets this much more on each axis: what its noise model leaves out (line jitter, the
  // twin's render against the camera's) measured 2-3 times its lateral sigma of 4 um; without
  // it the motion filter took good frames for jumps.
  double pose_floor_deg = 0.02, pose_floor_mm = 0.01;
  std::size_t keep_results = 100000;   // results kept for drain() before the oldest are dropped
};

struct LiveResult {
  std::uint64_t sequence = 0;          // 1, 2, ... in mapping order
  int frame_index = 0;                 // the source's own count
  std::string name;
  double arrival_s = 0;                // since start(), when the frame arrived
  double time_s = 0;                   // when it was taken (the recording's clock; live: its arrival)
  double latency_ms = 0;               // arrival to the result
  mapping::FrameResult frame;          // the mapper's own result (raw joints)
  Configuration joints;                // what the twin shows: filtered (the raw result when lost: last good)
  Eigen::VectorXd sigma;               // 1 sigma of each mapped joint (solved_joints order); 0: unknown
  Eigen::VectorXd raw_sigma;           // the single frame's, from its pose covariance
  int reference = 0;                   // how many references had been rendered when it was mapped
  Configuration reference_joints;      // where the reference it was mapped against was rendered
  double rest_probability = 0;         // the motion filter's belief that the stage stands still
  std::vector<Eigen::Vector2d> outline_px;  // every marker box corner (8 per box) at the shown joints
};

struct LiveStats {
  std::uint64_t received = 0, mapped = 0, dropped = 0, tracked = 0, low_confidence = 0, lost = 0, unreadable = 0;
  int references = 0;                  // rendered so far (the first included)
  double rate_hz = 0;                  // mapped frames per second over the last two seconds
  // p50 and p99 over the newest LiveEngine::kLatencyWindow frames; the max over the whole run.
  double latency_p50_ms = 0, latency_p99_ms = 0, latency_max_ms = 0;
  double reference_ms = 0;             // the last reference's render and map time
  bool running = false, source_ended = false;
  std::string source_error;            // why the source stopped early, if it did
  std::string last_message;            // the latest frame's reason for low confidence or loss
  // Camera registration (register_at): frames still to collect, and once done its correction.
  int registration_frames_left = 0;
  bool registered = false;
  Eigen::Vector3d registration_offset_mm = Eigen::Vector3d::Zero();  // camera frame, z: line of sight
  double registration_rotation_deg = 0;
  Eigen::Vector3d registration_spread_mm = Eigen::Vector3d::Zero();
  // The reference pull once measured (solved joints x solved joints; empty before, or off).
  Eigen::MatrixXd reference_pull;
};

class LiveEngine {
 public:
  static constexpr std::size_t kLatencyWindow = 10000;
  // Renders the first reference at `start` (validated; throws InvalidInput out of range).
  LiveEngine(const Setup& setup, const Configuration& start, const LiveOptions& options = {});
  ~LiveEngine();
  LiveEngine(const LiveEngine&) = delete;
  LiveEngine& operator=(const LiveEngine&) = delete;

  // Follows a source (open_frame_source); throws InvalidInput when it cannot be opened. Frames
  // can also be pushed by the caller (push), with or without a source.
  void start(const std::string& source_spec);
  void start();  // no source: frames come from push()
  // A frame that arrived now: replaces a frame still waiting (counted as dropped), unless
  // lossless, where it waits its turn. `time_s` is when it was taken on the recording's clock
  // (what the motion filter sees); below 0, its arrival.
  void push(GrayImage frame, const std::string& name = "", int index = -1, double time_s = -1);
  // The set-up stands at `known` (e.g. its home, read on the stage's scales) for the next `frames`
  // mapped frames: their mean measured pose registers the camera (live/camera_registration.hpp),
  // and every later frame is mapped with the corrected camera; the twin is put at `known` then.
  // Throws InvalidInput for joints out of range or frames < 1. Callable before or while running.
  void register_at(const Configuration& known, int frames);
  // Ends capture, lets the mapper finish the frame in hand, joins the threads. Idempotent.
  void stop();
  // Blocks until the source has ended and every frame taken has been mapped (or timeout_s).
  bool wait_until_done(double timeout_s);

  // Following: started, not stopped, and (with a source) not yet at its end with every frame mapped.
  bool running() const { return running_; }
  // The newest result after `after_sequence` (0: any), or nullopt.
  std::optional<LiveResult> latest(std::uint64_t after_sequence = 0) const;
  // Every result since the last drain, oldest first.
  std::vector<LiveResult> drain();
  LiveStats stats() const;

  // The newest frame that was mapped (for showing it with the twin over it), empty before any.
  GrayImage latest_frame() const;

  const std::vector<std::string>& solved_joints() const { return solved_; }
  const KinematicTree& kinematics() const { return tree_; }
  Configuration configuration() const;  // what the twin shows now

 private:
  struct Pending {
    GrayImage image;
    std::string name, error;
    int index = 0;
    double arrival_s = 0;
    double time_s = 0;  // on the recording's clock: the motion filter's time
  };
  double now_s() const;
  void enqueue(Pending p);
  void capture_loop(std::unique_ptr<FrameSource> source);
  void mapper_loop();
  // mapper_loop's stages: the next frame (false: the run has ended) with the reference and the
  // registration asked for since; the frame mapped (or why not); a reference asked for where the
  // marker stays lost; the joints through the motion filter into shown_ (and r's sigmas); a new
  // reference once shown_ has drifted from the last.
  bool take_frame(Pending& p);
  mapping::FrameResult map_frame(const Pending& p);
  void ask_reference_when_lost();
  void filter_joints(const mapping::FrameResult& f, double time_s, LiveResult& r);
  void follow_with_reference();
  void reference_loop();
  // The reference pull measured at the start (frame: the first reference's render).
  ReferencePull measure_pull(const GrayImage& frame) const;
  mapping::ReferenceMap build_reference(const Configuration& q, double& ms) const;  // with renderer_
  mapping::ReferenceMap build_reference(const render::IrRenderer& renderer, const Configuration& q, double& ms) const;
  void publish(LiveResult r);
  bool needs_reference(const Configuration& q, double drift_mm, double drift_deg) const;
  void launch();
  void collect_registration(mapping::FrameResult& f);
  Eigen::Isometry3d displayed_camera_from_marker(const Configuration& q) const;

  Setup setup_;
  KinematicTree tree_;
  LiveOptions options_;
  render::IrRenderer renderer_;
  mapping::MarkerModel marker_;
  geometry::Camera camera_;
  std::unique_ptr<mapping::FrameMapper> mapper_;  // the mapper thread's alone once started
  std::vector<std::string> solved_;
  std::vector<int> solved_index_;
  MotionFilter filter_;
  int start_at_registration_ = 0;  // > 0: the next frame starts the filter at the registered configuration
  Configuration shown_;
  Configuration reference_q_;
  int lost_in_a_row_ = 0;  // the mapper thread's
  struct PendingRegistration {
    Configuration known;
    int frames = 0;
    std::vector<geometry::Pose> measured;
  };
  std::optional<PendingRegistration> registration_request_;  // set under mutex_, taken by the mapper
  std::optional<PendingRegistration> registering_;           // the mapper thread's
  Eigen::Isometry3d camera_correction_ = Eigen::Isometry3d::Identity();  // the mapper thread's
  std::chrono::steady_clock::time_point t0_;

  mutable std::mutex mutex_;
  std::condition_variable frame_ready_, frame_taken_, reference_wanted_, done_;
  std::optional<Pending> pending_;
  bool capturing_ = false, has_source_ = false, mapping_busy_ = false;
  std::atomic<bool> running_{false}, stopping_{false};
  std::optional<Configuration> reference_request_;
  std::optional<std::pair<mapping::ReferenceMap, Configuration>> reference_ready_;
  bool reference_busy_ = false;
  ReferencePull pull_;  // the mapper thread's once started
  std::deque<LiveResult> results_;
  std::optional<LiveResult> newest_;
  GrayImage newest_frame_;
  std::uint64_t sequence_ = 0;
  LiveStats stats_;
  std::deque<double> latencies_ms_;  // the newest kLatencyWindow
  double latency_max_ms_ = 0;
  std::deque<double> mapped_times_;
  std::thread capture_thread_, mapper_thread_, reference_thread_;
};

}  // namespace semtwin::live
