#include <voxfuse/stereo/pipeline.hpp>

#include <voxfuse/core/error.hpp>

#include <Eigen/Geometry>

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

namespace voxfuse::stereo {

// ---------------------------------------------------------------------------------------------------------------
// Figures of merit, parameters, the frame context

FigureOfMerit& FigureOfMerit::Add(const std::string& key, double value) {
  Value v;
  v.kind = Value::Kind::kReal, v.key = key, v.real = value;
  values_.push_back(v);
  return *this;
}

FigureOfMerit& FigureOfMerit::Add(const std::string& key, long long value) {
  Value v;
  v.kind = Value::Kind::kInteger, v.key = key, v.integer = value;
  values_.push_back(v);
  return *this;
}

FigureOfMerit& FigureOfMerit::Add(const std::string& key, bool value) {
  Value v;
  v.kind = Value::Kind::kFlag, v.key = key, v.flag = value;
  values_.push_back(v);
  return *this;
}

std::optional<double> FigureOfMerit::Get(const std::string& key) const {
  for (const Value& v : values_)
    if (v.key == key)
      return v.kind == Value::Kind::kReal      ? v.real
             : v.kind == Value::Kind::kInteger ? static_cast<double>(v.integer)
                                               : (v.flag ? 1.0 : 0.0);
  return std::nullopt;
}

StageParameters::StageParameters(std::string where, std::map<std::string, std::string> values)
    : where_(std::move(where)), values_(std::move(values)) {}

void StageParameters::Fail(const std::string& key, const std::string& message) const {
  throw Error(where_ + ": parameter '" + key + "' " + message);
}

const std::string* StageParameters::Find(const std::string& key) {
  used_[key] = true;
  const auto it = values_.find(key);
  return it == values_.end() ? nullptr : &it->second;
}

namespace {
std::string Number(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}
}  // namespace

double StageParameters::Real(const std::string& key, double fallback, double min, double max) {
  const std::string* text = Find(key);
  double value = fallback;
  if (text) {
    char* end = nullptr;
    value = std::strtod(text->c_str(), &end);
    if (text->empty() || end != text->c_str() + text->size() || !std::isfinite(value))
      Fail(key, "must be a number, got '" + *text + "'");
  }
  if (!(value >= min && value <= max))
    Fail(key, "must be in [" + Number(min) + ", " + Number(max) + "], got " + Number(value));
  return value;
}

long StageParameters::Integer(const std::string& key, long fallback, long min, long max) {
  const std::string* text = Find(key);
  long value = fallback;
  if (text) {
    char* end = nullptr;
    value = std::strtol(text->c_str(), &end, 10);
    if (text->empty() || end != text->c_str() + text->size())
      Fail(key, "must be a whole number, got '" + *text + "'");
  }
  if (value < min || value > max)
    Fail(key, "must be in " + std::to_string(min) + ".." + std::to_string(max) + ", got " + std::to_string(value));
  return value;
}

bool StageParameters::Flag(const std::string& key, bool fallback) {
  const std::string* text = Find(key);
  if (!text) return fallback;
  if (*text == "true") return true;
  if (*text == "false") return false;
  Fail(key, "must be true or false, got '" + *text + "'");
}

std::string StageParameters::Text(const std::string& key, const std::string& fallback) {
  const std::string* text = Find(key);
  return text ? *text : fallback;
}

std::vector<std::string> StageParameters::Unused() const {
  std::vector<std::string> out;
  for (const auto& kv : values_)
    if (!used_.count(kv.first)) out.push_back(kv.first);
  return out;
}

std::vector<std::string> StageParameters::Defaulted() const {
  std::vector<std::string> out;
  for (const auto& kv : used_)
    if (!values_.count(kv.first)) out.push_back(kv.first);
  return out;
}

std::vector<std::string> StageParameters::Used() const {
  std::vector<std::string> out;
  for (const auto& kv : used_) out.push_back(kv.first);
  return out;
}

void FrameContext::MissingProduct(const std::string& name) {
  throw Error("pipeline: no earlier stage gave this frame's '" + name + "'");
}

// ---------------------------------------------------------------------------------------------------------------
// Parsing

namespace {

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + items[i];
  return out;
}

/// " (line N)" of a node, when yaml-cpp knows it.
std::string Location(const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  return m.line >= 0 ? " (line " + std::to_string(m.line + 1) + ")" : "";
}

/// The scalars of a parameter map, per-layout maps resolved for `layout`.
PipelineSpec::Section ReadSection(const YAML::Node& node, const std::string& where, const std::string& layout) {
  PipelineSpec::Section section;
  section.where = where;
  if (!node || node.IsNull()) return section;
  if (!node.IsMap()) throw Error(where + ": must be a map of parameter: value" + Location(node));
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& value = kv.second;
    const std::string at = where + ": parameter '" + key + "'";
    if (value.IsScalar()) {
      section.values[key] = value.Scalar();
    } else if (value.IsMap()) {
      const YAML::Node chosen = value[layout];
      if (!chosen) {
        std::vector<std::string> layouts;
        for (const auto& l : value) layouts.push_back(l.first.as<std::string>());
        throw Error(at + " has no value for clip layout '" + layout + "' (it has " + Join(layouts) + ")");
      }
      if (!chosen.IsScalar()) throw Error(at + ": the value for '" + layout + "' must be a single value");
      section.values[key] = chosen.Scalar();
    } else {
      throw Error(at + " must be a single value or a map from clip layout to value (kitti: ..., euroc: ...)");
    }
  }
  return section;
}

