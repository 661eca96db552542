// Renders bench.md from the Google Benchmark JSON files of one run (bench/run): a ratio table
// and a detail table per family, ratios computed from this run only (medians when the run has
// repetitions), GFLOP/s from the "flops" counter, and the issue's targets checked (reported,
// never asserted). Usage: bench_report --out bench.md [--note TEXT]... file.json...
// Exit status: 0, or 1 when a benchmark reported an error (a failed correctness check) or an
// input could not be read.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

using nlohmann::json;

struct Result {
  double real_ns = NAN;
  double cpu_ns = NAN;
  double cv = NAN;  // coefficient of variation of real time over repetitions
  double flops = NAN;
  double allocs = NAN;
  long iterations = 0;
  int repetitions = 1;
  double solver_iterations = NAN;  // solvers_benchmark counters
  double cost = NAN;
  bool median = false;
  std::string error;
};

bool g_use_cpu = true;
double Basis(const Result& r) { return g_use_cpu ? r.cpu_ns : r.real_ns; }
const char* BasisName() { return g_use_cpu ? "CPU time" : "real time"; }

struct Variant {
  std::string suffix;
  std::string label;
};

struct Family {
  std::string title;
  std::string prefix;  // BM_<prefix><variant suffix>[/arg]
  std::string arg_name;
  std::vector<Variant> variants;
  std::string reference;  // suffix of the variant every ratio divides by
  std::string what;
};

const std::vector<Family>& Families() {
  static const std::vector<Family> families = {
      {"Critic output-layer update",
       "CriticOutputUpdate",
       "h",
       {{"Structured", "structured σΔe_cᵀ/‖σ‖²"},
        {"Literal", "literal, COD"},
        {"EigenKron", "Eigen KroneckerProduct, COD"},
        {"LiteralSvd", "literal, JacobiSVD"},
        {"LiteralMinNorm", "dense ∇⁺ (COD), no 𝔖"}},
       "Structured",
       "(σ, Δe_c) → ΔW_co, m = 6. Literal: ∇_o = I_m ⊗ σᵀ formed, 𝔖 = 2∇ᵀ∇ formed, "
       "2·𝔖⁺∇ᵀΔe_c (the appendix's eq. 37, consistent factor)."},
      {"Critic input-layer update",
       "CriticInputUpdate",
       "h",
       {{"Structured", "structured e(M⁺Δe_c)ᵀ/‖e‖²"},
        {"Literal", "literal, COD"},
        {"EigenKron", "Eigen KroneckerProduct, COD"},
        {"LiteralSvd", "literal, JacobiSVD"},
        {"LiteralMinNorm", "dense ∇⁺ (COD), no 𝔖"}},
       "Structured",
       "(critic, σ', e, Δe_c) → ΔW_ci, n = 3, m = 6. Literal: ∇_i = W_coᵀ diag(σ')(I_h ⊗ eᵀ) "
       "formed, 𝔖_i = 2∇_iᵀ∇_i formed, 2·𝔖_i⁺∇_iᵀΔe_c. Structured includes forming M."},
      {"Whole control step",
       "ControlStep",
       "h",
       {{"Fixed", "lyapac, fixed-size Eigen"}, {"Dynamic", "same step, dynamic-size Eigen"}},
       "Fixed",
       "KinematicController::Step of the actor-critic controller: FK, Jacobian, feed-forward, "
       "actor, clamping, critic at k and k+1, critic and actor updates; closed loop."},
      {"Kinematics: FK + 6×6 Jacobian",
       "FkJacobian",
       "",
       {{"Lyapac", "lyapac ComputeKinematics"}, {"Kdl", "KDL JntToCart + JntToJac"}},
       "Lyapac",
       "TCP pose and geometric Jacobian, 1024 random configurations cycled."},
      {"Kinematics: FK only",
       "Fk",
       "",
       {{"Lyapac", "lyapac ComputeForwardKinematics"}, {"Kdl", "KDL JntToCart"}},
       "Lyapac",
       "TCP pose only."},
  };
  return families;
}

double ToNs(double t, const std::string& unit) {
  if (unit == "ns") return t;
  if (unit == "us") return t * 1e3;
  if (unit == "ms") return t * 1e6;
  if (unit == "s") return t * 1e9;
  return NAN;
}

