#include "language/captions.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "language/internal/random.h"
#include "language/qa_templates.h"
#include "scenes/atomic_file.h"
#include "scenes/classes.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::language {
namespace {

using internal::Rng;
using nlohmann::json;

enum Region { Ahead, Behind, Left, Right };

std::string metres(double d) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f m", d);
  return buf;
}

std::string speed_text(double v) {
  char buf[48];
  if (v < 0.3) return "standing still";
  std::snprintf(buf, sizeof buf, "driving at %.1f m/s", v);
  return buf;
}

std::string join(const std::vector<std::string>& parts, const char* last = "and") {
  if (parts.empty()) return "";
  if (parts.size() == 1) return parts[0];
  std::string s;
  for (size_t i = 0; i + 1 < parts.size(); ++i) s += (i ? ", " : "") + parts[i];
  return s + " " + last + " " + parts.back();
}

std::string capitalised(std::string s) {
  if (!s.empty() && s[0] >= 'a' && s[0] <= 'z') s[0] = char(s[0] - 'a' + 'A');
  return s;
}

// The ego: speed and command.
std::string ego_sentence(const Frame& f, Rng& rng) {
  const std::string cmd(command_name(f.command));
  switch (rng.below(3)) {
    case 0:
      return "The ego car is " + speed_text(f.ego_speed) + " and will " + cmd + ".";
    case 1:
      return "I am " + speed_text(f.ego_speed) + "; my command is to " + cmd + ".";
    default:
      return "Ego vehicle: " + speed_text(f.ego_speed) + ", next it will " + cmd + ".";
  }
}

std::string layout_sentence(const RoadLayout& l) {
  const bool ahead = l.road[Ahead] > 0.5, behind = l.road[Behind] > 0.5;
  const bool left = l.road[Left] > 0.6, right = l.road[Right] > 0.6;
  std::string s;
  std::vector<std::string> dirs;
  if (ahead) dirs.push_back("ahead");
  if (left) dirs.push_back("to the left");
  if (right) dirs.push_back("to the right");
  if (dirs.empty())
    s = behind ? "The drivable area ends ahead of me." : "Little drivable surface is around me.";
  else if (left || right)
    s = "There is a junction: the road continues " + join(dirs) + ".";
  else
    s = "The road runs straight ahead.";
  std::vector<std::string> walks;
  if (l.sidewalk[Left] > 0.15) walks.push_back("on the left");
  if (l.sidewalk[Right] > 0.15) walks.push_back("on the right");
  if (walks.size() == 2)
    s += " There are sidewalks on both sides.";
  else if (walks.size() == 1)
    s += " There is a sidewalk " + walks[0] + ".";
  return s;
}

struct Group {
  AgentCategory category;
  AgentStatus status;
  Relation sector;
  std::vector<const GraphObject*> members;  // nearest first
};

// Where the object will be in 3 s (or its last valid future step), relative to now.
std::string motion_text(const GraphObject& o) {
  const Trajectory& tr = o.future;
  int last = -1;
  for (size_t t = 0; t < tr.points.size(); ++t) {
    if (t < tr.valid.size() && !tr.valid[t]) break;
    last = int(t);
  }
  if (last < 0) return "";
  const Eigen::Vector2d d = tr.points[size_t(last)] - o.position;
  const double secs = 0.5 * (last + 1);
  char when[32];
  std::snprintf(when, sizeof when, "%g s", secs);
  if (d.norm() < 1.0) return "it will stay where it is for the next " + std::string(when);
  return "it will move " + metres(d.norm()) + " to the " +
         std::string(relation_name(relation_between({0, 0}, d))) + " in the next " + when;
}

std::string group_phrase(const Group& g, int style) {
  ObjectFilter f;
  f.category = g.category;
  f.status = g.status;
  const std::string where = "to the " + std::string(relation_name(g.sector));
  const GraphObject& first = *g.members.front();
  if (g.members.size() == 1) {
    const std::string np = filter_singular(f);
    const std::string motion = motion_text(first);
    const std::string a =
        (np[0] == 'a' || np[0] == 'e' || np[0] == 'i' || np[0] == 'o' || np[0] == 'u') ? "an "
                                                                                       : "a ";
    std::string s;
    if (style == 0)
      s = a + np + " " + metres(first.distance) + " " + where;
    else if (style == 1)
      s = a + np + " " + where + ", " + metres(first.distance) + " away";
    else
      s = where + ", " + metres(first.distance) + " away, " + a + np;
    return motion.empty() ? s : s + " (" + motion + ")";
  }
  const std::string np = filter_plural(f);
  const std::string n = std::to_string(g.members.size());
  const std::string range = metres(first.distance) + " to " + metres(g.members.back()->distance);
  if (style == 2) return where + ", " + n + " " + np + " (" + range + ")";
  return n + " " + np + " " + where + " (" + range + " away)";
}

