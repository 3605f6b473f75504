// NuScenes-QA programs on a hand-built scene with known answers: every type and hop, the
// uniqueness and impossibility rules, unknown statuses, relations and phrasing.
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "language/qa_program.h"
#include "language/qa_templates.h"
#include "language/scene_graph.h"
#include "scenes/error.h"

namespace occ::language {
namespace {

AgentBox agent(AgentCategory c, AgentStatus s, double x, double y) {
  AgentBox a;
  a.category = c;
  a.status = s;
  a.center_ego = Eigen::Vector3d(x, y, 0.8);
  return a;
}

// Ego at the origin heading +x. Sectors seen from the ego in the comments.
struct HandScene {
  Scene scene;
  SceneGraph graph;
  HandScene() {
    scene.name = "hand";
    Frame f;
    f.token = "t0";
    using C = AgentCategory;
    using S = AgentStatus;
    f.agents = {
        agent(C::Car, S::Moving, 10, 0),           // 0 front
        agent(C::Car, S::Parked, 10, 10),          // 1 front left (45 deg)
        agent(C::Truck, S::Stopped, -10, 0),       // 2 back
        agent(C::Pedestrian, S::Standing, 5, -5),  // 3 front right (-45 deg)
        agent(C::TrafficCone, S::None, -5, 5),     // 4 back left (135 deg)
        agent(C::Bicycle, S::WithRider, -5, -5),   // 5 back right (225 deg)
        agent(C::Bus, S::Moving, 50, 0),           // outside the grid: not in view
    };
    scene.frames.push_back(f);
    graph = build_scene_graph(scene, scene.frames[0]);
  }
};

ObjectFilter F(std::optional<AgentCategory> c, AgentStatus s = AgentStatus::None) {
  ObjectFilter f;
  f.category = c;
  f.status = s;
  return f;
}

QaProgram P(QaType t, ObjectFilter target) {
  QaProgram p;
  p.type = t;
  p.target = target;
  return p;
}

QaProgram H1(QaProgram p, Relation r, std::optional<ObjectFilter> referent = std::nullopt) {
  p.hop = 1;
  p.relation = r;
  p.referent_is_ego = !referent;
  if (referent) p.referent = *referent;
  return p;
}

QaProgram Cmp(Attribute a, ObjectFilter target, ObjectFilter other) {
  QaProgram p = P(QaType::Comparison, target);
  p.attribute = a;
  p.other = other;
  return p;
}

std::string A(const QaProgram& p, const SceneGraph& g) {
  const auto a = answer_program(p, g);
  return a ? *a : "<not asked>";
}

using C = AgentCategory;
using S = AgentStatus;
using R = Relation;
constexpr auto kNone = std::nullopt;

TEST(SceneGraph, KeepsAgentsInsideTheGridOnly) {
  HandScene h;
  EXPECT_EQ(h.graph.objects.size(), 6u);
  EXPECT_EQ(h.graph.outside_grid, 1);
  EXPECT_EQ(h.graph.objects[3].agent, 3);
  EXPECT_NEAR(h.graph.objects[1].distance, std::sqrt(200.0), 1e-12);
}

TEST(SceneGraph, RelationsAreSixtyDegreeSectorsOfTheEgoHeading) {
  const Eigen::Vector2d o(0, 0);
  EXPECT_EQ(relation_between(o, {1, 0}), R::Front);
  EXPECT_EQ(relation_between(o, {1, 0.5}), R::Front);      // 26.6 deg
  EXPECT_EQ(relation_between(o, {1, 1}), R::FrontLeft);    // 45
  EXPECT_EQ(relation_between(o, {0, 1}), R::BackLeft);     // 90: back left starts there
  EXPECT_EQ(relation_between(o, {-1, 1}), R::BackLeft);    // 135
  EXPECT_EQ(relation_between(o, {-1, 0}), R::Back);        // 180
  EXPECT_EQ(relation_between(o, {-1, -1}), R::BackRight);  // 225
  EXPECT_EQ(relation_between(o, {1, -1}), R::FrontRight);  // 315
  EXPECT_EQ(relation_between(o, {1, -0.5}), R::Front);     // 333
  // From another object: only the direction between the two centres matters.
  EXPECT_EQ(relation_between({-10, 0}, {10, 10}), R::Front);  // 26.6 deg
  EXPECT_EQ(parse_relation("back right"), R::BackRight);
  EXPECT_FALSE(parse_relation("left"));
}

TEST(QaProgram, ExistZeroAndOneHop) {
  HandScene h;
  EXPECT_EQ(A(P(QaType::Exist, F(C::Car, S::Moving)), h.graph), "yes");
  EXPECT_EQ(A(P(QaType::Exist, F(C::Truck, S::Moving)), h.graph), "no");
  EXPECT_EQ(A(P(QaType::Exist, F(C::Bus)), h.graph), "no");  // outside the grid
  EXPECT_EQ(A(H1(P(QaType::Exist, F(C::Car)), R::FrontLeft), h.graph), "yes");
  EXPECT_EQ(A(H1(P(QaType::Exist, F(C::Car)), R::Back), h.graph), "no");
  EXPECT_EQ(A(H1(P(QaType::Exist, F(C::Car)), R::Front, F(C::Truck)), h.graph), "yes");
}

TEST(QaProgram, CountZeroAndOneHop) {
  HandScene h;
  EXPECT_EQ(A(P(QaType::Count, F(C::Car)), h.graph), "2");
  EXPECT_EQ(A(P(QaType::Count, F(kNone)), h.graph), "6");
  EXPECT_EQ(A(P(QaType::Count, F(C::Car, S::Parked)), h.graph), "1");
  EXPECT_EQ(A(P(QaType::Count, F(C::Barrier)), h.graph), "0");
  // Seen from the truck (-10, 0) both cars are in front (0 and 26.6 deg).
  EXPECT_EQ(A(H1(P(QaType::Count, F(C::Car)), R::Front, F(C::Truck)), h.graph), "2");
  EXPECT_EQ(A(H1(P(QaType::Count, F(kNone)), R::FrontLeft), h.graph), "1");
  // The referent is not its own target: things in front of the truck are the two cars and the
  // pedestrian (15, -5) = -18 deg; the truck is not counted.
  EXPECT_EQ(A(H1(P(QaType::Count, F(kNone)), R::Front, F(C::Truck)), h.graph), "3");
}

TEST(QaProgram, ObjectZeroAndOneHop) {
  HandScene h;
  EXPECT_EQ(A(P(QaType::Object, F(kNone, S::Standing)), h.graph), "pedestrian");
  EXPECT_EQ(A(P(QaType::Object, F(kNone, S::Moving)), h.graph), "car");
  EXPECT_EQ(A(P(QaType::Object, F(kNone, S::WithRider)), h.graph), "bicycle");
  EXPECT_EQ(A(H1(P(QaType::Object, F(kNone)), R::BackLeft), h.graph), "traffic cone");
  EXPECT_EQ(A(H1(P(QaType::Object, F(kNone)), R::Front), h.graph), "car");
  // Not unique: six things.
  EXPECT_EQ(A(P(QaType::Object, F(kNone)), h.graph), "<not asked>");
  // Asking the class a filter already names is not a question.
  EXPECT_EQ(A(P(QaType::Object, F(C::Truck)), h.graph), "<not asked>");
}

TEST(QaProgram, StatusZeroAndOneHop) {
  HandScene h;
  EXPECT_EQ(A(P(QaType::Status, F(C::Truck)), h.graph), "stopped");
  EXPECT_EQ(A(P(QaType::Status, F(C::Bicycle)), h.graph), "with rider");
  EXPECT_EQ(A(H1(P(QaType::Status, F(C::Car)), R::FrontLeft), h.graph), "parked");
  EXPECT_EQ(A(H1(P(QaType::Status, F(C::Pedestrian)), R::FrontRight), h.graph), "standing");
  EXPECT_EQ(A(H1(P(QaType::Status, F(C::Car)), R::Back, F(kNone, S::WithRider)), h.graph),
            "<not asked>");                                                    // nothing there
  EXPECT_EQ(A(P(QaType::Status, F(C::Car)), h.graph), "<not asked>");          // two cars
  EXPECT_EQ(A(P(QaType::Status, F(C::TrafficCone)), h.graph), "<not asked>");  // no statuses
  EXPECT_EQ(A(P(QaType::Status, F(C::Bus)), h.graph), "<not asked>");          // none in view
  EXPECT_EQ(A(H1(P(QaType::Status, F(C::Car)), R::Front, F(C::Truck)), h.graph),
            "<not asked>");  // two cars in front of the truck
}

TEST(QaProgram, ComparisonZeroAndOneHop) {
  HandScene h;
  EXPECT_EQ(A(Cmp(Attribute::Status, F(C::Truck), F(C::Pedestrian)), h.graph), "no");
  EXPECT_EQ(A(Cmp(Attribute::Class, F(kNone, S::Moving), F(kNone, S::Parked)), h.graph), "yes");
  EXPECT_EQ(A(Cmp(Attribute::Class, F(kNone, S::Standing), F(kNone, S::Stopped)), h.graph), "no");
  EXPECT_EQ(A(H1(Cmp(Attribute::Status, F(C::Car), F(C::Truck)), R::FrontLeft), h.graph), "no");
  EXPECT_EQ(A(H1(Cmp(Attribute::Class, F(kNone), F(kNone, S::Standing)), R::BackLeft), h.graph),
            "no");
  EXPECT_EQ(A(H1(Cmp(Attribute::Class, F(kNone), F(kNone, S::Parked)), R::Front), h.graph),
            "yes");  // the car in front (moving) and the parked car
  // The thing in front of me is the moving thing itself: not a comparison.
  EXPECT_EQ(A(H1(Cmp(Attribute::Class, F(kNone), F(kNone, S::Moving)), R::Front), h.graph),
            "<not asked>");
}

TEST(QaProgram, UniquenessAndImpossibility) {
  HandScene h;
  // Referent "the car" is not unique.
  EXPECT_EQ(A(H1(P(QaType::Exist, F(C::Truck)), R::Back, F(C::Car)), h.graph), "<not asked>");
  // A referent that is not in view.
  EXPECT_EQ(A(H1(P(QaType::Exist, F(C::Car)), R::Back, F(C::Bus)), h.graph), "<not asked>");
  // Impossible pairs are never asked, whatever the scene holds.
  EXPECT_EQ(A(P(QaType::Exist, F(C::TrafficCone, S::Moving)), h.graph), "<not asked>");
  EXPECT_EQ(A(P(QaType::Count, F(C::Pedestrian, S::Parked)), h.graph), "<not asked>");
  EXPECT_EQ(A(P(QaType::Exist, F(C::Bicycle, S::Stopped)), h.graph), "<not asked>");
  EXPECT_EQ(A(H1(P(QaType::Exist, F(C::Car)), R::Back, F(C::Barrier, S::Moving)), h.graph),
            "<not asked>");
  // Comparing an object with itself is not a question.
  EXPECT_EQ(A(Cmp(Attribute::Class, F(kNone, S::Moving), F(kNone, S::Moving)), h.graph),
            "<not asked>");
  EXPECT_FALSE(status_possible(C::Barrier, S::Moving));
  EXPECT_TRUE(status_possible(C::Pedestrian, S::NotStanding));
  EXPECT_FALSE(status_possible(C::Pedestrian, S::Parked));
  EXPECT_TRUE(status_possible(C::Motorcycle, S::WithoutRider));
}

TEST(QaProgram, UnknownStatusesSkipStatusQuestionsOnly) {
  HandScene h;
  h.scene.frames[0].agents.push_back(agent(C::Car, S::None, -20, -20));  // back right, no status
  h.scene.frames[0].agents.push_back(agent(C::Pedestrian, S::Parked, -20, 20));  // impossible
  const SceneGraph g = build_scene_graph(h.scene, h.scene.frames[0]);
  EXPECT_EQ(g.impossible_statuses, 1);
  EXPECT_EQ(g.objects.back().status, S::None);  // kept, status unknown
  EXPECT_EQ(A(P(QaType::Count, F(C::Car)), g), "3");
  EXPECT_EQ(A(P(QaType::Count, F(C::Car, S::Moving)), g), "<not asked>");
  EXPECT_EQ(A(P(QaType::Exist, F(kNone, S::Moving)), g), "<not asked>");
  // Truck statuses are all known: still asked.
  EXPECT_EQ(A(P(QaType::Exist, F(C::Truck, S::Stopped)), g), "yes");
  // The unique car to the back right has no status.
  EXPECT_EQ(A(H1(P(QaType::Status, F(C::Car)), R::BackRight), g), "<not asked>");
  EXPECT_EQ(A(H1(P(QaType::Object, F(kNone)), R::BackRight), g), "<not asked>");  // two things
  EXPECT_EQ(A(H1(Cmp(Attribute::Status, F(C::Car), F(C::Truck)), R::BackRight), g), "<not asked>");
  EXPECT_EQ(A(H1(Cmp(Attribute::Class, F(kNone), F(C::Truck)), R::BackLeft), g), "<not asked>");
}

TEST(QaProgram, AnswersComeFromTheThirtyWordVocabulary) {
  const auto& v = answer_vocabulary();
  EXPECT_EQ(v.size(), 30u);
  for (const char* a : {"0", "10", "yes", "no", "construction vehicle", "traffic cone",
                        "not standing", "without rider"})
    EXPECT_TRUE(in_answer_vocabulary(a)) << a;
  EXPECT_FALSE(in_answer_vocabulary("11"));
  EXPECT_FALSE(in_answer_vocabulary("construction_vehicle"));
}

TEST(QaProgram, JsonRoundTripAndErrors) {
  QaProgram p =
      H1(Cmp(Attribute::Status, F(C::Car), F(C::Pedestrian)), R::BackLeft, F(C::Truck, S::Stopped));
  const std::string j = program_json(p);
  const QaProgram r = program_from_json(j, "q.json question 3");
  EXPECT_EQ(program_json(r), j);
  EXPECT_NE(j.find("\"referent\":{\"class\":\"truck\",\"status\":\"stopped\"}"), std::string::npos)
      << j;
  EXPECT_THROW(program_from_json("{\"type\": \"exist\"}", "q.json"), Error);
  EXPECT_THROW(program_from_json("{\"type\": \"sing\", \"hop\": 0}", "q.json"), Error);
  try {
    program_from_json(R"({"type":"exist","hop":0,"target":{"class":"spaceship","status":null}})",
                      "q.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("q.json: program names unknown class"), std::string::npos);
  }
}

TEST(QaTemplates, PhrasesEveryTypeAndHop) {
  EXPECT_EQ(phrase_question(P(QaType::Exist, F(C::Truck, S::Moving)), 0),
            "Are there any moving trucks?");
  EXPECT_EQ(phrase_question(P(QaType::Count, F(C::Car, S::Parked)), 0),
            "How many parked cars are there?");
  EXPECT_EQ(phrase_question(H1(P(QaType::Status, F(C::Bus)), R::FrontLeft), 0),
            "What status is the bus to the front left of me?");
  EXPECT_EQ(phrase_question(H1(Cmp(Attribute::Status, F(C::Truck), F(C::Trailer)), R::Back), 2),
            "There is a trailer; is it the same status as the truck to the back of me?");
  EXPECT_EQ(phrase_question(H1(P(QaType::Object, F(kNone, S::WithRider)), R::Front,
                               F(C::Pedestrian, S::NotStanding)),
                            0),
            "What is the thing with a rider to the front of the pedestrian that is not standing?");
  EXPECT_EQ(phrase_question(P(QaType::Exist, F(C::Pedestrian, S::NotStanding)), 0),
            "Are there any pedestrians that are not standing?");
  EXPECT_EQ(phrase_question(P(QaType::Exist, F(C::ConstructionVehicle)), 1),
            "Is there a construction vehicle?");
  for (QaType t : {QaType::Exist, QaType::Count, QaType::Object, QaType::Status}) {
    EXPECT_GE(template_count(P(t, F(C::Car))), 3);
    // Each phrasing differs.
    std::set<std::string> texts;
    for (int i = 0; i < template_count(P(t, F(C::Car))); ++i)
      texts.insert(phrase_question(H1(P(t, F(C::Car)), R::Back), i));
    EXPECT_EQ(int(texts.size()), template_count(P(t, F(C::Car))));
  }
}

}  // namespace
}  // namespace occ::language