std::string Sig(double v, int digits = 3) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

std::string Fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string Time(double ns) {
  if (!std::isfinite(ns)) return "–";
  char buf[64];
  if (ns < 1e3) {
    std::snprintf(buf, sizeof buf, "%.1f ns", ns);
  } else if (ns < 1e6) {
    std::snprintf(buf, sizeof buf, "%.2f µs", ns / 1e3);
  } else if (ns < 1e9) {
    std::snprintf(buf, sizeof buf, "%.2f ms", ns / 1e6);
  } else {
    std::snprintf(buf, sizeof buf, "%.2f s", ns / 1e9);
  }
  return buf;
}

std::string Ratio(double r) {
  if (!std::isfinite(r)) return "–";
  if (r >= 100) return Fixed(r, 0) + "×";
  if (r >= 10) return Fixed(r, 1) + "×";
  return Fixed(r, 2) + "×";
}

struct Run {
  std::map<std::string, Result> results;  // by run name, e.g. BM_ControlStepFixed/15
  std::vector<std::string> order;
  std::vector<std::string> context_lines;
  bool any_error = false;
};

// A number field, NAN when absent or null.
double Num(const json& b, const char* key) {
  const auto it = b.find(key);
  return it != b.end() && it->is_number() ? it->get<double>() : NAN;
}

void Load(const std::string& path, Run* run) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::stringstream text;
  text << in.rdbuf();
  // Google Benchmark writes non-finite values (e.g. the cv of a counter that is always 0) as
  // bare NaN / inf, which is not JSON: read them as null.
  static const std::regex non_finite(R"((:\s*)-?(nan|NaN|inf|Inf|Infinity)\b)");
  const json j = json::parse(std::regex_replace(text.str(), non_finite, "$1null"));
  const json& ctx = j.at("context");
  std::ostringstream os;
  os << "`" << ctx.value("executable", path) << "`: " << ctx.value("date", "?");
  if (ctx.contains("load_avg")) {
    os << ", load average";
    for (const auto& l : ctx["load_avg"]) os << " " << Fixed(l.get<double>(), 2);
  }
  run->context_lines.push_back(os.str());
  if (run->context_lines.size() == 1) {
    std::ostringstream h;
    h << "- host " << ctx.value("host_name", "?") << ", " << ctx.value("num_cpus", 0) << " CPUs at "
      << ctx.value("mhz_per_cpu", 0) << " MHz, CPU scaling "
      << (ctx.value("cpu_scaling_enabled", false) ? "enabled" : "disabled") << "\n"
      << "- compiler " << ctx.value("lyapac_compiler", "?") << ", build type "
      << ctx.value("lyapac_build_type", "?") << ", flags `" << ctx.value("lyapac_cxx_flags", "?")
      << "`, Eigen SIMD: " << ctx.value("eigen_simd", "?") << "\n"
      << "- allocator: " << ctx.value("lyapac_malloc", "?") << "\n"
      << "- lyapac revision " << ctx.value("lyapac_git_revision", "?")
      << ", Google Benchmark library build " << ctx.value("library_build_type", "?")
      << (ctx.value("library_build_type", "") == "debug"
              ? " (Debian's libbenchmark says so; the measured code is built as above)"
              : "");
    run->context_lines.insert(run->context_lines.begin(), h.str());
  }
  // Iteration runs (one per repetition) and aggregates; medians win when present.
  std::map<std::string, std::vector<Result>> reps;
  for (const json& b : j.at("benchmarks")) {
    const std::string name = b.value("run_name", b.value("name", ""));
    const std::string unit = b.value("time_unit", "ns");
    Result r;
    r.real_ns = ToNs(Num(b, "real_time"), unit);
    r.cpu_ns = ToNs(Num(b, "cpu_time"), unit);
    r.flops = Num(b, "flops");
    r.allocs = Num(b, "allocs_per_step");
    r.solver_iterations = Num(b, "solver_iterations");
    r.cost = Num(b, "cost");
    r.iterations = b.value("iterations", 0L);
    r.repetitions = b.value("repetitions", 1);
    if (b.value("error_occurred", false)) {
      r.error = b.value("error_message", "error");
      run->any_error = true;
    }
    if (!run->results.count(name) && !reps.count(name)) run->order.push_back(name);
    const std::string type = b.value("run_type", "iteration");
    if (type == "aggregate") {
      const std::string agg = b.value("aggregate_name", "");
      if (agg == "median") {
        r.median = true;
        const double cv = run->results.count(name) ? run->results[name].cv : NAN;
        r.cv = cv;
        run->results[name] = r;
      } else if (agg == "cv") {
        run->results[name].cv = Num(b, "real_time");  // a fraction, not a time
      }
    } else {
      reps[name].push_back(r);
    }
  }
  for (auto& [name, list] : reps) {
    Result& slot = run->results[name];
    if (slot.median) {
      // The aggregate's "iterations" is the number of repetitions: show a repetition's instead.
      slot.iterations = list.front().iterations;
      for (const Result& r : list)
        if (!r.error.empty()) slot.error = r.error;
      continue;
    }
    const double cv = slot.cv;
    slot = list.front();  // a single repetition
    slot.cv = cv;
    for (const Result& r : list)
      if (!r.error.empty()) slot.error = r.error;
  }
}