void RefuseUnknownKeys(const YAML::Node& node, const std::set<std::string>& known, const std::string& where) {
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key)) {
      std::vector<std::string> k(known.begin(), known.end());
      throw Error(where + ": unknown key '" + key + "' (expected " + Join(k) + ")");
    }
  }
}

std::string RequiredText(const YAML::Node& node, const std::string& key, const std::string& where) {
  const YAML::Node v = node[key];
  if (!v) throw Error(where + ": missing '" + key + "'");
  if (!v.IsScalar() || v.Scalar().empty()) throw Error(where + ": '" + key + "' must be a non-empty word");
  return v.Scalar();
}

}  // namespace

PipelineSpec ParsePipelineText(const std::string& text, const std::string& file, const std::string& layout) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(file + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) throw Error(file + ": a pipeline file is a map with 'pipeline' and 'stages'");
  try {
    RefuseUnknownKeys(root, {"pipeline", "description", "map", "motion_model", "stages"}, file);
    PipelineSpec spec;
    spec.file = file;
    spec.name = RequiredText(root, "pipeline", file);
    if (root["description"] && root["description"].IsScalar()) spec.description = root["description"].Scalar();
    spec.map = ReadSection(root["map"], file + ": map", layout);
    spec.motion_model = ReadSection(root["motion_model"], file + ": motion_model", layout);
    const YAML::Node stages = root["stages"];
    if (!stages) throw Error(file + ": missing 'stages' (the list of stages, each with a name and an implementation)");
    if (!stages.IsSequence() || stages.size() == 0)
      throw Error(file + ": 'stages' must be a non-empty list of stages (each with a name and an implementation)");
    std::set<std::string> names;
    for (size_t i = 0; i < stages.size(); ++i) {
      const YAML::Node s = stages[i];
      const std::string at = file + ": stages[" + std::to_string(i) + "]";
      if (!s.IsMap()) throw Error(at + ": a stage is a map with name, implementation and parameters");
      RefuseUnknownKeys(s, {"name", "implementation", "parameters"}, at);
      PipelineSpec::StageSpec stage;
      stage.name = RequiredText(s, "name", at);
      stage.implementation = RequiredText(s, "implementation", at);
      if (!names.insert(stage.name).second) throw Error(at + ": a second stage named '" + stage.name + "'");
      stage.parameters =
          ReadSection(s["parameters"], at + " '" + stage.name + "' (" + stage.implementation + ")", layout);
      spec.stages.push_back(std::move(stage));
    }
    return spec;
  } catch (const YAML::Exception& e) {
    throw Error(file + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

PipelineSpec ReadPipelineFile(const std::filesystem::path& file, const std::string& layout) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": cannot open the pipeline file");
  std::stringstream s;
  s << in.rdbuf();
  return ParsePipelineText(s.str(), file.string(), layout);
}

// ---------------------------------------------------------------------------------------------------------------
// Building and running

namespace {

void ApplyOverrides(PipelineSpec::Section& section, const std::string& name,
                    const std::vector<ParameterOverride>& overrides) {
  for (const ParameterOverride& o : overrides) {
    if (o.section.empty() ? section.values.count(o.key) > 0 : o.section == name) section.values[o.key] = o.value;
  }
}

void RefuseUnused(const StageParameters& p) {
  const std::vector<std::string> unused = p.Unused();
  if (!unused.empty())
    throw Error(p.where() + ": unknown parameter '" + unused.front() + "' (known: " + Join(p.Used()) + ")");
}

}  // namespace

