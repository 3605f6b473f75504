#include "analysis/report.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"
#include "scenes/classes.h"

namespace occ {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kHorizonNames[4] = {"1s", "2s", "3s", "Avg"};

std::string fmt(double v, int precision = 2) {
  if (std::isnan(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}

std::string pad(const std::string& s, size_t width, bool left = false) {
  if (s.size() >= width) return s;
  return left ? s + std::string(width - s.size(), ' ') : std::string(width - s.size(), ' ') + s;
}

std::array<double, 4> as_array(const HorizonColumns& c) {
  return {c.s1, c.s2, c.s3, c.avg};
}

// Per-step series as percentages.
std::vector<double> miou_series(const OccupancyMetrics& m) {
  std::vector<double> v;
  for (int t = 0; t < m.steps(); ++t) v.push_back(100 * m.scores(t).miou);
  return v;
}
std::vector<double> iou_series(const OccupancyMetrics& m) {
  std::vector<double> v;
  for (int t = 0; t < m.steps(); ++t) v.push_back(100 * m.scores(t).iou);
  return v;
}
std::vector<double> class_series(const OccupancyMetrics& m, int c) {
  std::vector<double> v;
  for (int t = 0; t < m.steps(); ++t) v.push_back(100 * m.scores(t).class_iou[size_t(c)]);
  return v;
}

HorizonColumns mean_of_three(double a, double b, double c) {
  return {a, b, c, (a + b + c) / 3};
}

HorizonColumns l2_columns(const PlanningMetrics& p, PlanningConvention conv) {
  return mean_of_three(p.l2(1, conv), p.l2(2, conv), p.l2(3, conv));
}
HorizonColumns collision_columns(const PlanningMetrics& p, PlanningConvention conv, ObstacleSet s) {
  return mean_of_three(100 * p.collision(1, conv, s), 100 * p.collision(2, conv, s),
                       100 * p.collision(3, conv, s));
}

double recon_miou(const EvalReport& r) {
  return r.reconstruction ? 100 * r.reconstruction->occupancy.scores(0).miou : kNaN;
}
double recon_iou(const EvalReport& r) {
  return r.reconstruction ? 100 * r.reconstruction->occupancy.scores(0).iou : kNaN;
}

std::string method_label(const EvalReport& r) {
  return r.method.empty() ? "forecast" : r.method;
}

double json_number(double v) {
  return v;
}
nlohmann::json num(double v) {
  if (std::isnan(v)) return nullptr;  // JSON has no NaN
  return json_number(v);
}
nlohmann::json columns_json(const HorizonColumns& c) {
  return {{"1s", num(c.s1)}, {"2s", num(c.s2)}, {"3s", num(c.s3)}, {"avg", num(c.avg)}};
}

std::string latex_escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '_' || ch == '&' || ch == '%' || ch == '#' || ch == '$') out += '\\';
    out += ch;
  }
  return out;
}

}  // namespace

HorizonColumns horizon_columns(const std::vector<double>& s) {
  auto at = [&](size_t i) { return i < s.size() ? s[i] : kNaN; };
  return mean_of_three(at(1), at(3), at(5));
}