std::string objects_sentence(const SceneGraph& g, int max_groups, Rng& rng) {
  if (g.objects.empty()) {
    static const char* none[] = {"No objects are in view.", "There is nothing around me.",
                                 "The scene holds no other road users or obstacles."};
    return none[rng.below(3)];
  }
  std::map<std::tuple<int, int, int>, Group> groups;
  std::vector<const GraphObject*> by_distance;
  for (const GraphObject& o : g.objects) by_distance.push_back(&o);
  std::stable_sort(
      by_distance.begin(), by_distance.end(),
      [](const GraphObject* a, const GraphObject* b) { return a->distance < b->distance; });
  std::vector<std::tuple<int, int, int>> order;
  for (const GraphObject* o : by_distance) {
    const Relation sector = relation_between({0, 0}, o->position);
    const auto key = std::make_tuple(int(o->category), int(o->status), int(sector));
    auto [it, inserted] = groups.try_emplace(key, Group{o->category, o->status, sector, {}});
    it->second.members.push_back(o);
    if (inserted) order.push_back(key);
  }
  const int style = int(rng.below(3));
  std::vector<std::string> parts;
  for (size_t i = 0; i < order.size() && int(i) < max_groups; ++i)
    parts.push_back(group_phrase(groups.at(order[i]), style));
  static const char* openers[] = {"Around me there is ", "In view: ", "I can see "};
  std::string s = openers[rng.below(3)] + join(parts) + ".";
  if (int(order.size()) > max_groups) {
    size_t rest = 0;
    for (size_t i = size_t(max_groups); i < order.size(); ++i)
      rest += groups.at(order[i]).members.size();
    s += rest == 1 ? std::string(" 1 more object is farther away.")
                   : " " + std::to_string(rest) + " more objects are farther away.";
  }
  return capitalised(s);
}

}  // namespace

RoadLayout road_layout(const OccupancyGrid& grid) {
  RoadLayout l;
  std::array<size_t, 4> columns{}, road{}, walk{};
  const GridSpec& s = grid.spec;
  for (int i = 0; i < s.nx; ++i) {
    for (int j = 0; j < s.ny; ++j) {
      const Eigen::Vector3f c = s.voxel_center(i, j, 0);
      const double x = c.x(), y = c.y();
      int region = -1;
      if (std::abs(y) < 5 && x >= 5 && x < 25) region = Ahead;
      if (std::abs(y) < 5 && x <= -5 && x > -25) region = Behind;
      if (std::abs(x) < 5 && y >= 5 && y < 25) region = Left;
      if (std::abs(x) < 5 && y <= -5 && y > -25) region = Right;
      if (region < 0) continue;
      bool has_road = false, has_walk = false;
      for (int k = 0; k < s.nz; ++k) {
        const uint8_t v = grid.at(i, j, k);
        has_road |= v == uint8_t(OccClass::DriveableSurface);
        has_walk |= v == uint8_t(OccClass::Sidewalk);
      }
      ++columns[size_t(region)];
      road[size_t(region)] += has_road;
      walk[size_t(region)] += has_walk;
    }
  }
  for (size_t r = 0; r < 4; ++r) {
    l.road[r] = columns[r] ? double(road[r]) / double(columns[r]) : 0.0;
    l.sidewalk[r] = columns[r] ? double(walk[r]) / double(columns[r]) : 0.0;
  }
  return l;
}

Caption caption_frame(const Scene& scene, const Frame& frame,
                      const std::optional<RoadLayout>& layout, const CaptionOptions& o) {
  Rng rng(o.seed, "caption:" + frame.token);
  const SceneGraph g = build_scene_graph(scene, frame);
  Caption c;
  c.sample_token = frame.token;
  c.scene = scene.name;
  // The template index records the sentence order and the phrasing of the ego sentence.
  const int order = int(rng.below(2));
  const std::string ego = ego_sentence(frame, rng);
  const std::string objects = objects_sentence(g, o.max_groups, rng);
  std::string text = order == 0 ? ego : objects;
  if (layout) text += " " + layout_sentence(*layout);
  text += " " + (order == 0 ? objects : ego);
  c.text = text;
  c.template_index = order;
  return c;
}

std::vector<Caption> caption_dataset(const Dataset& dataset, const std::filesystem::path& root,
                                     const std::vector<std::string>& splits_in, bool with_layout,
                                     const CaptionOptions& o, const std::string& where) {
  std::vector<std::string> splits = splits_in;
  if (splits.empty())
    for (const auto& [name, scenes] : dataset.splits) splits.push_back(name);
  if (splits.empty()) throw Error(where, "the dataset has no splits");
  if (o.max_groups < 1) throw Error(where, "--max-groups must be at least 1");
  std::vector<Caption> out;
  for (const std::string& split : splits) {
    std::vector<const Scene*> scenes;
    try {
      scenes = dataset.split(split);
    } catch (const Error& e) {
      throw Error(where, e.problem());
    }
    const size_t before = out.size();
    for (const Scene* s : scenes) {
      for (const Frame& f : s->frames) {
        std::optional<RoadLayout> layout;
        if (with_layout) layout = road_layout(read_labels_npz(frame_labels_path(root, *s, f)));
        Caption c = caption_frame(*s, f, layout, o);
        c.split = split;
        out.push_back(std::move(c));
      }
    }
    if (out.size() == before) throw Error(where, "split '" + split + "' has no frames");
  }
  return out;
}

void write_captions_jsonl(const std::filesystem::path& path, const std::vector<Caption>& captions) {
  std::string text;
  for (const Caption& c : captions)
    text += json{{"sample_token", c.sample_token},
                 {"scene", c.scene},
                 {"split", c.split},
                 {"caption", c.text},
                 {"template", c.template_index}}
                .dump() +
            "\n";
  write_text_atomic(path, text);
}

std::vector<std::string> read_caption_texts(const std::filesystem::path& path) {
  std::istringstream in(read_file(path));
  std::vector<std::string> out;
  std::string line;
  for (size_t n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      out.push_back(json::parse(line).at("caption").get<std::string>());
    } catch (const json::exception& e) {
      throw Error(path.string() + " line " + std::to_string(n),
                  std::string("not a caption line: ") + e.what());
    }
  }
  if (out.empty()) throw Error(path.string(), "holds no captions");
  return out;
}

}  // namespace occ::language
