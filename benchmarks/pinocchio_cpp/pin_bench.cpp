// pin_bench.cpp -- times Pinocchio's dynamics algorithms, instantiated from
// Pinocchio's C++ headers only (no link against the wheel's libpinocchio_*,
// no URDF parser), on models rebuilt from the plain-text files that run.py
// writes with the pin wheel (model_text()).
//
// Why header-only: built with -march=native, Eigen's alignment changes the
// layout of pinocchio::Data, so such code must not exchange Pinocchio objects
// with the wheel's precompiled libraries (see README.md).
//
// Usage (normally called through run.py):
//   pin_bench info
//   pin_bench check <model.txt> <n_states> <seed>
//       prints JSON with n_states random states (q, v, a, tau) and the C++
//       outputs of every algorithm, for comparison with the Python wheel.
//   pin_bench bench [--n N] [--reps R] [--seed S] [--raw] name=model.txt [name=model.txt ...]
//       prints JSON {robot: {algorithm: {"median_ns": .., "min_ns": ..}}}
//       (with --raw, also "samples_ns": the ns per call of every batch, in order)
//       timed with CLOCK_THREAD_CPUTIME_ID, per call, over R batches of N
//       precomputed random states.

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/regressor.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace pin = pinocchio;
typedef pin::Model Model;
typedef pin::Data Data;
typedef Eigen::VectorXd VectorXd;

// ---------------------------------------------------------------- model file

static pin::JointModel make_joint(const std::string & type, const Eigen::Vector3d & axis)
{
  if (type == "JointModelRX") return pin::JointModelRX();
  if (type == "JointModelRY") return pin::JointModelRY();
  if (type == "JointModelRZ") return pin::JointModelRZ();
  if (type == "JointModelRUBX") return pin::JointModelRUBX();
  if (type == "JointModelRUBY") return pin::JointModelRUBY();
  if (type == "JointModelRUBZ") return pin::JointModelRUBZ();
  if (type == "JointModelPX") return pin::JointModelPX();
  if (type == "JointModelPY") return pin::JointModelPY();
  if (type == "JointModelPZ") return pin::JointModelPZ();
  if (type == "JointModelRevoluteUnaligned") return pin::JointModelRevoluteUnaligned(axis);
  if (type == "JointModelRevoluteUnboundedUnaligned")
    return pin::JointModelRevoluteUnboundedUnaligned(axis);
  if (type == "JointModelPrismaticUnaligned") return pin::JointModelPrismaticUnaligned(axis);
  throw std::runtime_error("unsupported joint type in model file: " + type);
}

static void expect(std::istream & in, const std::string & word)
{
  std::string tok;
  if (!(in >> tok) || tok != word)
    throw std::runtime_error("model file: expected '" + word + "', got '" + tok + "'");
}