Pipeline::Pipeline(const PipelineSpec& spec_in, const RectifiedStereo& stereo, int num_threads,
                   const std::vector<ParameterOverride>& overrides)
    : name_(spec_in.name) {
  PipelineSpec spec = spec_in;
  ApplyOverrides(spec.map, "map", overrides);
  ApplyOverrides(spec.motion_model, "motion_model", overrides);
  for (auto& s : spec.stages) ApplyOverrides(s.parameters, s.name, overrides);
  for (const ParameterOverride& o : overrides) {
    if (o.section.empty() || o.section == "map" || o.section == "motion_model") continue;
    bool found = false;
    for (const auto& s : spec.stages) found = found || s.name == o.section;
    if (!found) throw Error(spec.file + ": no stage named '" + o.section + "' (set " + o.section + "." + o.key + ")");
  }

  build_.stereo = stereo;
  build_.num_threads = num_threads;
  {
    StageParameters map(spec.map.where, spec.map.values);
    build_.voxel_size_m = map.Real("voxel_size_m", 0.1, 1e-3, 10.0);
    // 0 = four voxels, the band the trackers and fusion were tuned with
    const double truncation = map.Real("truncation_m", 0.0, 0.0, 1e3);
    build_.truncation_m = truncation > 0 ? truncation : 4.0 * build_.voxel_size_m;
    if (build_.truncation_m < build_.voxel_size_m)
      map.Fail("truncation_m", "must be at least voxel_size_m (" + Number(build_.voxel_size_m) + ")");
    RefuseUnused(map);
    for (const std::string& key : map.Defaulted()) defaulted_.push_back("map." + key);
  }
  {
    StageParameters motion(spec.motion_model.where, spec.motion_model.values);
    MotionModelConfig config;
    config.constant_velocity = motion.Flag("constant_velocity", true);
    const std::string lost = motion.Text("lost_frames", "hold");
    try {
      config.lost_frames = LostFramePolicyFromString(lost);
    } catch (const Error&) {
      motion.Fail("lost_frames", "must be 'hold' or 'coast', got '" + lost + "'");
    }
    RefuseUnused(motion);
    for (const std::string& key : motion.Defaulted()) defaulted_.push_back("motion_model." + key);
    motion_ = MotionModel(config);
  }

  std::set<std::string> available;
  for (size_t i = 0; i < spec.stages.size(); ++i) {
    const PipelineSpec::StageSpec& s = spec.stages[i];
    const StageImplementation* implementation = nullptr;
    for (const StageImplementation& candidate : StageImplementations())
      if (s.implementation == candidate.name) implementation = &candidate;
    if (!implementation) {
      std::vector<std::string> names;
      for (const StageImplementation& candidate : StageImplementations()) names.push_back(candidate.name);
      throw Error(s.parameters.where + ": unknown implementation '" + s.implementation + "' (this build has " +
                  Join(names) + ")");
    }
    StageParameters parameters(s.parameters.where, s.parameters.values);
    std::unique_ptr<Stage> stage;
    try {
      stage = implementation->make(parameters, build_);
    } catch (const Error& e) {
      const std::string what = e.what();
      throw Error(what.rfind(spec.file, 0) == 0 ? what : s.parameters.where + ": " + what);
    }
    RefuseUnused(parameters);
    for (const std::string& key : parameters.Defaulted()) defaulted_.push_back(s.name + "." + key);
    for (const std::string& input : stage->Inputs())
      if (!available.count(input))
        throw Error(s.parameters.where + ": needs '" + input + "', which no earlier stage outputs");
    for (const std::string& output : stage->Outputs()) available.insert(output);
    stages_.push_back({s.name, std::move(stage)});
  }
  if (!available.count("pose"))
    throw Error(spec.file + ": no stage outputs 'pose' (a tracking stage such as sdf_tracker, icp or pnp)");
  map_ = std::make_unique<Volume>(VolumeConfig{build_.voxel_size_m, build_.truncation_m});
  if (build_.elevation) elevation_ = std::make_unique<ElevationMap>(*build_.elevation);
}

Pipeline::~Pipeline() = default;

std::vector<std::string> Pipeline::stage_names() const {
  std::vector<std::string> out;
  for (const Entry& e : stages_) out.push_back(e.name);
  return out;
}

Pipeline::Frame Pipeline::AddFrame(const GreyImage& left, const GreyImage& right) {
  FrameContext context;
  context.index = motion_.frames();
  context.left = &left, context.right = &right;
  context.motion = &motion_;
  context.map = map_.get();
  context.elevation = elevation_.get();
  context.tracked = motion_.frames() == 0;
  context.T_world_camera = motion_.Predicted();
  Frame frame;
  frame.index = context.index;
  for (Entry& e : stages_) {
    const auto t0 = std::chrono::steady_clock::now();
    StageMerit m;
    m.stage = e.name;
    e.stage->Process(context, m.merit);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    m.merit.Add("seconds", seconds);
    frame.seconds += seconds;
    frame.merits.push_back(std::move(m));
  }
  if (motion_.has_motion()) {
    // How far the frame's pose lands from the motion model's prediction: a step unlike the last one is the
    // best predictor of a failed frame on the KITTI clips (bench/stereo/fom_vs_error.py).
    const Pose miss = motion_.Predicted().inverse() * context.T_world_camera;
    StageMerit m;
    m.stage = "motion";
    m.merit.Add("prediction_miss_m", miss.translation().norm())
        .Add("prediction_miss_deg", Eigen::AngleAxisd(miss.rotation()).angle() * 180.0 / M_PI);
    frame.merits.push_back(std::move(m));
  }
  if (context.tracked)
    motion_.Tracked(context.T_world_camera, context.T_world_previous_refined);
  else
    motion_.Lost();
  for (Entry& e : stages_) e.stage->EndFrame(context);
  frame.tracked = context.tracked;
  frame.T_world_camera = context.T_world_camera;
  return frame;
}

}  // namespace voxfuse::stereo