// Splits BM_<prefix><suffix>[/arg] for a family; returns the suffix and the argument.
std::optional<std::pair<std::string, std::string>> Match(const Family& f, const std::string& name) {
  const std::string head = "BM_" + f.prefix;
  if (name.rfind(head, 0) != 0) return std::nullopt;
  const std::size_t slash = name.find('/');
  const std::string base = name.substr(0, slash);
  const std::string suffix = base.substr(head.size());
  for (const Variant& v : f.variants)
    if (v.suffix == suffix)
      return std::make_pair(suffix, slash == std::string::npos ? "" : name.substr(slash + 1));
  return std::nullopt;
}

std::string Key(const Family& f, const std::string& suffix, const std::string& arg) {
  return "BM_" + f.prefix + suffix + (arg.empty() ? "" : "/" + arg);
}

void RenderFamily(const Family& f, const Run& run, std::ostream& md) {
  std::vector<std::string> args;
  bool any = false;
  for (const std::string& name : run.order) {
    const auto m = Match(f, name);
    if (!m) continue;
    any = true;
    if (std::find(args.begin(), args.end(), m->second) == args.end()) args.push_back(m->second);
  }
  if (!any) return;
  std::sort(args.begin(), args.end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  auto get = [&](const std::string& suffix, const std::string& arg) -> const Result* {
    const auto it = run.results.find(Key(f, suffix, arg));
    return it == run.results.end() ? nullptr : &it->second;
  };
  md << "\n## " << f.title << "\n\n" << f.what << "\n\n";
  // Ratio table: each variant's time over the reference's, same run.
  const std::string ref_label = [&] {
    for (const Variant& v : f.variants)
      if (v.suffix == f.reference) return v.label;
    return f.reference;
  }();
  md << "Time ratio to " << ref_label << " (" << BasisName() << ", same run):\n\n| "
     << (f.arg_name.empty() ? "case" : f.arg_name) << " | " << f.reference << " " << BasisName()
     << " |";
  std::string sep = "| ---: | ---: |";
  for (const Variant& v : f.variants) {
    if (v.suffix == f.reference) continue;
    md << " " << v.suffix << " / " << f.reference << " |";
    sep += " ---: |";
  }
  md << "\n" << sep << "\n";
  for (const std::string& arg : args) {
    const Result* ref = get(f.reference, arg);
    md << "| " << (arg.empty() ? "–" : arg) << " | " << (ref ? Time(Basis(*ref)) : "–") << " |";
    for (const Variant& v : f.variants) {
      if (v.suffix == f.reference) continue;
      const Result* r = get(v.suffix, arg);
      md << " " << (r && ref ? Ratio(Basis(*r) / Basis(*ref)) : "–") << " |";
    }
    md << "\n";
  }
  // Detail table.
  const bool show_allocs = f.prefix == "ControlStep";
  md << "\n| " << (f.arg_name.empty() ? "case" : f.arg_name)
     << " | variant | real time | CPU time | cv | iterations/rep. | flops/call | GFLOP/s |"
     << (show_allocs ? " allocs/step |" : "")
     << "\n| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |"
     << (show_allocs ? " ---: |" : "") << "\n";
  for (const std::string& arg : args) {
    for (const Variant& v : f.variants) {
      const Result* r = get(v.suffix, arg);
      if (!r) continue;
      md << "| " << (arg.empty() ? "–" : arg) << " | " << v.label << " | ";
      if (!r->error.empty()) {
        md << "**ERROR: " << r->error << "** | | | | | |" << (show_allocs ? " |" : "") << "\n";
        continue;
      }
      md << Time(r->real_ns) << " | " << Time(r->cpu_ns) << " | "
         << (std::isfinite(r->cv) ? Fixed(100.0 * r->cv, 1) + " %" : "–") << " | " << r->iterations
         << " | " << Sig(r->flops, 4) << " | " << Fixed(r->flops / Basis(*r), 2) << " |";
      if (show_allocs) md << " " << Sig(r->allocs, 3) << " |";
      md << "\n";
    }
  }
}

// The ground-truth solvers (solvers_benchmark): rows "<Backend>/<bounded|unconstrained>/<N>",
// one table per problem with each backend's time, solver iterations, time per stage and per
// stage-iteration, the ratio to Riccati and the relative cost difference to Ipopt.
// "<Backend>/<kind>/<N>", optionally with Google Benchmark's "/iterations:K" suffix.
const std::regex& SolverRow() {
  static const std::regex row(
      R"(^(Riccati|Ipopt|Ceres)/(bounded|unconstrained)/(\d+)(/iterations:\d+)?$)");
  return row;
}

const Result* SolverResult(const Run& run, const std::string& backend, const std::string& kind,
                           const std::string& n) {
  for (const std::string& name : run.order) {
    std::smatch m;
    if (std::regex_match(name, m, SolverRow()) && m[1] == backend && m[2] == kind && m[3] == n) {
      return &run.results.at(name);
    }
  }
  return nullptr;
}

std::vector<std::string> SolverSizes(const Run& run) {
  std::vector<std::string> sizes;
  for (const std::string& name : run.order) {
    std::smatch m;
    if (std::regex_match(name, m, SolverRow()) &&
        std::find(sizes.begin(), sizes.end(), m[3].str()) == sizes.end()) {
      sizes.push_back(m[3].str());
    }
  }
  std::sort(sizes.begin(), sizes.end(),
            [](const std::string& a, const std::string& b) { return std::stol(a) < std::stol(b); });
  return sizes;
}

void RenderSolverTable(const Run& run, const std::string& kind,
                       const std::vector<std::string>& backends, std::ostream& md) {
  const std::vector<std::string> sizes = SolverSizes(run);
  md << "\n### " << kind << " problem\n\n| N |";
  std::string sep = "| ---: |";
  for (const std::string& b : backends) {
    md << " " << b << " iter. | " << b << " time | " << b << " /stage | " << b
       << " /(stage·iter.) |";
    sep += " ---: | ---: | ---: | ---: |";
    if (b != "Riccati") {
      md << " " << b << " / Riccati | " << b << " cost − Riccati's (rel.) |";
      sep += " ---: | ---: |";
    }
  }
  md << "\n" << sep << "\n";
  for (const std::string& n : sizes) {
    const Result* ric = SolverResult(run, "Riccati", kind, n);
    md << "| " << n << " |";
    for (const std::string& b : backends) {
      const Result* r = SolverResult(run, b, kind, n);
      if (!r || !r->error.empty()) {
        md << (r ? " **" + r->error + "** |" : " – |") << " – | – | – |"
           << (b != "Riccati" ? " – | – |" : "");
        continue;
      }
      const double t = Basis(*r), stages = std::stod(n);
      md << " " << Fixed(r->solver_iterations, 0) << " | " << Time(t) << " | " << Time(t / stages)
         << " | " << Time(t / (stages * std::max(1.0, r->solver_iterations))) << " |";
      if (b != "Riccati") {
        const bool ok = ric && ric->error.empty();
        md << " " << (ok ? Ratio(t / Basis(*ric)) : "–") << " | "
           << (ok ? Sig((r->cost - ric->cost) / std::abs(ric->cost), 2) : "–") << " |";
      }
    }
    md << "\n";
  }
}

void RenderSolvers(const Run& run, std::ostream& md) {
  if (SolverSizes(run).empty()) return;
  md << "\n## Ground-truth solvers (paper-sim tracking problem, cold start)\n\n"
     << "Riccati: the structure-exploiting interior point (solvers/riccati_solver.h); Ipopt: "
        "exact Hessian, MUMPS; Ceres: states parameterisation, unconstrained only. Times are "
     << BasisName()
     << " per solve; iter. = the solver's own iterations; ratios divide by Riccati's time in "
        "this run. A cost difference is relative to Riccati's cost (positive: Riccati lower).\n";
  RenderSolverTable(run, "bounded", {"Riccati", "Ipopt"}, md);
  RenderSolverTable(run, "unconstrained", {"Riccati", "Ipopt", "Ceres"}, md);
}

void RenderTargets(const Run& run, std::ostream& md) {
  auto time = [&](const std::string& name) {
    const auto it = run.results.find(name);
    return it == run.results.end() || !it->second.error.empty() ? NAN : Basis(it->second);
  };
  auto allocs = [&](const std::string& name) {
    const auto it = run.results.find(name);
    return it == run.results.end() ? NAN : it->second.allocs;
  };
  struct Row {
    std::string target, measured;
    bool met;
  };
  std::vector<Row> rows;
  auto ratio_row = [&](const std::string& what, const std::string& num, const std::string& den,
                       double at_least) {
    const double r = time(num) / time(den);
    rows.push_back({what + " ≥ " + Fixed(at_least, 0) + "×", Ratio(r), r >= at_least});
  };
  auto below_row = [&](const std::string& what, const std::string& name, double ns) {
    const double t = time(name);
    std::string measured = Time(t);
    const auto it = run.results.find(name);
    if (g_use_cpu && std::isfinite(t) && it != run.results.end()) {
      measured += " (real time " + Time(it->second.real_ns) + ")";
    }
    rows.push_back({what + " < " + Time(ns), std::isfinite(t) ? measured : "–", t < ns});
  };
  ratio_row("output update literal / structured, h = 15", "BM_CriticOutputUpdateLiteral/15",
            "BM_CriticOutputUpdateStructured/15", 100);
  ratio_row("output update literal / structured, h = 64", "BM_CriticOutputUpdateLiteral/64",
            "BM_CriticOutputUpdateStructured/64", 1000);
  below_row("structured output update, h = 15", "BM_CriticOutputUpdateStructured/15", 100);
  below_row("whole control step, fixed size, h = 15", "BM_ControlStepFixed/15", 2000);
  const double a = allocs("BM_ControlStepFixed/15");
  rows.push_back({"control step heap allocations, h = 15: 0", Sig(a), a == 0.0});
  // Issue 29: ac-certified's step with a trained correction (gate open every step, h = 6, with
  // the null-space term: README's hardware set-ups) stays under 2 µs and allocation-free.
  below_row("ac-certified step with a trained correction, h = 6, k_σ = 2", "BM_CertifiedStep/6/2/1",
            2000);
  const double t = allocs("BM_CertifiedStep/6/2/1");
  rows.push_back(
      {"ac-certified step with a trained correction, heap allocations: 0", Sig(t), t == 0.0});
  // Issue 27 S2: a filter call where the singularity barrier binds (its search on λ, each step
  // a solve of the decrease) within a tenth of a 500 Hz period, leaving the loop its time.
  below_row("filter call where the singularity barrier binds", "BM_LyapunovFilterBarrier", 200e3);
  ratio_row("FK + Jacobian KDL / lyapac", "BM_FkJacobianKdl", "BM_FkJacobianLyapac", 3);
  // Issue 13: the Riccati ground truth on the bounded paper problem, cold start.
  below_row("Riccati, bounded paper problem, N = 1000", "Riccati/bounded/1000", 20e6);
  below_row("Riccati, bounded paper problem, N = 5000", "Riccati/bounded/5000", 100e6);
  for (const char* n : {"1000", "5000"}) {
    const Result* r = SolverResult(run, "Riccati", "bounded", n);
    const Result* i = SolverResult(run, "Ipopt", "bounded", n);
    const double ratio =
        r && i && r->error.empty() && i->error.empty() ? Basis(*i) / Basis(*r) : NAN;
    rows.push_back({std::string("Ipopt / Riccati, bounded, N = ") + n + " ≥ 30×", Ratio(ratio),
                    ratio >= 30.0});
  }
  for (const char* n : {"250", "1000", "5000"}) {
    const Result* r = SolverResult(run, "Riccati", "bounded", n);
    const Result* i = SolverResult(run, "Ipopt", "bounded", n);
    if (!r || !i) continue;
    const double d = std::abs(r->cost - i->cost) / std::abs(i->cost);
    rows.push_back({std::string("Riccati cost = Ipopt's to 1e-8 relative, bounded, N = ") + n,
                    Sig(d, 2), d <= 1e-8});
  }
  md << "\n## Targets (issues 5, 13 and 29; measured, not asserted; " << BasisName()
     << ")\n\n| target | this run | met |\n"
     << "| --- | ---: | :---: |\n";
  for (const Row& r : rows) {
    const bool known = r.measured != "–";
    md << "| " << r.target << " | " << r.measured << " | "
       << (known ? (r.met ? "yes" : "**no**") : "not run") << " |\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  std::vector<std::string> notes, files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--time" && i + 1 < argc) {
      const std::string t = argv[++i];
      if (t != "cpu" && t != "real") {
        std::cerr << "bench_report: --time: expected 'cpu' or 'real', got '" << t << "'\n";
        return 2;
      }
      g_use_cpu = t == "cpu";
    } else if (a == "--note" && i + 1 < argc) {
      notes.push_back(argv[++i]);
    } else if (a.rfind("--", 0) == 0) {
      std::cerr << "bench_report: unknown option " << a << "\n";
      return 2;
    } else {
      files.push_back(a);
    }
  }
  if (out.empty() || files.empty()) {
    std::cerr
        << "usage: bench_report --out bench.md [--time cpu|real] [--note TEXT]... file.json...\n";
    return 2;
  }
  Run run;
  try {
    for (const std::string& f : files) Load(f, &run);
  } catch (const std::exception& e) {
    std::cerr << "bench_report: " << e.what() << "\n";
    return 1;
  }
  std::ostringstream md;
  md << "# lyapac microbenchmarks\n\n";
  for (const std::string& line : run.context_lines) {
    if (line.rfind("- ", 0) == 0) {
      md << line << "\n";
    } else {
      md << "- " << line << "\n";
    }
  }
  for (const std::string& n : notes) md << "- " << n << "\n";
  md << "\nTimes are medians over the repetitions when the run has several (cv = coefficient of "
        "variation of the real time over them), else one repetition. Ratios, targets and GFLOP/s "
        "use the "
     << BasisName()
     << " and divide times from this run only. GFLOP/s = nominal flops per call "
        "(bench/flops.h: the algorithm's operation count, not counted instructions) / time.\n";
  RenderTargets(run, md);
  for (const auto& f : Families()) RenderFamily(f, run, md);
  RenderSolvers(run, md);
  // Anything no family or the solver section claims.
  std::vector<std::string> other;
  for (const std::string& name : run.order) {
    bool claimed = std::regex_match(name, SolverRow());
    for (const auto& f : Families()) claimed = claimed || Match(f, name).has_value();
    if (!claimed) other.push_back(name);
  }
  if (!other.empty()) {
    md << "\n## Other\n\n| benchmark | real time | CPU time | GFLOP/s |\n| --- | ---: | ---: | "
          "---: |\n";
    for (const std::string& name : other) {
      const Result& r = run.results.at(name);
      md << "| " << name << " | " << Time(r.real_ns) << " | " << Time(r.cpu_ns) << " | "
         << Fixed(r.flops / Basis(r), 2) << " |\n";
    }
  }
  const std::string tmp = out + ".tmp";
  {
    std::ofstream f(tmp);
    f << md.str();
    if (!f) {
      std::cerr << "bench_report: cannot write " << tmp << "\n";
      return 1;
    }
  }
  if (std::rename(tmp.c_str(), out.c_str()) != 0) {
    std::cerr << "bench_report: cannot rename " << tmp << " to " << out << "\n";
    return 1;
  }
  if (run.any_error) {
    std::cerr << "bench_report: some benchmarks reported errors (failed correctness checks)\n";
    return 1;
  }
  return 0;
}