// Format (whitespace separated, written by run.py's model_text()):
//   serialdyn-pinocchio-model 1
//   name <name>
//   gravity <lx ly lz ax ay az>
//   njoints <N>            (joints after the universe)
//   joint <id> <parent> <name> <type> <axis 3> <R 9 row-major> <p 3>
//         <mass> <lever 3> <I_com 9 row-major> <nv_j> <armature nv_j>
//   frame <name> <parent joint> <R 9 row-major> <p 3>     (optional, at most one: the tip
//         frame that the frame algorithms are timed on)
//   end
static Model load_model(const std::string & path)
{
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open model file " + path);
  expect(in, "serialdyn-pinocchio-model");
  int version = 0;
  in >> version;
  if (version != 1) throw std::runtime_error("model file: unsupported version");
  Model model;
  expect(in, "name");
  in >> model.name;
  expect(in, "gravity");
  Eigen::Matrix<double, 6, 1> g;
  for (int k = 0; k < 6; ++k) in >> g[k];
  model.gravity = pin::Motion(g);
  expect(in, "njoints");
  int nj = 0;
  in >> nj;
  std::vector<std::pair<int, VectorXd>> armatures;
  for (int j = 0; j < nj; ++j)
  {
    expect(in, "joint");
    int id, parent;
    std::string name, type;
    in >> id >> parent >> name >> type;
    Eigen::Vector3d axis, p, lever;
    Eigen::Matrix3d R, I;
    for (int k = 0; k < 3; ++k) in >> axis[k];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) in >> R(r, c);
    for (int k = 0; k < 3; ++k) in >> p[k];
    double mass;
    in >> mass;
    for (int k = 0; k < 3; ++k) in >> lever[k];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) in >> I(r, c);
    int nvj;
    in >> nvj;
    VectorXd arm(nvj);
    for (int k = 0; k < nvj; ++k) in >> arm[k];
    if (!in) throw std::runtime_error("model file: truncated joint line");

    pin::JointIndex jid =
      model.addJoint(pin::JointIndex(parent), make_joint(type, axis), pin::SE3(R, p), name);
    if (int(jid) != id) throw std::runtime_error("model file: joint ids out of order");
    model.appendBodyToJoint(jid, pin::Inertia(mass, lever, pin::Symmetric3(I)),
                            pin::SE3::Identity());
    armatures.emplace_back(model.joints[jid].idx_v(), arm);
  }
  std::string tok;
  in >> tok;
  if (tok == "frame")
  {
    std::string name;
    int parent;
    in >> name >> parent;
    Eigen::Matrix3d R;
    Eigen::Vector3d p;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) in >> R(r, c);
    for (int k = 0; k < 3; ++k) in >> p[k];
    if (!in || parent < 1 || parent >= model.njoints)
      throw std::runtime_error("model file: bad frame line");
    model.addFrame(pin::Frame(name, pin::JointIndex(parent), pin::SE3(R, p), pin::OP_FRAME));
    in >> tok;
  }
  if (tok != "end") throw std::runtime_error("model file: expected 'end', got '" + tok + "'");
  for (auto & a : armatures) model.armature.segment(a.first, a.second.size()) = a.second;
  return model;
}

// ---------------------------------------------------------------- states

struct States
{
  std::vector<VectorXd> q, v, a, tau;
};

static States random_states(const Model & model, int n, unsigned long seed)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  auto rand_vec = [&](double scale) {
    VectorXd x(model.nv);
    for (int k = 0; k < model.nv; ++k) x[k] = scale * U(rng);
    return x;
  };
  const VectorXd q0 = pin::neutral(model);
  States s;
  for (int i = 0; i < n; ++i)
  {
    // q = neutral (+) random tangent: valid for (cos, sin) continuous joints too
    s.q.push_back(pin::integrate(model, q0, rand_vec(M_PI)));
    s.v.push_back(rand_vec(2.0));
    s.a.push_back(rand_vec(5.0));
    s.tau.push_back(rand_vec(20.0));
  }
  return s;
}

// ---------------------------------------------------------------- algorithms

static const char * const ALGORITHMS[] = {
  "rnea", "crba", "computeGeneralizedGravity", "nonLinearEffects", "aba", "computeCoriolisMatrix",
  "computeRNEADerivatives", "computeABADerivatives", "computeJointTorqueRegressor",
  // the last three need the model's tip frame (a "frame" line in the model file)
  "framePlacement", "computeFrameJacobian", "frameClassicalAcceleration"};
static const int N_ALGORITHMS = sizeof(ALGORITHMS) / sizeof(ALGORITHMS[0]);
static const int N_FRAME_ALGORITHMS = 3;

// The tip frame: the one a "frame" line added (the universe frame 0 is always there).
static bool has_tip(const Model & m) { return m.frames.size() > 1; }
static pin::FrameIndex tip(const Model & m) { return pin::FrameIndex(m.frames.size() - 1); }

// The algorithms timed on this model: the frame ones only if it has a tip frame.
static int n_algorithms(const Model & m)
{
  return has_tip(m) ? N_ALGORITHMS : N_ALGORITHMS - N_FRAME_ALGORITHMS;
}

