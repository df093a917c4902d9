// Stereo pipelines from files: a pipeline is an ordered list of stages, each built by its implementation's
// name from a YAML pipeline file (pipelines/*.yaml) with its parameters. A stage reads and writes named products
// of the frame (FrameContext: "depth", "features", "pose", ...) and reports figures of merit per frame; the
// motion bookkeeping (prediction, lost frames) is the pipeline's, in one MotionModel. Part of stereo_mapping.
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/fusion/elevation_map.hpp>
#include <voxfuse/stereo/calibration.hpp>
#include <voxfuse/stereo/image.hpp>
#include <voxfuse/stereo/motion_model.hpp>
#include <voxfuse/stereo/stereo_fusion.hpp>

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <typeindex>
#include <utility>
#include <vector>

namespace voxfuse::stereo {

/// One stage's figures of merit for one frame: named numbers, in the order the stage adds them.
class FigureOfMerit {
 public:
  struct Value {
    enum class Kind { kReal, kInteger, kFlag } kind = Kind::kReal;
    std::string key;
    double real = 0.0;
    long long integer = 0;
    bool flag = false;
  };
  FigureOfMerit& Add(const std::string& key, double value);
  FigureOfMerit& Add(const std::string& key, long long value);
  FigureOfMerit& Add(const std::string& key, size_t value) { return Add(key, static_cast<long long>(value)); }
  FigureOfMerit& Add(const std::string& key, int value) { return Add(key, static_cast<long long>(value)); }
  FigureOfMerit& Add(const std::string& key, bool value);
  const std::vector<Value>& values() const { return values_; }
  /// The value of `key` as a number (flags 0 / 1); nullopt when the stage did not add it.
  std::optional<double> Get(const std::string& key) const;

 private:
  std::vector<Value> values_;
};

/// One section's parameters from a pipeline file (the map, the motion model, or a stage). A value is a scalar
/// or a map from clip layout to scalar ({kitti: 0.1, euroc: 0.02}), resolved for the layout being run. Every
/// getter marks its key used; the pipeline refuses keys no getter asked for. Errors name the file and the key.
class StageParameters {
 public:
  /// `where` names the section in messages, e.g. "pipelines/X.yaml: stages[1] (registration)".
  StageParameters(std::string where, std::map<std::string, std::string> values);

  double Real(const std::string& key, double fallback, double min, double max);
  long Integer(const std::string& key, long fallback, long min, long max);
  bool Flag(const std::string& key, bool fallback);
  std::string Text(const std::string& key, const std::string& fallback);
  bool Has(const std::string& key) const { return values_.count(key) > 0; }

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;
  /// Keys present in the file that no getter asked for.
  std::vector<std::string> Unused() const;
  std::vector<std::string> Used() const;
  /// Keys a getter asked for that the file does not give (their defaults were used).
  std::vector<std::string> Defaulted() const;
  const std::string& where() const { return where_; }

 private:
  const std::string* Find(const std::string& key);
  std::string where_;
  std::map<std::string, std::string> values_;
  std::map<std::string, bool> used_;
};

/// What every stage is built against: the rig, the map and what earlier stages settled.
struct StageBuild {
  RectifiedStereo stereo;
  double voxel_size_m = 0.1;  ///< the map volume [m]
  double truncation_m = 0.4;  ///< [m]
  int num_threads = 0;        ///< every stage; 0 = OpenMP default; results do not depend on it
  /// Set by the depth stage: the matcher and the depth range / weights its "depth" product follows.
  std::optional<DisparityConfig> disparity;
  std::optional<StereoFusionConfig> depth;
  /// Set by an elevation stage: the pipeline then keeps an elevation map (dem.tif) with these settings.
  std::optional<ElevationMapConfig> elevation;

  /// Settings a stage hands to the later ones (e.g. the keypoint stage's cloud resolution to the registration).
  template <class T>
  void Share(const std::string& name, const T& value) {
    shared_.insert_or_assign(name, std::make_pair(std::type_index(typeid(T)),
                                                  std::static_pointer_cast<const void>(std::make_shared<T>(value))));
  }
  /// nullptr when no earlier stage shared `name` (with this type).
  template <class T>
  const T* Shared(const std::string& name) const {
    const auto it = shared_.find(name);
    if (it == shared_.end() || it->second.first != std::type_index(typeid(T))) return nullptr;
    return static_cast<const T*>(it->second.second.get());
  }

 private:
  std::map<std::string, std::pair<std::type_index, std::shared_ptr<const void>>> shared_;
};

/// One frame as it passes through the stages.
class FrameContext {
 public:
  size_t index = 0;
  const GreyImage* left = nullptr;
  const GreyImage* right = nullptr;
  const MotionModel* motion = nullptr;  ///< prediction and reference, before this frame
  Volume* map = nullptr;                ///< the pipeline's TSDF volume
  ElevationMap* elevation = nullptr;    ///< its elevation map, when an elevation stage asked for one
  /// The frame's estimate: the prediction until a stage tracks it; the first frame is tracked by definition.
  bool tracked = false;
  Pose T_world_camera = Pose::Identity();
  /// Set by a window stage: the previous tracked frame's refined pose, which the motion is measured from.
  const Pose* T_world_previous_refined = nullptr;