std::string report_text(const EvalReport& r) {
  std::ostringstream o;
  if (r.forecast || r.reconstruction)
    o << "Metric convention: " << convention_description(r.convention) << "\n";
  if (r.forecast) {
    const ForecastEvaluation& f = *r.forecast;
    o << "Forecasts: method \"" << method_label(r) << "\" from " << r.forecast_dir << ", "
      << f.samples << " samples of split " << f.split << " (" << f.manifest.history_frames
      << " observed frames, " << f.manifest.horizon << " future steps), " << fmt(f.seconds, 1)
      << " s\n";
  }
  if (r.reconstruction)
    o << "Reconstruction: " << r.reconstruction->frames << " frames from " << r.recon_dir
      << (r.reconstruction->missing ? " (" + std::to_string(r.reconstruction->missing) +
                                          " frames of the split have no reconstruction)"
                                    : std::string())
      << "\n";
  if (r.forecast || r.reconstruction) {
    o << "\n4D occupancy forecasting (%)\n";
    o << pad("", 8, true) << pad("Recon.", 8) << "  |" << pad("1s", 8) << pad("2s", 8)
      << pad("3s", 8) << pad("Avg", 8) << "\n";
    auto row = [&](const char* name, double recon, const std::vector<double>& series) {
      o << pad(name, 8, true) << pad(fmt(recon), 8) << "  |";
      const auto c = as_array(horizon_columns(series));
      for (double v : c) o << pad(fmt(v), 8);
      o << "\n";
    };
    std::vector<double> none;
    row("mIoU", recon_miou(r), r.forecast ? miou_series(r.forecast->occupancy) : none);
    row("IoU", recon_iou(r), r.forecast ? iou_series(r.forecast->occupancy) : none);
  }
  if (r.forecast) {
    const OccupancyMetrics& m = r.forecast->occupancy;
    o << "\nPer-step (%):" << pad("step", 7);
    for (int t = 0; t < m.steps(); ++t) o << pad(fmt((t + 1) * kStepSeconds, 1) + "s", 8);
    o << "\n" << pad("mIoU", 20, true);
    for (double v : miou_series(m)) o << pad(fmt(v), 8);
    o << "\n" << pad("IoU", 20, true);
    for (double v : iou_series(m)) o << pad(fmt(v), 8);
    o << "\n\nPer-class IoU (%)" << pad("1s", 11) << pad("2s", 8) << pad("3s", 8) << pad("Avg", 8)
      << "\n";
    for (int c = 0; c < kNumSemanticClasses; ++c) {
      o << pad(std::string(class_name(c)), 20, true);
      for (double v : as_array(horizon_columns(class_series(m, c)))) o << pad(fmt(v), 8);
      o << "\n";
    }
  }
  if (r.forecast && r.forecast->has_planning) {
    const PlanningMetrics& p = r.forecast->planning;
    o << "\nMotion planning (" << planning_convention_description(r.planning_convention) << ")\n";
    if (r.forecast->samples_without_trajectory)
      o << "  " << r.forecast->samples_without_trajectory
        << " samples have no ground-truth ego trajectory and are not scored\n";
    o << pad("", 28, true) << pad("1s", 8) << pad("2s", 8) << pad("3s", 8) << pad("Avg", 8) << "\n";
    auto row = [&](const std::string& name, const HorizonColumns& c) {
      o << pad(name, 28, true);
      for (double v : as_array(c)) o << pad(fmt(v), 8);
      o << "\n";
    };
    row("L2 (m)", l2_columns(p, r.planning_convention));
    row("Coll. (%) vehicles+peds",
        collision_columns(p, r.planning_convention, ObstacleSet::VehiclesAndPedestrians));
    row("Coll. (%) vehicles only",
        collision_columns(p, r.planning_convention, ObstacleSet::VehiclesOnly));
  }
  if (r.qa) {
    const QaAccuracy& q = *r.qa;
    o << (o.tellp() > 0 ? "\n" : "") << "NuScenes-QA accuracy (%) from " << r.qa_file << "\n";
    o << pad("", 12, true) << pad("H0", 8) << pad("H1", 8) << pad("all", 8) << "\n";
    for (int t = 0; t < kNumQaTypes; ++t) {
      o << pad(std::string(qa_type_name(QaType(t))), 12, true);
      for (int h = 0; h < 3; ++h)
        o << pad(fmt(100 * q.by_type[size_t(t)][size_t(h)].accuracy(), 1), 8);
      o << "\n";
    }
    o << pad("overall", 12, true) << pad(fmt(100 * q.overall.accuracy(), 1), 24) << "  ("
      << q.overall.correct << " / " << q.overall.total << " questions"
      << (q.missing ? ", " + std::to_string(q.missing) + " unanswered" : std::string()) << ")\n";
  }
  return o.str();
}