// Runs algorithm number `which` (index into ALGORITHMS) once on every state.
// One loop per algorithm, calling Pinocchio directly: no indirection per call.
// Each result feeds a sum so that no call can be optimised away.
static double run_batch(int which, const Model & m, Data & d, const States & s)
{
  const int n = int(s.q.size());
  double sink = 0.0;
  Data::Matrix6x J = Data::Matrix6x::Zero(6, m.nv); // computeFrameJacobian wants it zeroed once
  const VectorXd zero = VectorXd::Zero(m.nv);
  switch (which)
  {
  case 0:
    for (int i = 0; i < n; ++i) sink += pin::rnea(m, d, s.q[i], s.v[i], s.a[i])[0];
    break;
  case 1: // crba fills the upper triangle of data.M only
    for (int i = 0; i < n; ++i) sink += pin::crba(m, d, s.q[i])(0, m.nv - 1);
    break;
  case 2:
    for (int i = 0; i < n; ++i) sink += pin::computeGeneralizedGravity(m, d, s.q[i])[0];
    break;
  case 3:
    for (int i = 0; i < n; ++i) sink += pin::nonLinearEffects(m, d, s.q[i], s.v[i])[0];
    break;
  case 4:
    for (int i = 0; i < n; ++i) sink += pin::aba(m, d, s.q[i], s.v[i], s.tau[i])[0];
    break;
  case 5:
    for (int i = 0; i < n; ++i) sink += pin::computeCoriolisMatrix(m, d, s.q[i], s.v[i])(0, m.nv - 1);
    break;
  case 6: // d tau/d q, d tau/d v (and d tau/d a = M) into data
    for (int i = 0; i < n; ++i)
    {
      pin::computeRNEADerivatives(m, d, s.q[i], s.v[i], s.a[i]);
      sink += d.dtau_dq(0, m.nv - 1) + d.dtau_dv(0, m.nv - 1);
    }
    break;
  case 7: // d ddq/d q, d ddq/d v, M^-1 into data
    for (int i = 0; i < n; ++i)
    {
      pin::computeABADerivatives(m, d, s.q[i], s.v[i], s.tau[i]);
      sink += d.ddq_dq(0, m.nv - 1) + d.ddq_dv(0, m.nv - 1) + d.Minv(0, m.nv - 1);
    }
    break;
  case 8: // Y(q, v, a) with tau = Y pi, 10 columns a joint
    for (int i = 0; i < n; ++i)
      sink += pin::computeJointTorqueRegressor(m, d, s.q[i], s.v[i], s.a[i])(m.nv - 1, 0);
    break;
  case 9: // the tip's pose: the joints' placements, then the frame's
    for (int i = 0; i < n; ++i)
    {
      pin::forwardKinematics(m, d, s.q[i]);
      sink += pin::updateFramePlacement(m, d, tip(m)).translation()[0];
    }
    break;
  case 10: // the tip's Jacobian (it computes the placements along the tip's support itself)
    for (int i = 0; i < n; ++i)
    {
      pin::computeFrameJacobian(m, d, s.q[i], tip(m), pin::LOCAL_WORLD_ALIGNED, J);
      sink += J(0, m.nv - 1);
    }
    break;
  case 11: // J-dot v of the tip: its classical acceleration at zero joint acceleration
    for (int i = 0; i < n; ++i)
    {
      pin::forwardKinematics(m, d, s.q[i], s.v[i], zero);
      sink += pin::getFrameClassicalAcceleration(m, d, tip(m), pin::LOCAL_WORLD_ALIGNED).linear()[0];
    }
    break;
  default:
    throw std::runtime_error("bad algorithm index");
  }
  return sink;
}

static double thread_ns()
{
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e9 + double(ts.tv_nsec);
}

// ---------------------------------------------------------------- output