  template <class T>
  void Put(const std::string& name, std::shared_ptr<const T> value) {
    products_.insert_or_assign(name, std::make_pair(std::type_index(typeid(T)),
                                                    std::static_pointer_cast<const void>(std::move(value))));
  }
  /// @throw voxfuse::Error when no earlier stage put `name` (with this type).
  template <class T>
  std::shared_ptr<const T> Get(const std::string& name) const {
    const auto it = products_.find(name);
    if (it == products_.end() || it->second.first != std::type_index(typeid(T))) MissingProduct(name);
    return std::static_pointer_cast<const T>(it->second.second);
  }
  void Clear() { products_.clear(); }

 private:
  [[noreturn]] static void MissingProduct(const std::string& name);
  std::map<std::string, std::pair<std::type_index, std::shared_ptr<const void>>> products_;
};

/// A stage: a name (from the file), products in and out, one Process per frame with its figures of merit.
class Stage {
 public:
  virtual ~Stage() = default;
  virtual std::vector<std::string> Inputs() const = 0;
  virtual std::vector<std::string> Outputs() const = 0;
  virtual void Process(FrameContext& frame, FigureOfMerit& merit) = 0;
  /// After every stage has run and the frame's outcome (tracked, pose) is final.
  virtual void EndFrame(const FrameContext& /*frame*/) {}
};

/// Builds one stage from its parameters (each read through `parameters`, with today's defaults).
using StageFactory = std::unique_ptr<Stage> (*)(StageParameters& parameters, StageBuild& build);

struct StageImplementation {
  const char* name;
  const char* summary;
  StageFactory make;
};

/// Every stage implementation this build has (the registry: stage_registry.cpp).
const std::vector<StageImplementation>& StageImplementations();

/// A parameter set from outside the file (command-line flags): `section` is "map", "motion_model", a stage's
/// name, or empty for every section that lists `key`.
struct ParameterOverride {
  std::string section, key, value;
};

/// The parsed file, before building: name, sections and stages with their raw parameters.
struct PipelineSpec {
  struct Section {
    std::string where;  ///< for messages
    std::map<std::string, std::string> values;
  };
  struct StageSpec {
    std::string name, implementation;
    Section parameters;
  };
  std::string file;  ///< as given, for messages
  std::string name;  ///< the pipeline's name (key `pipeline`)
  std::string description;
  Section map, motion_model;
  std::vector<StageSpec> stages;
};

/// Parses a pipeline file's text for clip layout `layout` ("kitti", "euroc"); `file` names it in messages.
/// @throw voxfuse::Error naming the file and the key (syntax, missing stages, wrong types, unknown layout).
PipelineSpec ParsePipelineText(const std::string& text, const std::string& file, const std::string& layout);
PipelineSpec ReadPipelineFile(const std::filesystem::path& file, const std::string& layout);

class Pipeline {
 public:
  /// Builds the stages in order (each stage's inputs must come from an earlier one; some stage must output
  /// "pose"). @throw voxfuse::Error naming the file, the stage and the key.
  Pipeline(const PipelineSpec& spec, const RectifiedStereo& stereo, int num_threads,
           const std::vector<ParameterOverride>& overrides = {});
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  struct StageMerit {
    std::string stage;
    FigureOfMerit merit;  ///< the stage's own figures plus "seconds" (wall time of its Process)
  };
  struct Frame {
    size_t index = 0;
    bool tracked = false;
    Pose T_world_camera = Pose::Identity();
    std::vector<StageMerit> merits;
    double seconds = 0.0;  ///< all stages
  };
  /// One rectified grey pair. @throw voxfuse::Error as the stages do.
  Frame AddFrame(const GreyImage& left, const GreyImage& right);

  const std::string& name() const { return name_; }
  const Volume& volume() const { return *map_; }
  /// The elevation map (z up, see the elevation stage), or nullptr when no stage builds one.
  const ElevationMap* elevation_map() const { return elevation_.get(); }
  double voxel_size_m() const { return build_.voxel_size_m; }
  std::vector<std::string> stage_names() const;
  /// "section.key" of every parameter the file leaves to its default (the shipped files give them all).
  const std::vector<std::string>& defaulted_parameters() const { return defaulted_; }

 private:
  struct Entry {
    std::string name;
    std::unique_ptr<Stage> stage;
  };
  std::string name_;
  StageBuild build_;
  std::unique_ptr<Volume> map_;
  std::unique_ptr<ElevationMap> elevation_;
  MotionModel motion_;
  std::vector<Entry> stages_;
  std::vector<std::string> defaulted_;
};

}  // namespace voxfuse::stereo