std::string report_json(const EvalReport& r) {
  nlohmann::ordered_json j;
  j["method"] = method_label(r);
  j["dataset"] = r.dataset;
  j["convention"] = {
      {"occupancy", convention_name(r.convention)},
      {"occupancy_description", convention_description(r.convention)},
      {"planning", planning_convention_name(r.planning_convention)},
      {"planning_description", planning_convention_description(r.planning_convention)}};
  j["units"] = "mIoU, IoU, collision in percent; L2 in metres";
  if (r.reconstruction) {
    const auto& rc = *r.reconstruction;
    const StepScores s = rc.occupancy.scores(0);
    nlohmann::ordered_json cls;
    for (int c = 0; c < kNumSemanticClasses; ++c)
      cls[std::string(class_name(c))] = num(100 * s.class_iou[size_t(c)]);
    j["reconstruction"] = {{"dir", r.recon_dir},
                           {"frames", rc.frames},
                           {"missing", rc.missing},
                           {"miou", num(100 * s.miou)},
                           {"iou", num(100 * s.iou)},
                           {"class_iou", cls},
                           {"confusion", rc.occupancy.confusion(0).counts}};
  }
  if (r.forecast) {
    const ForecastEvaluation& f = *r.forecast;
    const OccupancyMetrics& m = f.occupancy;
    nlohmann::ordered_json fj;
    fj["dir"] = r.forecast_dir;
    fj["manifest_method"] = f.manifest.method;
    fj["notes"] = f.manifest.notes;
    fj["split"] = f.split;
    fj["samples"] = f.samples;
    fj["samples_without_trajectory"] = f.samples_without_trajectory;
    fj["history_frames"] = f.manifest.history_frames;
    fj["horizon"] = f.manifest.horizon;
    fj["seconds"] = f.seconds;
    fj["miou"] = columns_json(horizon_columns(miou_series(m)));
    fj["iou"] = columns_json(horizon_columns(iou_series(m)));
    nlohmann::ordered_json steps = nlohmann::ordered_json::array();
    for (int t = 0; t < m.steps(); ++t) {
      const StepScores s = m.scores(t);
      nlohmann::ordered_json cls;
      for (int c = 0; c < kNumSemanticClasses; ++c)
        cls[std::string(class_name(c))] = num(100 * s.class_iou[size_t(c)]);
      nlohmann::ordered_json sj = {{"time_s", (t + 1) * kStepSeconds},
                                   {"miou", num(100 * s.miou)},
                                   {"iou", num(100 * s.iou)},
                                   {"frames", s.frames},
                                   {"voxels", s.voxels},
                                   {"class_iou", cls},
                                   {"confusion", m.confusion(t).counts}};
      if (f.has_planning) {
        sj["l2_m"] = num(f.planning.l2_step(t));
        sj["collision_vehicles_pedestrians"] =
            num(100 * f.planning.collision_step(t, ObstacleSet::VehiclesAndPedestrians));
        sj["collision_vehicles"] =
            num(100 * f.planning.collision_step(t, ObstacleSet::VehiclesOnly));
        sj["gt_collisions_vehicles_pedestrians"] =
            f.planning.gt_collisions(t, ObstacleSet::VehiclesAndPedestrians);
        sj["gt_collisions_vehicles"] = f.planning.gt_collisions(t, ObstacleSet::VehiclesOnly);
      }
      steps.push_back(sj);
    }
    fj["steps"] = steps;
    fj["confusion_layout"] =
        "row-major 18 x 18, rows = ground truth class 0..17, columns = prediction";
    if (f.has_planning) {
      const PlanningMetrics& p = f.planning;
      nlohmann::ordered_json pj;
      for (PlanningConvention pc : {PlanningConvention::AtTime, PlanningConvention::AverageUpTo}) {
        pj[std::string(planning_convention_name(pc))] = {
            {"l2_m", columns_json(l2_columns(p, pc))},
            {"collision_vehicles_pedestrians",
             columns_json(collision_columns(p, pc, ObstacleSet::VehiclesAndPedestrians))},
            {"collision_vehicles",
             columns_json(collision_columns(p, pc, ObstacleSet::VehiclesOnly))}};
      }
      fj["planning"] = pj;
    }
    j["forecast"] = fj;
  }
  if (r.qa) {
    const QaAccuracy& q = *r.qa;
    nlohmann::ordered_json qj;
    qj["file"] = r.qa_file;
    for (int t = 0; t < kNumQaTypes; ++t) {
      const auto& bt = q.by_type[size_t(t)];
      qj[std::string(qa_type_name(QaType(t)))] = {{"h0", num(100 * bt[0].accuracy())},
                                                  {"h1", num(100 * bt[1].accuracy())},
                                                  {"all", num(100 * bt[2].accuracy())},
                                                  {"questions", bt[2].total}};
    }
    qj["overall"] = num(100 * q.overall.accuracy());
    qj["questions"] = q.overall.total;
    qj["unanswered"] = q.missing;
    j["qa"] = qj;
  }
  return j.dump(2) + "\n";
}