static void print_vec(std::ostream & os, const VectorXd & x)
{
  os << "[";
  for (int k = 0; k < x.size(); ++k)
  {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", x[k]);
    os << (k ? "," : "") << buf;
  }
  os << "]";
}

static void print_mat(std::ostream & os, const Eigen::MatrixXd & M)
{
  os << "[";
  for (int r = 0; r < M.rows(); ++r)
  {
    os << (r ? "," : "");
    print_vec(os, M.row(r).transpose());
  }
  os << "]";
}

static int cmd_info()
{
  std::cout << "{\"pinocchio\":\"" << PINOCCHIO_VERSION << "\",\"eigen\":\"" << EIGEN_WORLD_VERSION
            << "." << EIGEN_MAJOR_VERSION << "." << EIGEN_MINOR_VERSION
            << "\",\"sizeof_Data\":" << sizeof(Data) << ",\"sizeof_Model\":" << sizeof(Model)
            << ",\"EIGEN_MAX_ALIGN_BYTES\":" << EIGEN_MAX_ALIGN_BYTES
#ifdef NDEBUG
            << ",\"NDEBUG\":true"
#else
            << ",\"NDEBUG\":false"
#endif
#ifdef __VERSION__
            << ",\"compiler\":\"" << __VERSION__ << "\""
#endif
            << "}" << std::endl;
  return 0;
}

static int cmd_check(const std::string & path, int n, unsigned long seed)
{
  const Model model = load_model(path);
  Data data(model);
  const States s = random_states(model, n, seed);
  std::ostream & os = std::cout;
  os << "{\"name\":\"" << model.name << "\",\"nq\":" << model.nq << ",\"nv\":" << model.nv
     << ",\"states\":[";
  for (int i = 0; i < n; ++i)
  {
    os << (i ? "," : "") << "\n{\"q\":";
    print_vec(os, s.q[i]);
    os << ",\"v\":";
    print_vec(os, s.v[i]);
    os << ",\"a\":";
    print_vec(os, s.a[i]);
    os << ",\"tau\":";
    print_vec(os, s.tau[i]);
    os << ",\"rnea\":";
    print_vec(os, pin::rnea(model, data, s.q[i], s.v[i], s.a[i]));
    data.M.setZero();
    os << ",\"crba\":";
    print_mat(os, pin::crba(model, data, s.q[i]));
    os << ",\"computeGeneralizedGravity\":";
    print_vec(os, pin::computeGeneralizedGravity(model, data, s.q[i]));
    os << ",\"nonLinearEffects\":";
    print_vec(os, pin::nonLinearEffects(model, data, s.q[i], s.v[i]));
    os << ",\"aba\":";
    print_vec(os, pin::aba(model, data, s.q[i], s.v[i], s.tau[i]));
    os << ",\"computeCoriolisMatrix\":";
    print_mat(os, pin::computeCoriolisMatrix(model, data, s.q[i], s.v[i]));
    os << ",\"computeJointTorqueRegressor\":";
    print_mat(os, pin::computeJointTorqueRegressor(model, data, s.q[i], s.v[i], s.a[i]));
    if (has_tip(model))
    {
      pin::forwardKinematics(model, data, s.q[i]);
      os << ",\"framePlacement\":";
      print_mat(os, pin::updateFramePlacement(model, data, tip(model)).toHomogeneousMatrix());
      Data::Matrix6x J = Data::Matrix6x::Zero(6, model.nv);
      pin::computeFrameJacobian(model, data, s.q[i], tip(model), pin::LOCAL_WORLD_ALIGNED, J);
      os << ",\"computeFrameJacobian\":";
      print_mat(os, J);
      pin::forwardKinematics(model, data, s.q[i], s.v[i], VectorXd::Zero(model.nv));
      os << ",\"frameClassicalAcceleration\":";
      print_vec(os, pin::getFrameClassicalAcceleration(model, data, tip(model), pin::LOCAL_WORLD_ALIGNED)
                      .toVector());
    }
    os << "}";
  }
  os << "]}" << std::endl;
  return 0;
}

