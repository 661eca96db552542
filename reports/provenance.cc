#include "reports/provenance.h"

#include <sys/utsname.h>
#include <unistd.h>

#include <thread>

#include "lyapac_build_info.h"
#include "lyapac_git_revision.h"

namespace lyapac::reports {

std::string GitRevision() { return LYAPAC_GIT_REVISION; }

nlohmann::json Provenance() {
  nlohmann::json j;
  j["git_revision"] = GitRevision();
  j["lyapac_version"] = LYAPAC_VERSION;
  j["compiler"] = LYAPAC_COMPILER;
  j["build_type"] = LYAPAC_BUILD_TYPE;
  j["libraries"] = {
      {"eigen", LYAPAC_EIGEN_VERSION},
      {"ipopt", LYAPAC_IPOPT_VERSION},
      {"ipopt_linear_solver", "mumps (the linear_solver option lyapac passes by default)"},
      {"nlopt", LYAPAC_NLOPT_VERSION},
      {"sundials", LYAPAC_SUNDIALS_VERSION},
      {"ceres", LYAPAC_CERES_VERSION},
      {"orocos_kdl", LYAPAC_KDL_VERSION},
      {"yaml_cpp", LYAPAC_YAMLCPP_VERSION}};
  struct utsname u {};
  nlohmann::json m;
  if (uname(&u) == 0) {
    m["system"] = u.sysname;
    m["release"] = u.release;
    m["arch"] = u.machine;
    m["host"] = u.nodename;
  }
  m["hardware_threads"] = std::thread::hardware_concurrency();
  j["machine"] = m;
  return j;
}

}  // namespace lyapac::reports