std::string report_csv(const EvalReport& r) {
  std::ostringstream o;
  o << "method,convention,planning_convention,section,metric,horizon,class,value\n";
  const std::string head = method_label(r) + "," + std::string(convention_name(r.convention)) +
                           "," + std::string(planning_convention_name(r.planning_convention)) + ",";
  auto line = [&](const char* section, const std::string& metric, const std::string& horizon,
                  const std::string& cls, double v) {
    o << head << section << "," << metric << "," << horizon << "," << cls << ","
      << (std::isnan(v) ? std::string() : fmt(v, 4)) << "\n";
  };
  if (r.reconstruction) {
    const StepScores s = r.reconstruction->occupancy.scores(0);
    line("reconstruction", "miou", "recon", "", 100 * s.miou);
    line("reconstruction", "iou", "recon", "", 100 * s.iou);
    for (int c = 0; c < kNumSemanticClasses; ++c)
      line("reconstruction", "class_iou", "recon", std::string(class_name(c)),
           100 * s.class_iou[size_t(c)]);
  }
  if (r.forecast) {
    const OccupancyMetrics& m = r.forecast->occupancy;
    const auto mi = as_array(horizon_columns(miou_series(m)));
    const auto io = as_array(horizon_columns(iou_series(m)));
    for (int h = 0; h < 4; ++h) {
      line("forecasting", "miou", kHorizonNames[h], "", mi[size_t(h)]);
      line("forecasting", "iou", kHorizonNames[h], "", io[size_t(h)]);
    }
    for (int c = 0; c < kNumSemanticClasses; ++c) {
      const auto cc = as_array(horizon_columns(class_series(m, c)));
      for (int h = 0; h < 4; ++h)
        line("forecasting", "class_iou", kHorizonNames[h], std::string(class_name(c)),
             cc[size_t(h)]);
    }
    if (r.forecast->has_planning) {
      const PlanningMetrics& p = r.forecast->planning;
      const auto l2 = as_array(l2_columns(p, r.planning_convention));
      const auto cvp = as_array(
          collision_columns(p, r.planning_convention, ObstacleSet::VehiclesAndPedestrians));
      const auto cv =
          as_array(collision_columns(p, r.planning_convention, ObstacleSet::VehiclesOnly));
      for (int h = 0; h < 4; ++h) {
        line("planning", "l2_m", kHorizonNames[h], "", l2[size_t(h)]);
        line("planning", "collision_vehicles_pedestrians", kHorizonNames[h], "", cvp[size_t(h)]);
        line("planning", "collision_vehicles", kHorizonNames[h], "", cv[size_t(h)]);
      }
    }
  }
  if (r.qa) {
    const char* hops[3] = {"h0", "h1", "all"};
    for (int t = 0; t < kNumQaTypes; ++t)
      for (int h = 0; h < 3; ++h)
        line("qa", std::string(qa_type_name(QaType(t))), hops[h], "",
             100 * r.qa->by_type[size_t(t)][size_t(h)].accuracy());
    line("qa", "overall", "all", "", 100 * r.qa->overall.accuracy());
  }
  return o.str();
}