static double median(std::vector<double> x)
{
  std::sort(x.begin(), x.end());
  const size_t n = x.size();
  return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

static int cmd_bench(int argc, char ** argv)
{
  int n = 1000, reps = 30;
  bool raw = false;
  unsigned long seed = 1;
  std::vector<std::pair<std::string, std::string>> robots;
  for (int k = 0; k < argc; ++k)
  {
    std::string arg = argv[k];
    if (arg == "--n" && k + 1 < argc) n = std::atoi(argv[++k]);
    else if (arg == "--reps" && k + 1 < argc) reps = std::atoi(argv[++k]);
    else if (arg == "--seed" && k + 1 < argc) seed = std::strtoul(argv[++k], nullptr, 10);
    else if (arg == "--raw") raw = true;
    else
    {
      const size_t eq = arg.find('=');
      if (eq == std::string::npos) throw std::runtime_error("expected name=model.txt, got " + arg);
      robots.emplace_back(arg.substr(0, eq), arg.substr(eq + 1));
    }
  }
  if (n < 1 || reps < 1) throw std::runtime_error("--n and --reps must be positive");
  volatile double sink = 0.0;

  std::ostringstream out;
  out << "{";
  for (size_t r = 0; r < robots.size(); ++r)
  {
    const Model model = load_model(robots[r].second);
    Data data(model);
    const States s = random_states(model, n, seed);
    const int na = n_algorithms(model);
    // warm-up: one batch of each algorithm
    for (int a = 0; a < na; ++a) sink = sink + run_batch(a, model, data, s);
    // interleave the algorithms inside each repetition so that slow phases of
    // the shared machine hit all of them alike
    std::vector<std::vector<double>> per_call(na);
    for (int rep = 0; rep < reps; ++rep)
      for (int a = 0; a < na; ++a)
      {
        const double t0 = thread_ns();
        sink = sink + run_batch(a, model, data, s);
        const double t1 = thread_ns();
        per_call[a].push_back((t1 - t0) / n);
      }
    out << (r ? "," : "") << "\n\"" << robots[r].first << "\":{";
    for (int a = 0; a < na; ++a)
    {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s\"%s\":{\"median_ns\":%.2f,\"min_ns\":%.2f",
                    a ? "," : "", ALGORITHMS[a], median(per_call[a]),
                    *std::min_element(per_call[a].begin(), per_call[a].end()));
      out << buf;
      if (raw)
      {
        out << ",\"samples_ns\":[";
        for (int rep = 0; rep < reps; ++rep)
        {
          std::snprintf(buf, sizeof buf, "%s%.2f", rep ? "," : "", per_call[a][rep]);
          out << buf;
        }
        out << "]";
      }
      out << "}";
    }
    out << "}";
    std::cerr << "pin_bench: " << robots[r].first << " nq=" << model.nq << " nv=" << model.nv
              << " done" << std::endl;
  }
  out << "\n}";
  std::cout << out.str() << std::endl;
  std::cerr << "pin_bench: sink " << double(sink) << std::endl;
  return 0;
}

int main(int argc, char ** argv)
{
  try
  {
    if (argc >= 2 && std::strcmp(argv[1], "info") == 0) return cmd_info();
    if (argc == 5 && std::strcmp(argv[1], "check") == 0)
      return cmd_check(argv[2], std::atoi(argv[3]), std::strtoul(argv[4], nullptr, 10));
    if (argc >= 3 && std::strcmp(argv[1], "bench") == 0) return cmd_bench(argc - 2, argv + 2);
    std::cerr << "usage: pin_bench info | check MODEL N SEED | bench [--n N] [--reps R] "
                 "[--seed S] [--raw] NAME=MODEL...\n";
    return 2;
  }
  catch (const std::exception & e)
  {
    std::cerr << "pin_bench: error: " << e.what() << std::endl;
    return 1;
  }
}