std::string report_markdown(const EvalReport& r) {
  std::ostringstream o;
  o << "# Evaluation: " << method_label(r) << "\n\n";
  o << "- Dataset: `" << r.dataset << "`\n";
  o << "- Occupancy metrics: " << convention_description(r.convention) << "\n";
  if (r.forecast)
    o << "- Forecasts: `" << r.forecast_dir << "`, " << r.forecast->samples << " samples of split "
      << r.forecast->split
      << "\n- Planning: " << planning_convention_description(r.planning_convention) << "\n";
  if (r.reconstruction)
    o << "- Reconstruction: `" << r.recon_dir << "`, " << r.reconstruction->frames << " frames\n";
  if (r.forecast || r.reconstruction) {
    o << "\n## 4D occupancy forecasting\n\n";
    o << "| Method | mIoU Recon. | mIoU 1s | mIoU 2s | mIoU 3s | mIoU Avg | IoU Recon. | IoU 1s | "
         "IoU 2s | IoU 3s | IoU Avg |\n";
    o << "|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::vector<double> none;
    const auto mi =
        as_array(horizon_columns(r.forecast ? miou_series(r.forecast->occupancy) : none));
    const auto io =
        as_array(horizon_columns(r.forecast ? iou_series(r.forecast->occupancy) : none));
    o << "| " << method_label(r) << " | " << fmt(recon_miou(r));
    for (double v : mi) o << " | " << fmt(v);
    o << " | " << fmt(recon_iou(r));
    for (double v : io) o << " | " << fmt(v);
    o << " |\n";
  }
  if (r.forecast) {
    const OccupancyMetrics& m = r.forecast->occupancy;
    o << "\n### Per-class IoU (%)\n\n| Class | 1s | 2s | 3s | Avg |\n|---|---|---|---|---|\n";
    for (int c = 0; c < kNumSemanticClasses; ++c) {
      o << "| " << class_name(c);
      for (double v : as_array(horizon_columns(class_series(m, c)))) o << " | " << fmt(v);
      o << " |\n";
    }
  }
  if (r.forecast && r.forecast->has_planning) {
    const PlanningMetrics& p = r.forecast->planning;
    o << "\n## Motion planning\n\n";
    o << "| Method | L2 1s | L2 2s | L2 3s | L2 Avg | Coll. 1s | Coll. 2s | Coll. 3s | Coll. Avg "
         "|\n";
    o << "|---|---|---|---|---|---|---|---|---|\n";
    const auto l2 = as_array(l2_columns(p, r.planning_convention));
    for (ObstacleSet s : {ObstacleSet::VehiclesAndPedestrians, ObstacleSet::VehiclesOnly}) {
      o << "| " << method_label(r) << " (obstacles: " << obstacle_set_name(s) << ")";
      for (double v : l2) o << " | " << fmt(v);
      for (double v : as_array(collision_columns(p, r.planning_convention, s)))
        o << " | " << fmt(v);
      o << " |\n";
    }
    o << "\nL2 in metres, collision in %.\n";
  }
  if (r.qa) {
    o << "\n## NuScenes-QA (`" << r.qa_file << "`)\n\n| Method";
    for (int t = 0; t < kNumQaTypes; ++t)
      for (const char* h : {"h0", "h1", "all"}) o << " | " << qa_type_name(QaType(t)) << " " << h;
    o << " | acc |\n|---";
    for (int i = 0; i < 3 * kNumQaTypes + 1; ++i) o << "|---";
    o << "|\n| " << method_label(r);
    for (int t = 0; t < kNumQaTypes; ++t)
      for (int h = 0; h < 3; ++h)
        o << " | " << fmt(100 * r.qa->by_type[size_t(t)][size_t(h)].accuracy(), 1);
    o << " | " << fmt(100 * r.qa->overall.accuracy(), 1) << " |\n";
  }
  return o.str();
}

std::string report_latex(const EvalReport& r) {
  std::ostringstream o;
  const std::string name = latex_escape(method_label(r));
  o << "% occ eval: " << latex_escape(convention_description(r.convention)) << "\n"
    << "% needs \\usepackage{multirow}\n";
  if (r.forecast || r.reconstruction) {
    std::vector<double> none;
    const auto mi =
        as_array(horizon_columns(r.forecast ? miou_series(r.forecast->occupancy) : none));
    const auto io =
        as_array(horizon_columns(r.forecast ? iou_series(r.forecast->occupancy) : none));
    o << "\\begin{table*}[!h]\n\\centering\n\\begin{tabular}{l|c|ccccc|ccccc}\n\\cline{1-12}\n"
      << "\\multirow{2}{*}{Method} & \\multirow{2}{*}{Input} & "
         "\\multicolumn{5}{c|}{MIOU(\\%)$\\uparrow$} & "
         "\\multicolumn{5}{c}{IOU(\\%)$\\uparrow$} \\\\\n"
      << " &  & Recon. & 1s & 2s & 3s & Avg. & Recon. & 1s & 2s & 3s & Avg. \\\\\n\\cline{1-12}\n";
    o << name << " & Occ & " << fmt(recon_miou(r));
    for (double v : mi) o << " & " << fmt(v);
    o << " & " << fmt(recon_iou(r));
    for (double v : io) o << " & " << fmt(v);
    o << " \\\\\n\\cline{1-12}\n\\end{tabular}\n\\caption{4D occupancy forecasting ("
      << (r.convention == MetricConvention::OccWorld
              ? "OccWorld convention: no visibility mask, absent classes score 1"
              : "Occ3D convention: camera mask, nanmean over classes")
      << ").}\n"
      << "\\label{tab:forecasting}\n\\end{table*}\n\n";
  }
  if (r.forecast && r.forecast->has_planning) {
    const PlanningMetrics& p = r.forecast->planning;
    o << "\\begin{table*}[!h]\n\\centering\n\\begin{tabular}{l|cc|cccc|cccc}\n\\cline{1-11}\n"
      << "\\multirow{2}{*}{Method} & \\multirow{2}{*}{Input} & \\multirow{2}{*}{Sup.} & "
         "\\multicolumn{4}{c|}{L2(m)$\\downarrow$} & \\multicolumn{4}{c}{Coll.(\\%)$\\downarrow$} "
         "\\\\\n"
      << "& & & 1s & 2s & 3s & Avg. & 1s & 2s & 3s & Avg. \\\\\n\\cline{1-11}\n";
    o << name << " & Occ & None";
    for (double v : as_array(l2_columns(p, r.planning_convention))) o << " & " << fmt(v);
    for (double v :
         as_array(collision_columns(p, r.planning_convention, ObstacleSet::VehiclesAndPedestrians)))
      o << " & " << fmt(v);
    o << " \\\\\n\\cline{1-11}\n\\end{tabular}\n\\caption{Motion planning: L2 and collision "
      << (r.planning_convention == PlanningConvention::AtTime
              ? "at t (UniAD convention)"
              : "averaged up to t (ST-P3 convention)")
      << "; collisions with vehicles and pedestrians.}\n\\label{tab:planning}\n\\end{table*}\n\n";
  }
  if (r.qa) {
    o << "\\begin{table*}[!h]\n\\centering\n\\begin{tabular}{c|c|ccc|ccc|ccc|ccc|ccc|c}\n\\hline\n"
      << "\\multirow{2}{*}{Method} & \\multirow{2}{*}{input}";
    for (int t = 0; t < kNumQaTypes; ++t)
      o << " & \\multicolumn{3}{c|}{" << qa_type_name(QaType(t)) << "(\\%)$\\uparrow$}";
    o << " & \\multirow{2}{*}{acc(\\%)$\\uparrow$} \\\\\n &";
    for (int t = 0; t < kNumQaTypes; ++t) o << " & h0 & h1 & all";
    o << " & \\\\ \\hline\n" << name << " & Occ";
    for (int t = 0; t < kNumQaTypes; ++t)
      for (int h = 0; h < 3; ++h)
        o << " & " << fmt(100 * r.qa->by_type[size_t(t)][size_t(h)].accuracy(), 1);
    o << " & " << fmt(100 * r.qa->overall.accuracy(), 1)
      << " \\\\ \\hline\n\\end{tabular}\n\\caption{NuScenes-QA accuracy.}\n\\end{table*}\n";
  }
  return o.str();
}

std::vector<std::filesystem::path> write_reports(const EvalReport& r,
                                                 const std::filesystem::path& out_dir,
                                                 std::string_view stem) {
  std::vector<std::filesystem::path> paths;
  const std::string s(stem);
  const std::pair<const char*, std::string> files[] = {{".json", report_json(r)},
                                                       {".csv", report_csv(r)},
                                                       {".md", report_markdown(r)},
                                                       {".tex", report_latex(r)}};
  for (const auto& [ext, text] : files) {
    const auto path = out_dir / (s + ext);
    write_text_atomic(path, text);
    paths.push_back(path);
  }
  return paths;
}

}  // namespace occ
